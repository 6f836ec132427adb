// The clamped rod's boundary-value problems over the closed-form chart: CLAMPED_WRENCH (3 unknowns) and
// CLAMPED_POSE (6 unknowns), continuation and search (clamped.h).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>

#include "helix_rod/equilibria/clamped.h"
#include "clamped_newton.h"
#include "near_circle.h"
#include "segmented_pose.h"
#include "helix_rod/equilibria/clamped_search.h"
#include "helix_rod/stability/clamped_stability.h"
#include "helix_rod/util.h"

#include "clamped_jacobian.h"

namespace helix_rod::core {

ClampedEquilibrium clampedEquilibrium(const ClampedRod& c) {
  ClampedEquilibrium e;
  e.rod = c;
  e.status = c.status;
  e.base_force = c.base_force;
  e.base_moment = c.base_moment;
  e.tip_pose = clampedPose(c, c.rod.length);
  e.tip_moment = c.base_moment - e.tip_pose.position.cross(c.base_force);
  e.energy = clampedEnergy(c);
  e.max_curvature = clampedMaxCurvature(c);
  e.constants = c.constants;
  e.roots = c.roots;
  e.k2 = c.k2;
  return e;
}

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

template <int N>
using VecN = Eigen::Matrix<double, N, 1>;
template <int N>
using MatN = Eigen::Matrix<double, N, N>;

/// Rotation vector of a unit quaternion (shortest, continuous at identity) [rad].
Vec3 rotationVector(const Quat& q0) {
  Quat q = q0;
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const double s = q.vec().norm();
  if (s == 0.0) return Vec3::Zero();
  return (2.0 * std::atan2(s, q.w()) / s) * q.vec();
}

inline Eigen::Matrix3d hat(const Vec3& x) {
  Eigen::Matrix3d S;
  S << 0.0, -x.z(), x.y(), x.z(), 0.0, -x.x(), -x.y(), x.x(), 0.0;
  return S;
}

/// The inverse of SO(3)'s left Jacobian at the rotation vector @p th: d(log(exp(w) R)) = J_l^-1(log R) w.
Eigen::Matrix3d leftJacobianInverse(const Vec3& th) {
  const double a = th.norm();
  const Eigen::Matrix3d W = hat(th);
  const double c = a < 1e-4 ? 1.0 / 12.0 + a * a / 720.0
                            : 1.0 / (a * a) - (1.0 + std::cos(a)) / (2.0 * a * std::sin(a));
  return Eigen::Matrix3d::Identity() - 0.5 * W + c * W * W;
}

/// A boundary-value problem along a path t in [0, 1]: the scaled residual R(x; t) of the scaled unknowns x.
template <int N>
struct PathProblem {
  Rod rod;
  mutable long evals = 0;
  /// ClampedOptions::exact_jacobian: false, residualJacobian reports "not available" (the differences of before).
  bool exact = true;
  /// The residual is invariant under rotations about x (a tip on the x axis with a pure twist, at both ends of the
  /// path): the solutions form circles, the Jacobian has a null direction; Newton then takes the minimum-norm step
  /// in the other directions and fixes the gauge (gauge()).
  bool symmetric = false;
  /// Where the exact Jacobian is not available, central differences instead of forward ones (fdJacobian): the
  /// search's Newton at a fixed target. Forward differences stay the continuations' (their step control and fold
  /// detection were tuned with them).
  bool central = false;
  /// > 0: the continuation gives up early where its steps have fallen below 1e-3 of the path with the scaled force
  /// |x.head(3)| at least this (a held tip under a tension whose chart is too ill-conditioned for it: the caller
  /// goes on by multiple shooting, segmented_pose.h, instead of paying for hundreds of tiny steps first).
  double stall_tension = 0.0;
  /// Rotate x about the x axis to the member of its circle with m(0).y = 0, m(0).z >= 0 (symmetric problems).
  virtual void gauge(VecN<N>*) const {}
  virtual ~PathProblem() = default;
  /// R(x; t) and the chart; false when the chart cannot be built.
  virtual bool residual(const VecN<N>& x, double t, VecN<N>* R, ClampedRod* chart) const = 0;
  /// R(x; t) and its exact Jacobian dR/dx from one evaluation of the chart's derivative (clamped_jacobian.h); false
  /// where that is not available (near a degenerate form of the chart, or no chart, or a problem without it): the
  /// caller differences.
  virtual bool residualJacobian(const VecN<N>&, double, VecN<N>*, MatN<N>*) const { return false; }
  /// dR/dt at fixed x (the predictor's right-hand side), @p R = R(x; t); false: the caller differences in t.
  virtual bool pathDerivative(const VecN<N>&, double, const VecN<N>&, VecN<N>*) const { return false; }
  /// Rounding floor of |R|_inf near x (the convergence tolerance).
  virtual double floor(const VecN<N>& x, double t) const = 0;
  /// The base wrench of x.
  virtual void wrench(const VecN<N>& x, double t, Vec3* n, Vec3* m0) const = 0;
  /// The scaled force |n| L^2/A at x (stall_tension's measure).
  double tension(const VecN<N>& x, double t) const {
    Vec3 n, m0;
    wrench(x, t, &n, &m0);
    return n.norm() * rod.length * rod.length / rod.stiffness.A;
  }
};

/// CLAMPED_WRENCH: x = m(0) L/A; R = (m(L) - M) L/A with n = F along the load path (F, M)(t).
struct WrenchProblem : PathProblem<3> {
  Vec3 F0, M0, F1, M1;
  void load(double t, Vec3* F, Vec3* M) const {
    *F = (1.0 - t) * F0 + t * F1;
    *M = (1.0 - t) * M0 + t * M1;
  }
  void wrench(const VecN<3>& x, double t, Vec3* n, Vec3* m0) const override {
    Vec3 M;
    load(t, n, &M);
    *m0 = x * (rod.stiffness.A / rod.length);
  }
  bool residual(const VecN<3>& x, double t, VecN<3>* R, ClampedRod* chart) const override {
    ++evals;
    const double A = rod.stiffness.A, L = rod.length;
    Vec3 F, M;
    load(t, &F, &M);
    const Vec3 m0 = x * (A / L);
    *chart = clampedRod(rod, F, m0);
    if (!chart->ok) return false;
    const Vec3 r = clampedPose(*chart, L).position;
    *R = (m0 - r.cross(F) - M) * (L / A);
    return R->allFinite();
  }
  bool residualJacobian(const VecN<3>& x, double t, VecN<3>* R, MatN<3>* J) const override {
    if (!exact) return false;
    ++evals;
    const double A = rod.stiffness.A, L = rod.length;
    Vec3 F, M;
    load(t, &F, &M);
    const Vec3 m0 = x * (A / L);
    Pose tip;
    Eigen::Matrix<double, 6, 6> D;
    if (!detail::chartDerivative(rod, F, m0, false, L, &tip, &D, nullptr, detail::kNewtonRegular)) return false;
    *R = (m0 - tip.position.cross(F) - M) * (L / A);
    // m(L) = m(0) - r(L) x F: dR/dx = I + [F]x dr(L)/dm(0) (the scales L/A and A/L cancel).
    *J = Eigen::Matrix3d::Identity() + hat(F) * D.block<3, 3>(0, 3);
    return R->allFinite() && J->allFinite();
  }
  bool pathDerivative(const VecN<3>&, double, const VecN<3>&, VecN<3>* Rt) const override {
    // Along a path of the moment alone R is linear in t: dR/dt = -(M1 - M0) L/A.
    if (F1 != F0) return false;
    *Rt = -(M1 - M0) * (rod.length / rod.stiffness.A);
    return true;
  }
  double floor(const VecN<3>& x, double t) const override {
    const double A = rod.stiffness.A, L = rod.length;
    Vec3 F, M;
    load(t, &F, &M);
    return 32.0 * kEps * (x.lpNorm<Eigen::Infinity>() + M.norm() * L / A + F.norm() * L * L / A) + 1e-300;
  }
  /// An exactly axial load (symmetric): rotate m(0) about x to m(0).y = 0, m(0).z >= 0.
  void gauge(VecN<3>* x) const override {
    const double my = (*x)[1], mz = (*x)[2];
    if (my == 0.0 && mz >= 0.0) return;
    (*x)[1] = 0.0;
    (*x)[2] = std::hypot(my, mz);
  }
};

/// CLAMPED_POSE: x = (n L^2/A, m(0) L/A); R = ((r(L) - r_T)/L, rotation vector of Q_T^-1 Q(L)) along the pose path.
struct PoseProblem : PathProblem<6> {
  Vec3 r0, r1;
  Quat q0, q1;
  /// >= 0: the path is run in sigma = sqrt(path fraction) from sigma0 = sqrt_start (the branch leaving the straight
  /// rod at a buckling load grows like sqrt(path fraction): smooth in sigma), t = (sigma - sigma0)/(1 - sigma0).
  double sqrt_start = -1.0;
  double fraction(double t) const {
    if (sqrt_start < 0.0) return t;
    const double sg = sqrt_start + t * (1.0 - sqrt_start);
    return sg * sg;
  }
  void target(double t, Vec3* r, Quat* q) const {
    const double f = fraction(t);
    *r = (1.0 - f) * r0 + f * r1;
    *q = q0.slerp(f, q1);
  }
  void wrench(const VecN<6>& x, double, Vec3* n, Vec3* m0) const override {
    const double A = rod.stiffness.A, L = rod.length;
    *n = x.head<3>() * (A / (L * L));
    *m0 = x.tail<3>() * (A / L);
  }
  bool residual(const VecN<6>& x, double t, VecN<6>* R, ClampedRod* chart) const override {
    ++evals;
    Vec3 n, m0, rt;
    Quat qt;
    wrench(x, t, &n, &m0);
    target(t, &rt, &qt);
    *chart = clampedRod(rod, n, m0);
    if (!chart->ok) return false;
    const Pose P = clampedPose(*chart, rod.length);
    R->head<3>() = (P.position - rt) / rod.length;
    R->tail<3>() = rotationVector(qt.conjugate() * P.orientation);
    return R->allFinite();
  }
  bool residualJacobian(const VecN<6>& x, double t, VecN<6>* R, MatN<6>* J) const override {
    if (!exact) return false;
    ++evals;
    const double A = rod.stiffness.A, L = rod.length;
    Vec3 n, m0, rt;
    Quat qt;
    wrench(x, t, &n, &m0);
    target(t, &rt, &qt);
    Pose tip;
    Eigen::Matrix<double, 6, 6> D;
    if (!detail::chartDerivative(rod, n, m0, true, L, &tip, &D, nullptr, detail::kNewtonRegular)) return false;
    R->head<3>() = (tip.position - rt) / L;
    const Vec3 th = rotationVector(qt.conjugate() * tip.orientation);
    R->tail<3>() = th;
    // d(r/L) = (1/L) J_r dw; the rotation vector of Q_T^-1 Q(L) moves by J_l^-1(th) Q_T^-1 dphi (left perturbation);
    // dw = diag(A/L^2, A/L) dx.
    D.leftCols<3>() *= A / (L * L);
    D.rightCols<3>() *= A / L;
    J->topRows<3>() = D.topRows<3>() / L;
    J->bottomRows<3>() = leftJacobianInverse(th) * qt.conjugate().toRotationMatrix() * D.bottomRows<3>();
    return R->allFinite() && J->allFinite();
  }
  bool pathDerivative(const VecN<6>&, double t, const VecN<6>& R, VecN<6>* Rt) const override {
    // r_T(f) linear, Q_T(f) = q0 exp(f Omega) (slerp), so dR/df = (-(r1 - r0)/L, -J_l^-1(th) Omega).
    const double dfdt = sqrt_start < 0.0 ? 1.0 : 2.0 * (sqrt_start + t * (1.0 - sqrt_start)) * (1.0 - sqrt_start);
    const Vec3 Omega = rotationVector(q0.conjugate() * q1);
    Rt->head<3>() = -(r1 - r0) / rod.length * dfdt;
    Rt->tail<3>() = -(leftJacobianInverse(Vec3(R.tail<3>())) * Omega) * dfdt;
    return Rt->allFinite();
  }
  double floor(const VecN<6>& x, double) const override {
    return 64.0 * kEps * (1.0 + 0.05 * x.lpNorm<Eigen::Infinity>());
  }
  void gauge(VecN<6>* x) const override {
    const double my = (*x)[4], mz = (*x)[5];
    if (my == 0.0 && mz >= 0.0) return;
    const double a = std::atan2(my, mz), c = std::cos(a), s = std::sin(a);
    for (int off : {0, 3}) {
      const double y = (*x)[off + 1], z = (*x)[off + 2];
      (*x)[off + 1] = c * y - s * z;
      (*x)[off + 2] = s * y + c * z;
    }
    (*x)[4] = 0.0;
  }
};

/// J d = b by LU, or, where J is (nearly) singular, the minimum-norm least-squares solution by SVD: a symmetric
/// problem (a tip on the x axis with a pure twist: every rotation of a solution about x is one) has a circle of
/// solutions and a rank-deficient Jacobian, and Newton then moves to the nearest member.
template <int N>
bool solveLinear(const MatN<N>& J, const VecN<N>& b, VecN<N>* d, bool* singular = nullptr, bool rank_deficient = false) {
  if (!J.allFinite() || !b.allFinite()) return false;
  Eigen::PartialPivLU<MatN<N>> lu(J);
  const bool sing = rank_deficient || !(lu.rcond() > 1e-14);
  if (singular) *singular = sing;
  if (!sing) {
    *d = lu.solve(b);
    return d->allFinite();
  }
  Eigen::JacobiSVD<MatN<N>> svd(J, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  if (!(sv[0] > 0.0)) return false;
  VecN<N> c = svd.matrixU().transpose() * b;
  for (int i = 0; i < N; ++i) c[i] = (sv[i] > 1e-10 * sv[0] && !(rank_deficient && i == N - 1)) ? c[i] / sv[i] : 0.0;
  *d = svd.matrixV() * c;
  return d->allFinite();
}

/// The Jacobian of R at x (R0 = R(x; t)): exact, from the chart's derivative (residualJacobian), or by differences
/// where that is not available (near a degenerate form of the chart, e.g. every planar rod: its orbit passes through
/// the axis): forward, or central when P.central. A stiff rod (tension, near the homoclinic orbit) has a pose Jacobian
/// whose small singular values are ~1e-7 of its largest, below a forward difference's error, and Newton stalls short
/// of a true equilibrium there (issue 15: the planar energy minimiser at (0, 0.9, 0) L, 5.9299 J, stalled at |R| =
/// 2e-7; central differences converge in 3 steps). The name is the search's entry point (it keeps calling it) from
/// before the chart had a derivative.
template <int N>
bool fdJacobian(const PathProblem<N>& P, const VecN<N>& x, double t, const VecN<N>& R0, MatN<N>* J) {
  VecN<N> R;
  if (P.residualJacobian(x, t, &R, J)) return true;
  ClampedRod ch;
  for (int j = 0; j < N; ++j) {
    VecN<N> xp = x, xm = x;
    const double h = 1e-7 * std::max(1.0, std::fabs(x[j]));
    xp[j] += h;
    VecN<N> Rp, Rm = R0;
    if (!P.residual(xp, t, &Rp, &ch)) return false;
    if (P.central) {
      xm[j] -= h;
      if (!P.residual(xm, t, &Rm, &ch)) return false;
    }
    J->col(j) = (Rp - Rm) / (xp[j] - xm[j]);
  }
  return J->allFinite();
}

template <int N>
struct Point {
  VecN<N> x = VecN<N>::Zero();
  VecN<N> R = VecN<N>::Zero();
  MatN<N> J = MatN<N>::Identity();
  ClampedRod chart;
  int iterations = 0;
  bool exact = false;  ///< J is the exact Jacobian at x (the chart's derivative), not a Broyden or difference one
};

/// Newton at fixed t from p->x: the first Jacobian is the exact one at p->x (the chart's derivative, residualJacobian;
/// where it is not available, near a degenerate form of the chart, the given p->J, or forward differences with
/// fresh_start), then Broyden updates with the residuals of the trial points, refreshed by fdJacobian (exact where
/// available) when Broyden stops decreasing |R|, with backtracking when even that fails. (An exact Jacobian at every
/// iterate costs more than it saves: one dual evaluation of the chart is ~3.6 residuals for 3 unknowns, ~6 for 6:
/// measured with callgrind on warm solves, 164k instructions against 259k.)
/// `monotone`: fail as soon as a full step does not decrease |R| (continuation: out of the corrector's basin).
/// `slow` > 0: also refresh (fdJacobian) after a Broyden step that decreased |R| by less than that factor (a start
/// far from the solution: the Jacobian of where Newton began, updated along the way, converges only linearly at
/// the solution, e.g. 17 Broyden steps from |R| = 5e-3 to the floor where the refreshed one takes 3; the search's
/// cold starts, whose iteration budget is small).
/// Converged: |R|_inf <= floor; then p->chart is the chart of p->x and p->J its Jacobian.
/// `guard`: the search's early exits (clamped_newton.h, ColdStartGuard): false as soon as one applies.
template <int N>
bool newton(const PathProblem<N>& P, double t, Point<N>* p, int max_it, bool monotone, bool fresh_start,
            double loose = 0.0, double slow = 0.0, const clamped_internal::ColdStartGuard<N>* guard = nullptr) {
  auto tol = [&](const VecN<N>& x) { return std::max(P.floor(x, t), loose); };
  // The chart of p->x (the dual evaluations give R and J, not the double chart the caller keeps).
  bool chart_current = false;
  auto done = [&](bool ok) {
    if (ok && !chart_current) {
      VecN<N> R;
      if (!P.residual(p->x, t, &R, &p->chart)) return false;
    }
    return ok;
  };
  // Not where the point's previous chart (a continuation's last point) sat at a degenerate form: the dual evaluation
  // would only find that out at its own cost.
  const bool exact = !(p->chart.ok && detail::chartRegularity(p->chart) < detail::kNewtonRegular) &&
                     P.residualJacobian(p->x, t, &p->R, &p->J);
  p->exact = exact;
  bool fresh = exact;
  if (!exact) {
    if (!P.residual(p->x, t, &p->R, &p->chart)) return false;
    chart_current = true;
    if (fresh_start) {
      if (!fdJacobian(P, p->x, t, p->R, &p->J)) return false;
      fresh = true;
    }
  }
  double rn = p->R.template lpNorm<Eigen::Infinity>();
  constexpr int kHistory = 64;
  double least[kHistory];  // least[i]: min |R| over the iterates 0..i (the stall exit)
  VecN<N> previous = p->x;
  for (int it = 0; it < max_it; ++it) {
    if (rn <= tol(p->x)) return done(true);
    if (guard && it < kHistory) {
      least[it] = it > 0 ? std::min(least[it - 1], rn) : rn;
      const int w = guard->stall_window;
      if (w > 0 && it >= w && rn > 1e-2 && least[it] > 0.9 * least[it - w]) return false;
      if (guard->known && it > 0) {
        for (const VecN<N>& s : *guard->known) {
          const double d1 = (p->x - s).cwiseProduct(guard->weight).norm();
          if (d1 < guard->radius && d1 < 0.5 * (previous - s).cwiseProduct(guard->weight).norm()) return false;
        }
      }
      previous = p->x;
    }
    VecN<N> d;
    if (!solveLinear<N>(p->J, p->R, &d, nullptr, P.symmetric)) {
      if (fresh) return false;
      if (!fdJacobian(P, p->x, t, p->R, &p->J)) return false;
      fresh = true;
      continue;
    }
    d = -d;
    const double cap = 3.0 + 0.25 * p->x.template lpNorm<Eigen::Infinity>();
    const double dn = d.template lpNorm<Eigen::Infinity>();
    // At the rounding floor: the Newton step is below the unknowns' own rounding and |R| is small (the floor
    // estimate can be low by a modest factor where the closed form is ill-conditioned, e.g. near k = 1).
    if (dn <= 8.0 * kEps * (1.0 + p->x.template lpNorm<Eigen::Infinity>()) &&
        rn <= clamped_internal::kFloorSlack * P.floor(p->x, t))
      return done(true);
    if (!(dn <= cap)) d *= cap / dn;
    double alpha = 1.0;
    bool accepted = false;
    for (int bt = 0; bt < (fresh && !monotone ? 8 : 1); ++bt, alpha *= 0.5) {
      Point<N> q;
      q.x = p->x + alpha * d;
      if (P.symmetric) P.gauge(&q.x);
      if (!P.residual(q.x, t, &q.R, &q.chart)) continue;
      const double qn = q.R.template lpNorm<Eigen::Infinity>();
      if (qn < (1.0 - 0.25 * alpha * (fresh ? 1.0 : 0.0)) * rn || qn <= tol(q.x)) {
        // Broyden's rank-one update with the step actually taken.
        const VecN<N> s = q.x - p->x;
        p->J += ((q.R - p->R) - p->J * s) * s.transpose() / s.squaredNorm();
        p->exact = false;
        p->x = q.x;
        p->R = q.R;
        p->chart = q.chart;
        chart_current = true;
        const bool broyden = !fresh, stalled = slow > 0.0 && qn > slow * rn && qn > tol(q.x);
        rn = qn;
        fresh = false;
        accepted = true;
        ++p->iterations;
        if (broyden && stalled) {
          // A slow Broyden step: a fresh Jacobian at the new point (kept only when it could be formed).
          MatN<N> J;
          if (fdJacobian(P, p->x, t, p->R, &J)) {
            p->J = J;
            fresh = true;
          }
        }
        break;
      }
    }
    if (!accepted) {
      if (fresh) return done(rn <= std::max(loose, 100.0 * P.floor(p->x, t)));  // no decrease left: at the floor
      if (monotone && it > 0) return false;
      if (!fdJacobian(P, p->x, t, p->R, &p->J)) return false;
      fresh = true;
    }
  }
  return done(rn <= tol(p->x));
}

/// The most a continuation's corrector beside a circle may move along it in one step [rad].
constexpr double kCircleStepTurn = 0.1;

/// Result of a continuation.
template <int N>
struct PathResult {
  bool ok = false;
  Point<N> end;
  double t_reached = 0.0;
  int steps = 0, rejected = 0, iterations = 0;
  std::string note;  ///< bifurcations passed
  std::string why;   ///< why it stopped
  bool stalled = false;  ///< stopped early under a tension (PathProblem::stall_tension), not at min_step
  bool at_fold = false;  ///< stopped because steps below min_step fail (a fold, or a stretch it cannot resolve)
  /// The end is one of a near-circle whose breaking was never resolved above the residual's floor on the way (a
  /// cold start beside a circle, or a point taken where it was flat, not settled since): which member is arbitrary.
  bool unsettled = false;
};

/// Continuation of p0 (a solution at t = 0 with its Jacobian) to t = 1 (clamped.h, solveClampedWrench). @p settle: p0
/// is a cold start picked near the straight pose, where a near-circle's member may be arbitrary (see the corrector
/// beside a circle below).
template <int N>
PathResult<N> continuePath(const PathProblem<N>& P, const Point<N>& p0, const ClampedOptions& opt, double h0,
                           bool settle = false) {
  PathResult<N> out;
  Point<N> cur = p0;
  double t = 0.0, h = std::min(1.0, h0);
  // The sign of det J is followed where it is determined: a forward-difference Jacobian is accurate to ~1e-7, so
  // along the path, below a reciprocal condition of 1e-6 (beside a symmetric pose, where the margin falls like the
  // offset squared), its sign is rounding and the last determined one is kept (a fold between is seen at the next
  // determined point: det J changes sign across a fold, and only touches zero beside a symmetric pose). A start
  // with no sign at all (rcond <= 1e-12: on a circle of solutions) takes it from the first determined point.
  // (cur_rcond: cur.J's reciprocal condition, kept from the step that accepted cur; it also gates the circle below.)
  auto rcondOf = [](const MatN<N>& J) { return Eigen::PartialPivLU<MatN<N>>(J).rcond(); };
  double cur_rcond = rcondOf(cur.J);
  double det_sign = cur_rcond > 1e-12 ? (cur.J.determinant() >= 0.0 ? 1.0 : -1.0) : 0.0;
  {
    VecN<N> u0;
    settle = settle && !P.symmetric && clamped_internal::besideACircle<N>(cur.J, cur.x, &u0);
  }
  int total = 0;
  while (t < 1.0) {
    if (++total > opt.max_steps) {
      out.why = "continuation step limit (" + std::to_string(opt.max_steps) + ") reached at t = " + num(t, 4);
      break;
    }
    h = std::min(h, 1.0 - t);
    // Beside a circle of solutions (near_circle.h: J's smallest singular direction the turn about x, ~1e-8 of the
    // others beside a symmetric pose): the step along it rests on the Jacobian's least accurate direction (forward
    // or central differences resolve ~1e-7 / 1e-9 of it; the chart there, a planar rod, has no exact derivative), and
    // the corrector's tolerance let the point settle anywhere within ~0.4 rad along the circle, where Newton could not
    // take it back: from the straight pose towards (0.1, 0.1, 0.1) L the path wandered round the circle and stopped
    // at 0.24 % of the way, "a fold", while the followed member stays stable and smooth. There the predictor leaves
    // the turn out and the corrector goes across the circle onto the residual's valley and along it to the nearest
    // solution (circleRoots).
    VecN<N> u_circle;
    const bool circle = !P.symmetric && cur_rcond < 1e-6 &&
                        clamped_internal::besideACircle<N>(cur.J, cur.x, &u_circle);
    // Tangent predictor: dx/dt = -J^-1 dR/dt.
    VecN<N> v = VecN<N>::Zero();
    {
      VecN<N> Rdot;
      // Exact where the Jacobian is (the difference in t otherwise, as before the chart had a derivative).
      bool have = cur.exact && P.pathDerivative(cur.x, t, cur.R, &Rdot);
      if (!have) {
        const double dt = 1e-7;
        VecN<N> Rt;
        ClampedRod ch;
        have = P.residual(cur.x, std::min(1.0, t + dt), &Rt, &ch);
        if (have) Rdot = (Rt - cur.R) / (std::min(1.0, t + dt) - t);
      }
      if (have && solveLinear<N>(cur.J, Rdot, &v, nullptr, P.symmetric || circle)) v = -v;
      if (!v.allFinite()) v.setZero();
    }
    // Step length: at most a bounded predicted move of the unknowns (a sharp turn of the path gets small steps).
    {
      const double vn = v.template lpNorm<Eigen::Infinity>();
      const double max_move = 2.0 + 0.5 * cur.x.template lpNorm<Eigen::Infinity>();
      if (vn * h > max_move) h = std::max(opt.min_step, max_move / vn);
    }
    const double tn = (h >= 1.0 - t) ? 1.0 : t + h;
    Point<N> q = cur;
    q.x = cur.x + (tn - t) * v;
    q.iterations = 0;
    // Intermediate points to 1e-10 (relative), the end to the rounding floor.
    const double loose = tn < 1.0 ? 1e-10 * (1.0 + cur.x.template lpNorm<Eigen::Infinity>()) : 0.0;
    auto residualAt = [&](const VecN<N>& y, VecN<N>* R) {  // the residual at tn (near_circle.h's form)
      ClampedRod ch;
      return P.residual(y, tn, R, &ch);
    };
    bool ok = false, flat = false;
    if (circle) {
      // The solution: |R| at most the intermediate points' tolerance (the end's: the search's Newton's, kFloorSlack
      // times the rounding floor).
      auto floorAt = [&](const VecN<N>& y) { return clamped_internal::kFloorSlack * P.floor(y, tn); };
      auto tolAt = [&](const VecN<N>& y) { return std::max(loose, floorAt(y)); };
      // The point across the circle when it is flat there to the floor (every point of it a solution to the
      // residual's resolution: flatArcs of clamped_search.cpp), else the nearest solution along the circle.
      VecN<N> y, u;
      double g0 = 0.0, rn0 = 0.0;
      ok = clamped_internal::valleyThrough<N>(q.x, u_circle, residualAt, &y, &g0, &u, &rn0);
      flat = ok && rn0 <= floorAt(y);
      if (ok && !flat) {
        VecN<N> y0;
        int n = 0;
        ok = clamped_internal::circleRoots<N>(q.x, u_circle, residualAt, 0.5 * kPi, &y, &n, &y0, &rn0) && n > 0;
        if (ok) {
          // A smooth branch moves little along the circle per step (the predictor leaves that out); a solution far
          // along it is another member, reached only where the followed one has met its partner (a fold on the
          // circle): the step is refused, as Newton's would be, and the continuation halves it down to the fold.
          // (Not while the member is still arbitrary, settle: the least-energy one is taken below.)
          const double turn = std::remainder(std::atan2(y[N - 1], y[N - 2]) - std::atan2(q.x[N - 1], q.x[N - 2]),
                                             2.0 * kPi);
          ok = settle || std::fabs(turn) <= kCircleStepTurn;
        }
      }
      ok = ok && P.residual(y, tn, &q.R, &q.chart) && fdJacobian(P, y, tn, q.R, &q.J);
      if (ok) {
        q.x = y;
        q.exact = false;
        q.iterations = N + 1;
        ok = q.R.template lpNorm<Eigen::Infinity>() <= tolAt(y);
      }
    } else {
      ok = newton(P, tn, &q, 10, true, false, loose);
    }
    // A cold start beside a circle (settle), or a point taken where the circle was flat, is one of its members
    // picked where the circle may be flat to the residual's resolution, so which one is arbitrary (from the straight
    // pose towards (0.8, 0.1, 0) L the in-plane buckled shape, unstable, was followed and "folded at once"). At the
    // first point where the circle's breaking is resolved (circleStarts: its largest g above the floor) the rod takes
    // its member of least energy: as the breaking grows out of the noise the rod slides down along the circle into a
    // minimum (the start's least-energy rule, applied where it can tell). det J's sign is then taken afresh.
    if (ok && settle) {
      double gmax = 0.0;
      const std::vector<VecN<N>> members = clamped_internal::circleStarts<N>(q.x, residualAt, &gmax);
      const double tol = std::max(loose, clamped_internal::kFloorSlack * P.floor(q.x, tn));
      if (gmax > clamped_internal::kFloorSlack * P.floor(q.x, tn)) {
        double least = std::numeric_limits<double>::infinity();
        Point<N> best;
        for (const VecN<N>& z : members) {
          Point<N> c;
          c.x = z;
          if (!P.residual(z, tn, &c.R, &c.chart) || !(c.R.template lpNorm<Eigen::Infinity>() <= tol)) continue;
          const double E = clampedEnergy(c.chart);
          if (E < least && fdJacobian(P, z, tn, c.R, &c.J)) least = E, best = c;
        }
        if (least < std::numeric_limits<double>::infinity()) {
          best.iterations = q.iterations;
          q = best;
          det_sign = 0.0;
        }
        settle = false;
      }
    }
    bool smooth = false;
    double q_rcond = 0.0;
    if (ok) {
      const double move = (q.x - cur.x).template lpNorm<Eigen::Infinity>();
      const double corr = (q.x - cur.x - (tn - t) * v).template lpNorm<Eigen::Infinity>();
      const double scale = 1.0 + cur.x.template lpNorm<Eigen::Infinity>();
      ok = move <= 2.0 + 0.5 * scale && corr <= 0.3 * (move + 0.1 * scale);
      smooth = corr <= 0.02 * scale;
      if (ok) {
        // The sign of det J (a fold or bifurcation between t and tn): from the Broyden Jacobian, confirmed by a
        // fresh one when it changes or when the corrector was slow (then also the next predictor's).
        double s = q.J.determinant() >= 0.0 ? 1.0 : -1.0;
        if (s != det_sign || q.iterations > 4) {
          MatN<N> Jf;
          if (fdJacobian(P, q.x, tn, q.R, &Jf)) q.J = Jf;
          s = q.J.determinant() >= 0.0 ? 1.0 : -1.0;
        }
        // A rank-deficient Jacobian (a symmetric problem's circle of solutions, or det J within its rounding of 0)
        // has no sign to follow.
        q_rcond = P.symmetric ? 0.0 : rcondOf(q.J);  // (not needed on a symmetric problem)
        const bool degenerate = P.symmetric || !(q_rcond > 1e-6);
        if (degenerate || det_sign == 0.0) {
          if (!degenerate) det_sign = s;
          s = det_sign;
        }
        if (s != det_sign) {
          if (smooth && h < 0.05) {
            out.note += (out.note.empty() ? "" : "; ") + std::string("passed a singular Jacobian (bifurcation) near t = ") +
                        num(0.5 * (t + tn), 4);
            det_sign = s;
          } else {
            ok = false;
          }
        }
      }
    }
    if (ok) {
      out.iterations += q.iterations;
      cur = q;
      cur_rcond = q_rcond;
      t = tn;
      // A point taken where the circle is flat to the floor is an arbitrary member of it, as a cold start's (a held
      // tip's: the least elastic energy is the rule there; a dead load's would be the least total potential).
      if (flat && N == 6) settle = true;
      ++out.steps;
      // Broyden reaches the rounding floor in ~4 iterations from a good predictor.
      h = std::min(1.0, (q.iterations <= N + 1 ? 2.0 : (q.iterations <= N + 3 ? 1.25 : 0.7)) * h);
    } else {
      ++out.rejected;
      h *= 0.25;
      if (P.stall_tension > 0.0 && h < 1e-3 && P.tension(cur.x, t) >= P.stall_tension) {
        out.why = "the continuation stalls at t = " + num(t, 4) + " under a tension |n| L^2/A = " +
                  num(P.tension(cur.x, t), 4) + " (steps below 1e-3 of the path fail)";
        out.stalled = true;
        break;
      }
      if (h < opt.min_step) {
        out.at_fold = true;
        out.why = "the continuation cannot get past t = " + num(t, 4) +
                  " (steps below " + num(opt.min_step, 4) + " fail: the path reaches a fold, a limit point where the "
                  "quasi-statically loaded rod snaps, or a stretch the continuation cannot resolve; "
                  "settleClamped tells them apart)";
        break;
      }
    }
  }
  out.t_reached = t;
  if (t < 1.0) {
    // Stopped: polish the last point (intermediate points are converged to 1e-10 only).
    Point<N> pol = cur;
    if (newton(P, t, &pol, 10, false, true)) cur = pol;
  }
  out.end = cur;
  out.ok = t >= 1.0;
  out.unsettled = settle;
  return out;
}

/// Damped Newton from a start (search for other equilibria).
template <int N>
bool solveFrom(const PathProblem<N>& P, const VecN<N>& x0, int max_it, Point<N>* out) {
  Point<N> p;
  p.x = x0;
  if (!newton(P, 1.0, &p, max_it, false, true)) return false;
  // A fresh Jacobian at the solution (warm starts, stability).
  MatN<N> Jf;
  if (fdJacobian(P, p.x, 1.0, p.R, &Jf)) p.J = Jf;
  *out = p;
  return true;
}

template <int N>
bool sameSolution(const VecN<N>& a, const VecN<N>& b) {
  const double sc = 1.0 + std::max(a.template lpNorm<Eigen::Infinity>(), b.template lpNorm<Eigen::Infinity>());
  return (a - b).template lpNorm<Eigen::Infinity>() <= 1e-6 * sc;
}

/// Fill an equilibrium from a converged point of P at t = 1.
template <int N>
ClampedEquilibrium makeEquilibrium(const PathProblem<N>& P, const Point<N>& p, double residual, int iterations) {
  // (A solved base wrench's helix, k^2 ~ 1e-15, is already OK: clampedRod applies kHelixK2.)
  ClampedEquilibrium e = clampedEquilibrium(p.chart);
  e.residual = residual;
  e.iterations = iterations;
  e.jacobian.setZero();
  e.jacobian.template topLeftCorner<N, N>() = p.J;
  e.has_jacobian = true;
  e.jacobian_exact = p.exact;
  e.jacobian_size = N;
  (void)P;
  return e;
}

double wrenchResidual(const ClampedRod& c, const Vec3& F, const Vec3& M) {
  const double L = c.rod.length;
  const Vec3 mL = c.base_moment - clampedPose(c, L).position.cross(c.base_force);
  const double den = M.norm() + F.norm() * L;
  const double err = (mL - M).norm() + (c.base_force - F).norm() * L;
  return den > 0.0 ? err / den : err * L / c.rod.stiffness.A;
}

double poseResidual(const ClampedRod& c, const Pose& tip) {
  const Pose P = clampedPose(c, c.rod.length);
  return std::max((P.position - tip.position).norm() / c.rod.length,
                  rotationVector(tip.orientation.conjugate() * P.orientation).norm());
}

/// Damped Newton from each start at t = 1; converged solutions not yet in @p found become others.
template <int N, class Residual>
void collectOthers(const PathProblem<N>& P, const std::vector<VecN<N>>& starts, const ClampedOptions& opt,
                   std::vector<VecN<N>>* found, ClampedSolution* sol, Residual residual) {
  for (const VecN<N>& x0 : starts) {
    Point<N> p;
    if (!solveFrom<N>(P, x0, opt.max_iterations, &p)) continue;
    bool dup = false;
    for (const auto& f : *found) dup = dup || sameSolution<N>(f, p.x);
    if (dup) continue;
    found->push_back(p.x);
    ClampedEquilibrium e = makeEquilibrium<N>(P, p, residual(p.chart), p.iterations);
    e.message = "found by Newton from a search start";
    sol->others.push_back(e);
  }
}

/// The selected equilibrium of a continuation that stopped (a fold): status, messages, and the last point.
template <int N>
void stopped(const PathProblem<N>& P, const PathResult<N>& path, double residual, ClampedSolution* sol) {
  sol->status = Status::NO_EQUILIBRIUM;
  sol->stalled = path.stalled;
  sol->message = path.why;
  sol->selected.status = Status::NO_EQUILIBRIUM;
  sol->selected.message = path.why;
  sol->last = makeEquilibrium<N>(P, path.end, residual, path.iterations);
}

ClampedSolution invalid(const std::string& why) {
  ClampedSolution s;
  s.status = Status::INVALID_INPUT;
  s.message = why;
  s.selected.status = Status::INVALID_INPUT;
  s.selected.message = why;
  return s;
}

// ------------------------------------------------------------------------------------------------------------
// CLAMPED_WRENCH
// ------------------------------------------------------------------------------------------------------------

std::string checkWrenchInput(const Rod& rod, const Vec3& F, const Vec3& M) {
  const std::string re = rodError(rod);
  if (!re.empty()) return re;
  if (!(F.allFinite() && M.allFinite())) return "tip load not finite (NaN or Inf)";
  const double A = rod.stiffness.A, L = rod.length;
  if (!(F.norm() * L * L / A <= 1e8 && M.norm() * L / A <= 1e6))
    return "tip load beyond the supported range (|F| L^2/A <= 1e8, |M| L/A <= 1e6): |F| L^2/A = " +
           num(F.norm() * L * L / A, 4) + ", |M| L/A = " + num(M.norm() * L / A, 4);
  return "";
}

/// Equilibria of an atlas search (clamped_search.h) not yet in @p found (scaled unknowns of size N) become others.
template <int N>
void addSearched(const ClampedSearchResult& r, const Rod& rod, std::vector<VecN<N>>* found, ClampedSolution* sol) {
  const double A = rod.stiffness.A, L = rod.length;
  for (const ClampedEquilibrium& e : r.equilibria) {
    VecN<N> x;
    if (N == 3)
      x.template head<3>() = e.base_moment * (L / A);
    else
      x << e.base_force * (L * L / A), e.base_moment * (L / A);
    bool dup = false;
    for (const auto& f : *found) dup = dup || sameSolution<N>(f, x);
    if (dup) continue;
    found->push_back(x);
    sol->others.push_back(e);
  }
  sol->evaluations += r.evaluations;
}

/// The search for other equilibria at the full load (clamped.h): the atlas search, then a few starts of the load's
/// own (the helices of the same wrench, the straight rod's moment with one more loop or twist).
void searchWrench(const WrenchProblem& P, const Vec3& F, const Vec3& M, const ClampedOptions& opt,
                  ClampedSolution* sol) {
  const Rod& rod = P.rod;
  const double A = rod.stiffness.A, L = rod.length;
  std::vector<VecN<3>> found;
  if (sol->selected.ok()) found.push_back(sol->selected.base_moment * (L / A));
  // As searchPose: a stable selected equilibrium is the answer the fallback is there for (a hard pull, 500 A/L^2:
  // 12 s of fallback continuations against 0.1 s).
  ClampedSearchOptions so = opt.search;
  if (so.neighbour_fallback && sol->selected.ok() &&
      clampedStability(rod, sol->selected, clampedBoundary(false)).stability == Stability::STABLE)
    so.neighbour_fallback = false;
  addSearched<3>(searchClampedWrench(rod, F, M, so), rod, &found, sol);
  std::vector<VecN<3>> starts;
  starts.push_back(VecN<3>::Zero());
  const VecN<3> straight = (M + Vec3(L, 0, 0).cross(F)) * (L / A);
  starts.push_back(straight);
  const Solution hel = solveWrench(rod, F, M);
  for (const HelixBranch& b : hel.branches) starts.push_back((M + b.tip_pose.position.cross(F)) * (L / A));
  // One more loop about y or z, one more twist about x, around the straight rod's moment.
  for (const Vec3& e : {Vec3(0, 1, 0), Vec3(0, -1, 0), Vec3(0, 0, 1), Vec3(0, 0, -1), Vec3(1, 0, 0), Vec3(-1, 0, 0)})
    starts.push_back(straight + 2.0 * kPi * e);
  collectOthers<3>(P, starts, opt, &found, sol, [&](const ClampedRod& c) { return wrenchResidual(c, F, M); });
}

/// Above this scaled tension |n| L^2/A a stalled continuation (held tip or dead load) is taken on by multiple shooting
/// (segmented_pose.h): the base-wrench chart's sensitivity exp(L sqrt(T/A)) passes 1e3 here, and the continuation
/// stalls from ~110 A/L^2 on (issue 15's poses near the reach); below it a stall is a fold or a stretch the chart
/// resolves, which the segments would only pay for again.
constexpr double kSegmentedTension = 50.0;
/// Above this scaled tension a continuation whose steps fall below 1e-3 of the path stops there and hands over to
/// the multiple shooting (PathProblem::stall_tension).
constexpr double kStallTension = 100.0;
/// The largest tip error (scaled pose residual, or relative tip moment) of a multiple-shooting answer. One
/// base-wrench chart meets it up to about |n| L^2/A ~ 400 (the chart's rounding grows like exp(L sqrt(T/A)): 5e-9 at
/// 316, 8e-8 at 378, 2e-6 at 577, 2 at 2983); beyond, the segmented chart does (to ~1e-13).
constexpr double kSegmentedResidual = 1e-9;
/// Segments of that multiple shooting: sqrt(T) L / K <= 3 up to T = 1300 A/L^2.
constexpr int kSegments = 12;

/// A few Newton steps of the fixed problem @p P (central differences where the chart has no exact derivative) from
/// @p x0, a multiple-shooting answer; kept in *c, *res when they lower the residual and stay within 1e-6 (relative)
/// of x0. The segments' base wrench reaches the end only to the chart's amplified rounding, which Newton lowers to
/// the chart's own floor under a moderate tension (~1e-9 -> ~1e-12 at |n| L^2/A ~ 150), not under a high one.
template <int N, class Residual>
void polishOnChart(const PathProblem<N>& P, const VecN<N>& x0, Residual residual, ClampedRod* c, double* res) {
  Point<N> p;
  p.x = x0;
  if (!newton<N>(P, 1.0, &p, 6, false, true) || !p.chart.ok) return;
  const double pr = residual(p.chart);
  const double moved = (p.x - x0).template lpNorm<Eigen::Infinity>();
  if (pr < *res && moved <= 1e-6 * (1.0 + x0.template lpNorm<Eigen::Infinity>())) {
    *c = p.chart;
    *res = pr;
  }
}

/// Where one base-wrench chart cannot represent the multiple shooting's equilibrium @p seg (its tension amplifies
/// the chart's rounding past kSegmentedResidual): the segmented chart of the segments themselves, kept in *c, *res
/// when it meets the target (@p residual) within kSegmentedResidual (the segments meet to ~1e-13).
template <class Residual>
bool segmentedChart(const Rod& rod, const clamped_internal::SegmentedPoseResult& seg, ClampedRod* c, double* res,
                    Residual residual) {
  const ClampedRod s = segmentedClampedRod(rod, seg.base_force, seg.base_moment, seg.starts);
  if (!s.ok) return false;
  *res = residual(s);
  if (!(*res <= kSegmentedResidual)) return false;
  *c = s;
  return true;
}

std::string segmentedNote(int segments) {
  return "; so the answer is the segmented chart (" + std::to_string(segments) + " charts of L/" +
         std::to_string(segments) + " each, started at the segments' poses): its shape, energy and verdict come from "
         "the segments";
}

/// The segments meet, but neither the base-wrench chart (its tension amplifies its rounding past a usable shape)
/// nor the segmented chart meets the target within kSegmentedResidual: the reason, in the message.
void sayBeyondChart(int segments, const std::string& reached, double tension, const std::string& off,
                    ClampedSolution* sol) {
  sol->beyond_chart = true;
  sol->message += "; multiple shooting (" + std::to_string(segments) + " segments) reaches the " + reached +
                  ", where the tension |n| L^2/A = " + num(tension, 4) + " is beyond what one base-wrench chart "
                  "represents, and the segments' charts do not meet it either: its " + off + " (limit " +
                  num(kSegmentedResidual, 2) + ")";
}

/// The rest of a path that stalled under a tension (@p path) by the single chart's continuation in its small steps,
/// from where it gave up: @p R is the rest's problem (its path from the stall point on), run without the early stop
/// and within what is left of the step budget; its steps are added to *sol.
template <int N>
PathResult<N> resumeInSmallSteps(PathProblem<N>* R, const PathResult<N>& path, const ClampedOptions& opt,
                                 ClampedSolution* sol) {
  R->stall_tension = 0.0;
  R->evals = 0;
  ClampedOptions ro = opt;
  ro.max_steps = std::max(1, opt.max_steps - path.steps - path.rejected);
  const PathResult<N> rest = continuePath<N>(*R, path.end, ro, 1e-3);
  sol->steps += rest.steps;
  sol->rejected += rest.rejected;
  return rest;
}

/// The equilibrium @p e that the multiple shooting or the resumed continuation reached at the path's end becomes the
/// solution's selected one.
void adoptReached(const ClampedEquilibrium& e, ClampedSolution* sol) {
  sol->selected = e;
  sol->status = e.status;
  sol->message = e.message;
  sol->stopped_at = 1.0;
  sol->last = ClampedEquilibrium();
}

/// The rest of a load path that stalled at @p end (at the load @p Ft, @p Mt, path fraction @p l0) to (@p F, @p M) by
/// multiple shooting, as segmentedRest for a held tip.
bool segmentedWrenchRest(const Rod& rod, const Point<3>& end, const Vec3& Ft, const Vec3& Mt, const Vec3& F,
                         const Vec3& M, double l0, const std::string& how, ClampedSolution* sol,
                         const std::vector<Pose>* starts = nullptr) {
  const double A = rod.stiffness.A, L = rod.length;
  const clamped_internal::SegmentedPoseResult seg =
      clamped_internal::segmentedWrenchContinuation(rod, end.x * (A / L), Ft, Mt, F, M, kSegments, 400, starts);
  sol->evaluations += seg.evaluations;
  if (!seg.ok) {
    sol->message += "; multiple shooting (" + std::to_string(seg.segments) +
                    " segments) from there stopped at lambda = " + num(l0 + seg.reached * (1.0 - l0), 4) + ": " +
                    seg.why;
    return false;
  }
  ClampedRod c = clampedRod(rod, F, seg.base_moment);
  if (!c.ok) return false;
  double res = wrenchResidual(c, F, M);
  {
    WrenchProblem W;
    W.rod = rod;
    W.F0 = W.F1 = F;
    W.M0 = W.M1 = M;
    W.central = true;
    const VecN<3> x0 = seg.base_moment * (L / A);
    polishOnChart<3>(W, x0, [&](const ClampedRod& ch) { return wrenchResidual(ch, F, M); }, &c, &res);
    sol->evaluations += W.evals;
  }
  const double one_chart = res;
  const bool segmented = !(res <= kSegmentedResidual);
  if (segmented &&
      !segmentedChart(rod, seg, &c, &res, [&](const ClampedRod& ch) { return wrenchResidual(ch, F, M); })) {
    sayBeyondChart(seg.segments, "load", F.norm() * L * L / A,
                   "tip moment is off by " + num(one_chart, 2) + " (relative), and its segmented chart's by " +
                       num(res, 2), sol);
    return false;
  }
  ClampedEquilibrium e = clampedEquilibrium(c);
  e.residual = res;
  e.iterations = end.iterations;
  e.message = how + (starts ? std::string(" (a segmented chart)") : " to lambda = " + num(l0, 4) +
              ", where the tension (|n| L^2/A = " + num(Ft.norm() * L * L / A, 4) +
              ") made the base-wrench chart too ill-conditioned to go on") + ", by multiple shooting (" + std::to_string(seg.segments) + " segments, " + std::to_string(seg.steps) +
              " steps): the segments meet to " + num(seg.residual, 2) + ", the base-wrench chart alone meets the tip "
              "load to " + num(one_chart, 2) + (segmented ? segmentedNote(seg.segments) : std::string());
  adoptReached(e, sol);
  return true;
}

ClampedSolution runWrench(const Rod& rod, const Point<3>& start, const Vec3& F0, const Vec3& M0, const Vec3& F,
                          const Vec3& M, const ClampedOptions& opt, bool cold) {
  const auto t0 = std::chrono::steady_clock::now();
  ClampedSolution sol;
  WrenchProblem P;
  P.rod = rod;
  P.exact = opt.exact_jacobian;
  P.central = opt.central_differences;
  P.F0 = F0;
  P.M0 = M0;
  P.F1 = F;
  P.M1 = M;
  // (Not along an exactly axial load: its circles of solutions need the chart's minimum-norm steps.)
  const bool axial = axisymmetricLoad(F0, M0) && axisymmetricLoad(F, M);
  if (!axial && opt.multiple_shooting) P.stall_tension = kStallTension;
  const PathResult<3> path = continuePath<3>(P, start, opt, 1.0);
  sol.steps = path.steps;
  sol.rejected = path.rejected;
  if (path.ok) {
    sol.selected = makeEquilibrium<3>(P, path.end, wrenchResidual(path.end.chart, F, M), path.iterations);
    sol.status = sol.selected.status;
    sol.message = std::string(cold ? "continued from the unloaded rod" : "continued from the previous equilibrium") +
                  " in " + std::to_string(path.steps) + " steps" + (path.note.empty() ? "" : "; " + path.note);
    sol.selected.message = sol.message;
  } else {
    Vec3 Ft, Mt;
    P.load(path.t_reached, &Ft, &Mt);
    stopped<3>(P, path, wrenchResidual(path.end.chart, Ft, Mt), &sol);
    sol.last.message = "the last equilibrium on the load path, at lambda = " + num(path.t_reached, 4);
    sol.stopped_at = path.t_reached;
    const std::string how = cold ? "continued from the unloaded rod" : "continued from the previous equilibrium";
    const std::size_t said = sol.message.size();
    const bool segmented = !axial && opt.multiple_shooting &&
                           P.tension(path.end.x, path.t_reached) >= kSegmentedTension &&
                           segmentedWrenchRest(rod, path.end, Ft, Mt, F, M, path.t_reached, how, &sol);
    if (!segmented && path.stalled) {
      // The segments did not get through: the single chart's continuation goes on from where it gave up.
      WrenchProblem R = P;
      R.F0 = Ft;
      R.M0 = Mt;
      const double l0 = path.t_reached;
      const PathResult<3> rest = resumeInSmallSteps<3>(&R, path, opt, &sol);
      const std::string seg_why = sol.message.substr(said);
      if (rest.ok) {
        ClampedEquilibrium e = makeEquilibrium<3>(R, rest.end, wrenchResidual(rest.end.chart, F, M),
                                                  path.iterations + rest.iterations);
        e.message = how + " in " + std::to_string(sol.steps) + " steps, in small ones from lambda = " + num(l0, 4) +
                    seg_why;
        adoptReached(e, &sol);
      } else {
        Vec3 F2, M2;
        R.load(rest.t_reached, &F2, &M2);
        stopped<3>(R, rest, wrenchResidual(rest.end.chart, F2, M2), &sol);
        sol.stalled = sol.beyond_chart || !rest.at_fold;  // it had stalled under the tension, then ran out of steps
        sol.stopped_at = l0 + rest.t_reached * (1.0 - l0);
        sol.last.message = "the last equilibrium on the load path, at lambda = " + num(sol.stopped_at, 4);
        sol.message +=
            " (at lambda = " + num(sol.stopped_at, 4) + ", in small steps from " + num(l0, 4) + seg_why + ")";
      }
      P.evals += R.evals;
    }
  }
  if (opt.find_others) searchWrench(P, F, M, opt, &sol);
  sol.evaluations += P.evals;  // (plus the multiple shooting's, counted as it ran)
  sol.solve_time = secondsSince(t0);
  return sol;
}

// ------------------------------------------------------------------------------------------------------------
// CLAMPED_POSE
// ------------------------------------------------------------------------------------------------------------

/// The linear (Euler-Bernoulli) clamped-clamped answer for a small tip displacement d (units of L) and rotation th:
/// x = (n L^2/A, m0 L/A) with the given axial n L^2/A.
VecN<6> linearPoseGuess(const Rod& rod, const Vec3& d, const Vec3& th, double nx) {
  VecN<6> x;
  const double ny = 12.0 * d.y() - 6.0 * th.z(), nz = 12.0 * d.z() + 6.0 * th.y();
  const double my = -2.0 * th.y() - 6.0 * d.z(), mz = 6.0 * d.y() - 2.0 * th.z();
  x << nx, ny, nz, th.x() * rod.stiffness.C / rod.stiffness.A, my, mz;
  return x;
}

/// Starts of the buckled clamped-clamped rod: mode j (axial n = -(2 pi j)^2... for j = 1: -4 pi^2; j = 2: -8.18 pi^2),
/// amplitude from the shortening dl (units of L), direction chi about x.
VecN<6> buckledGuess(double shortening, double chi, int mode) {
  VecN<6> x = VecN<6>::Zero();
  const double amp = (2.0 / kPi) * std::sqrt(std::max(0.0, shortening)) / (mode == 1 ? 1.0 : 1.43);
  const double nx = mode == 1 ? -4.0 * kPi * kPi : -8.183 * kPi * kPi;
  const double k0 = (mode == 1 ? 2.0 * kPi * kPi : 4.0 * kPi * kPi) * amp;  // base curvature L
  x << nx, 0.0, 0.0, 0.0, -k0 * std::sin(chi), k0 * std::cos(chi);
  return x;
}

std::vector<VecN<6>> poseStarts(const PoseProblem& P, double t, bool search) {
  Vec3 rt;
  Quat qt;
  P.target(t, &rt, &qt);
  const double L = P.rod.length;
  const Vec3 d = (rt - Vec3(L, 0, 0)) / L;
  const Vec3 th = rotationVector(qt);
  const double shortening = 1.0 - rt.norm() / L;
  std::vector<VecN<6>> s;
  const VecN<6> lin0 = linearPoseGuess(P.rod, d, th, 0.0);
  for (double nx : {0.0, -20.0, 20.0}) s.push_back(linearPoseGuess(P.rod, d, th, nx));
  // Buckling directions: 4 about x, and the pair the end rotation favours (mode 1 couples to the end's bending
  // rotation through its end moment; a lateral offset does not couple at first order).
  std::vector<double> chis = {0.0, 0.5 * kPi, kPi, 1.5 * kPi};
  if (std::hypot(th.y(), th.z()) > 0.0) {
    const double c = std::atan2(th.y(), th.z());  // the mode whose base curvature turns the tip by th
    chis.push_back(c);
    chis.push_back(c + kPi);
  }
  // A lateral offset selects the plane of the offset or the one across it (at second order).
  if (std::hypot(d.y(), d.z()) > 0.0) {
    const double c = std::atan2(d.z(), d.y());
    for (double k : {0.0, 0.5, 1.0, 1.5}) chis.push_back(c + k * kPi);
  }
  for (int mode = 1; mode <= (search ? 2 : 1); ++mode)
    for (double chi : chis) {
      VecN<6> b = buckledGuess(shortening, chi, mode);
      b.tail<3>() += lin0.tail<3>();
      b.segment<2>(1) += lin0.segment<2>(1);
      s.push_back(b);
      if (search) {
        VecN<6> c = b;
        c.tail<3>() *= -1.0;
        s.push_back(c);
      }
    }
  return s;
}

/// The search for other equilibria at the target (clamped.h): the atlas search (clamped_search.h).
void searchPose(const PoseProblem& P, const Pose& tip, const ClampedOptions& opt, ClampedSolution* sol) {
  const double L = P.rod.length, A = P.rod.stiffness.A;
  std::vector<VecN<6>> found;
  if (sol->selected.ok()) {
    VecN<6> xs;
    xs << sol->selected.base_force * (L * L / A), sol->selected.base_moment * (L / A);
    found.push_back(xs);
  }
  // The search's fallback (continuation from neighbouring poses) is there so that a tip closer than L never goes
  // without a stable equilibrium; a stable selected one already is that answer (and near the reach, under a high
  // tension, the fallback's continuations cost seconds: issue 15's poses, 4 s against 40 ms).
  ClampedSearchOptions so = opt.search;
  if (so.neighbour_fallback && sol->selected.ok() &&
      clampedStability(P.rod, sol->selected, StabilityBoundary::BOTH_CLAMPED).stability == Stability::STABLE)
    so.neighbour_fallback = false;
  addSearched<6>(searchClampedPose(P.rod, tip, so), P.rod, &found, sol);
}

std::string checkPoseInput(const Rod& rod, const Pose& tip) {
  const std::string re = rodError(rod);
  if (!re.empty()) return re;
  if (!(tip.position.allFinite() && tip.orientation.coeffs().allFinite()))
    return "tip pose not finite (NaN or Inf)";
  const double qn = tip.orientation.norm();
  if (!(qn > 1e-6 && qn < 1e6)) return "tip orientation is not a rotation (quaternion norm " + num(qn, 4) + ")";
  return "";
}

/// The rest of a pose path that stalled at @p end (its nominal target @p at) to @p tip by multiple shooting; on
/// success sol's selected equilibrium is the one reached (the base wrench's chart where it meets the tip within
/// kSegmentedResidual, else the segmented chart of the segments: residual says how far), else the reason is added.
/// From a segmented equilibrium (@p starts, its segments' poses) the multiple shooting starts from them.
bool segmentedRest(const Rod& rod, const Point<6>& end, const Pose& at, const Pose& tip, const std::string& how,
                   ClampedSolution* sol, const std::vector<Pose>* starts = nullptr) {
  const double A = rod.stiffness.A, L = rod.length;
  const clamped_internal::SegmentedPoseResult seg = clamped_internal::segmentedPoseContinuation(
      rod, end.x.head<3>() * (A / (L * L)), end.x.tail<3>() * (A / L), at, tip, kSegments, 400, starts);
  sol->evaluations += seg.evaluations;
  const double f0 = sol->stopped_at;
  if (!seg.ok) {
    sol->message += "; multiple shooting (" + std::to_string(seg.segments) + " segments) from there stopped at path "
                    "fraction " + num(f0 + seg.reached * (1.0 - f0), 4) + ": " + seg.why;
    return false;
  }
  ClampedRod c = clampedRod(rod, seg.base_force, seg.base_moment);
  if (!c.ok) return false;
  double res = poseResidual(c, tip);
  {
    PoseProblem F;
    F.rod = rod;
    F.r0 = F.r1 = tip.position;
    F.q0 = F.q1 = tip.orientation.normalized();
    F.central = true;
    VecN<6> x0;
    x0 << seg.base_force * (L * L / A), seg.base_moment * (L / A);
    polishOnChart<6>(F, x0, [&](const ClampedRod& ch) { return poseResidual(ch, tip); }, &c, &res);
    sol->evaluations += F.evals;
  }
  const double one_chart = res;
  const bool segmented = !(res <= kSegmentedResidual);
  if (segmented && !segmentedChart(rod, seg, &c, &res, [&](const ClampedRod& ch) { return poseResidual(ch, tip); })) {
    sayBeyondChart(seg.segments, "target", seg.base_force.norm() * L * L / A,
                   "tip is off by " + num(one_chart, 2) + " L, and its segmented chart's by " + num(res, 2) + " L", sol);
    return false;
  }
  ClampedEquilibrium e = clampedEquilibrium(c);
  e.residual = res;
  e.iterations = end.iterations;
  e.message = how + (starts ? std::string(" (a segmented chart)") : " to path fraction " + num(f0, 4) +
              ", where the tension (|n| L^2/A = " + num(end.x.head<3>().norm(), 4) +
              ") made the base-wrench chart too ill-conditioned to go on") + ", by multiple shooting (" + std::to_string(seg.segments) + " segments, " + std::to_string(seg.steps) +
              " steps; |n| L^2/A = " + num(seg.base_force.norm() * L * L / A, 4) + " at the target): the segments "
              "meet to " + num(seg.residual, 2) + ", the base-wrench chart alone reaches the tip to " + num(one_chart, 2) +
              (segmented ? segmentedNote(seg.segments) : std::string());
  adoptReached(e, sol);
  return true;
}

ClampedSolution runPose(const Rod& rod, const Point<6>* warm, const Pose& from, const Pose& tip,
                        const ClampedOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  ClampedSolution sol;
  const double L = rod.length, A = rod.stiffness.A, C = rod.stiffness.C;
  PoseProblem P;
  P.rod = rod;
  P.exact = opt.exact_jacobian;
  P.central = opt.central_differences;
  P.r0 = from.position;
  P.q0 = from.orientation.normalized();
  P.r1 = tip.position;
  P.q1 = tip.orientation.normalized();
  P.symmetric = axisymmetricTarget(Pose{P.r0, P.q0}) && axisymmetricTarget(Pose{P.r1, P.q1});
  Point<6> start;
  double t_start = 0.0;
  std::string how;
  if (warm) {
    start = *warm;
    how = "continued from the previous equilibrium";
  } else {
    // Start slightly inside the straight pose (clamped.h): the least-energy equilibrium found at t_start.
    t_start = std::min(1.0, std::max(1e-9, opt.pose_start));
    bool have = false;
    for (int attempt = 0; attempt < 3 && !have; ++attempt, t_start = std::min(1.0, 10.0 * t_start)) {
      // Newton from every start (the buckled shapes in and across the plane of a lateral offset are near-degenerate
      // in energy close to the straight pose, and only one pair of them is stable: the least energy decides).
      std::vector<std::pair<double, VecN<6>>> starts;
      for (const VecN<6>& x0 : poseStarts(P, t_start, false)) {
        VecN<6> R0;
        ClampedRod ch;
        if (P.residual(x0, t_start, &R0, &ch)) starts.emplace_back(R0.lpNorm<Eigen::Infinity>(), x0);
      }
      std::stable_sort(starts.begin(), starts.end(),
                       [](const auto& a, const auto& b) { return a.first < b.first; });
      double best = std::numeric_limits<double>::infinity();
      int converged = 0;
      for (const auto& st : starts) {
        Point<6> p;
        p.x = st.second;
        if (!newton<6>(P, t_start, &p, opt.max_iterations, false, true)) continue;
        ++converged;
        const double E = clampedEnergy(p.chart);
        if (E < best) {
          MatN<6> Jf;
          if (fdJacobian<6>(P, p.x, t_start, p.R, &Jf)) p.J = Jf;
          best = E;
          start = p;
          have = true;
        }
      }
      if (have || t_start >= 1.0) break;
    }
    if (!have) {
      sol.status = Status::NO_EQUILIBRIUM;
      sol.message = "no equilibrium found near the straight pose to start the continuation";
      sol.selected.status = Status::NO_EQUILIBRIUM;
      sol.selected.message = sol.message;
      if (opt.find_others) searchPose(P, tip, opt, &sol);
      sol.evaluations = P.evals;
      sol.solve_time = secondsSince(t0);
      return sol;
    }
    how = "continued from the straight pose (started at path fraction " + num(t_start, 4) +
          ", the least-energy equilibrium there)";
  }
  // From a cold start the continuation runs in sigma = sqrt(path fraction) from sqrt(t_start) (see PoseProblem).
  PoseProblem Q = P;
  Q.evals = 0;  // (the start's evaluations are P's, counted once below)
  if (!warm) Q.sqrt_start = std::sqrt(t_start);
  // (Not on a symmetric path: its circles of solutions need the chart's minimum-norm steps, which the segments do
  // not take.)
  if (!Q.symmetric && opt.multiple_shooting) Q.stall_tension = kStallTension;
  const PathResult<6> path = continuePath<6>(Q, start, opt, 1.0, !warm);
  sol.steps = path.steps;
  sol.rejected = path.rejected;
  if (path.ok) {
    sol.selected = makeEquilibrium<6>(Q, path.end, poseResidual(path.end.chart, tip), path.iterations + start.iterations);
    sol.status = sol.selected.status;
    sol.message = how + " in " + std::to_string(path.steps) + " steps" + (path.note.empty() ? "" : "; " + path.note);
    // Beside a symmetric pose, a near-circle flat to the floor all the way: the member reached is arbitrary (its
    // margin, ~1e-11, is rounding), so it is decided as one of a circle, as the search decides such a circle.
    if (path.unsettled && !Q.symmetric) {
      sol.selected.unresolved_circle = true;
      sol.message += "; one of a near-circle of equilibria whose breaking stays below the residual's resolution "
                     "(decided as one of a circle)";
    }
    sol.selected.message = sol.message;
  } else {
    Pose at;
    Q.target(path.t_reached, &at.position, &at.orientation);
    stopped<6>(Q, path, poseResidual(path.end.chart, at), &sol);
    sol.last.message = "the last equilibrium on the pose path";
    sol.stopped_at = Q.fraction(path.t_reached);
    sol.message += " (path fraction " + num(sol.stopped_at, 4) + " of the whole path from the straight pose)";
    const std::size_t said = sol.message.size();
    const bool segmented = !Q.symmetric && opt.multiple_shooting &&
                           path.end.x.head<3>().norm() >= kSegmentedTension &&
                           segmentedRest(rod, path.end, at, tip, how, &sol);
    if (!segmented && path.stalled) {
      // The segments did not get through either (e.g. a planar rod near the homoclinic orbit, whose chart has no
      // exact derivative): the single chart's continuation goes on from where it gave up, in its small steps.
      PoseProblem R = Q;
      R.r0 = at.position;
      R.q0 = at.orientation;
      R.sqrt_start = -1.0;
      const double f0 = sol.stopped_at;
      const PathResult<6> rest = resumeInSmallSteps<6>(&R, path, opt, &sol);
      const std::string seg_why = sol.message.substr(said);  // the segments' reason, if they ran
      if (rest.ok) {
        ClampedEquilibrium e = makeEquilibrium<6>(R, rest.end, poseResidual(rest.end.chart, tip),
                                                  path.iterations + rest.iterations + start.iterations);
        e.message = how + " in " + std::to_string(sol.steps) + " steps, in small ones from path fraction " +
                    num(f0, 4) + seg_why;
        adoptReached(e, &sol);
      } else {
        Pose at2;
        R.target(rest.t_reached, &at2.position, &at2.orientation);
        stopped<6>(R, rest, poseResidual(rest.end.chart, at2), &sol);
        sol.stalled = sol.beyond_chart || !rest.at_fold;  // it had stalled under the tension, then ran out of steps
        sol.last.message = "the last equilibrium on the pose path";
        sol.stopped_at = f0 + rest.t_reached * (1.0 - f0);
        sol.message += " (path fraction " + num(sol.stopped_at, 4) + " of the whole path from the straight pose, in "
                       "small steps from " + num(f0, 4) + seg_why + ")";
      }
      Q.evals += R.evals;
    }
  }
  (void)L;
  (void)A;
  (void)C;
  if (opt.find_others) searchPose(Q, tip, opt, &sol);
  sol.evaluations += P.evals + Q.evals;  // (plus the multiple shooting's, counted as it ran)
  sol.solve_time = secondsSince(t0);
  return sol;
}

/// The segments' start poses of a segmented chart.
std::vector<Pose> segmentStarts(const ClampedRod& c) {
  std::vector<Pose> starts;
  if (c.segments)
    for (const ClampedSegment& g : *c.segments) starts.push_back(g.start);
  return starts;
}

/// Where the multiple shooting from a segmented equilibrium did not reach the target: NO_EQUILIBRIUM, the previous
/// equilibrium as the last one (a stall, not a fold: the segments' continuation does not tell them apart).
void segmentedStopped(const ClampedEquilibrium& previous, ClampedSolution* sol) {
  sol->status = Status::NO_EQUILIBRIUM;
  sol->selected = ClampedEquilibrium();
  sol->selected.status = Status::NO_EQUILIBRIUM;
  sol->selected.message = sol->message;
  sol->last = previous;
  sol->stopped_at = 0.0;
  sol->stalled = true;
}

/// A held tip continued from a segmented equilibrium (clamped.h): its base wrench alone gives the single chart's
/// noise, so the continuation is the multiple shooting started from its own segments.
ClampedSolution continueSegmentedPose(const Rod& rod, const ClampedEquilibrium& previous, const Pose& tip,
                                      const ClampedOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  const double L = rod.length, A = rod.stiffness.A;
  ClampedSolution sol;
  sol.message = "continued from the previous equilibrium (a segmented chart)";
  Point<6> end;
  end.x << previous.base_force * (L * L / A), previous.base_moment * (L / A);
  sol.stopped_at = 0.0;
  const std::vector<Pose> starts = segmentStarts(previous.rod);
  if (!segmentedRest(rod, end, previous.tip_pose, tip, "continued from the previous equilibrium", &sol, &starts))
    segmentedStopped(previous, &sol);
  PoseProblem P;
  P.rod = rod;
  P.r0 = P.r1 = tip.position;
  P.q0 = P.q1 = tip.orientation.normalized();
  P.symmetric = axisymmetricTarget(Pose{P.r1, P.q1});
  P.exact = opt.exact_jacobian;
  P.central = opt.central_differences;
  if (opt.find_others) searchPose(P, tip, opt, &sol);
  sol.evaluations += P.evals;
  sol.solve_time = secondsSince(t0);
  return sol;
}

/// A dead load continued from a segmented equilibrium, as continueSegmentedPose.
ClampedSolution continueSegmentedWrench(const Rod& rod, const ClampedEquilibrium& previous, const Vec3& F,
                                        const Vec3& M, const ClampedOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  const double L = rod.length, A = rod.stiffness.A;
  ClampedSolution sol;
  sol.message = "continued from the previous equilibrium (a segmented chart)";
  Point<3> end;
  end.x = previous.base_moment * (L / A);
  const std::vector<Pose> starts = segmentStarts(previous.rod);
  if (!segmentedWrenchRest(rod, end, previous.base_force, previous.tip_moment, F, M, 0.0,
                           "continued from the previous equilibrium", &sol, &starts))
    segmentedStopped(previous, &sol);
  WrenchProblem P;
  P.rod = rod;
  P.F0 = P.F1 = F;
  P.M0 = P.M1 = M;
  P.exact = opt.exact_jacobian;
  P.central = opt.central_differences;
  if (opt.find_others) searchWrench(P, F, M, opt, &sol);
  sol.evaluations += P.evals;
  sol.solve_time = secondsSince(t0);
  return sol;
}

}  // namespace

namespace {

/// Whether @p e is one of a circle of equilibria at its own target (held: tip on the x axis with a pure twist;
/// dead load: force and tip moment along x, to 1e-9) and not itself invariant (base wrench off the axis).
bool onCircle(const ClampedEquilibrium& e, bool held) {
  const double A = e.rod.rod.stiffness.A, L = e.rod.rod.length;
  const Vec3 &n = e.base_force, &m0 = e.base_moment;
  const double off = std::hypot(n.y(), n.z()) * L * L / A + std::hypot(m0.y(), m0.z()) * L / A;
  if (!(off > 1e-9 * (1.0 + n.norm() * L * L / A + m0.norm() * L / A))) return false;
  if (held) {
    Quat q = e.tip_pose.orientation.normalized();
    if (q.w() < 0.0) q.coeffs() = -q.coeffs();
    return std::hypot(e.tip_pose.position.y(), e.tip_pose.position.z()) <= 1e-9 * L &&
           std::hypot(q.y(), q.z()) <= 1e-9;
  }
  const double sc = n.norm() * L + e.tip_moment.norm() + 1e-300;
  return std::hypot(n.y(), n.z()) * L <= 1e-9 * sc && std::hypot(e.tip_moment.y(), e.tip_moment.z()) <= 1e-9 * sc;
}

/// Leaving a circle of equilibria (the previous target symmetric, the new one not): a continuation has no direction
/// there (the Jacobian is singular along the circle) and the circle breaks into a few equilibria; the rod keeps the
/// one nearest to where it was, i.e. the equilibrium nearest in base wrench among those the search finds at the new
/// target. False when the search finds none (then the plain continuation is tried).
bool leaveCircle(const Rod& rod, const ClampedEquilibrium& previous, const ClampedSearchResult& r, bool held,
                 const ClampedOptions& opt, ClampedSolution* sol) {
  const double A = rod.stiffness.A, L = rod.length;
  int best = -1;
  double bd = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < r.equilibria.size(); ++i) {
    const ClampedEquilibrium& e = r.equilibria[i];
    const double d = std::hypot((e.base_force - previous.base_force).norm() * L * L / A,
                                (e.base_moment - previous.base_moment).norm() * L / A);
    if (d < bd) bd = d, best = static_cast<int>(i);
  }
  if (best < 0) return false;
  sol->selected = r.equilibria[static_cast<std::size_t>(best)];
  sol->status = sol->selected.status;
  sol->message = "continued from a symmetric " + std::string(held ? "pose" : "load") + " (one of a circle of "
                 "equilibria): the equilibrium nearest in base wrench (" + num(bd, 4) + " scaled) of the " +
                 std::to_string(r.equilibria.size()) + " the search finds at the new target";
  sol->selected.message = sol->message;
  if (opt.find_others)
    for (std::size_t i = 0; i < r.equilibria.size(); ++i)
      if (static_cast<int>(i) != best) sol->others.push_back(r.equilibria[i]);
  sol->evaluations = r.evaluations;
  sol->solve_time = r.seconds;
  return true;
}

}  // namespace

ClampedSolution solveClampedWrench(const Rod& rod, const Vec3& F, const Vec3& M, const ClampedOptions& opt) {
  const std::string bad = checkWrenchInput(rod, F, M);
  if (!bad.empty()) return invalid(bad);
  Point<3> start;  // the unloaded rod: m(0) = 0, J = I (the chart at n = 0: R = m(0) L/A)
  start.chart = clampedRod(rod, Vec3::Zero(), Vec3::Zero());
  start.J.setIdentity();
  return runWrench(rod, start, Vec3::Zero(), Vec3::Zero(), F, M, opt, true);
}

ClampedSolution continueClampedWrench(const Rod& rod, const ClampedEquilibrium& previous, const Vec3& F,
                                      const Vec3& M, const ClampedOptions& opt) {
  const std::string bad = checkWrenchInput(rod, F, M);
  if (!bad.empty()) return invalid(bad);
  if (!previous.ok() || !previous.rod.ok) return solveClampedWrench(rod, F, M, opt);
  if (!axisymmetricLoad(F, M) && onCircle(previous, false)) {
    ClampedSolution sol;
    if (leaveCircle(rod, previous, searchClampedWrench(rod, F, M, opt.search), false, opt, &sol)) return sol;
  }
  if (previous.rod.segmented() && opt.multiple_shooting) return continueSegmentedWrench(rod, previous, F, M, opt);
  const double A = rod.stiffness.A, L = rod.length;
  Point<3> start;
  start.x = previous.base_moment * (L / A);
  start.chart = previous.rod;
  const bool has_j = previous.has_jacobian && previous.jacobian_size == 3;
  start.J = has_j ? MatN<3>(previous.jacobian.topLeftCorner<3, 3>()) : MatN<3>::Identity();
  start.exact = has_j && previous.jacobian_exact && opt.exact_jacobian;
  const Vec3 F0 = previous.base_force, M0 = previous.tip_moment;
  // R at the start (the previous residual, ~0).
  WrenchProblem P;
  P.rod = rod;
  P.exact = opt.exact_jacobian;
  P.central = opt.central_differences;
  P.F0 = P.F1 = F0;
  P.M0 = P.M1 = M0;
  // At t = 0 the path's load is the previous equilibrium's own: R = 0 exactly (its tip_moment is m0 - r(L) x n).
  start.R.setZero();
  if (!has_j) {
    VecN<3> R;
    start.exact = P.residualJacobian(start.x, 0.0, &R, &start.J);
    if (!start.exact) fdJacobian<3>(P, start.x, 0.0, start.R, &start.J);
  }
  return runWrench(rod, start, F0, M0, F, M, opt, false);
}

ClampedSolution solveClampedPose(const Rod& rod, const Pose& tip, const ClampedOptions& opt) {
  const std::string bad = checkPoseInput(rod, tip);
  if (!bad.empty()) return invalid(bad);
  const double L = rod.length;
  const double dist = tip.position.norm();
  if (dist > L * (1.0 + 1e-12))
    return invalid("the tip is farther from the base than the rod's length: |r_T| = " + num(dist, 4) + " m > L = " +
                   num(L, 4) + " m (an inextensible rod cannot reach it)");
  if (dist >= L * (1.0 - 1e-12)) {
    // Full reach: only the straight rod along x, twisted.
    const Quat q = tip.orientation.normalized();
    const Vec3 rv = rotationVector(q);
    if ((tip.position - Vec3(L, 0, 0)).norm() > 1e-9 * L || std::hypot(rv.y(), rv.z()) > 1e-9)
      return invalid("a tip at distance L needs the straight rod along the base tangent x with an orientation that "
                     "is a twist about x; this pose is not reachable");
    ClampedSolution sol;
    const Vec3 m0(rod.stiffness.C * rv.x() / L, 0.0, 0.0);
    const ClampedRod c = clampedRod(rod, Vec3::Zero(), m0);
    ClampedEquilibrium& e = sol.selected;
    e.rod = c;
    e.status = Status::STRAIGHT;
    e.base_force = Vec3::Zero();
    e.base_moment = m0;
    e.tip_pose = clampedPose(c, L);
    e.tip_moment = m0;
    e.energy = clampedEnergy(c);
    e.constants = c.constants;
    e.residual = poseResidual(c, tip);
    e.message = "tip at distance L: the straight rod, twisted by " + num(rv.x(), 4) +
                " rad; its axial force is indeterminate (any tension keeps it straight): the zero-force answer";
    sol.status = Status::STRAIGHT;
    sol.message = e.message;
    return sol;
  }
  return runPose(rod, nullptr, Pose{Vec3(L, 0, 0), Quat::Identity()}, tip, opt);
}

ClampedSolution continueClampedPose(const Rod& rod, const ClampedEquilibrium& previous, const Pose& tip,
                                    const ClampedOptions& opt) {
  const std::string bad = checkPoseInput(rod, tip);
  if (!bad.empty()) return invalid(bad);
  const double L = rod.length, A = rod.stiffness.A;
  if (tip.position.norm() > L * (1.0 - 1e-12) || !previous.ok() || !previous.rod.ok ||
      previous.tip_pose.position.norm() >= L * (1.0 - 1e-12))
    return solveClampedPose(rod, tip, opt);
  if (!axisymmetricTarget(tip) && onCircle(previous, true)) {
    ClampedSolution sol;
    if (leaveCircle(rod, previous, searchClampedPose(rod, tip, opt.search), true, opt, &sol)) return sol;
  }
  if (previous.rod.segmented() && opt.multiple_shooting) return continueSegmentedPose(rod, previous, tip, opt);
  Point<6> start;
  start.x << previous.base_force * (L * L / A), previous.base_moment * (L / A);
  PoseProblem P;
  P.rod = rod;
  P.exact = opt.exact_jacobian;
  P.central = opt.central_differences;
  P.r0 = P.r1 = previous.tip_pose.position;
  P.q0 = P.q1 = previous.tip_pose.orientation;
  start.chart = previous.rod;
  start.R.setZero();  // the previous tip pose is its chart's own
  if (previous.has_jacobian && previous.jacobian_size == 6) {
    start.J = previous.jacobian;
    start.exact = previous.jacobian_exact && opt.exact_jacobian;
  } else {
    VecN<6> R;
    start.exact = P.residualJacobian(start.x, 0.0, &R, &start.J);
    if (!start.exact) fdJacobian<6>(P, start.x, 0.0, start.R, &start.J);
  }
  return runPose(rod, &start, previous.tip_pose, tip, opt);
}

// ------------------------------------------------------------------------------------------------------------
// Newton at a fixed target for the search (clamped_newton.h)
// ------------------------------------------------------------------------------------------------------------

namespace clamped_internal {
namespace {

PoseProblem fixedPose(const Rod& rod, const Pose& tip, bool symmetric) {
  PoseProblem P;
  P.rod = rod;
  P.r0 = P.r1 = tip.position;
  P.q0 = P.q1 = tip.orientation.normalized();
  P.symmetric = symmetric;
  P.central = true;
  return P;
}

WrenchProblem fixedWrench(const Rod& rod, const Vec3& F, const Vec3& M, bool symmetric) {
  WrenchProblem P;
  P.rod = rod;
  P.F0 = P.F1 = F;
  P.M0 = P.M1 = M;
  P.symmetric = symmetric;
  P.central = true;
  return P;
}

template <int N>
bool newtonAt(const PathProblem<N>& P, VecN<N>* x, int max_it, const ColdStartGuard<N>* guard) {
  Point<N> p;
  p.x = *x;
  if (P.symmetric) P.gauge(&p.x);
  // Cold starts of the search: a fresh Jacobian wherever Broyden's steps stop at least halving |R|.
  const bool ok = newton(P, 1.0, &p, max_it, false, true, 0.0, 0.5, guard);
  if (ok) *x = p.x;
  return ok;
}

template <int N, class Residual>
ClampedEquilibrium equilibriumAt(const PathProblem<N>& P, const VecN<N>& x, Residual residual) {
  Point<N> p;
  p.x = x;
  if (!P.residual(p.x, 1.0, &p.R, &p.chart)) return ClampedEquilibrium();
  if (!fdJacobian(P, p.x, 1.0, p.R, &p.J)) p.J.setIdentity();
  ClampedEquilibrium e = makeEquilibrium<N>(P, p, residual(p.chart), 0);
  e.message = "found by the search";
  return e;
}

}  // namespace

Vec3 rotationVector(const Quat& q) { return core::rotationVector(q); }
Eigen::Matrix3d leftJacobianInverse(const Vec3& th) { return core::leftJacobianInverse(th); }

bool newtonPose(const Rod& rod, const Pose& tip, bool symmetric, Vec6* x, int max_it, long* evals,
                const ColdStartGuard<6>* guard) {
  const PoseProblem P = fixedPose(rod, tip, symmetric);
  const bool ok = newtonAt<6>(P, x, max_it, guard);
  *evals += P.evals;
  return ok;
}

bool newtonWrench(const Rod& rod, const Vec3& F, const Vec3& M, bool symmetric, Vec3* x, int max_it, long* evals,
                  const ColdStartGuard<3>* guard) {
  const WrenchProblem P = fixedWrench(rod, F, M, symmetric);
  VecN<3> y = *x;
  const bool ok = newtonAt<3>(P, &y, max_it, guard);
  if (ok) *x = y;
  *evals += P.evals;
  return ok;
}

double poseAcceptance(const Rod& rod, const Pose& tip, const Vec6& x) {
  return kFloorSlack * fixedPose(rod, tip, false).floor(x, 1.0);
}

double wrenchAcceptance(const Rod& rod, const Vec3& F, const Vec3& M, const Vec3& x) {
  return kFloorSlack * fixedWrench(rod, F, M, false).floor(VecN<3>(x), 1.0);
}

ClampedEquilibrium poseEquilibrium(const Rod& rod, const Pose& tip, bool symmetric, const Vec6& x, long* evals) {
  const PoseProblem P = fixedPose(rod, tip, symmetric);
  ClampedEquilibrium e = equilibriumAt<6>(P, x, [&](const ClampedRod& c) { return poseResidual(c, tip); });
  *evals += P.evals;
  return e;
}

ClampedEquilibrium wrenchEquilibrium(const Rod& rod, const Vec3& F, const Vec3& M, bool symmetric, const Vec3& x,
                                     long* evals) {
  const WrenchProblem P = fixedWrench(rod, F, M, symmetric);
  ClampedEquilibrium e = equilibriumAt<3>(P, VecN<3>(x), [&](const ClampedRod& c) { return wrenchResidual(c, F, M); });
  *evals += P.evals;
  return e;
}

}  // namespace clamped_internal

}  // namespace helix_rod::core
