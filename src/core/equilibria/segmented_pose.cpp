// CLAMPED_POSE by multiple shooting on the closed-form chart (segmented_pose.h).
#include "segmented_pose.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "clamped_jacobian.h"
#include "clamped_newton.h"

namespace helix_rod::core {
namespace clamped_internal {
namespace {

using VecX = Eigen::VectorXd;
using MatX = Eigen::MatrixXd;
constexpr double kEps = std::numeric_limits<double>::epsilon();

Eigen::Matrix3d hat(const Vec3& x) {
  Eigen::Matrix3d S;
  S << 0.0, -x.z(), x.y(), x.z(), 0.0, -x.x(), -x.y(), x.x(), 0.0;
  return S;
}

Quat expMap(const Vec3& w) {
  const double a = w.norm();
  if (a == 0.0) return Quat::Identity();
  return Quat(Eigen::AngleAxisd(a, w / a));
}

/// What the rod's end must meet: a held tip's pose, or (dead) the tip load: n = F and m(L) = M.
struct Target {
  bool dead = false;
  Pose tip;
  Vec3 F = Vec3::Zero(), M = Vec3::Zero();
};

/// The unknowns: the base wrench and the start pose of every segment (r[0] = 0, Q[0] = identity: the base).
struct State {
  Vec3 n = Vec3::Zero(), m0 = Vec3::Zero();
  std::vector<Vec3> r;
  std::vector<Quat> Q;
};

struct Problem {
  Problem(const Rod& r, int segments) : rod(r), K(std::max(2, segments)), seg(r.length / K) {}
  Rod rod;
  int K = 0;
  double seg = 0.0;  // L / K
  mutable long evals = 0;

  /// The pose at the end of segment k: its chart from its own start pose with the local wrench.
  bool endPose(const State& s, int k, Vec3* r, Quat* Q) const {
    ++evals;
    const Eigen::Matrix3d Rk = s.Q[k].toRotationMatrix();
    const Vec3 mk = s.m0 - s.r[k].cross(s.n);  // m(s) = m(0) - r(s) x n (no distributed load)
    const ClampedRod c = clampedRod(rod, Rk.transpose() * s.n, Rk.transpose() * mk);
    if (!c.ok) return false;
    const Pose P = clampedPose(c, seg);
    *r = s.r[k] + Rk * P.position;
    *Q = (s.Q[k] * P.orientation).normalized();
    return r->allFinite() && Q->coeffs().allFinite();
  }

  /// Block k of the residual: the end of segment k against the start of segment k + 1; for the last segment the
  /// target's pose, or under a dead load (n - F) L^2/A and (m(L) - M) L/A with m(L) = m(0) - r(L) x n.
  Vec6 block(const State& s, int k, const Vec3& Er, const Quat& EQ, const Target& tg) const {
    const double A = rod.stiffness.A, L = rod.length;
    Vec6 b;
    if (k + 1 == K && tg.dead) {
      b.head<3>() = (s.n - tg.F) * (L * L / A);
      b.tail<3>() = (s.m0 - Er.cross(s.n) - tg.M) * (L / A);
      return b;
    }
    const Vec3& r1 = k + 1 < K ? s.r[k + 1] : tg.tip.position;
    const Quat& Q1 = k + 1 < K ? s.Q[k + 1] : tg.tip.orientation;
    b.head<3>() = (Er - r1) / L;
    b.tail<3>() = rotationVector(Q1.conjugate() * EQ);
    return b;
  }

  bool residual(const State& s, const Target& tip, VecX* F, std::vector<Vec3>* Er = nullptr,
                std::vector<Quat>* EQ = nullptr) const {
    F->resize(6 * K);
    std::vector<Vec3> er(K);
    std::vector<Quat> eq(K);
    for (int k = 0; k < K; ++k) {
      if (!endPose(s, k, &er[k], &eq[k])) return false;
      F->segment<6>(6 * k) = block(s, k, er[k], eq[k], tip);
    }
    if (Er) *Er = er;
    if (EQ) *EQ = eq;
    return F->allFinite();
  }

  /// s moved by the scaled increment d (wrench d[0..5] in A/L^2, A/L; positions in L; rotations left, in rad).
  State apply(const State& s, const VecX& d) const {
    const double A = rod.stiffness.A, L = rod.length;
    State o = s;
    o.n += d.segment<3>(0) * (A / (L * L));
    o.m0 += d.segment<3>(3) * (A / L);
    for (int k = 1; k < K; ++k) {
      o.r[k] += d.segment<3>(6 * k) * L;
      o.Q[k] = (expMap(d.segment<3>(6 * k + 3)) * s.Q[k]).normalized();
    }
    return o;
  }

  double wrenchScale(const State& s) const {
    const double A = rod.stiffness.A, L = rod.length;
    return std::max(s.n.lpNorm<Eigen::Infinity>() * L * L / A, s.m0.lpNorm<Eigen::Infinity>() * L / A);
  }

  /// The rounding floor of |F|_inf (as the single chart's, per segment).
  double floor(const State& s) const { return 64.0 * kEps * (1.0 + 0.05 * wrenchScale(s)); }

  /// Segment k's rows of the Jacobian: exact from the chart's derivative (chartDerivative at the local wrench,
  /// composed with the segment's start pose), or by central differences where the chart is near a degenerate form.
  /// The wrench's columns move every block; segment k's start pose its own block (through its chart) and block
  /// k - 1 (through the comparison only, in closed form).
  bool jacobian(const State& s, const Target& tip, const std::vector<Vec3>& Er, const std::vector<Quat>& EQ,
                MatX* J) const {
    const double A = rod.stiffness.A, L = rod.length;
    J->setZero(6 * K, 6 * K);
    for (int k = 0; k < K; ++k) {
      const Eigen::Matrix3d Rk = s.Q[k].toRotationMatrix();
      const Vec3 mk = s.m0 - s.r[k].cross(s.n);
      const Vec6 b = block(s, k, Er[k], EQ[k], tip);
      const bool dead_end = k + 1 == K && tip.dead;
      const Eigen::Matrix3d Rn = k + 1 < K ? s.Q[k + 1].toRotationMatrix() : tip.tip.orientation.toRotationMatrix();
      const Eigen::Matrix3d G = leftJacobianInverse(b.tail<3>()) * Rn.transpose();  // d rho = G (dphi_E - dtheta)
      if (k + 1 < K) {  // the next segment's start pose (only compared against)
        J->block<3, 3>(6 * k, 6 * (k + 1)) = -Eigen::Matrix3d::Identity();
        J->block<3, 3>(6 * k + 3, 6 * (k + 1) + 3) = -G;
      }
      Pose P;
      Eigen::Matrix<double, 6, 6> D;
      ++evals;
      if (detail::chartDerivative(rod, Rk.transpose() * s.n, Rk.transpose() * mk, true, seg, &P, &D, nullptr,
                                  detail::kNewtonRegular)) {
        // d(local wrench) / d(unknowns): columns n (scaled), m0 (scaled), r_k / L, theta_k.
        Eigen::Matrix<double, 6, 12> W = Eigen::Matrix<double, 6, 12>::Zero();
        W.block<3, 3>(0, 0) = Rk.transpose() * (A / (L * L));
        W.block<3, 3>(3, 0) = -Rk.transpose() * hat(s.r[k]) * (A / (L * L));
        W.block<3, 3>(3, 3) = Rk.transpose() * (A / L);
        W.block<3, 3>(3, 6) = Rk.transpose() * hat(s.n) * L;
        W.block<3, 3>(0, 9) = Rk.transpose() * hat(s.n);
        W.block<3, 3>(3, 9) = Rk.transpose() * hat(mk);
        // d(end pose) = the chart's part, rotated to the world, plus the start pose's own motion.
        Eigen::Matrix<double, 6, 12> E;
        E.topRows<3>() = Rk * D.topRows<3>() * W;
        E.bottomRows<3>() = Rk * D.bottomRows<3>() * W;
        E.block<3, 3>(0, 6) += Eigen::Matrix3d::Identity() * L;
        E.block<3, 3>(0, 9) -= hat(Rk * P.position);
        E.block<3, 3>(3, 9) += Eigen::Matrix3d::Identity();
        Eigen::Matrix<double, 6, 12> B;
        if (dead_end) {
          // d(n - F) L^2/A = d xi_n; d m(L) = dm(0) + [n]x dr(L) - [r(L)]x dn, times L/A.
          B.setZero();
          B.block<3, 3>(0, 0).setIdentity();
          B.bottomRows<3>() = hat(s.n) * E.topRows<3>() * (L / A);
          B.block<3, 3>(3, 3) += Eigen::Matrix3d::Identity();
          B.block<3, 3>(3, 0) -= hat(Er[k]) / L;
        } else {
          B.topRows<3>() = E.topRows<3>() / L;
          B.bottomRows<3>() = G * E.bottomRows<3>();
        }
        J->block<6, 6>(6 * k, 0) = B.leftCols<6>();
        if (k > 0) J->block<6, 6>(6 * k, 6 * k) = B.rightCols<6>();
        continue;
      }
      // Near a degenerate form: central differences of this segment's chart.
      VecX d = VecX::Zero(6 * K);
      for (int j : {0, 1, 2, 3, 4, 5, 6 * k, 6 * k + 1, 6 * k + 2, 6 * k + 3, 6 * k + 4, 6 * k + 5}) {
        if (k == 0 && j >= 6) break;
        const double h = 1e-6;
        d.setZero();
        d[j] = h;
        const State sp = apply(s, d), sm = apply(s, -d);
        Vec3 rp, rm;
        Quat qp, qm;
        if (!endPose(sp, k, &rp, &qp) || !endPose(sm, k, &rm, &qm)) return false;
        J->block<6, 1>(6 * k, j) = (block(sp, k, rp, qp, tip) - block(sm, k, rm, qm, tip)) / (2.0 * h);
      }
    }
    return J->allFinite();
  }
};

int detSign(const Eigen::PartialPivLU<MatX>& lu) {
  int s = lu.permutationP().determinant() > 0 ? 1 : -1;
  const auto d = lu.matrixLU().diagonal();
  for (int i = 0; i < d.size(); ++i) s *= d[i] >= 0.0 ? 1 : -1;
  return s;
}

/// Newton at the fixed target @p tip from *s; on success *s is the solution and *sign the sign of det J there.
bool newtonAt(const Problem& P, const Target& tip, State* s, double tol, int max_it, int* sign, int* iterations) {
  VecX F;
  std::vector<Vec3> Er;
  std::vector<Quat> EQ;
  if (!P.residual(*s, tip, &F, &Er, &EQ)) return false;
  double fn = F.lpNorm<Eigen::Infinity>();
  MatX J;
  for (int it = 0; it < max_it; ++it) {
    if (!P.jacobian(*s, tip, Er, EQ, &J)) return false;
    const Eigen::PartialPivLU<MatX> lu(J);
    if (fn <= std::max(tol, P.floor(*s))) {
      *sign = detSign(lu);
      return true;
    }
    const VecX d = -lu.solve(F);
    if (!d.allFinite()) return false;
    // Below the unknowns' own rounding: at the floor.
    if (d.lpNorm<Eigen::Infinity>() <= 1e-13 * (1.0 + P.wrenchScale(*s)) && fn <= 1e3 * P.floor(*s)) {
      *sign = detSign(lu);
      return true;
    }
    bool accepted = false;
    for (double alpha = 1.0; alpha >= 1.0 / 64.0 && !accepted; alpha *= 0.5) {
      const State q = P.apply(*s, alpha * d);
      VecX Fq;
      std::vector<Vec3> Eq;
      std::vector<Quat> EQq;
      if (!P.residual(q, tip, &Fq, &Eq, &EQq)) continue;
      const double qn = Fq.lpNorm<Eigen::Infinity>();
      if (qn < (1.0 - 1e-4 * alpha) * fn) {
        *s = q;
        F = Fq;
        Er = Eq;
        EQ = EQq;
        fn = qn;
        accepted = true;
        ++*iterations;
      }
    }
    if (!accepted) {
      if (fn <= 1e3 * P.floor(*s)) {
        *sign = detSign(lu);
        return true;
      }
      return false;
    }
  }
  if (!(fn <= std::max(tol, P.floor(*s)))) return false;
  if (!P.jacobian(*s, tip, Er, EQ, &J)) return false;
  *sign = detSign(Eigen::PartialPivLU<MatX>(J));
  return true;
}

/// The scaled distance between two states (for the step's bounds).
double distance(const Problem& P, const State& a, const State& b) {
  const double A = P.rod.stiffness.A, L = P.rod.length;
  double d = std::max(((a.n - b.n) * (L * L / A)).lpNorm<Eigen::Infinity>(),
                      ((a.m0 - b.m0) * (L / A)).lpNorm<Eigen::Infinity>());
  for (int k = 1; k < P.K; ++k)
    d = std::max({d, ((a.r[k] - b.r[k]) / L).lpNorm<Eigen::Infinity>(),
                  rotationVector(a.Q[k] * b.Q[k].conjugate()).lpNorm<Eigen::Infinity>()});
  return d;
}

/// Secant predictor: cur + f (cur - prev).
State extrapolate(const Problem& P, const State& prev, const State& cur, double f) {
  State o = cur;
  o.n += f * (cur.n - prev.n);
  o.m0 += f * (cur.m0 - prev.m0);
  for (int k = 1; k < P.K; ++k) {
    o.r[k] += f * (cur.r[k] - prev.r[k]);
    o.Q[k] = (expMap(f * rotationVector(cur.Q[k] * prev.Q[k].conjugate())) * cur.Q[k]).normalized();
  }
  return o;
}

/// The unknowns of the base wrench (@p n, @p m0) with every segment's start pose on its chart.
bool chartState(const Problem& P, const Vec3& n, const Vec3& m0, State* s) {
  const ClampedRod c = clampedRod(P.rod, n, m0);
  if (!c.ok) return false;
  s->n = n;
  s->m0 = m0;
  s->r.assign(P.K, Vec3::Zero());
  s->Q.assign(P.K, Quat::Identity());
  for (int k = 1; k < P.K; ++k) {
    const Pose pk = clampedPose(c, k * P.seg);
    s->r[k] = pk.position;
    s->Q[k] = pk.orientation.normalized();
  }
  return true;
}

/// The continuation of the equilibrium (@p n, @p m0) at target(0) along target(t), t in [0, 1] (segmented_pose.h).
template <class TargetAt>
SegmentedPoseResult segmentedContinuation(const Rod& rod, const Vec3& n, const Vec3& m0, TargetAt target, int segments,
                                          int max_steps, const std::vector<Pose>* starts) {
  SegmentedPoseResult out;
  const bool given = starts && starts->size() >= 2;
  const Problem P(rod, given ? static_cast<int>(starts->size()) : segments);
  out.segments = P.K;
  // The start: the given inner poses (a segmented chart's), else the base-wrench chart's own (accurate where the
  // continuation stalled).
  State cur;
  if (given) {
    cur.n = n;
    cur.m0 = m0;
    cur.r.assign(P.K, Vec3::Zero());
    cur.Q.assign(P.K, Quat::Identity());
    for (int k = 1; k < P.K; ++k) {
      cur.r[k] = (*starts)[static_cast<std::size_t>(k)].position;
      cur.Q[k] = (*starts)[static_cast<std::size_t>(k)].orientation.normalized();
    }
  } else if (!chartState(P, n, m0, &cur)) {
    out.why = "the start's chart cannot be built";
    return out;
  }
  int sign = 0, its = 0;
  if (!newtonAt(P, target(0.0), &cur, 1e-12, 12, &sign, &its)) {
    out.why = "the segmented form of the start does not converge";
    out.evaluations = P.evals;
    return out;
  }
  State prev = cur;
  double t = 0.0, h = 0.02, h_prev = 0.0;
  int total = 0;
  while (t < 1.0) {
    if (++total > max_steps) {
      out.why = "segmented continuation step limit (" + std::to_string(max_steps) + ") reached";
      break;
    }
    h = std::min(h, 1.0 - t);
    const double tn = h >= 1.0 - t ? 1.0 : t + h;
    State q = h_prev > 0.0 ? extrapolate(P, prev, cur, (tn - t) / h_prev) : cur;
    const State pred = q;
    int s = 0, it = 0;
    bool ok = newtonAt(P, target(tn), &q, tn < 1.0 ? 1e-11 : 0.0, 8, &s, &it);
    if (ok) {
      const double scale = 1.0 + P.wrenchScale(cur);
      const double move = distance(P, q, cur), corr = distance(P, q, pred);
      ok = move <= 2.0 + 0.5 * scale && corr <= 0.3 * (move + 0.1 * scale) && s == sign;
    }
    if (ok) {
      prev = cur;
      cur = q;
      h_prev = tn - t;
      t = tn;
      ++out.steps;
      h = std::min(0.25, (it <= 3 ? 2.0 : (it <= 5 ? 1.25 : 0.7)) * h);
    } else {
      ++out.rejected;
      h *= 0.25;
      if (h < 1e-7) {
        out.why = "the segmented continuation cannot get past path fraction " + std::to_string(t) +
                  " (a fold, or a stretch it cannot resolve)";
        break;
      }
    }
  }
  out.reached = t;
  out.ok = t >= 1.0;
  out.base_force = cur.n;
  out.base_moment = cur.m0;
  out.starts.resize(static_cast<std::size_t>(P.K));
  for (int k = 0; k < P.K; ++k) out.starts[static_cast<std::size_t>(k)] = Pose{cur.r[k], cur.Q[k]};
  VecX F;
  if (P.residual(cur, target(t), &F)) out.residual = F.lpNorm<Eigen::Infinity>();
  out.evaluations = P.evals;
  return out;
}

}  // namespace

SegmentedJacobians segmentedJacobians(const Rod& rod, const Vec3& n, const Vec3& m0, const Eigen::VectorXd& offset,
                                      bool dead, const Pose& tip, const Vec3& F, const Vec3& M, int segments,
                                      double step) {
  SegmentedJacobians out;
  const Problem P(rod, segments);
  State s;
  if (!chartState(P, n, m0, &s)) return out;
  if (offset.size() == 6 * P.K) s = P.apply(s, offset);
  Target tg;
  tg.dead = dead;
  tg.tip = tip;
  tg.F = F;
  tg.M = M;
  VecX F0;
  std::vector<Vec3> er;
  std::vector<Quat> eq;
  if (!P.residual(s, tg, &F0, &er, &eq) || !P.jacobian(s, tg, er, eq, &out.exact)) return out;
  out.differences.resize(6 * P.K, 6 * P.K);
  for (int j = 0; j < 6 * P.K; ++j) {
    VecX d = VecX::Zero(6 * P.K), Fp, Fm;
    d[j] = step;
    if (!P.residual(P.apply(s, d), tg, &Fp) || !P.residual(P.apply(s, -d), tg, &Fm)) return out;
    out.differences.col(j) = (Fp - Fm) / (2.0 * step);
  }
  out.ok = true;
  return out;
}

SegmentedPoseResult segmentedPoseContinuation(const Rod& rod, const Vec3& n, const Vec3& m0, const Pose& from,
                                              const Pose& to, int segments, int max_steps,
                                              const std::vector<Pose>* starts) {
  const Quat q0 = from.orientation.normalized(), q1 = to.orientation.normalized();
  auto target = [&](double t) {
    Target tg;
    tg.tip = Pose{(1.0 - t) * from.position + t * to.position, q0.slerp(t, q1)};
    return tg;
  };
  return segmentedContinuation(rod, n, m0, target, segments, max_steps, starts);
}

SegmentedPoseResult segmentedWrenchContinuation(const Rod& rod, const Vec3& m0, const Vec3& F0, const Vec3& M0,
                                                const Vec3& F1, const Vec3& M1, int segments, int max_steps,
                                                const std::vector<Pose>* starts) {
  auto target = [&](double t) {
    Target tg;
    tg.dead = true;
    tg.F = (1.0 - t) * F0 + t * F1;
    tg.M = (1.0 - t) * M0 + t * M1;
    return tg;
  };
  return segmentedContinuation(rod, F0, m0, target, segments, max_steps, starts);
}

}  // namespace clamped_internal
}  // namespace helix_rod::core
