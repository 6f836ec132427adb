// Constant-coefficient propagation of the Jacobi equations (helices and straight rods): in the frame turning with
// the helix about its axis, d3, m and n are constant, so the Jacobi fields are exp(x A) z0 (jacobi.h).
#include "constant_coefficient.h"

#include <unsupported/Eigen/MatrixFunctions>

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <limits>

namespace helix_rod::core {
namespace stability_detail {

namespace {

using Cplx = std::complex<double>;

/// Modified Gram-Schmidt on the columns of Z (one pass suffices: Z was orthonormal one step before, so its
/// condition number is at most e^2); returns false if they are dependent. *T is replaced by T R^{-1}, R the
/// triangular factor with positive (real) diagonal: the orthonormalisation keeps the phase of any determinant.
template <typename Mat, typename Tmat>
bool orthonormalise(Mat* Z, Tmat* T) {
  using Scalar = typename Mat::Scalar;
  const int nc = static_cast<int>(Z->cols());
  std::array<std::array<Scalar, 6>, 6> R{};
  for (int j = 0; j < nc; ++j) {
    auto zj = Z->col(j);
    for (int i = 0; i < j; ++i) {
      const Scalar r = Z->col(i).dot(zj);  // conjugates the first factor (complex)
      zj -= r * Z->col(i);
      R[i][j] = r;
    }
    const double nrm = zj.norm();
    if (!(nrm > 0.0) || !std::isfinite(nrm)) return false;
    zj /= nrm;
    R[j][j] = nrm;
  }
  for (int j = 0; j < nc; ++j) {
    for (int i = 0; i < j; ++i) T->col(j) -= R[i][j] * T->col(i);
    T->col(j) /= R[j][j];
  }
  return true;
}

/// A Z for small fixed sizes as column axpys (twice as fast as Eigen's lazy product at 12 x 12 times 12 x 6).
template <typename Am, typename Zm>
Zm mul(const Am& A, const Zm& Z) {
  Zm R;
  for (int j = 0; j < Zm::ColsAtCompileTime; ++j) {
    typename Zm::ColXpr::PlainObject a = A.col(0) * Z(0, j);
    for (int k = 1; k < Am::ColsAtCompileTime; ++k) a += A.col(k) * Z(k, j);
    R.col(j) = a;
  }
  return R;
}

/// M^{-1} B for small fixed sizes: LU with partial pivoting in plain loops (Eigen's fixed-size solve goes through its
/// blocked triangular kernels, several times the arithmetic at 12 x 12).
template <typename Am>
Am luSolve(Am M, Am B) {
  const int n = static_cast<int>(M.rows());
  for (int k = 0; k < n; ++k) {
    int p = k;
    for (int i = k + 1; i < n; ++i)
      if (std::abs(M(i, k)) > std::abs(M(p, k))) p = i;
    if (p != k) {
      M.row(k).swap(M.row(p));
      B.row(k).swap(B.row(p));
    }
    const typename Am::Scalar piv = M(k, k);
    for (int i = k + 1; i < n; ++i) {
      const typename Am::Scalar f = M(i, k) / piv;
      for (int j = k + 1; j < n; ++j) M(i, j) -= f * M(k, j);
      B.row(i) -= f * B.row(k);
    }
  }
  for (int i = n - 1; i >= 0; --i) {
    for (int k = i + 1; k < n; ++k) B.row(i) -= M(i, k) * B.row(k);
    B.row(i) /= M(i, i);
  }
  return B;
}

/// exp(M) by the diagonal Pade approximant of degree 7 or 9 where the 1-norm of M allows it without scaling
/// (Higham 2005's bounds theta_7 = 0.950, theta_9 = 2.098 for double: the same choice as Eigen's MatrixExponential),
/// its products as plain fixed-size loops (Eigen's exp goes through its blocked GEMM, 3-4x the arithmetic's cost at
/// 12 x 12); a larger norm falls back to Eigen's scaling and squaring. @p leftM(X) returns M X (a structured product
/// where M has one: see BothClampedProblem).
template <typename Am, typename LeftM>
Am padeExp(const Am& M, const LeftM& leftM) {
  const double l1 = M.cwiseAbs().colwise().sum().maxCoeff();
  if (!(l1 <= 2.097847961257068)) return M.exp();
  const Am I = Am::Identity();
  const Am M2 = leftM(M);
  const Am M4 = M2.lazyProduct(M2);
  const Am M6 = M4.lazyProduct(M2);
  Am U, V;
  if (l1 <= 0.9504178996162932) {
    constexpr double b[] = {17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0};
    U = leftM(Am(b[7] * M6 + b[5] * M4 + b[3] * M2 + b[1] * I));
    V = b[6] * M6 + b[4] * M4 + b[2] * M2 + b[0] * I;
  } else {
    constexpr double b[] = {17643225600.0, 8821612800.0, 2075673600.0, 302702400.0, 30270240.0,
                            2162160.0,     110880.0,     3960.0,       90.0,        1.0};
    const Am M8 = M6.lazyProduct(M2);
    U = leftM(Am(b[9] * M8 + b[7] * M6 + b[5] * M4 + b[3] * M2 + b[1] * I));
    V = b[8] * M8 + b[6] * M6 + b[4] * M4 + b[2] * M2 + b[0] * I;
  }
  return luSolve(Am(V - U), Am(V + U));
}

/// The propagated frame: Z (orthonormal at samples) and T with Z = Z_true(x) T, Z_true(x) = exp(x A) Z0.
template <typename Zm, typename Tm>
struct Checkpoint {
  double x = 0.0;
  Zm Z;
  Tm T;
};

/**
 * The scan with constant coefficients, generic over the problem (RealProblem, StraightProblem below):
 *   pose(Z)                      the pose rows (square)
 *   value(Z, x)                  g for any frame Z (normalised by its volume)
 *   sampleValue(Z, AZ, x, &dg)   g and g' at an orthonormal frame Z, AZ = A Z
 *   combination(X, T)            the unit null combination of the start columns
 */
template <typename Problem>
ScanOutcome scan(const Problem& pb, double horizon, double spacing) {
  using Zm = typename Problem::Zm;
  using Am = typename Problem::Am;
  using Tm = typename Problem::Tm;
  const Am& A = pb.A;
  ScanOutcome out;
  // Step: the exponential is exact at any step; the step only has to resolve g(x), whose variation is set by the
  // rates of the equations: h |A|_inf <= 1, and at least 4 samples per unit length (times spacing).
  const double norm = A.cwiseAbs().rowwise().sum().maxCoeff();
  const double h0 = spacing * std::min(0.25, 1.0 / std::max(norm, 1e-300));
  const int n = std::max(1, static_cast<int>(std::ceil(horizon / h0 - 1e-9)));
  const double h = horizon / n;
  const Am E = padeExp(Am(h * A), [&](const Am& X) { return Am(h * pb.timesMatrix(X)); });
  if (!E.allFinite()) {
    out.message = "matrix exponential overflow";
    return out;
  }
  std::array<Checkpoint<Zm, Tm>, 2> ring;
  Tm T = Tm::Identity();
  Zm Z = pb.Z0;
  if (!orthonormalise(&Z, &T)) {
    out.message = "dependent start columns";
    return out;
  }
  int count = 0;
  auto push = [&](double x) {
    Checkpoint<Zm, Tm>& c = ring[count % 2];
    c.x = x;
    c.Z = Z;
    c.T = T;
    ++count;
  };
  auto checkpointBelow = [&](double x) -> const Checkpoint<Zm, Tm>& {
    if (count < 2) return ring[0];
    const Checkpoint<Zm, Tm>& a = ring[0];
    const Checkpoint<Zm, Tm>& b = ring[1];
    if (a.x <= x && (b.x > x || a.x > b.x)) return a;
    return b.x <= x ? b : a;
  };
  // Between samples (root refinement): the Taylor series of exp(t A) Z_c, t <= h, h |A| <= 1, its coefficients
  // A^k Z_c / k! computed once per checkpoint (20 terms: 1/20! < 1e-18).
  constexpr int kTerms = 21;
  std::array<Zm, kTerms> taylor;
  double taylor_x = std::numeric_limits<double>::quiet_NaN();
  auto propagate = [&](const Checkpoint<Zm, Tm>& c, double x) -> Zm {
    const double dx = x - c.x;
    if (dx == 0.0) return c.Z;
    if (!(taylor_x == c.x)) {
      taylor[0] = c.Z;
      for (int k = 1; k < kTerms; ++k) taylor[k] = pb.times(taylor[k - 1]) / static_cast<double>(k);
      taylor_x = c.x;
    }
    Zm r = taylor[kTerms - 1];
    for (int k = kTerms - 2; k >= 0; --k) r = (dx * r + taylor[k]).eval();
    return r;
  };
  RootScanner scanner([&](double x) { return pb.value(propagate(checkpointBelow(x), x), x); }, Problem::kLeadingPower);
  push(0.0);
  {
    double dg;
    const double g = pb.sampleValue(Z, pb.times(Z), 0.0, &dg);
    scanner.add(0.0, g, dg);
  }
  bool found = false;
  for (int k = 1; k <= n; ++k) {
    Z = mul(E, Z);
    if (!orthonormalise(&Z, &T)) {
      out.message = "Jacobi fields became dependent";
      return out;
    }
    const double x = k == n ? horizon : k * h;
    push(x);
    out.steps = k;
    double dg;
    const double g = pb.sampleValue(Z, pb.times(Z), x, &dg);
    if (scanner.add(x, g, dg)) {
      found = true;
      break;
    }
  }
  if (!completeScan(&out, scanner, found)) return out;
  const Checkpoint<Zm, Tm>& c = checkpointBelow(out.x_root);
  out.combination = pb.combination(pb.pose(propagate(c, out.x_root)), c.T);
  return out;
}

/// Real frames: both ends (12 x 6, pose = top 6 rows) and the cantilever (6 x 3, pose = top 3 rows).
template <int NS, int NC>
struct RealProblem {
  using Am = Eigen::Matrix<double, NS, NS>;
  using Zm = Eigen::Matrix<double, NS, NC>;
  using Tm = Eigen::Matrix<double, NC, NC>;
  using Xm = Eigen::Matrix<double, NC, NC>;
  Am A;
  Zm Z0;
  static constexpr int kLeadingPower = 0;  // g(0) != 0 (the cantilever's start is the identity)
  Zm times(const Zm& Z) const { return mul(A, Z); }
  Am timesMatrix(const Am& X) const { return A.lazyProduct(X); }
  Xm pose(const Zm& Z) const { return Z.template topRows<NC>(); }
  double value(const Zm& Z, double /*x*/) const {
    const double gram = luDet<Xm>(Z.transpose().lazyProduct(Z));
    return gram > 0.0 ? luDet<Xm>(pose(Z)) / std::sqrt(gram) : 0.0;
  }
  /// g = det X (Z orthonormal); g' = g (tr(X^{-1} X') - tr(Z^T Z')): the frame's volume changes too.
  double sampleValue(const Zm& Z, const Zm& Zd, double /*x*/, double* dg) const {
    double det, tr;
    detAndTrace<Xm>(pose(Z), pose(Zd), &det, &tr);
    *dg = det * (tr - Z.cwiseProduct(Zd).sum());
    return det;
  }
  Eigen::VectorXd combination(const Xm& X, const Tm& T) const {
    Eigen::JacobiSVD<Xm> svd(X, Eigen::ComputeFullV);
    const Eigen::Matrix<double, NC, 1> w = T * svd.matrixV().col(NC - 1);
    return w.normalized();
  }
};

/**
 * Both ends, with A's products by blocks. In (dr, dphi, dn, dm) A is (jacobiMatrix)
 *   [ -W  -T   0   0 ]     W = hat(Omega), T = hat(d3), K = K^{-1} of the rod,
 *   [  0   P   0   K ]     P = K hat(m) - W,
 *   [  0   0  -W   0 ]     N = hat(n) T:
 *   [  0  -N  -T  -W ]
 * 7 of its 16 blocks are zero (the translation drives nothing, the force is only turned), so A Z costs 7 products of
 * 3 x 3 blocks instead of a dense 12 x 12 one.
 */
struct BothClampedProblem : RealProblem<12, 6> {
  static constexpr int kLeadingPower = kBothEndsLeadingPower;
  Eigen::Matrix3d W, T, P, K, N;
  explicit BothClampedProblem(const Am& a) {
    A = a;
    W = -a.block<3, 3>(0, 0);
    T = -a.block<3, 3>(0, 3);
    P = a.block<3, 3>(3, 3);
    K = a.block<3, 3>(3, 9);
    N = -a.block<3, 3>(9, 3);
  }
  template <int NCols>
  Eigen::Matrix<double, 12, NCols> apply(const Eigen::Matrix<double, 12, NCols>& Z) const {
    Eigen::Matrix<double, 12, NCols> R;
    const auto zr = Z.template middleRows<3>(0), zp = Z.template middleRows<3>(3), zn = Z.template middleRows<3>(6),
               zm = Z.template middleRows<3>(9);
    R.template middleRows<3>(0) = -(W.lazyProduct(zr) + T.lazyProduct(zp));
    R.template middleRows<3>(3) = P.lazyProduct(zp) + K.lazyProduct(zm);
    R.template middleRows<3>(6) = -W.lazyProduct(zn);
    R.template middleRows<3>(9) = -(N.lazyProduct(zp) + T.lazyProduct(zn) + W.lazyProduct(zm));
    return R;
  }
  Zm times(const Zm& Z) const { return apply(Z); }
  Am timesMatrix(const Am& X) const { return apply(X); }
};

/**
 * Straight rods in complex form. Along a straight rod every coefficient is invariant under rotations about the
 * tangent t, so the transverse Jacobi equations are complex-linear in v = v.e1 + i v.e2 (t x v <-> i v); the axial
 * ones decouple and never vanish. The real determinant is |det_C|^2 and every conjugate point is double; but
 * det_C(x) exp(-tr(B) x / 2), B the complex system matrix (tr B = +-i M3 L/A: the half-twist), is real (the frame
 * turning at half the twist rate carries the symmetry that makes it so) and changes sign at each conjugate point.
 * Both ends: rows (rho, phi, nu, mu) = (dr, dphi, dn, dm) transverse, columns nu, mu; pose rows rho, phi.
 * Cantilever: rows (phi, mu), column phi(L) = 1.
 */
template <int NS, int NC>
struct StraightProblem {
  using Am = Eigen::Matrix<Cplx, NS, NS>;
  using Zm = Eigen::Matrix<Cplx, NS, NC>;
  using Tm = Eigen::Matrix<Cplx, NC, NC>;
  using Xm = Eigen::Matrix<Cplx, NC, NC>;
  Am A;
  Zm Z0;
  Cplx half_trace;  // tr(A) / 2
  /// The largest |Im| of the phased determinant normalised by the frame's volume (|.| <= 1) met: 0 up to rounding
  /// (an identity). Absolute, not relative to |det|: near a conjugate point (where the scan refines its root)
  /// det -> 0 and the rounding of Im would dominate any relative measure.
  mutable double max_imag = 0.0;
  double phasedReal(const Cplx& d) const {
    max_imag = std::max(max_imag, std::fabs(std::imag(d)));
    return std::real(d);
  }
  static constexpr int kLeadingPower = 0;  // unchanged: its scan is cheap
  Zm times(const Zm& Z) const { return mul(A, Z); }
  Am timesMatrix(const Am& X) const { return A.lazyProduct(X); }
  Xm pose(const Zm& Z) const { return Z.template topRows<NC>(); }
  double value(const Zm& Z, double x) const {
    const double gram = std::real(Z.adjoint().lazyProduct(Z).determinant());
    return gram > 0.0 ? phasedReal(pose(Z).determinant() * std::exp(-half_trace * x) / std::sqrt(gram)) : 0.0;
  }
  /// g = Re(det X e^{-a x}) (Z orthonormal); g' = Re(det X e^{-a x} (tr(X^{-1} X') - a)) - g Re tr(Z^H Z').
  double sampleValue(const Zm& Z, const Zm& Zd, double x, double* dg) const {
    Cplx det, tr;
    detAndTrace<Xm>(pose(Z), pose(Zd), &det, &tr);
    const Cplx d = det * std::exp(-half_trace * x);
    const double g = phasedReal(d);
    *dg = std::real(d * (tr - half_trace)) - g * std::real(Z.conjugate().cwiseProduct(Zd).sum());
    return g;
  }
  Eigen::VectorXd combination(const Xm& X, const Tm& T) const {
    Eigen::JacobiSVD<Xm> svd(X, Eigen::ComputeFullV);
    const Eigen::Matrix<Cplx, NC, 1> w = T * svd.matrixV().col(NC - 1);
    Eigen::VectorXd r(2 * NC);
    for (int i = 0; i < NC; ++i) {
      r[2 * i] = std::real(w[i]);
      r[2 * i + 1] = std::imag(w[i]);
    }
    return r.normalized();
  }
};

/// The straight rod's scan, refused if the phase identity did not hold to 1e-6 of the normalised determinant (it is
/// exact: see the doc).
template <typename Problem>
ScanOutcome scanStraight(const Problem& pb, double horizon, double spacing) {
  ScanOutcome out = scan(pb, horizon, spacing);
  if (out.ok && !(pb.max_imag <= 1e-6)) {
    out.ok = false;
    out.message = "internal: the straight rod's half-twist phase identity failed (|Im| of the normalised determinant = " +
                  std::to_string(pb.max_imag) + ")";
  }
  return out;
}

}  // namespace

ScanOutcome scanConstantBothClamped(const Coefficients& q, double c, const Vec3& Omega, bool straight,
                                    double horizon, double spacing) {
  if (!straight) {
    BothClampedProblem pb(jacobiMatrix(q, c, Omega));
    pb.Z0.setZero();
    pb.Z0.bottomRows<6>().setIdentity();  // columns: dn, dm(0); pose rows: dr, dphi
    return scan(pb, horizon, spacing);
  }
  // Straight rod at distance L, reduced problem (axial force held): the transverse part in complex form.
  const double F = q.n.dot(q.d3), M = q.m.dot(q.d3);
  const Cplx I(0.0, 1.0);
  StraightProblem<4, 2> pb;
  pb.A.setZero();
  pb.A(0, 1) = -I;     // rho' = dphi x t        -> -i phi
  pb.A(1, 1) = I * M;  // phi' = mu + m x phi    -> mu + i M phi
  pb.A(1, 3) = 1.0;
  pb.A(3, 2) = -I;     // mu'  = nu x t + n x (phi x t) -> -i nu + F phi
  pb.A(3, 1) = F;
  pb.Z0.setZero();
  pb.Z0(2, 0) = 1.0;
  pb.Z0(3, 1) = 1.0;
  pb.half_trace = 0.5 * pb.A.trace();
  ScanOutcome out = scanStraight(pb, horizon, spacing);
  if (out.found) {
    // (Re, Im) of (nu, mu) -> the real base-wrench variation (dn, dm(0)), transverse.
    const Vec3 e1 = q.d3.unitOrthogonal(), e2 = q.d3.cross(e1);
    const Eigen::VectorXd w = out.combination;
    out.combination = Eigen::VectorXd::Zero(6);
    out.combination.head<3>() = w[0] * e1 + w[1] * e2;
    out.combination.tail<3>() = w[2] * e1 + w[3] * e2;
  }
  return out;
}

ScanOutcome scanConstantCantilever(const Coefficients& q, double c, const Vec3& Omega, bool straight,
                                   bool semi_tangential, double horizon, double spacing) {
  if (!straight) {
    // Backward from the tip: x = L - s, d/dx = -d/ds.
    RealProblem<6, 3> pb;
    pb.A = -cantileverJacobiMatrix(q, c, Omega);
    pb.Z0.topRows<3>().setIdentity();  // columns: dphi(L) = e_i
    // Tip condition: dm(L) = (1/2) dphi(L) x m(L) (semi-tangential) or 0 (no tip moment).
    pb.Z0.bottomRows<3>() = semi_tangential ? Eigen::Matrix3d(-0.5 * hat(q.m)) : Eigen::Matrix3d::Zero();
    return scan(pb, horizon, spacing);
  }
  const double F = q.n.dot(q.d3), M = q.m.dot(q.d3);
  const Cplx I(0.0, 1.0);
  StraightProblem<2, 1> pb;
  pb.A(0, 0) = -I * M;  // backward: -(phi' = i M phi + mu), -(mu' = F phi)
  pb.A(0, 1) = -1.0;
  pb.A(1, 0) = -F;
  pb.A(1, 1) = 0.0;
  pb.Z0(0, 0) = 1.0;
  pb.Z0(1, 0) = semi_tangential ? Cplx(-0.5 * I * M) : Cplx(0.0);  // dm = (1/2) dphi x M t -> -(i M/2) phi
  pb.half_trace = 0.5 * pb.A.trace();
  ScanOutcome out = scanStraight(pb, horizon, spacing);
  if (out.found) {
    const Vec3 e1 = q.d3.unitOrthogonal(), e2 = q.d3.cross(e1);
    const Eigen::VectorXd w = out.combination;
    out.combination = Eigen::VectorXd::Zero(3);
    out.combination.head<3>() = w[0] * e1 + w[1] * e2;
  }
  return out;
}

void sampleConstantMode(const Coefficients& q, double c, const Vec3& Omega, bool cantilever, bool semi_tangential,
                        const Eigen::VectorXd& combination, double x_root, std::size_t n_samples,
                        std::vector<double>* s, std::vector<Vec3>* dr, std::vector<Vec3>* dphi) {
  const Eigen::Matrix<double, 12, 12> A = jacobiMatrix(q, c, Omega);
  Eigen::Matrix<double, 12, 1> z0 = Eigen::Matrix<double, 12, 1>::Zero();
  if (!cantilever) {
    z0.tail<6>() = combination.head<6>();
  } else {
    const Vec3 w = combination.head<3>();
    z0.segment<3>(3) = w;
    if (semi_tangential) z0.segment<3>(9) = 0.5 * w.cross(q.m);
  }
  const double wn = Omega.norm();
  const Vec3 axis = wn > 0.0 ? Vec3(Omega / wn) : Vec3::UnitZ();
  // Spatial components at scaled arc length t: rotate the turning-frame components by Omega t.
  auto spatial = [&](const Eigen::Matrix<double, 12, 1>& z, double t, Vec3* r, Vec3* p) {
    const Eigen::Matrix3d Rt = Eigen::AngleAxisd(wn * t, axis).toRotationMatrix();
    *r = Rt * z.head<3>();
    *p = Rt * z.segment<3>(3);
  };
  const std::size_t n = n_samples;
  s->assign(n, 0.0);
  dr->assign(n, Vec3::Zero());
  dphi->assign(n, Vec3::Zero());
  Vec3 r_root = Vec3::Zero(), p_root = Vec3::Zero();
  if (cantilever) {
    // The free translation: dr(sigma*) = 0 (sigma* = 1 - x_root, scaled). Turning frame at the tip: t = 1.
    const Eigen::Matrix<double, 12, 12> Er = (-x_root * A).exp();
    spatial(Er * z0, 1.0 - x_root, &r_root, &p_root);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const double t = n > 1 ? static_cast<double>(i) / static_cast<double>(n - 1) : 0.0;  // scaled s
    (*s)[i] = t;
    Vec3 r, p;
    if (!cantilever) {
      if (t > x_root) continue;
      const Eigen::Matrix<double, 12, 12> Et = (t * A).exp();
      spatial(Et * z0, t, &r, &p);
    } else {
      if (t < 1.0 - x_root) continue;
      const Eigen::Matrix<double, 12, 12> Et = (-(1.0 - t) * A).exp();
      spatial(Et * z0, t, &r, &p);
      r -= r_root;
    }
    (*dr)[i] = r;
    (*dphi)[i] = p;
  }
}

}  // namespace stability_detail
}  // namespace helix_rod::core
