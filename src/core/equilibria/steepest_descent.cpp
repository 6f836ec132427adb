// The paper's steepest descent on the integral constants (physics.md §6); see steepest_descent.h.
#include "helix_rod/equilibria/steepest_descent.h"

#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "helix_rod/util.h"

namespace helix_rod::core {

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

constexpr int kMaxVars = 3;
constexpr int kMaxEqs = 4;
using VecX = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxVars, 1>;
using VecE = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxEqs, 1>;
using MatJ = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxEqs, kMaxVars>;

inline double sqr(double x) { return x * x; }

// ---------------------------------------------------------------------------------------------------------------
// The paper's equations in dimensionless constants (hat: a R^2, l R, m R, p R^2 for a length unit R; R = 1 below),
// written in the shifted constants Q = a - p g0 and D = m - l g0 (g0 = cos(beta)), the combinations every one of
// them is made of. The descent variables are Q and D instead of a and m: a ~ p g0 and m ~ l g0 to O(p) when the
// force is small against the moments (F R^2 << A), so in (a, m) the valley of the objective is both curved and
// thin (condition numbers 1e2..1e4 of the scaled Jacobian on the test loads, i.e. 1e4..1e8 slower steepest
// descent); in (Q, D) it is about 10 (physics.md §8: the paper's sqrt(a - p g0) cancels). The weights s_i are the
// magnitudes of the terms in these same forms.
// ---------------------------------------------------------------------------------------------------------------

struct Eq {
  double e1, e2, e3, e4;  // E1..E4
  double s1, s2, s3, s4;  // sum of |terms|
};

Eq equations(double Q, double D, double l, double p, double sigma, double c) {
  const double s2 = sigma * sigma;
  Eq q;
  q.e1 = Q - 0.25 * p * p;
  q.s1 = std::fabs(Q) + 0.25 * p * p;
  q.e2 = p * D - 2.0 * Q * sigma;
  q.s2 = std::fabs(p * D) + 2.0 * std::fabs(Q * sigma);
  q.e3 = Q * s2 - D * D;
  q.s3 = std::fabs(Q) * s2 + D * D;
  q.e4 = -p * s2 - 2.0 * c * Q + 2.0 * l * D;
  q.s4 = std::fabs(p) * s2 + 2.0 * std::fabs(c * Q) + 2.0 * std::fabs(l * D);
  return q;
}

/// A problem for the descent: n variables, k equations.
struct Problem {
  virtual ~Problem() = default;
  virtual int vars() const = 0;
  /// Residuals E, magnitudes S and (if J) the Jacobian dE/dx.
  virtual void eval(const VecX& x, VecE* E, VecE* S, MatJ* J) const = 0;
  /// Scales W of the objective's terms E_i / W_i at x (see descend()).
  virtual void scales(const VecX& x, VecE* W) const = 0;
  /// Lower bounds of the magnitudes S in the convergence measure, from the load.
  VecE floor;
};

/// Lower bound of |sin(beta)| in the scales of E2 and E3 (which vanish with sin(beta) on the straight rod). 0.1 was
/// the best of 1e-3, 1e-2, 0.1, 1 on the test loads (near-straight branches: 60-100 iterations instead of 400 or
/// no convergence at all).
constexpr double sigmaMin() { return 0.1; }

/// Scales of E1..E4 at the helix of the load with angle (sigma, c): Q = p^2/4, D = p sigma/2 (physics.md §6), the
/// sin(beta) factors of E2, E3 bounded below by sigmaMin().
void helixScales(double p, double l, double sigma, double c, VecE* W) {
  const double sa = std::max(std::fabs(sigma), sigmaMin());
  W->resize(4);
  *W << 0.5 * p * p, p * p * sa, 0.5 * p * p * sa * sa, std::fabs(p) * sigma * sigma + 0.5 * std::fabs(c) * p * p +
                                                          std::fabs(l * p * sigma) + 1e-3 * std::fabs(p) * (std::fabs(p) + std::fabs(l));
}

/// 1e-8 of each equation's magnitude at a helix of the load with sin(beta) = 1 (Q = p^2/4, |D| <= |p|/2): keeps the
/// relative weights from blowing up where every term of an equation vanishes (Q = D = sin(beta) = 0), a degenerate
/// point where the relative objective is scale invariant and the descent would otherwise stall.
VecE helixFloors(double p, double l) {
  VecE f(4);
  f << 0.5 * p * p, p * p, 0.5 * p * p, std::fabs(p) + 0.5 * p * p + std::fabs(l * p);
  return 1e-8 * f;
}

/// Wrench: x = (Q, D, beta); held p, l; R = 1. Equations E1..E4.
struct WrenchProblem final : Problem {
  double p, l;
  int vars() const override { return 3; }
  void eval(const VecX& x, VecE* E, VecE* S, MatJ* J) const override {
    const double Q = x[0], D = x[1], sg = std::sin(x[2]), c = std::cos(x[2]);
    const Eq q = equations(Q, D, l, p, sg, c);
    E->resize(4);
    S->resize(4);
    *E << q.e1, q.e2, q.e3, q.e4;
    *S << q.s1, q.s2, q.s3, q.s4;
    if (!J) return;
    J->resize(4, 3);
    (*J) << 1.0, 0.0, 0.0,                 //
        -2.0 * sg, p, -2.0 * Q * c,        //
        sg * sg, -2.0 * D, 2.0 * Q * sg * c,  //
        -2.0 * c, 2.0 * l, 2.0 * sg * (Q - p * c);
  }
  void scales(const VecX& x, VecE* W) const override { helixScales(p, l, std::sin(x[2]), std::cos(x[2]), W); }
};

/// Axial: x = (Q, theta); held p, l, m (so D = m - l cos(theta)). Equations E3, E4 (even in sin(theta)).
struct AxialProblem final : Problem {
  double p, l, m;
  int vars() const override { return 2; }
  void eval(const VecX& x, VecE* E, VecE* S, MatJ* J) const override {
    const double Q = x[0], sg = std::sin(x[1]), c = std::cos(x[1]);
    const double D = m - l * c;
    const Eq q = equations(Q, D, l, p, sg, c);
    E->resize(2);
    S->resize(2);
    *E << q.e3, q.e4;
    *S << q.s3, q.s4;
    if (!J) return;
    J->resize(2, 2);
    // dD/dtheta = l sin(theta).
    (*J) << sg * sg, 2.0 * Q * sg * c - 2.0 * D * l * sg,  //
        -2.0 * c, 2.0 * sg * (Q - p * c + l * l);
  }
  void scales(const VecX& x, VecE* W) const override {
    // At the helix of the load with this theta: D = m - l cos(theta), Q = D^2 / sin^2(theta) (E3).
    const double sg = std::sin(x[1]), c = std::cos(x[1]);
    const double D = m - l * c, s2 = std::max(sg * sg, sigmaMin() * sigmaMin());
    W->resize(2);
    *W << std::max(2.0 * D * D, floor[0]),
        std::max(std::fabs(p) * sg * sg + 2.0 * std::fabs(c) * D * D / s2 + 2.0 * std::fabs(l * D), floor[1]);
  }
};

/// Geometry: x = (Q, l, D); held p, R = 1, beta. Equations E1..E4 (rank 3 in 3 unknowns).
struct GeometryProblem final : Problem {
  double p, sg, c;
  int vars() const override { return 3; }
  void eval(const VecX& x, VecE* E, VecE* S, MatJ* J) const override {
    const double Q = x[0], l = x[1], D = x[2];
    const Eq q = equations(Q, D, l, p, sg, c);
    E->resize(4);
    S->resize(4);
    *E << q.e1, q.e2, q.e3, q.e4;
    *S << q.s1, q.s2, q.s3, q.s4;
    if (!J) return;
    J->resize(4, 3);
    (*J) << 1.0, 0.0, 0.0,          //
        -2.0 * sg, 0.0, p,          //
        sg * sg, 0.0, -2.0 * D,     //
        -2.0 * c, 2.0 * D, 2.0 * l;
  }
  void scales(const VecX& x, VecE* W) const override { helixScales(p, x[1], sg, c, W); }
};

struct DescentOutcome {
  bool converged = false;
  std::string message;
  int iterations = 0;
  double objective = 0.0;
  double residual = 0.0;
};

/// Weighted residual r = E / S (weights from the magnitudes at the point where they were taken).
VecE weighted(const VecE& E, const VecE& w) { return E.cwiseProduct(w); }

/// Steepest descent with Jacobi scaling and a Cauchy-step / Armijo line search (see the header).
DescentOutcome descend(const Problem& pr, VecX* x, const SteepestDescentOptions& opt, std::vector<double>* history) {
  DescentOutcome out;
  const int n = pr.vars();
  VecE E, S, W, w, r, Et, St;
  double phi_checkpoint = 0.0;
  MatJ J;
  for (int it = 0;; ++it) {
    pr.eval(*x, &E, &S, &J);
    pr.scales(*x, &W);
    w.resize(E.size());
    out.residual = 0.0;
    for (int i = 0; i < E.size(); ++i) {
      w[i] = W[i] > 0.0 ? 1.0 / W[i] : 0.0;
      // Relative to the terms' magnitude, but never finer than the objective's own scale (else a residual the
      // objective resolves only to rounding, e.g. E2 on a near-straight branch, could never pass).
      const double si = std::max({S[i], W[i], pr.floor[i]});
      out.residual = std::max(out.residual, si > 0.0 ? std::fabs(E[i]) / si : 0.0);
    }
    r = weighted(E, w);
    const double phi = 0.5 * r.squaredNorm();
    out.objective = phi;
    if (!std::isfinite(phi) || !x->allFinite()) {
      out.message = "the iterate is no longer finite (the start is too far from an equilibrium)";
      return out;
    }
    if (out.residual <= opt.tolerance) {
      out.converged = true;
      return out;
    }
    if (it >= opt.max_iterations) {
      char b[160];
      std::snprintf(b, sizeof b, "max_iterations (%d) reached; equation residual %.3e > tolerance %.1e",
                    opt.max_iterations, out.residual, opt.tolerance);
      out.message = b;
      return out;
    }
    const MatJ Jw = w.asDiagonal() * J;
    const VecX g = Jw.transpose() * r;
    VecX d(n);
    double gd = 0.0;  // g . d (a plain loop: Eigen's packet dot on these max-size vectors trips -Warray-bounds)
    for (int j = 0; j < n; ++j) {
      const double cn = Jw.col(j).squaredNorm();
      d[j] = cn > 0.0 ? -g[j] / cn : 0.0;
      gd += g[j] * d[j];
    }
    const VecE Jd = Jw * d;
    const double jd2 = Jd.squaredNorm();
    if (!(gd < 0.0) || !(jd2 > 0.0)) {
      char b[160];
      std::snprintf(b, sizeof b, "zero gradient at equation residual %.3e: a non-zero stationary point", out.residual);
      out.message = b;
      return out;
    }
    double t = -gd / jd2;  // minimiser of the quadratic model along d
    bool accepted = false;
    VecX xt(n);
    for (int bt = 0; bt <= opt.max_backtracks; ++bt, t *= 0.5) {
      xt = *x + t * d;
      pr.eval(xt, &Et, &St, nullptr);
      const double phit = 0.5 * weighted(Et, w).squaredNorm();
      if (std::isfinite(phit) && phit <= phi + opt.armijo * t * gd) {
        accepted = true;
        break;
      }
    }
    if (!accepted) {
      char b[200];
      std::snprintf(b, sizeof b,
                    "line search stalled at equation residual %.3e (rounding floor or a non-zero local minimum)",
                    out.residual);
      out.message = b;
      return out;
    }
    *x = xt;
    out.iterations = it + 1;
    // Stagnation: less than 0.1 % decrease over 1000 iterations (a non-zero minimum: the branch the start leads to
    // does not exist for this load; or an extremely ill-conditioned fold).
    if (out.iterations % 1000 == 0) {
      if (it >= 1000 && phi > 0.999 * phi_checkpoint) {
        char b[220];
        std::snprintf(b, sizeof b,
                      "no progress (objective %.3e, equation residual %.3e) after %d iterations: a non-zero local "
                      "minimum (no equilibrium near the start) or a fold",
                      phi, out.residual, out.iterations);
        out.message = b;
        return out;
      }
      phi_checkpoint = phi;
    }
    if (history) history->push_back(0.5 * weighted(Et, w).squaredNorm());
  }
}

/// The straight branch t = c k (c = +-1).
HelixBranch straightBranch(const Rod& rod, const Vec3& k, double F, double M_par, double c,
                           Status status = Status::STRAIGHT) {
  HelixSeed h;
  h.k = k;
  h.e_psi = k.unitOrthogonal();
  h.F = F;
  h.M_par = M_par;
  h.c = c;
  h.status = status;
  return buildBranch(rod, h);
}

/// The branch of the descent's converged state: its own twisting moment and constants (a, l, m, p).
HelixBranch descentBranch(const Rod& rod, HelixSeed h, const EllipticConstants& c, double M3) {
  h.omega = h.R > 0.0 ? h.sigma / h.R : 0.0;
  h.has_twist_moment = true;
  h.twist_moment = M3;
  h.has_constants = true;
  h.a = c.a, h.l = c.l, h.m = c.m, h.p = c.p;
  return buildBranch(rod, h);
}

SteepestDescentResult failure(const std::string& why, std::chrono::steady_clock::time_point t0) {
  SteepestDescentResult r;
  r.converged = false;
  r.message = why;
  r.branch.status = Status::INVALID_INPUT;
  r.solve_time = secondsSince(t0);
  return r;
}

bool finiteStart(const DescentStart* s) {
  if (!s) return true;
  if (!std::isfinite(s->beta)) return false;
  if (!s->has_constants) return true;
  const EllipticConstants& c = s->constants;
  return std::isfinite(c.a) && std::isfinite(c.l) && std::isfinite(c.m) && std::isfinite(c.p);
}

/// The checks every descent entry point shares after its own load checks: a finite start and a valid rod.
std::string startAndRodError(const Rod& rod, const DescentStart* start) {
  if (!finiteStart(start)) return "start is not finite (NaN or Inf)";
  return rodError(rod);
}

/// Fills the result's descent fields and marks a non-converged branch.
void finish(const DescentOutcome& o, SteepestDescentResult* res) {
  res->converged = o.converged;
  res->message = o.message;
  res->iterations = o.iterations;
  res->objective = o.objective;
  res->equation_residual = o.residual;
  if (!o.converged) res->branch.status = Status::NO_EQUILIBRIUM;
}

/// Coarse start when none is given: of n angles spread over [lo, hi], the one whose consistent point (built by
/// @p point) has the smallest objective. A globalisation of the local descent, not a root bracketing: it picks a
/// basin, the descent does the solving.
template <class PointAt>
double coarseStart(const Problem& pr, double lo, double hi, int n, PointAt point) {
  double best = 0.5 * (lo + hi), bphi = std::numeric_limits<double>::infinity();
  VecE E, S, W;
  for (int i = 0; i < n; ++i) {
    const double ang = lo + (hi - lo) * (i + 0.5) / n;
    const VecX x = point(ang);
    pr.eval(x, &E, &S, nullptr);
    pr.scales(x, &W);
    double phi = 0.0;
    for (int j = 0; j < E.size(); ++j) phi += W[j] > 0.0 ? sqr(E[j] / W[j]) : 0.0;
    if (phi < bphi) {
      bphi = phi;
      best = ang;
    }
  }
  return best;
}

}  // namespace

Solution SteepestDescentResult::solution() const {
  Solution s;
  s.solve_time = solve_time;
  s.message = message;
  if (converged) {
    s.status = branch.status;
    s.branches.push_back(branch);
  } else {
    s.status = branch.status == Status::INVALID_INPUT ? Status::INVALID_INPUT : Status::NO_EQUILIBRIUM;
  }
  return s;
}

PaperEquations paperEquations(const EllipticConstants& c, double R, double beta) {
  // In SI: E1 = Q - (p R/2)^2, E2 = p R (m - l g) - 2 Q sigma, E3, E4 (all 1/m^2).
  const double sg = std::sin(beta), g = std::cos(beta);
  const double Q = c.a - c.p * g, D = c.m - c.l * g, s2 = sg * sg;
  PaperEquations e;
  e.e1 = Q - 0.25 * sqr(c.p * R);
  e.s1 = std::fabs(c.a) + std::fabs(c.p * g) + 0.25 * sqr(c.p * R);
  e.e2 = c.p * R * D - 2.0 * Q * sg;
  e.s2 = std::fabs(c.p * R * c.m) + std::fabs(c.p * R * c.l * g) + 2.0 * std::fabs(c.a * sg) +
         2.0 * std::fabs(c.p * g * sg);
  e.e3 = Q * s2 - D * D;
  e.s3 = (std::fabs(c.a) + std::fabs(c.p * g)) * s2 + sqr(std::fabs(c.m) + std::fabs(c.l * g));
  e.e4 = -c.p * s2 - 2.0 * g * Q + 2.0 * c.l * D;
  e.s4 = std::fabs(c.p) * s2 + 2.0 * std::fabs(g * c.a) + 2.0 * g * g * std::fabs(c.p) + 2.0 * std::fabs(c.l * c.m) +
         2.0 * c.l * c.l * std::fabs(g);
  return e;
}

namespace {

/// The wrench problem's input checks (the messages of solveWrench); empty when the load can be solved.
std::string wrenchInputError(const Rod& rod, const Vec3& force, const Vec3& torque) {
  if (!force.allFinite()) return "force is not finite (NaN or Inf)";
  if (!torque.allFinite()) return "torque is not finite (NaN or Inf)";
  const std::string rodErr = rodError(rod);
  if (!rodErr.empty()) return rodErr;
  const double F = force.norm(), Mn = torque.norm();
  if (F == 0.0 && Mn == 0.0) return "zero force and torque: an unloaded rod has no helix axis";
  if (!std::isfinite(F) || !std::isfinite(Mn)) return "load too large: |F| or |M| overflows";
  return {};
}

/// The pure couple (no force, solveWrench's threshold F L <= 1e-15 |M|) is not handled; see steepest_descent.h.
constexpr const char* kPureCouple =
    "pure couple (F = 0): not handled by the descent, whose axis k = F/|F|, radius R = |M_perp|/F and held "
    "p = 2F/A are undefined or zero there (use solveWrench: the straight rods along the torque)";

bool pureCouple(const Rod& rod, const Vec3& force, const Vec3& torque) {
  return force.norm() * rod.length <= 1e-15 * torque.norm();
}

/// A load whose answer is the straight rods t = -k, +k: a torque parallel to the force (k along F).
struct StraightLoad {
  bool straight = false;
  Status status = Status::STRAIGHT;
  Vec3 k = Vec3::UnitZ();
  double F = 0.0, M_par = 0.0;
  const char* note = "";
};

StraightLoad straightLoad(const Vec3& force, const Vec3& torque) {
  StraightLoad s;
  const double F = force.norm(), Mn = torque.norm();
  s.k = force / F;
  s.M_par = torque.dot(s.k);
  const double mp = (torque - s.M_par * s.k).norm();
  if (mp <= 4.0 * kEps * Mn || mp == 0.0) {
    s.straight = true;
    s.F = F;
    s.note = "straight twisted rod (M_perp = 0): no helix constants to descend on";
  }
  return s;
}

/// The straight branch t = c k of a straight load, as a converged result (0 iterations).
SteepestDescentResult straightResult(const Rod& rod, const StraightLoad& sl, double c,
                                     std::chrono::steady_clock::time_point t0) {
  SteepestDescentResult res;
  res.branch = straightBranch(rod, sl.k, sl.F, sl.M_par, c, sl.status);
  res.constants = constantsOf(res.branch);
  res.beta = res.branch.beta;
  res.converged = true;
  res.message = sl.note;
  res.solve_time = secondsSince(t0);
  return res;
}

/// The descent from @p start (the helical load: neither straight nor a pure couple).
SteepestDescentResult descendWrench(const Rod& rod, const Vec3& force, const Vec3& torque, const DescentStart& start,
                                    const SteepestDescentOptions& opt, std::chrono::steady_clock::time_point t0) {
  const double A = rod.stiffness.A;
  const double F = force.norm();
  const Vec3 k = force / F;
  const double M_par = torque.dot(k);
  const Vec3 Mperp = torque - M_par * k;
  const double mp = Mperp.norm();
  SteepestDescentResult res;
  const double R = mp / F;
  // Held, dimensionless in the length R: p^ = p R^2 = 2 F R^2 / A, l^ = l R = R M_par / A.
  WrenchProblem pr;
  pr.p = 2.0 * F * R * R / A;
  pr.l = R * M_par / A;
  pr.floor = helixFloors(pr.p, pr.l);
  const double beta0 = start.beta;
  VecX x(3);
  if (start.has_constants) {
    const EllipticConstants& s = start.constants;
    const double c = std::cos(beta0);
    x << (s.a - s.p * c) * R * R, (s.m - s.l * c) * R, beta0;
  } else {
    x << 0.25 * pr.p * pr.p, 0.5 * pr.p * std::sin(beta0), beta0;  // E1, E2 exact
  }
  const DescentOutcome o = descend(pr, &x, opt, opt.record_history ? &res.history : nullptr);
  const double beta = std::remainder(x[2], 2.0 * kPi);
  HelixSeed h;
  h.k = k;
  h.e_psi = Mperp / mp;
  h.F = F;
  h.M_par = M_par;
  h.R = R;
  h.sigma = std::sin(beta);
  h.c = std::cos(beta);
  // a = Q + p g0, m = D + l g0 (dimensionless), back to SI.
  const EllipticConstants cst{(x[0] + pr.p * h.c) / (R * R), M_par / A, (x[1] + pr.l * h.c) / R, 2.0 * F / A};
  // Fold measure as helix.cpp: |h'(beta)| relative to its terms, h = ft cos + sin^2 - mu sin.
  const double ft = 0.5 * pr.p, mu = pr.l;
  const double dh = -ft * h.sigma + 2.0 * h.sigma * h.c - mu * h.c;
  const double dsc = std::fabs(ft * h.sigma) + 2.0 * std::fabs(h.sigma * h.c) + std::fabs(mu * h.c);
  h.fold_measure = dsc > 0.0 ? std::fabs(dh) / dsc : 0.0;
  res.branch = descentBranch(rod, h, cst, cst.m * A);
  res.constants = cst;
  res.beta = beta;
  finish(o, &res);
  res.total_iterations = res.iterations;
  res.solve_time = secondsSince(t0);
  return res;
}


/// Two results are one branch when the direct solver would merge them: the same sign of cos(beta) and within
/// 1e-8 of the angle's distance from the straight directions 0, +-pi.
bool sameBranch(const HelixBranch& a, const HelixBranch& b) {
  if ((a.cos_beta > 0.0) != (b.cos_beta > 0.0)) return false;
  auto offStraight = [](double x) { return std::min(std::fabs(x), kPi - std::fabs(x)); };
  const double d = std::fabs(std::remainder(a.beta - b.beta, 2.0 * kPi));
  return d <= 1e-8 * std::max(offStraight(a.beta), offStraight(b.beta));
}

bool inBracket(double beta, const BetaBracket& br) {
  const double tol = 1e-9 * std::max(1.0, std::fabs(beta));
  return beta >= br.lo - tol && beta <= br.hi + tol;
}

}  // namespace

bool SteepestDescentBranches::selectionReliable() const {
  if (missing == 0) return true;
  if (missing_tension) return false;
  for (const HelixBranch& b : solution.branches)
    if (b.tension) return true;
  return false;
}

SteepestDescentBranches steepestDescentWrenchBranches(const Rod& rod, const Vec3& force, const Vec3& torque,
                                                      const SteepestDescentOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  SteepestDescentBranches out;
  Solution& sol = out.solution;
  const std::string err = wrenchInputError(rod, force, torque);
  if (!err.empty()) {
    sol.status = Status::INVALID_INPUT;
    sol.message = err;
    sol.solve_time = secondsSince(t0);
    return out;
  }
  if (pureCouple(rod, force, torque)) {
    sol.status = Status::PURE_COUPLE;
    sol.message = kPureCouple;
    sol.solve_time = secondsSince(t0);
    return out;
  }
  const StraightLoad sl = straightLoad(force, torque);
  if (sl.straight) {  // t = -k, then +k, as solveWrench
    for (double c : {-1.0, 1.0}) {
      out.results.push_back(straightResult(rod, sl, c, t0));
      sol.branches.push_back(out.results.back().branch);
    }
    sol.status = sl.status;
    sol.message = sl.note;
    sol.solve_time = secondsSince(t0);
    return out;
  }
  // One descent per bracket of the direct solver's root isolation, started at its middle, then at other points
  // of it while the descent converges to a branch elsewhere (kept: that bracket then needs no descent of its own).
  // A descent that does not converge ends the bracket's search.
  const std::vector<BetaBracket> brackets = wrenchBrackets(rod, force, torque);
  out.brackets = static_cast<int>(brackets.size());
  std::string first_failure, missing_list;
  for (const BetaBracket& br : brackets) {
    bool found = false;
    for (const SteepestDescentResult& r : out.results) found = found || inBracket(r.beta, br);
    for (double t : {0.5, 0.25, 0.75, 0.1, 0.9}) {
      if (found) break;
      DescentStart st;
      st.beta = br.lo + t * (br.hi - br.lo);
      SteepestDescentResult r = descendWrench(rod, force, torque, st, opt, std::chrono::steady_clock::now());
      ++out.starts;
      out.total_iterations += r.iterations;
      if (!r.converged) {  // stalled (a fold, or a rounding floor): another start in this bracket would too
        if (first_failure.empty()) first_failure = r.message;
        break;
      }
      found = inBracket(r.beta, br);
      bool duplicate = false;
      for (const SteepestDescentResult& o : out.results) duplicate = duplicate || sameBranch(o.branch, r.branch);
      if (!duplicate) out.results.push_back(std::move(r));
    }
    if (!found) {
      ++out.missing;
      out.missing_tension = out.missing_tension || br.tension;
      char b[96];
      std::snprintf(b, sizeof b, "%s[%.6g, %.6g]", missing_list.empty() ? "" : ", ", br.lo, br.hi);
      missing_list += b;
    }
  }
  std::sort(out.results.begin(), out.results.end(),
            [](const SteepestDescentResult& a, const SteepestDescentResult& b) { return a.beta < b.beta; });
  for (const SteepestDescentResult& r : out.results) sol.branches.push_back(r.branch);
  if (sol.branches.empty()) {
    sol.status = Status::NO_EQUILIBRIUM;
    sol.message = "no descent converged: " + first_failure;
  } else {
    sol.status = Status::OK;
    if (out.missing > 0)
      sol.message = std::to_string(out.missing) + " of " + std::to_string(out.brackets) +
                    " brackets of the root isolation yielded no branch (beta in " + missing_list + "): " +
                    first_failure;
  }
  sol.solve_time = secondsSince(t0);
  return out;
}

SteepestDescentResult steepestDescentWrench(const Rod& rod, const Vec3& force, const Vec3& torque,
                                            const DescentStart* start, const SteepestDescentOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string err = wrenchInputError(rod, force, torque);
  if (!err.empty()) return failure(err, t0);
  if (!finiteStart(start)) return failure("start is not finite (NaN or Inf)", t0);
  if (pureCouple(rod, force, torque)) return failure(kPureCouple, t0);
  const StraightLoad sl = straightLoad(force, torque);
  if (start) {
    if (sl.straight) return straightResult(rod, sl, std::cos(start->beta) >= 0.0 ? 1.0 : -1.0, t0);
    return descendWrench(rod, force, torque, *start, opt, t0);
  }
  // No start: every branch, and the one the branch rule picks (as solveWrench + selectBranch).
  SteepestDescentBranches all = steepestDescentWrenchBranches(rod, force, torque, opt);
  const int idx = selectBranch(all.solution, nullptr);
  SteepestDescentResult res;
  if (idx < 0) {
    // Nothing converged: the first descent's failure (its steps, message and final iterate).
    DescentStart st;
    const std::vector<BetaBracket> br = wrenchBrackets(rod, force, torque);
    st.beta = br.empty() ? 0.0 : 0.5 * (br.front().lo + br.front().hi);
    res = descendWrench(rod, force, torque, st, opt, t0);
  } else {
    res = all.results[static_cast<std::size_t>(idx)];
    if (!all.selectionReliable()) {
      res.converged = false;
      res.branch.status = Status::NO_EQUILIBRIUM;
      res.message = "the descent did not find every branch the branch rule needs, so it could answer another "
                    "equilibrium than solveWrench: " + all.solution.message;
    }
  }
  res.total_iterations = all.total_iterations;
  res.solve_time = secondsSince(t0);
  return res;
}

SteepestDescentResult steepestDescentAxial(const Rod& rod, double F, double M_par, double M3,
                                           const DescentStart* start, const SteepestDescentOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!std::isfinite(F) || !std::isfinite(M_par) || !std::isfinite(M3))
    return failure("axial_force, axial_moment and twist_moment must be finite", t0);
  if (const std::string e = startAndRodError(rod, start); !e.empty()) return failure(e, t0);
  if (F == 0.0 && M_par == 0.0 && M3 == 0.0)
    return failure("zero force and torque: an unloaded rod has no helix axis", t0);
  if (F == 0.0) return failure("F = 0: p = 0, not handled by the descent (use solveAxial)", t0);
  const double A = rod.stiffness.A;
  const Vec3 k = Vec3::UnitZ(), e_psi = Vec3::UnitX();
  SteepestDescentResult res;
  const double Ms = std::hypot(M_par, M3);
  if (Ms == 0.0) {
    res.branch = straightBranch(rod, k, F, 0.0, F >= 0.0 ? 1.0 : -1.0);
    res.branch.e_psi_tip = e_psi;
    res.constants = constantsOf(res.branch);
    res.beta = res.branch.beta;
    res.converged = true;
    res.message = "straight rod (M_par = M3 = 0): no helix constants to descend on";
    res.solve_time = secondsSince(t0);
    return res;
  }
  // Length unit A / |M|: l^ = M_par/|M|, m^ = M3/|M|, p^ = 2 F A / |M|^2, a^ = a (A/|M|)^2.
  const double ell = A / Ms;
  AxialProblem pr;
  pr.l = M_par / Ms;
  pr.m = M3 / Ms;
  pr.p = 2.0 * F * A / (Ms * Ms);
  pr.floor.resize(2);
  pr.floor.setConstant(1e-8 * (1.0 + std::fabs(pr.p)));
  auto consistent = [&](double th) {  // E3 exact at angle th
    const double c = std::cos(th), sn = std::sin(th);
    VecX y(2);
    y << (sn > 0.0 ? sqr(pr.m - pr.l * c) / (sn * sn) : 0.0), th;
    return y;
  };
  const double th0 =
      start ? std::fabs(std::remainder(start->beta, 2.0 * kPi)) : coarseStart(pr, 0.0, kPi, 32, consistent);
  VecX x(2);
  if (start && start->has_constants) {
    x << (start->constants.a - start->constants.p * std::cos(th0)) * ell * ell, th0;
  } else {
    x = consistent(th0);
  }
  const DescentOutcome o = descend(pr, &x, opt, opt.record_history ? &res.history : nullptr);

  const double th = std::fabs(std::remainder(x[1], 2.0 * kPi));
  const double c = std::cos(th), s = std::sin(th);
  const double lead = pr.l - pr.m * c;  // chi sin^3(theta) / R^ (physics.md §5)
  HelixSeed h;
  h.k = k;
  h.e_psi = e_psi;
  h.F = F;
  h.M_par = M_par;
  const EllipticConstants cst{(x[0] + pr.p * c) / (ell * ell), M_par / A, M3 / A, 2.0 * F / A};
  if (s == 0.0 || lead == 0.0) {
    h.status = Status::STRAIGHT;
    h.c = c >= 0.0 ? 1.0 : -1.0;
  } else {
    const int chi = lead > 0.0 ? 1 : -1;
    h.R = ell * s * s * s / std::fabs(lead);
    h.sigma = chi * s;
    h.c = c;
  }
  res.branch = descentBranch(rod, h, cst, cst.m * A);
  res.constants = cst;
  res.beta = res.branch.beta;
  finish(o, &res);
  res.solve_time = secondsSince(t0);
  return res;
}

SteepestDescentResult steepestDescentGeometry(const Rod& rod, double radius, double beta, double F,
                                              const DescentStart* start, const SteepestDescentOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!std::isfinite(radius) || !std::isfinite(beta) || !std::isfinite(F))
    return failure("radius, beta and axial_force must be finite", t0);
  if (const std::string e = startAndRodError(rod, start); !e.empty()) return failure(e, t0);
  if (!(radius > 0.0)) return failure("radius must be > 0", t0);
  const double bw = std::remainder(beta, 2.0 * kPi);
  if (bw == 0.0 || std::fabs(bw) >= kPi) return failure("|beta| must be in (0, pi)", t0);
  if (F == 0.0) return failure("axial_force = 0: p = 0, E1 degenerates", t0);
  const double A = rod.stiffness.A, R = radius;
  GeometryProblem pr;
  pr.p = 2.0 * F * R * R / A;
  pr.sg = std::sin(bw);
  pr.c = std::cos(bw);
  pr.floor = helixFloors(pr.p, 1.0);
  SteepestDescentResult res;
  VecX x(3);
  if (start && start->has_constants) {
    const EllipticConstants& s = start->constants;
    x << (s.a - s.p * pr.c) * R * R, s.l * R, (s.m - s.l * pr.c) * R;
  } else {
    x << 0.25 * pr.p * pr.p, 0.0, 0.5 * pr.p * pr.sg;  // E1, E2 exact at l = 0
  }
  const DescentOutcome o = descend(pr, &x, opt, opt.record_history ? &res.history : nullptr);

  HelixSeed h;
  h.k = Vec3::UnitZ();
  h.e_psi = Vec3::UnitX();
  h.F = F;
  const EllipticConstants cst{(x[0] + pr.p * pr.c) / (R * R), x[1] / R, (x[2] + x[1] * pr.c) / R, 2.0 * F / A};
  h.M_par = cst.l * A;
  h.R = R;
  h.sigma = pr.sg;
  h.c = pr.c;
  res.branch = descentBranch(rod, h, cst, cst.m * A);
  res.constants = cst;
  res.beta = bw;
  finish(o, &res);
  res.solve_time = secondsSince(t0);
  return res;
}

}  // namespace helix_rod::core
