// Stability of equilibria (stability.h): validation, the helix / straight / general dispatch, the verdict.
#include "helix_rod/stability/stability.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>

#include "chart_scan.h"
#include "constant_coefficient.h"
#include "integrated.h"
#include "verdict.h"

namespace helix_rod::core {

using stability_detail::Coefficients;
using stability_detail::ScanOutcome;

const char* toString(Stability s) {
  switch (s) {
    case Stability::STABLE:
      return "STABLE";
    case Stability::UNSTABLE:
      return "UNSTABLE";
    default:
      return "UNKNOWN";
  }
}

const char* toString(StabilityBoundary b) {
  return b == StabilityBoundary::CANTILEVER ? "CANTILEVER" : "BOTH_CLAMPED";
}

std::string stateError(const CosseratState& st) {
  if (!st.r.allFinite() || !st.D.allFinite() || !st.n.allFinite() || !st.m.allFinite())
    return "the state has a NaN or Inf component";
  const double orth = (st.D.transpose() * st.D - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!(orth <= 1e-9)) return "the frame D is not orthonormal (|D^T D - I| = " + std::to_string(orth) + ")";
  if (!(st.D.determinant() > 0.0)) return "the frame D is not right-handed";
  return std::string();
}

namespace {

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

/// @p v as printf's "%.9g" (std::to_chars' general format is specified so), without printf's cost: the verdict's
/// note carries l* on every verdict, and snprintf was 5 % of a helix's cantilever verdict.
std::string g9(double v) {
  char b[32];
  const std::to_chars_result r = std::to_chars(b, b + sizeof b, v, std::chars_format::general, 9);
  return r.ec == std::errc() ? std::string(b, r.ptr) : fmt("%.9g", v);
}

/// What kind of equilibrium the base state is, in scaled variables.
struct Shape {
  bool straight = false;  // n and m along d3: straight (twisted) rod
  bool helix = false;     // constant coefficients in the frame turning with Omega
  Vec3 Omega = Vec3::Zero();
};

Shape classify(const Coefficients& q) {
  Shape sh;
  const Vec3& t = q.d3;
  const double mn = q.m.norm(), nn = q.n.norm();
  const double scale = std::max({1.0, mn, nn});
  if (t.cross(q.m).norm() <= 1e-10 * scale && t.cross(q.n).norm() <= 1e-10 * scale) {
    sh.straight = sh.helix = true;
    return sh;
  }
  if (nn <= 1e-14 * scale) {
    // No force: m is constant in space and d3 turns about it at the rate |m|/A.
    sh.helix = true;
    sh.Omega = q.m;
    return sh;
  }
  // A helix about k = n/|n| turning at the rate w: m = A w k + (F/w) t (docs: "Which equilibria are helices").
  const Vec3 k = q.n / nn;
  const double kt = k.dot(t), det = 1.0 - kt * kt;
  if (!(det > 1e-20)) return sh;
  const double mk = q.m.dot(k), mt = q.m.dot(t);
  const double a = (mk - kt * mt) / det, b = (mt - kt * mk) / det;
  const double res = (q.m - a * k - b * t).norm();
  if (res <= 1e-10 * scale && std::fabs(a * b - nn) <= 1e-10 * std::max(std::fabs(a * b), nn)) {
    sh.helix = true;
    sh.Omega = a * k;
  }
  return sh;
}

/// The coefficients at scaled arc length t of a helix whose base coefficients are q (turning with Omega).
Coefficients turned(const Coefficients& q, const Vec3& Omega, double t) {
  const double w = Omega.norm();
  if (!(w > 0.0)) return q;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(w * t, Omega / w).toRotationMatrix();
  Coefficients r = q;
  r.d3 = R * q.d3;
  r.m = R * q.m;
  return r;
}

StabilityVerdict unknown(StabilityBoundary b, const std::string& why) {
  StabilityVerdict v;
  v.boundary = b;
  v.stability = Stability::UNKNOWN;
  v.note = why;
  return v;
}

void scaleMode(double L, CriticalMode* mode) {
  double mx = 0.0;
  for (std::size_t i = 0; i < mode->s.size(); ++i) mx = std::max({mx, mode->dr[i].norm(), mode->dphi[i].norm()});
  for (std::size_t i = 0; i < mode->s.size(); ++i) {
    mode->s[i] *= L;
    if (mx > 0.0) {
      mode->dr[i] *= L / mx;
      mode->dphi[i] /= mx;
    }
  }
}

}  // namespace

// (helix_omega: classify's test of the helix identity m = a k + b t is ill-conditioned when the tangent is nearly
// parallel to the force (a near-straight helix: 1 - (k.t)^2 -> 0) and would send such a helix to the integrated path,
// exact but ~5 x slower.)
StabilityVerdict stability_detail::stabilityOf(const Rod& rod, const CosseratState& base, StabilityBoundary boundary,
                                               const StabilityOptions& opt, const StateEvaluator& exact,
                                               const Vec3* helix_omega, const ClampedRod* chart) {
  const std::string rerr = rodError(rod);
  if (!rerr.empty()) return unknown(boundary, "invalid rod: " + rerr);
  const std::string serr = stateError(base);
  if (!serr.empty()) return unknown(boundary, "invalid base state: " + serr);
  if (!(opt.horizon >= 1.0 && opt.horizon <= 10.0))
    return unknown(boundary, "invalid option horizon = " + fmt("%g", opt.horizon) + " (valid: [1, 10])");
  if (!(opt.tolerance >= 1e-14 && opt.tolerance <= 1e-4))
    return unknown(boundary, "invalid option tolerance = " + fmt("%g", opt.tolerance) + " (valid: [1e-14, 1e-4])");
  if (opt.mode_samples > 100000) return unknown(boundary, "invalid option mode_samples (at most 100000)");
  if (!(opt.spacing >= 0.01 && opt.spacing <= 1.0))
    return unknown(boundary, "invalid option spacing = " + fmt("%g", opt.spacing) + " (valid: [0.01, 1])");

  const double L = rod.length, A = rod.stiffness.A, c = rod.stiffness.C / rod.stiffness.A;
  Coefficients q0;
  q0.d3 = base.D.col(2).normalized();
  q0.m = base.m * (L / A);
  q0.n = base.n * (L * L / A);
  const double load = std::max(q0.m.norm() * std::max(1.0, 1.0 / c), std::sqrt(q0.n.norm()));
  if (!(load <= 1e5))
    return unknown(boundary, "load too large for the test: max(|m| L/A, sqrt(|n| L^2/A)) = " + fmt("%.3g", load) +
                                 " (at most 1e5)");
  const bool cantilever = boundary == StabilityBoundary::CANTILEVER;
  Shape shape = classify(q0);
  if (helix_omega && !shape.straight) {
    shape.helix = true;
    shape.Omega = *helix_omega;
  }
  // Without closed_form, only the both-ends straight rod (the reduced problem) keeps the exponential propagator.
  if (!opt.closed_form && !(shape.straight && !cantilever)) shape.helix = false;
  const bool semi = opt.tip_moment == TipMomentModel::SEMI_TANGENTIAL;

  stability_detail::IntegrationSetup su;
  su.L = L;
  su.A = A;
  su.c = c;
  su.tolerance = opt.tolerance;
  su.exact = exact ? &exact : nullptr;
  su.spacing = opt.spacing;

  // A clamped chart (not of constant coefficients, not near a degenerate form): its own derivative, no integration.
  ClampedJacobian chart_j;
  if (!shape.helix && chart && (cantilever ? opt.chart_derivative_cantilever : opt.chart_derivative)) {
    chart_j = ClampedJacobian(*chart, false);
    if (!chart_j.ok() || chart_j.displaced() || chart_j.constantCoefficients()) chart_j = ClampedJacobian();
  }
  const bool on_chart = chart_j.ok();

  StabilityVerdict v;
  v.boundary = boundary;
  v.closed_form = shape.helix;
  v.chart = on_chart;
  v.evaluator = !shape.helix && (on_chart || su.exact != nullptr);
  v.reduced = !cantilever && shape.straight;
  std::string note;  // a string, not a stream: the stream's set-up cost a fifth of a helix's cantilever verdict

  // The tip state (cantilever): the load's moment there decides the tip condition.
  Coefficients qL = q0;
  if (cantilever) {
    if (shape.helix) {
      qL = turned(q0, shape.Omega, 1.0);
    } else {
      std::string msg;
      if (!stability_detail::coefficientsAt(su, q0, L, &qL, &msg)) return unknown(boundary, msg);
    }
    const double mL = qL.m.norm();
    const bool has_moment = mL > 1e-9 * (1.0 + qL.n.norm());
    if (has_moment && !semi)
      return unknown(boundary, "cantilever with a tip moment |M| L/A = " + fmt("%.3g", mL) +
                                   " fixed in space (dead): not a conservative load for finite rotations, the energy "
                                   "criterion does not apply (use the semi-tangential model)");
    note += "cantilever under a dead tip force: Jacobi test from the free tip (natural condition ";
    note += (has_moment ? "dm(L) = dphi(L) x M / 2, semi-tangential tip moment" : "dm(L) = 0, no tip moment");
    note += ")";
  } else {
    note += "both ends clamped: conjugate-point test (det d(pose)/d(base wrench), Bretl & McCarthy 2014)";
    if (v.reduced)
      note += "; straight rod held with its tip at distance L: the axial force is indeterminate (det J = 0 for "
              "every s), verdict of the reduced problem (axial force held, tip free to slide along the axis)";
  }
  note += (shape.helix ? (shape.straight ? "; straight rod, matrix-exponential propagator"
                                         : "; helix, matrix-exponential propagator in the frame turning with it")
                       : on_chart ? "; on the chart's own derivative J(s) (no integration)"
                       : (su.exact ? "; integrated along the supplied exact state (rk8pd)"
                                   : "; equilibrium and Jacobi fields integrated (rk8pd)"));

  ScanOutcome sc;
  if (shape.helix) {
    // In the turning frame the coefficients are those at the base, for both directions of propagation.
    sc = cantilever ? stability_detail::scanConstantCantilever(q0, c, shape.Omega, shape.straight, semi, opt.horizon,
                                                                 opt.spacing)
                    : stability_detail::scanConstantBothClamped(q0, c, shape.Omega, shape.straight, opt.horizon,
                                                                  opt.spacing);
  } else if (on_chart) {
    sc = cantilever ? stability_detail::scanChartCantilever(chart_j, *chart, semi, opt.horizon, opt.spacing)
                    : stability_detail::scanChartBothClamped(chart_j, *chart, opt.horizon, opt.spacing);
  } else {
    sc = cantilever ? stability_detail::scanIntegratedCantilever(su, qL, semi, opt.horizon)
                    : stability_detail::scanIntegratedBothClamped(su, q0, opt.horizon);
  }
  v.steps = sc.steps;
  if (!sc.ok) return unknown(boundary, note + "; failed: " + sc.message);

  if (sc.found) {
    v.critical_length = sc.x_root;
    v.margin = std::min(sc.x_root, opt.horizon) - 1.0;
    if (sc.x_root <= 1.0) {
      v.stability = Stability::UNSTABLE;
      v.conjugate_point = sc.x_root;
      note += "; conjugate point at l*/L = " + g9(sc.x_root) + (cantilever ? " (from the free tip)" : "");
    } else {
      v.stability = Stability::STABLE;
      note += "; no conjugate point in (0, L], first one of the continued solution at l*/L = " + g9(sc.x_root);
    }
    if (sc.double_root) note += " (double: symmetric mode pair)";
    CriticalMode& mode = v.mode;
    mode.found = true;
    mode.arc_length = (cantilever ? 1.0 - sc.x_root : sc.x_root) * L;
    if (!cantilever) {
      mode.base_wrench.head<3>() = sc.combination.head<3>() * (A / (L * L));
      mode.base_wrench.tail<3>() = sc.combination.tail<3>() * (A / L);
    } else {
      // Constant path: the combination is in the turning frame at s = L.
      const Vec3 w = sc.combination.head<3>();
      mode.tip_rotation = shape.helix ? turned(Coefficients{w, Vec3::Zero(), Vec3::Zero()}, shape.Omega, 1.0).d3 : w;
    }
    if (opt.mode_samples > 1) {
      bool ok = true;
      if (shape.helix) {
        stability_detail::sampleConstantMode(q0, c, shape.Omega, cantilever, semi, sc.combination, sc.x_root,
                                             opt.mode_samples, &mode.s, &mode.dr, &mode.dphi);
      } else if (on_chart) {
        ok = stability_detail::sampleChartMode(chart_j, *chart, cantilever, semi, sc.combination, sc.x_root,
                                               opt.mode_samples, &mode.s, &mode.dr, &mode.dphi);
      } else {
        ok = stability_detail::sampleIntegratedMode(su, q0, qL, cantilever, semi, sc.combination, sc.x_root,
                                                    opt.mode_samples, &mode.s, &mode.dr, &mode.dphi);
      }
      if (ok) scaleMode(L, &mode);
      else note += "; the mode could not be sampled";
    }
  } else {
    v.stability = Stability::STABLE;
    v.margin = opt.horizon - 1.0;
    note += "; no conjugate point within " + fmt("%g", opt.horizon) + " L (margin capped)";
  }
  v.note = std::move(note);
  return v;
}

StabilityVerdict equilibriumStability(const Rod& rod, const CosseratState& base, StabilityBoundary boundary,
                                      const StabilityOptions& opt, const StateEvaluator& exact) {
  return stability_detail::stabilityOf(rod, base, boundary, opt, exact, nullptr, nullptr);
}

StabilityVerdict bothClampedStability(const Rod& rod, const CosseratState& base, const StabilityOptions& opt,
                                      const StateEvaluator& exact) {
  return equilibriumStability(rod, base, StabilityBoundary::BOTH_CLAMPED, opt, exact);
}

StabilityVerdict cantileverStability(const Rod& rod, const CosseratState& base, const StabilityOptions& opt,
                                     const StateEvaluator& exact) {
  return equilibriumStability(rod, base, StabilityBoundary::CANTILEVER, opt, exact);
}

namespace {
CosseratState helixStateAt(const HelixBranch& b, const Vec3& F, const Vec3& M, double s) {
  CosseratState st;
  st.r = positionAt(b, s);
  const Eigen::Matrix3d Fr = frameAt(b, s);  // columns tangent, normal, binormal
  st.D.col(0) = Fr.col(1);
  st.D.col(1) = Fr.col(2);
  st.D.col(2) = Fr.col(0);
  st.n = F;
  st.m = M + (b.tip_pose.position - st.r).cross(F);  // moment about r(s) (physics.md §2)
  return st;
}
}  // namespace

CosseratState helixBaseState(const HelixBranch& b) {
  Vec3 F, M;
  branchWrench(b, &F, &M);
  return helixStateAt(b, F, M, 0.0);
}

StateEvaluator helixEvaluator(const HelixBranch& b) {
  Vec3 F, M;
  branchWrench(b, &F, &M);
  return [b, F, M](double s) { return helixStateAt(b, F, M, s); };
}

StabilityVerdict helixStability(const Rod& rod, const HelixBranch& branch, const StabilityOptions& opt,
                                StabilityBoundary boundary) {
  if (branch.status != Status::OK && branch.status != Status::STRAIGHT && branch.status != Status::PURE_COUPLE)
    return unknown(boundary, std::string("not a helix branch (status ") + toString(branch.status) + ")");
  if (branch.status != Status::OK) return equilibriumStability(rod, helixBaseState(branch), boundary, opt);
  // The frame of a helix turns about its axis k at psi' = omega (scaled: omega L).
  const Vec3 omega = branch.omega * rod.length * branch.axis_direction;
  return stability_detail::stabilityOf(rod, helixBaseState(branch), boundary, opt, StateEvaluator(), &omega, nullptr);
}

}  // namespace helix_rod::core
