// The clamped chart's derivative (clamped.h ClampedJacobian, clamped_jacobian.h): forward-mode dual numbers through
// the chart's own code for ELLIPTIC charts, the Jacobi equations' matrix exponential for charts of constant
// coefficients (STRAIGHT, COUPLE, the exact helix).
#include "clamped_jacobian.h"

#include <unsupported/Eigen/MatrixFunctions>

#include <cmath>
#include <limits>
#include <type_traits>

#include "../stability/jacobi.h"
#include "clamped_impl.h"
#include "dual.h"
#include "elliptic_impl.h"

namespace helix_rod::core {
namespace detail {

namespace {

constexpr double kMaxForceScaled = 1e10;   // |n| L^2/A, as clampedRod
constexpr double kMaxMomentScaled = 1e8;   // |m(0)| L/A

/// An ELLIPTIC chart in dual numbers: what clampedRod precomputes, with derivatives.
template <int N>
struct DualChart {
  using D = Dual<N>;
  CurveT<D> curve;
  D u0;
  PhasePointT<D> base;
  Q4<D> to_base, frame_right;
  Eigen::Matrix<D, 3, 3> G;       ///< to_base as a matrix (positions)
  Eigen::Matrix<D, 4, 4> QL;      ///< Q = G q Q_e(u0)^-1 G^-1 = QL q as a 4 x 4 map of quaternion coefficients
  /// The smallest distance to a degenerate form (see regularity()): below kRegular the dual derivative loses digits.
  double regularity = 0.0;
};

/// Below this regularity the chart's dual derivative loses more than ~1e-10 (measured against the Jacobi equations
/// integrated along the chart: its error grows like ~1e-15/regularity): the callers use an alternative there.
constexpr double kRegular = kChartRegular;

/// How far a chart is from the degenerate forms whose derivative the dual numbers cannot take accurately (each
/// dimensionless, 0 on the form itself): the helix (k^2), the homoclinic orbit (1 - k^2), a turning point at a pole
/// (1 -+ g), the orbit through the axis ((a - p g2)/(a - p g1)), the base at a turning point (sn^2, cn^2 of its
/// phase), and a negligible force (p L^2).
template <class Cv>
double regularity(const Cv& cv, double sn2, double cn2, double L) {
  return std::min({value(cv.k2), value(cv.kp2), std::min(value(cv.om1), value(cv.om2)),
                   std::min(value(cv.op1), value(cv.op2)), value(cv.apg2) / value(cv.apg1), sn2, cn2,
                   value(cv.constants.p) * L * L});
}

template <int N>
EllipticBasePoint valueOf(const BasePointT<Dual<N>>& b) {
  EllipticBasePoint v;
  v.p = b.p.v, v.l = b.l.v, v.m = b.m.v, v.g0 = b.g0.v, v.om0 = b.om0.v, v.op0 = b.op0.v, v.mu2 = b.mu2.v;
  v.w0 = b.w0.v, v.gp = b.gp.v, v.lpm = b.lpm.v, v.lmm = b.lmm.v;
  return v;
}

enum class Built { kOk, kFail, kConstant, kDegenerate };

/// The dual chart of base wrench (n, m0) (dual inputs, seeded by the caller). kConstant: the chart has constant
/// coefficients (straight, couple, exact helix); kDegenerate: its regularity is below kRegular (the build stops
/// there, out->regularity set); kFail: no chart (why). @p Closed as for evalDual: the base's phase point must be
/// computed as the points evaluated along it are, so that J(0) = 0 exactly (the both-ends scan starts there).
template <int N, bool Closed = false>
Built buildDual(const Rod& rod, const V3<Dual<N>>& n, const V3<Dual<N>>& m0, bool all_halves, DualChart<N>* out,
                std::string* why, bool stop_if_degenerate = true, double min_regularity = kRegular) {
  using D = Dual<N>;
  const Stiffness& k = rod.stiffness;
  const double A = k.A, L = rod.length;
  const Vec3 nv(n.x().v, n.y().v, n.z().v), mv(m0.x().v, m0.y().v, m0.z().v);
  if (!(nv.allFinite() && mv.allFinite())) {
    *why = "base wrench not finite";
    return Built::kFail;
  }
  const double nh = nv.norm() * L * L / A, mh = mv.norm() * L / A;
  if (!(nh <= kMaxForceScaled && mh <= kMaxMomentScaled)) {
    *why = "base wrench beyond the supported range";
    return Built::kFail;
  }
  const bool straight = nv.y() == 0.0 && nv.z() == 0.0 && mv.y() == 0.0 && mv.z() == 0.0;
  if (straight || nh <= kCoupleCut) return Built::kConstant;
  const ChartBase<D> cb = chartBase(n, m0, A);
  const EllipticBasePoint bv = valueOf(cb.b);
  AnchoredRoots<double> ar;
  const EllipticThrough th = prepareThrough(k, bv, &ar, true);
  if (!th.curve.ok) {
    *why = th.curve.message;
    return Built::kFail;
  }
  if (ar.helix) return Built::kConstant;
  // The roots' derivatives (implicit function theorem): root i is A[i] + y_i with P_a(y_i) = 0, P_a = f's Taylor form
  // at anchor a, so dy_i = -(dP_a)(y_i) / f'(g_i), f'(g_i) = p prod_{j != i} (g_i - g_j) from the root differences.
  const Anchors<BasePointT<D>> an(cb.b);
  const Anchors<EllipticBasePoint> av(bv);
  AnchoredRoots<D> ad;
  ad.helix = false;
  for (int i = 0; i < 3; ++i) {
    ad.A[i] = ar.A[i];
    const D num = an.P[ar.A[i]].val(D(ar.y[i]));
    double den = bv.p;
    for (int j = 0; j < 3; ++j)
      if (j != i) den *= av.diff(ar.A[i], ar.A[j]) + (ar.y[i] - ar.y[j]);
    D y(ar.y[i]);
    for (int c = 0; c < N; ++c) y.d[c] = -num.d[c] / den;
    ad.y[i] = y;
  }
  const RootDataT<D> rd = rootDataOf(cb.b, an, ad);
  const ConstantsT<D> cst{cb.b.mu2 + cb.b.p * cb.b.g0, cb.b.l, cb.b.m, cb.b.p};
  CurveT<D>& cv = out->curve;
  cv = CurveT<D>();
  if (curveNumbers(&cv, k, cst, rd, false) != kCurveOk) {
    *why = "the closed form cannot represent this base wrench";
    return Built::kFail;
  }
  cv.ok = true;
  {
    // The base's phase on its orbit: sn^2 = (g0 - g1)/(g2 - g1), cn^2 = (g2 - g0)/(g2 - g1) (values).
    const double xr1 = -(av.off[ar.A[0]] + ar.y[0]), xr2 = av.off[ar.A[1]] + ar.y[1], den = xr1 + xr2;
    out->regularity = regularity(cv, den > 0.0 ? xr1 / den : 0.0, den > 0.0 ? xr2 / den : 1.0, L);
    if (stop_if_degenerate && out->regularity < min_regularity) return Built::kDegenerate;
  }
  out->u0 = basePhase(cb.b, an, ad);
  if (!std::isfinite(out->u0.v)) {
    *why = "the base sits at the saddle of a homoclinic orbit";
    return Built::kFail;
  }
  const double uL = out->u0.v + cv.lambda.v * L;
  if (all_halves || !(std::fabs(uL) < cv.K.v)) curveHalves(&cv);
  out->base = phaseAt<Closed>(cv, out->u0);
  if (!out->base.ok) {
    *why = "the closed form is not finite at the base";
    return Built::kFail;
  }
  const Q4<D> Gk = fromZ(cb.k);
  const V3<D> te = out->base.frame * V3<D>(D(1.0), D(0.0), D(0.0));
  out->to_base = chartRotation(cb, m0, Gk, te, momentOf(cv, out->base));
  out->frame_right = (out->base.frame.conjugate() * out->to_base.conjugate()).normalized();
  out->G = out->to_base.toRotationMatrix();
  // a q b in coefficients (x, y, z, w): the left map of a times the right map of b.
  auto left = [](const Q4<D>& a) {
    Eigen::Matrix<D, 4, 4> M;
    M << a.w(), -a.z(), a.y(), a.x(), a.z(), a.w(), -a.x(), a.y(), -a.y(), a.x(), a.w(), a.z(), -a.x(), -a.y(), -a.z(),
        a.w();
    return M;
  };
  auto right = [](const Q4<D>& b) {
    Eigen::Matrix<D, 4, 4> M;
    M << b.w(), b.z(), -b.y(), b.x(), -b.z(), b.w(), b.x(), b.y(), b.y(), -b.x(), b.w(), b.z(), -b.x(), -b.y(), -b.z(),
        b.w();
    return M;
  };
  out->QL = left(out->to_base) * right(out->frame_right);
  return Built::kOk;
}

/// Pose and derivative columns [col0, col0 + N) of J at s. @p Closed: the Carlson integrals' closed partials
/// (PhaseCarlson; ClampedJacobian, the verdicts' scans), else their duplication in dual numbers (chartDerivative, the
/// solvers' Newton: its iterates stay those the search's coverage was measured with; docs/stability_of_equilibria.md
/// §5).
template <int N, bool Closed = false>
bool evalDual(const DualChart<N>& ch, double s, int col0, Pose* pose, Eigen::Matrix<double, 6, 6>* J) {
  using D = Dual<N>;
  const PhasePointT<D> q = phaseAt<Closed>(ch.curve, ch.u0 + ch.curve.lambda * s);
  if (!q.ok) return false;
  // r = G (r_e(u) - r_e(u0)), Q = G Q_e(u) Q_e(u0)^-1 G^-1 (chartPose, with the s-independent maps precomputed; a
  // product of unit quaternions, normalised to rounding).
  const V3<D> r = ch.G * displacementOf(ch.curve, ch.base, q);
  const Eigen::Matrix<D, 4, 1> qcf = ch.QL * q.frame.coeffs();
  const Q4<D> Q(qcf[3], qcf[0], qcf[1], qcf[2]);
  const Quat qv(Q.w().v, Q.x().v, Q.y().v, Q.z().v);
  if (pose) {
    pose->position = Vec3(r.x().v, r.y().v, r.z().v);
    pose->orientation = qv;
  }
  const Quat qc = qv.conjugate();
  for (int c = 0; c < N; ++c) {
    const Quat dq(Q.w().d[c], Q.x().d[c], Q.y().d[c], Q.z().d[c]);
    const Vec3 dphi = 2.0 * (dq * qc).vec();  // dQ = [dphi]x Q  <=>  dq = (dphi/2) q
    J->col(col0 + c) << r.x().d[c], r.y().d[c], r.z().d[c], dphi;
  }
  return J->allFinite();
}

/// The seeded dual inputs: n -> components 0..2, m0 -> 3..5 (N = 6), or m0 -> 0..2 with n constant (N = 3).
template <int N>
void seed(const Vec3& n, const Vec3& m0, V3<Dual<N>>* nd, V3<Dual<N>>* md) {
  for (int i = 0; i < 3; ++i) {
    (*nd)[i] = N == 6 ? Dual<N>::variable(n[i], i) : Dual<N>(n[i]);
    (*md)[i] = Dual<N>::variable(m0[i], N == 6 ? 3 + i : i);
  }
}

// ---------------------------------------------------------------------------------------------------------------
// Constant coefficients: in the frame turning with Omega the Jacobi equations (stability/jacobi.h) have constant
// coefficients (the straight rod: Omega = 0; the couple: m constant in space, d3 turning about it at |m|/A; the
// helix: at psi' about its axis), so the fields are exp(x A) z0, turned back by Omega s.

struct ConstantJacobi {
  double L = 1.0, A = 1.0;
  Vec3 Omega = Vec3::Zero();  ///< physical [1/m]
  Eigen::Matrix<double, 12, 12> M = Eigen::Matrix<double, 12, 12>::Zero();  ///< scaled generator
};

ConstantJacobi constantJacobi(const ClampedRod& c) {
  ConstantJacobi cj;
  const double A = c.rod.stiffness.A, L = c.rod.length;
  cj.L = L;
  cj.A = A;
  if (c.form == ClampedForm::COUPLE) cj.Omega = c.base_moment / A;
  else if (c.form == ClampedForm::ELLIPTIC) cj.Omega = c.curve.psi_rate * c.axis;
  stability_detail::Coefficients q;
  q.d3 = Vec3::UnitX();
  q.m = c.base_moment * (L / A);
  q.n = c.form == ClampedForm::COUPLE ? Vec3::Zero() : Vec3(c.base_force * (L * L / A));
  cj.M = stability_detail::jacobiMatrix(q, c.rod.stiffness.C / A, cj.Omega * L);
  return cj;
}

/// J(s) of constant coefficients, physical units.
Eigen::Matrix<double, 6, 6> constantAt(const ConstantJacobi& cj, double s) {
  const double x = s / cj.L;
  const Eigen::Matrix<double, 12, 12> E = (x * cj.M).exp();
  Eigen::Matrix<double, 6, 6> Js = E.block<6, 6>(0, 6);  // (dr/L, dphi) per (dn L^2/A, dm L/A), turning frame
  const double w = cj.Omega.norm();
  const Eigen::Matrix3d R = w > 0.0 ? Eigen::AngleAxisd(w * s, cj.Omega / w).toRotationMatrix()
                                    : Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 6, 6> J;
  J.topRows<3>() = (cj.L * R) * Js.topRows<3>();
  J.bottomRows<3>() = R * Js.bottomRows<3>();
  J.leftCols<3>() *= cj.L * cj.L / cj.A;
  J.rightCols<3>() *= cj.L / cj.A;
  return J;
}

}  // namespace

bool chartDerivative(const Rod& rod, const Vec3& n, const Vec3& m0, bool vary_force, double s, Pose* pose,
                     Eigen::Matrix<double, 6, 6>* J, std::string* why, double min_regularity) {
  std::string msg;
  J->setZero();
  Built b;
  bool ok = false;
  double reg = 1.0;
  auto with = [&](auto width) {
    constexpr int N = decltype(width)::value;
    V3<Dual<N>> nd, md;
    seed<N>(n, m0, &nd, &md);
    DualChart<N> ch;
    b = buildDual<N>(rod, nd, md, false, &ch, &msg, true, min_regularity);
    reg = ch.regularity;
    if (b == Built::kOk) ok = evalDual<N>(ch, s, N == 6 ? 0 : 3, pose, J);
  };
  if (vary_force)
    with(std::integral_constant<int, 6>());
  else
    with(std::integral_constant<int, 3>());
  if (b == Built::kOk) {
    if (!ok && why) *why = "the derivative is not finite at s";
    return ok;
  }
  if (b == Built::kDegenerate) {
    if (why) *why = "near a degenerate form of the chart (regularity " + std::to_string(reg) + ")";
    return false;
  }
  if (b == Built::kConstant) {
    const ClampedRod c = clampedRod(rod, n, m0);
    if (!c.ok) {
      if (why) *why = c.message;
      return false;
    }
    *J = constantAt(constantJacobi(c), s);
    if (!vary_force) J->leftCols<3>().setZero();
    if (pose) *pose = clampedPose(c, s);
    return J->allFinite();
  }
  if (why) *why = msg;
  return false;
}

double chartRegularity(const ClampedRod& c) {
  if (!c.ok || c.form != ClampedForm::ELLIPTIC || c.curve.is_helix) return 1.0;
  const double cn2 = c.base_point.cn2;
  return regularity(c.curve, 1.0 - cn2, cn2, c.rod.length);
}

}  // namespace detail

/// Near a degenerate form (regularity < kRegular) the derivative is the Richardson extrapolation of the dual
/// derivatives at base wrenches displaced by +-eps, +-2 eps along a fixed generic direction (scaled units), which are
/// regular: J = (4 (J(eps) + J(-eps))/2 - (J(2 eps) + J(-2 eps))/2)/3 + O(eps^4).
constexpr double kDisplacement = 1e-3;

struct ClampedJacobian::Impl {
  std::string message;
  bool ok = false;
  bool constant = false;
  bool displaced = false;
  detail::DualChart<6> chart[4];  // [0] the chart itself; displaced: at +eps, -eps, +2 eps, -2 eps
  detail::ConstantJacobi cj;
  ClampedRod rod;
};

ClampedJacobian::ClampedJacobian(const ClampedRod& c, bool allow_displaced) {
  auto impl = std::make_shared<Impl>();
  impl->rod = c;
  if (!c.ok) {
    impl->message = "the chart is not valid: " + c.message;
  } else if (c.segmented()) {
    impl->message = "a segmented chart (a tension beyond what one base-wrench chart resolves): its base wrench's "
                    "derivative is not the rod's";
  } else {
    detail::V3<detail::Dual<6>> nd, md;
    detail::seed<6>(c.base_force, c.base_moment, &nd, &md);
    detail::Built b = detail::buildDual<6, true>(c.rod, nd, md, true, &impl->chart[0], &impl->message);
    if (b == detail::Built::kConstant) {
      impl->constant = true;
      impl->cj = detail::constantJacobi(c);
    } else if (b == detail::Built::kDegenerate && !allow_displaced) {
      impl->message = "near a degenerate form of the chart";
      b = detail::Built::kFail;
    } else if (b == detail::Built::kDegenerate) {
      impl->displaced = true;
      b = detail::Built::kOk;
      const double A = c.rod.stiffness.A, L = c.rod.length;
      Eigen::Matrix<double, 6, 1> e;
      e << 0.31, -0.53, 0.47, 0.23, -0.41, 0.37;
      e.normalize();
      const double t[4] = {kDisplacement, -kDisplacement, 2.0 * kDisplacement, -2.0 * kDisplacement};
      for (int i = 0; i < 4 && b == detail::Built::kOk; ++i) {
        detail::seed<6>(c.base_force + t[i] * (A / (L * L)) * e.head<3>(), c.base_moment + t[i] * (A / L) * e.tail<3>(),
                        &nd, &md);
        b = detail::buildDual<6, true>(c.rod, nd, md, true, &impl->chart[i], &impl->message, false);
      }
    }
    impl->ok = b != detail::Built::kFail;
    if (impl->ok) impl->message.clear();
  }
  impl_ = impl;
}

bool ClampedJacobian::ok() const { return impl_ && impl_->ok; }

const std::string& ClampedJacobian::message() const {
  static const std::string none = "not built";
  return impl_ ? impl_->message : none;
}

bool ClampedJacobian::constantCoefficients() const { return impl_ && impl_->constant; }

bool ClampedJacobian::displaced() const { return impl_ && impl_->displaced; }

Eigen::Matrix<double, 6, 6> ClampedJacobian::at(double s, Pose* pose, bool* ok) const {
  Eigen::Matrix<double, 6, 6> J = Eigen::Matrix<double, 6, 6>::Zero();
  bool good = false;
  if (ok) *ok = false;
  if (!this->ok() || !std::isfinite(s)) return J;
  if (impl_->constant) {
    if (pose) *pose = clampedPose(impl_->rod, s);
    J = detail::constantAt(impl_->cj, s);
    good = J.allFinite();
  } else if (!impl_->displaced) {
    good = detail::evalDual<6, true>(impl_->chart[0], s, 0, pose, &J);
  } else {
    Eigen::Matrix<double, 6, 6> Ji[4];
    good = true;
    for (int i = 0; i < 4 && good; ++i) good = detail::evalDual<6, true>(impl_->chart[i], s, 0, nullptr, &Ji[i]);
    if (good) J = (2.0 * (Ji[0] + Ji[1]) - 0.5 * (Ji[2] + Ji[3])) / 3.0;
    if (pose) *pose = clampedPose(impl_->rod, s);
  }
  if (!good) J.setZero();
  if (ok) *ok = good;
  return J;
}

Eigen::Matrix<double, 6, 6> clampedJacobian(const ClampedRod& c, double s) { return ClampedJacobian(c).at(s); }

Eigen::Matrix3d clampedTipMomentJacobian(const ClampedRod& c) {
  if (!c.ok || c.segmented()) return Eigen::Matrix3d::Zero();
  Eigen::Matrix<double, 6, 6> J;
  // The dual derivative in m(0) alone; near a degenerate form the full ClampedJacobian (displaced).
  if (!detail::chartDerivative(c.rod, c.base_force, c.base_moment, false, c.rod.length, nullptr, &J)) {
    const ClampedJacobian full(c);
    if (!full.ok()) return Eigen::Matrix3d::Zero();
    J = full.at(c.rod.length);
  }
  return Eigen::Matrix3d::Identity() + stability_detail::hat(c.base_force) * J.block<3, 3>(0, 3);
}

}  // namespace helix_rod::core
