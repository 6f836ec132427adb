// The node's stability API (clamped_stability.h): clamped equilibria, helix branches, the stable branch rule, snap.
#include "helix_rod/stability/clamped_stability.h"

#include "helix_rod/equilibria/clamped_search.h"
#include "helix_rod/util.h"

#include <Eigen/Dense>
#include <Eigen/SVD>

#include <cmath>
#include <cstdio>
#include <limits>

#include "verdict.h"

namespace helix_rod::core {

namespace {

StabilityVerdict unknownVerdict(StabilityBoundary boundary, const std::string& why) {
  StabilityVerdict v;
  v.stability = Stability::UNKNOWN;
  v.boundary = boundary;
  v.note = why;
  return v;
}

/// Rotation vector of q (shortest rotation, |angle| <= pi).
Vec3 rotationVector(const Quat& q) {
  Eigen::AngleAxisd aa(q.normalized());
  double ang = aa.angle();
  Vec3 ax = aa.axis();
  if (ang > 3.14159265358979323846) ang -= 2.0 * 3.14159265358979323846;
  return ang * ax;
}

/// Total potential used to rank snap candidates: elastic energy, minus the dead force's work for a cantilever.
double totalPotential(const ClampedEquilibrium& e, StabilityBoundary boundary) {
  return boundary == StabilityBoundary::CANTILEVER ? e.energy - e.base_force.dot(e.tip_pose.position) : e.energy;
}

/// A snap at a fixed tip pose or load releases energy: its landing place has a total potential (elastic energy, minus
/// F . r(L) for a cantilever) below the start's, to this fraction of the rod's energy scale A/L (the members of a
/// nearly neutral circle of equilibria differ by ~1e-9 of it).
constexpr double kSnapPotentialSlack = 1e-9;

/// True when @p e lies below @p start's total potential (kSnapPotentialSlack): a place a snap from @p start at the same
/// tip pose or load can land. Not decided (true) for a cantilever with a tip moment: totalPotential leaves out the
/// moment's work, which has no global potential.
bool belowInPotential(const Rod& rod, const ClampedEquilibrium& e, const ClampedEquilibrium& start,
                      StabilityBoundary boundary) {
  const double A = rod.stiffness.A, L = rod.length;
  if (boundary == StabilityBoundary::CANTILEVER && start.tip_moment.norm() * L / A > 1e-12) return true;
  return totalPotential(e, boundary) <= totalPotential(start, boundary) + kSnapPotentialSlack * A / L;
}

/// Cantilever: the unit (scaled) direction dm(0) L/A whose chart rotation field fits the mode's.
bool cantileverDirection(const Rod& rod, const ClampedEquilibrium& start, const CriticalMode& mode, Vec3* dir,
                         std::string* why) {
  const double A = rod.stiffness.A, L = rod.length;
  std::vector<double> s = mode.s;
  std::vector<Vec3> target = mode.dphi;
  if (s.size() < 2) {
    s.assign(1, L);
    target.assign(1, mode.tip_rotation);
  }
  const std::size_t n = s.size();
  std::vector<Quat> q0(n);
  for (std::size_t i = 0; i < n; ++i) q0[i] = clampedPose(start.rod, s[i]).orientation;
  Eigen::MatrixXd G(3 * n, 3);
  Eigen::VectorXd b(3 * n);
  const double h = 1e-6;  // scaled step in m(0) L/A
  for (int k = 0; k < 3; ++k) {
    Vec3 m0 = start.base_moment;
    m0[k] += h * A / L;
    const ClampedRod cp = clampedRod(rod, start.base_force, m0);
    if (!cp.ok) {
      *why = "the chart of the perturbed base moment failed: " + cp.message;
      return false;
    }
    for (std::size_t i = 0; i < n; ++i) {
      const Quat qp = clampedPose(cp, s[i]).orientation;
      G.block<3, 1>(3 * static_cast<Eigen::Index>(i), k) = rotationVector(qp * q0[i].conjugate()) / h;
    }
  }
  for (std::size_t i = 0; i < n; ++i) b.segment<3>(3 * static_cast<Eigen::Index>(i)) = target[i];
  const Vec3 x = G.colPivHouseholderQr().solve(b);
  if (!x.allFinite() || !(x.norm() > 0.0)) {
    *why = "the critical mode has no component the base moment can excite";
    return false;
  }
  *dir = x.normalized();
  return true;
}


/// The boundary residual of the chart of scaled unknowns x at the start's load (cantilever, x = m(0) L/A, n fixed)
/// or tip pose (held, x = (n L^2/A, m(0) L/A)); false if the chart fails.
struct FixedProblem {
  Rod rod;
  bool held = false;
  Vec3 F = Vec3::Zero(), M = Vec3::Zero();  // cantilever: dead force and tip moment
  Pose tip;                                  // held: target tip pose
  int size() const { return held ? 6 : 3; }
  bool chart(const Eigen::VectorXd& x, ClampedRod* c) const {
    const double A = rod.stiffness.A, L = rod.length;
    *c = held ? clampedRod(rod, Vec3(x.head<3>()) * (A / (L * L)), Vec3(x.tail<3>()) * (A / L))
              : clampedRod(rod, F, Vec3(x) * (A / L));
    return c->ok;
  }
  bool residual(const Eigen::VectorXd& x, Eigen::VectorXd* R) const {
    ClampedRod c;
    if (!chart(x, &c)) return false;
    const double A = rod.stiffness.A, L = rod.length;
    R->resize(size());
    if (held) {
      const Pose p = clampedPose(c, L);
      R->head<3>() = (p.position - tip.position) / L;
      R->tail<3>() = rotationVector(tip.orientation.normalized().conjugate() * p.orientation);
    } else {
      *R = (clampedState(c, L).m - M) * (L / A);
    }
    return R->allFinite();
  }
};

/// Damped Gauss-Newton from x with the SVD pseudo-inverse (a symmetric target has a family of solutions: a singular
/// Jacobian, the minimum-norm step moves along none of it), backtracking on |R|. True when |R| <= 1e-11.
bool newtonAtFixedLoad(const FixedProblem& P, Eigen::VectorXd* x) {
  const int n = P.size();
  Eigen::VectorXd R, Rt, xt;
  if (!P.residual(*x, &R)) return false;
  for (int it = 0; it < 100; ++it) {
    if (R.norm() <= 1e-11) return true;
    Eigen::MatrixXd J(n, n);
    const double h = 1e-7;
    for (int k = 0; k < n; ++k) {
      xt = *x;
      xt[k] += h;
      if (!P.residual(xt, &Rt)) return false;
      J.col(k) = (Rt - R) / h;
    }
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::VectorXd sv = svd.singularValues();
    Eigen::VectorXd ub = svd.matrixU().transpose() * R;
    for (int k = 0; k < n; ++k) ub[k] = sv[k] > 1e-9 * sv[0] ? ub[k] / sv[k] : 0.0;
    Eigen::VectorXd dx = -(svd.matrixV() * ub);
    if (!dx.allFinite()) return false;
    const double cap = 0.25 * std::max(4.0, x->norm());  // scaled unknowns per step
    if (dx.norm() > cap) dx *= cap / dx.norm();
    bool moved = false;
    for (int half = 0; half < 30 && !moved; ++half, dx *= 0.5) {
      xt = *x + dx;
      if (P.residual(xt, &Rt) && Rt.norm() < R.norm()) {
        *x = xt;
        R = Rt;
        moved = true;
      }
    }
    if (!moved) return R.norm() <= 1e-9;
  }
  return R.norm() <= 1e-11;
}

}  // namespace

StateEvaluator clampedEvaluator(const ClampedRod& c) {
  return [c](double s) { return clampedState(c, s); };
}

namespace {

/// Whether @p eq is one of a circle of equilibria (physics.md §11): its target is invariant under rotations about x
/// (held: tip on the x axis with a pure twist; cantilever: force and tip moment along x, to 1e-9 relative) and it is
/// not itself invariant (its base wrench is not along x); or the search found its near-circle flat all around
/// (ClampedEquilibrium::unresolved_circle: the target's asymmetry is below the residual's resolution).
bool onSymmetryCircle(const Rod& rod, const ClampedEquilibrium& eq, StabilityBoundary boundary) {
  if (eq.unresolved_circle) return true;
  const double A = rod.stiffness.A, L = rod.length;
  const Vec3& n = eq.base_force;
  const Vec3& m0 = eq.base_moment;
  const double off = std::hypot(n.y(), n.z()) * L * L / A + std::hypot(m0.y(), m0.z()) * L / A;
  if (!(off > 1e-9 * (1.0 + n.norm() * L * L / A + m0.norm() * L / A))) return false;
  if (boundary == StabilityBoundary::BOTH_CLAMPED) {
    Quat q = eq.tip_pose.orientation.normalized();
    if (q.w() < 0.0) q.coeffs() = -q.coeffs();
    const Vec3& r = eq.tip_pose.position;
    return std::hypot(r.y(), r.z()) <= 1e-9 * L && std::hypot(q.y(), q.z()) <= 1e-9;
  }
  const Vec3& M = eq.tip_moment;
  const double scale = n.norm() * L + M.norm() + 1e-300;
  return std::hypot(n.y(), n.z()) * L <= 1e-9 * scale && std::hypot(M.y(), M.z()) <= 1e-9 * scale;
}

/// The singular values (descending) of the Jacobian of eq's scaled boundary residual with respect to its scaled
/// unknowns at eq (held: (n L^2/A, m(0) L/A) -> tip pose; cantilever: m(0) L/A -> m(L) L/A), by forward differences.
Eigen::VectorXd residualSingularValues(const Rod& rod, const ClampedEquilibrium& eq, bool held) {
  const double A = rod.stiffness.A, L = rod.length;
  const int N = held ? 6 : 3;
  Eigen::VectorXd x(N);
  if (held)
    x << eq.base_force * (L * L / A), eq.base_moment * (L / A);
  else
    x = eq.base_moment * (L / A);
  auto value = [&](const Eigen::VectorXd& y, Eigen::VectorXd* v) {
    const Vec3 n = held ? Vec3(y.head<3>() * (A / (L * L))) : eq.base_force;
    const Vec3 m0 = (held ? Vec3(y.tail<3>()) : Vec3(y)) * (A / L);
    const ClampedRod c = clampedRod(rod, n, m0);
    if (!c.ok) return false;
    const Pose p = clampedPose(c, L);
    v->resize(N);
    if (held) {
      v->head<3>() = p.position / L;
      v->tail<3>() = rotationVector(eq.tip_pose.orientation.normalized().conjugate() * p.orientation);
    } else {
      *v = (m0 - p.position.cross(n)) * (L / A);
    }
    return v->allFinite();
  };
  Eigen::VectorXd v0, v1;
  if (!value(x, &v0)) return Eigen::VectorXd();
  Eigen::MatrixXd J(N, N);
  for (int j = 0; j < N; ++j) {
    Eigen::VectorXd y = x;
    const double h = 1e-6 * std::max(1.0, std::fabs(x[j]));
    y[j] += h;
    if (!value(y, &v1)) return Eigen::VectorXd();
    J.col(j) = (v1 - v0) / h;
  }
  return Eigen::JacobiSVD<Eigen::MatrixXd>(J).singularValues();
}

}  // namespace

StabilityVerdict clampedStability(const Rod& rod, const ClampedEquilibrium& eq, StabilityBoundary boundary,
                                  const StabilityOptions& opt) {
  if (!eq.ok()) return unknownVerdict(boundary, std::string("not an equilibrium (status ") + toString(eq.status) + ")");
  if (!eq.rod.ok) return unknownVerdict(boundary, "the equilibrium has no valid chart: " + eq.rod.message);
  const std::string bad = rodError(rod);
  if (!bad.empty()) return unknownVerdict(boundary, bad);
  StabilityVerdict v = stability_detail::stabilityOf(rod, clampedState(eq.rod, 0.0), boundary, opt,
                                                     clampedEvaluator(eq.rod), nullptr, &eq.rod);
  if (v.stability == Stability::UNKNOWN || !onSymmetryCircle(rod, eq, boundary)) return v;
  // One of a circle of equilibria: turning it about x is a zero mode of the second variation, so there is a
  // conjugate point exactly at L (det J(L) = 0 by symmetry) and the plain verdict would be decided by the rounding
  // around it. Decided with the mode removed instead: a conjugate point before L (beyond 1e-6 L) is a genuine
  // instability; otherwise the equilibrium is stable modulo the rotation when the rotation is the only null
  // direction at L (the Jacobian of the boundary residual has one zero singular value), neutral otherwise.
  constexpr double kSymmetryGap = 1e-6;
  const std::string circle =
      eq.unresolved_circle
          ? "one of a near-circle of equilibria (the target's asymmetry breaks it below the residual's resolution)"
          : "one of a circle of equilibria (the target is invariant under rotations about x)";
  if (v.critical_length > 0.0 && v.critical_length < 1.0 - kSymmetryGap) {
    v.note += "; " + circle + ": a conjugate point before the symmetry's neutral one at L";
    return v;
  }
  const Eigen::VectorXd sv = residualSingularValues(rod, eq, boundary == StabilityBoundary::BOTH_CLAMPED);
  if (sv.size() < 2) return unknownVerdict(boundary, circle + ": the Jacobian at the equilibrium could not be formed");
  const bool simple = sv[sv.size() - 2] > 1e-5 * sv[0];
  v.stability = simple ? Stability::STABLE : Stability::UNSTABLE;
  v.margin = 0.0;
  v.conjugate_point = 1.0;
  v.critical_length = 1.0;
  v.note += "; " + circle + ": " +
            (simple ? "stable modulo the rotation (the symmetry's zero mode removed; margin 0: neutral along the circle)"
                    : "neutral beyond the rotation (a second null direction at L; margin 0)");
  return v;
}

void branchStabilities(const Rod& rod, const Solution& sol, std::vector<StabilityVerdict>* out,
                       const StabilityOptions& opt, StabilityBoundary boundary) {
  out->resize(sol.branches.size());
  for (std::size_t i = 0; i < sol.branches.size(); ++i) (*out)[i] = helixStability(rod, sol.branches[i], opt, boundary);
}

std::vector<StabilityVerdict> branchStabilities(const Rod& rod, const Solution& sol, const StabilityOptions& opt,
                                                StabilityBoundary boundary) {
  std::vector<StabilityVerdict> v;
  branchStabilities(rod, sol, &v, opt, boundary);
  return v;
}

int selectStableBranch(const Solution& sol, const std::vector<StabilityVerdict>& verdicts) {
  if (verdicts.size() != sol.branches.size()) return selectBranch(sol);
  int best = -1;
  for (int pass = 0; pass < 2 && best < 0; ++pass) {
    double be = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < sol.branches.size(); ++i) {
      const HelixBranch& b = sol.branches[i];
      if (verdicts[i].stability != Stability::STABLE || (pass == 0 && !b.tension)) continue;
      if (b.energy < be) {
        be = b.energy;
        best = static_cast<int>(i);
      }
    }
  }
  return best >= 0 ? best : selectBranch(sol);
}

namespace {

/// One snap attempt (see snapClamped); *down: the distinct unstable equilibrium of lowest potential below the
/// start's that the re-solves reached (with its verdict), for a further snap from it.
SnapResult snapOnce(const Rod& rod, const ClampedEquilibrium& start, StabilityBoundary boundary,
                    const CriticalMode& mode, const SnapOptions& opt, ClampedEquilibrium* down, StabilityVerdict* down_v,
                    bool* have_down) {
  *have_down = false;
  SnapResult res;
  const std::string bad = rodError(rod);
  if (!bad.empty()) {
    res.message = bad;
    return res;
  }
  if (!start.ok() || !start.rod.ok) {
    res.message = std::string("the start is not an equilibrium (status ") + toString(start.status) + ")";
    return res;
  }
  if (start.rod.segmented()) {  // its perturbed charts would be the single chart's rounding (clamped.h)
    res.message = "the start is a segmented chart (a tension beyond what one base-wrench chart represents): no snap "
                  "along its critical mode";
    return res;
  }
  if (!mode.found) {
    res.message = "no critical mode (no conjugate point within the horizon): nothing to perturb along";
    return res;
  }
  const bool held = boundary == StabilityBoundary::BOTH_CLAMPED;
  const double A = rod.stiffness.A, L = rod.length;
  // The start and the mode in the scaled unknowns x = (n L^2/A, m(0) L/A).
  Eigen::Matrix<double, 6, 1> x0, dir;
  x0 << start.base_force * (L * L / A), start.base_moment * (L / A);
  if (held) {
    dir << mode.base_wrench.head<3>() * (L * L / A), mode.base_wrench.tail<3>() * (L / A);
    if (!dir.allFinite() || !(dir.norm() > 0.0)) {
      res.message = "the critical mode's base-wrench variation is zero";
      return res;
    }
    dir.normalize();
  } else {
    Vec3 d;
    if (!cantileverDirection(rod, start, mode, &d, &res.message)) return res;
    dir << Vec3::Zero(), d;
  }
  FixedProblem P;
  P.rod = rod;
  P.held = held;
  P.F = start.base_force;
  P.M = start.tip_moment;
  P.tip = start.tip_pose;
  StabilityOptions sopt = opt.stability;
  sopt.mode_samples = 0;
  int tried_ok = 0;
  const double amp_scale = std::max(1.0, x0.norm());
  double down_pot = totalPotential(start, boundary);
  StabilityOptions dopt = sopt;
  dopt.mode_samples = 16;  // amplitudes relative to the start's own size (at least 1)
  for (double amp : opt.amplitudes) {
    if (!(std::isfinite(amp) && amp > 0.0)) continue;
    bool have = false;
    ClampedEquilibrium best;
    StabilityVerdict best_v;
    double best_amp = 0.0, best_pot = std::numeric_limits<double>::infinity();
    for (int sign : {1, -1}) {
      const Eigen::Matrix<double, 6, 1> xp = x0 + (sign * amp * amp_scale) * dir;
      Eigen::VectorXd x = held ? Eigen::VectorXd(xp) : Eigen::VectorXd(xp.tail<3>());
      ++res.attempts;
      if (!newtonAtFixedLoad(P, &x)) continue;
      ++tried_ok;
      Eigen::Matrix<double, 6, 1> xe;
      if (held)
        xe = x;
      else
        xe << x0.head<3>(), x;
      if ((xe - x0).norm() <= 1e-4 * std::max(1.0, x0.norm())) continue;  // back to the start
      ClampedRod c;
      P.chart(x, &c);
      ClampedEquilibrium e = clampedEquilibrium(c);  // under its own tip load, at its own tip pose
      const double load_scale = P.M.norm() + P.F.norm() * L;
      e.residual = held ? std::max((e.tip_pose.position - P.tip.position).norm() / L,
                                   rotationVector(P.tip.orientation.normalized().conjugate() *
                                                  e.tip_pose.orientation).norm())
                        : (e.tip_moment - P.M).norm() / (load_scale > 0.0 ? load_scale : A / L);
      e.message = "snapped";
      const StabilityVerdict v = clampedStability(rod, e, boundary, sopt);
      const double pot = totalPotential(e, boundary);
      if (v.stability != Stability::STABLE) {
        if (v.stability == Stability::UNSTABLE && pot < down_pot) {
          down_pot = pot;
          *down = e;
          *have_down = true;
        }
        continue;
      }
      if (!belowInPotential(rod, e, start, boundary)) continue;  // a snap releases energy
      if (pot < best_pot) {
        have = true;
        best = e;
        best_v = v;
        best_amp = sign * amp * amp_scale;
        best_pot = pot;
      }
    }
    if (have) {
      res.ok = true;
      res.equilibrium = best;
      res.verdict = best_v;
      res.amplitude = best_amp;
      res.message = "snapped: perturbed along the critical mode by " + num(best_amp) +
                    " (scaled), re-solved at the same " + (held ? "tip pose" : "load") +
                    ": a stable equilibrium, margin " + num(best_v.margin) + " (" + std::to_string(res.attempts) +
                    " re-solves)";
      return res;
    }
  }
  res.message = "no stable equilibrium found along the critical mode: " + std::to_string(res.attempts) +
                " re-solves (" + std::to_string(tried_ok) +
                " converged) at amplitudes up to the largest tried led back to the start or to unstable equilibria";
  if (*have_down) *down_v = clampedStability(rod, *down, boundary, dopt);
  return res;
}

}  // namespace

namespace {

/// A continuation that stops (no fold found, no step left) with the last equilibrium's margin above this stalled:
/// at a fold the margin is 0 and the last converged point lies within the smallest step of it (margin ~1e-4 or
/// less).
constexpr double kStalledMargin = 1e-2;

/// Two base wrenches closer than this (scaled, relative) are the same equilibrium to a snap: a fold's equilibrium is
/// determined only to ~sqrt(eps) (its Jacobian is singular).
constexpr double kSelfDistance = 1e-4;

/// Scaled distance of two base wrenches, (n L^2/A, m(0) L/A).
double wrenchDistance(const Rod& rod, const ClampedEquilibrium& a, const ClampedEquilibrium& b) {
  const double A = rod.stiffness.A, L = rod.length;
  Eigen::Matrix<double, 6, 1> d;
  d << (a.base_force - b.base_force) * (L * L / A), (a.base_moment - b.base_moment) * (L / A);
  return d.norm();
}

/// The equilibria the search (clamped_search.h) finds at a held tip pose or under a dead load, with verdicts.
struct Candidates {
  std::vector<ClampedEquilibrium> equilibria;
  std::vector<StabilityVerdict> verdicts;
};

Candidates searchAt(const Rod& rod, bool held, const Pose& tip, const Vec3& force, const Vec3& torque,
                    const StabilityOptions& sopt, const ClampedSearchOptions& search) {
  Candidates c;
  const ClampedSearchResult r =
      held ? searchClampedPose(rod, tip, search) : searchClampedWrench(rod, force, torque, search);
  for (const ClampedEquilibrium& e : r.equilibria) {
    c.equilibria.push_back(e);
    c.verdicts.push_back(clampedStability(rod, e, clampedBoundary(held), sopt));
  }
  return c;
}

/// Index of the STABLE candidate nearest in base wrench to @p from (-1: none); @p same_target: @p from is at the
/// candidates' own tip pose or load, so only those below it in potential (belowInPotential) are landing places.
int nearestStable(const Rod& rod, const Candidates& c, const ClampedEquilibrium& from, bool same_target = false,
                  StabilityBoundary boundary = StabilityBoundary::BOTH_CLAMPED) {
  int best = -1;
  double bd = std::numeric_limits<double>::infinity();
  const double A = rod.stiffness.A, L = rod.length;
  const double self =
      kSelfDistance * (1.0 + std::hypot(from.base_force.norm() * (L * L / A), from.base_moment.norm() * (L / A)));
  for (std::size_t i = 0; i < c.equilibria.size(); ++i) {
    if (c.verdicts[i].stability != Stability::STABLE) continue;
    if (same_target && !belowInPotential(rod, c.equilibria[i], from, boundary)) continue;
    const double d = wrenchDistance(rod, c.equilibria[i], from);
    // Never @p from itself: at a fold the search at its pose converges (slowly, the Jacobian singular) to the fold's
    // own equilibrium, neutral, whose verdict rounding may read as stable.
    if (d < self) continue;
    if (d < bd) bd = d, best = static_cast<int>(i);
  }
  return best;
}

SnapResult snapAlongMode(const Rod& rod, const ClampedEquilibrium& start, StabilityBoundary boundary,
                         const CriticalMode& mode, const SnapOptions& opt) {
  ClampedEquilibrium from = start, down;
  CriticalMode m = mode;
  StabilityVerdict down_v;
  int attempts = 0;
  std::string chain;
  for (int hop = 0; hop < 3; ++hop) {
    bool have_down = false;
    SnapResult r = snapOnce(rod, from, boundary, m, opt, &down, &down_v, &have_down);
    attempts += r.attempts;
    r.attempts = attempts;
    if (r.ok) {
      if (hop > 0) r.message += "; after " + chain;
      return r;
    }
    if (!have_down || !down_v.mode.found) {
      if (hop > 0) r.message += " (after " + chain + ")";
      return r;
    }
    chain += (chain.empty() ? "" : ", ") + std::string("a lower unstable equilibrium (margin ") + num(down_v.margin) +
             "), snapped again";
    from = down;
    m = down_v.mode;
  }
  SnapResult r;
  r.attempts = attempts;
  r.message = "no stable equilibrium found within 3 snaps (" + chain + ")";
  return r;
}

}  // namespace

SnapResult snapClamped(const Rod& rod, const ClampedEquilibrium& start, StabilityBoundary boundary,
                       const CriticalMode& mode, const SnapOptions& opt) {
  SnapResult r = snapAlongMode(rod, start, boundary, mode, opt);
  if (r.ok || !start.ok() || !start.rod.ok || !rodError(rod).empty()) return r;
  // Nothing stable along the critical mode: the stable equilibrium nearest in base wrench that the search finds at
  // the start's own tip pose or load (where the rod is likeliest to land; never a far one while a near one exists).
  StabilityOptions sopt = opt.stability;
  sopt.mode_samples = 0;
  const bool held = boundary == StabilityBoundary::BOTH_CLAMPED;
  const Candidates c = searchAt(rod, held, start.tip_pose, start.base_force, start.tip_moment, sopt, opt.search);
  const int k = nearestStable(rod, c, start, true, boundary);
  if (k < 0) {
    r.message += "; a search at the same " + std::string(held ? "tip pose" : "load") + " found " +
                 std::to_string(c.equilibria.size()) + " equilibria, none stable below the start's " +
                 (held ? "elastic energy" : "potential");
    return r;
  }
  const std::string along = r.message;
  r.ok = true;
  r.equilibrium = c.equilibria[static_cast<std::size_t>(k)];
  r.equilibrium.message = "snapped";
  r.verdict = c.verdicts[static_cast<std::size_t>(k)];
  r.amplitude = wrenchDistance(rod, r.equilibrium, start);
  r.message = "snapped: the stable equilibrium nearest in base wrench (" + num(r.amplitude) + " scaled) of the " +
              std::to_string(c.equilibria.size()) + " a search finds at the same " + (held ? "tip pose" : "load") +
              ", margin " + num(r.verdict.margin) + " (along the critical mode: " + along + ")";
  return r;
}

SettledRod settleClamped(const Rod& rod, ClampedSolution* sol, const ClampedTarget& target, bool was_stable,
                         const ClampedSearchOptions& search) {
  SettledRod out;
  const bool both = target.held_tip;
  const StabilityBoundary kind = clampedBoundary(both);
  const bool fold = !sol->ok() && sol->status != Status::INVALID_INPUT && sol->last.ok();
  if (!sol->ok() && !fold) {
    // No quasi-static path at all (nothing to continue from the unloaded / straight rod): the stable equilibrium of
    // least potential (elastic energy, minus F . r(L) for a cantilever) that the search finds at the target.
    if (sol->status == Status::INVALID_INPUT) return out;
    const Candidates c = searchAt(rod, both, target.tip, target.force, target.torque, StabilityOptions(), search);
    int best = -1;
    double bu = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < c.equilibria.size(); ++i) {
      if (c.verdicts[i].stability != Stability::STABLE) continue;
      const double u = totalPotential(c.equilibria[i], kind);
      if (u < bu) bu = u, best = static_cast<int>(i);
    }
    if (best < 0) {
      out.note = "no quasi-static path to the target (" + sol->message + ") and no stable equilibrium found there (" +
                 std::to_string(c.equilibria.size()) + " equilibria)";
      return out;
    }
    sol->selected = c.equilibria[static_cast<std::size_t>(best)];
    sol->status = sol->selected.status;
    out.verdict = c.verdicts[static_cast<std::size_t>(best)];
    out.note = "no quasi-static path to the target (" + sol->message + "): the stable equilibrium of least " +
               (both ? "elastic energy" : "potential") + " of the " + std::to_string(c.equilibria.size()) +
               " the search finds there";
    return out;
  }
  const ClampedEquilibrium start = sol->ok() ? sol->selected : sol->last;
  out.verdict = clampedStability(rod, start, kind);
  if (sol->ok() && out.verdict.stability != Stability::UNSTABLE) return out;
  // Again with the critical mode sampled along the rod: snapClamped fits a cantilever's perturbation to it.
  StabilityOptions with_mode;
  with_mode.mode_samples = 33;
  out.verdict = clampedStability(rod, start, kind, with_mode);
  // At a fold of a held tip's path the followed equilibrium is neutral (det J(L) = 0: its conjugate point reaches L,
  // margin 0) and the continuation stops within min_step of it; a path that stops where the equilibrium is still
  // clearly stable stalled (e.g. a tip near the reach with its end turned: the tension grows and the base-wrench
  // chart's sensitivity with it, like exp(L sqrt(|n|/A))) and nothing snaps there. (A dead load's fold is where the
  // dead moment's Jacobian is singular, which the semi-tangential verdict does not see: not told apart.)
  // The solver also says where it stopped short of a fold (sol->stalled: its step budget, or a tension beyond what
  // it resolves), for a dead load too.
  const bool stalled = fold && out.verdict.stability == Stability::STABLE &&
                       (sol->stalled || (both && out.verdict.margin > kStalledMargin));
  const std::string why =
      stalled ? "the continuation stalled at path fraction " + num(sol->stopped_at) +
                    ", not at a fold (the equilibrium there is stable, margin " + num(out.verdict.margin) + ")"
      : fold ? "the quasi-static path reaches a fold at path fraction " + num(sol->stopped_at)
             : std::string("the followed equilibrium ") + (was_stable ? "lost stability" : "is unstable") +
                   " (conjugate point at s/L = " + num(out.verdict.conjugate_point) + ")";
  auto land = [&](const ClampedEquilibrium& e, const StabilityVerdict& v, const std::string& how) {
    out.left = start;
    out.left_verdict = out.verdict;
    out.left_at_target = sol->ok();
    sol->selected = e;
    sol->status = e.status;
    out.verdict = v;
    out.snapped = !stalled;
    out.note = (stalled ? "" : "snapped: ") + why + "; the rod rests in " + how;
  };
  SnapResult sr;
  SnapOptions snap;
  snap.search = search;
  if (out.verdict.mode.found && !stalled) sr = snapClamped(rod, start, kind, out.verdict.mode, snap);
  std::string snap_why = stalled                 ? std::string("no snap: not a fold")
                         : out.verdict.mode.found ? sr.message
                                                  : "no critical mode: " + out.verdict.note;
  if (sr.ok) {
    if (!fold) {
      land(sr.equilibrium, sr.verdict, "the stable equilibrium of the snap (" + sr.message + ")");
      return out;
    }
    // Snapped at the fold's load: the rest of the quasi-static path from the equilibrium it snapped to.
    ClampedOptions co;
    co.find_others = false;
    const ClampedSolution cont = both ? continueClampedPose(rod, sr.equilibrium, target.tip, co)
                                      : continueClampedWrench(rod, sr.equilibrium, target.force, target.torque, co);
    if (cont.ok()) {
      land(cont.selected, clampedStability(rod, cont.selected, kind),
           "the stable equilibrium of the snap (" + sr.message + "), continued to the target");
      return out;
    }
    snap_why = "snapped at the fold, but the path from the new equilibrium to the target fails: " + cont.message;
  }
  // Fallback: the equilibria the search finds at the target itself, the stable one nearest in base wrench to where
  // the rod was (the equilibrium it snapped to at the fold, else the one left behind).
  const Candidates c = searchAt(rod, both, target.tip, target.force, target.torque, StabilityOptions(), search);
  const ClampedEquilibrium& from = (fold && sr.ok) ? sr.equilibrium : start;
  const int k = nearestStable(rod, c, from);
  if (k < 0) {
    out.note = why + "; no stable equilibrium found " + (stalled ? "at the target" : "to snap to") +
               " (along the critical mode: " + snap_why +
               "; a search at the target found " + std::to_string(c.equilibria.size()) + " equilibria, none stable)";
    return out;
  }
  const std::size_t ku = static_cast<std::size_t>(k);
  land(c.equilibria[ku], c.verdicts[ku],
       "the stable equilibrium nearest in base wrench (" + num(wrenchDistance(rod, c.equilibria[ku], from)) +
           " scaled) of the " + std::to_string(c.equilibria.size()) + " a search at the target finds (along the "
           "critical mode: " + snap_why + ")");
  return out;
}

}  // namespace helix_rod::core
