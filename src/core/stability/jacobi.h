// Internal to src/core/stability: the linearised (Jacobi) equations of the Kirchhoff rod in scaled variables, the
// scan for the first zero of the normalised Jacobi determinant, and the two propagators (constant coefficients by
// matrix exponential; GSL integration). See docs/stability_of_equilibria.md for the derivations.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "helix_rod/stability/stability.h"

namespace helix_rod::core {
namespace stability_detail {

// Scaled variables: length L, force A/L^2, moment A/L. Then A = 1 and C = c = C/A; every equation is homogeneous,
// so the verdict of a dimensionless load is the same for every rod size.

/// The equilibrium's coefficients at one arc length (scaled): tangent d3, moment m (about r(s)), force n.
struct Coefficients {
  Vec3 d3 = Vec3::UnitZ();
  Vec3 m = Vec3::Zero();
  Vec3 n = Vec3::Zero();
};

/// K^{-1} x for the isotropic rod in scaled units: x + (1/c - 1)(d3 . x) d3.
inline Vec3 complianceTimes(const Vec3& d3, double inv_c_minus_1, const Vec3& x) {
  return x + (inv_c_minus_1 * d3.dot(x)) * d3;
}

inline Eigen::Matrix3d hat(const Vec3& x) {
  Eigen::Matrix3d S;
  S << 0.0, -x.z(), x.y(), x.z(), 0.0, -x.x(), -x.y(), x.x(), 0.0;
  return S;
}

/**
 * The Jacobi equations (d/ds, scaled) of one column (dr, dphi, dn, dm), spatial components:
 *   dr'   = dphi x d3
 *   dphi' = K^{-1} (dm + m x dphi)
 *   dn'   = 0
 *   dm'   = dn x d3 + n x (dphi x d3)
 * as a 12 x 12 matrix acting on (dr, dphi, dn, dm), minus the rotation of the frame (omega about k) in which the
 * coefficients are expressed: for a helix in the frame turning with it they are constant.
 */
Eigen::Matrix<double, 12, 12> jacobiMatrix(const Coefficients& q, double c, const Vec3& Omega);

/// The power with which the both-ends determinant det d(r, phi)/d(n, m(0)) leaves its zero at the clamp: dr ~ x^3,
/// x^2 and dphi ~ x^2, x per pair of columns, so det ~ x^12 (RootScanner's leading_power for every both-ends scan).
constexpr int kBothEndsLeadingPower = 12;

/// The same restricted to (dphi, dm) with dn = 0 (cantilever under a dead force): 6 x 6.
Eigen::Matrix<double, 6, 6> cantileverJacobiMatrix(const Coefficients& q, double c, const Vec3& Omega);

/**
 * det(X) and tr(X^{-1} Xd) of a small square matrix (LU with partial pivoting, plain loops: the fixed-size Eigen
 * paths go through blocked kernels that cost more than the arithmetic at this size). *trace = 0 if X is singular.
 */
template <typename Mat>
void detAndTrace(Mat X, Mat Xd, typename Mat::Scalar* det, typename Mat::Scalar* trace) {
  using S = typename Mat::Scalar;
  const int n = static_cast<int>(X.rows());
  S d = S(1);
  for (int k = 0; k < n; ++k) {
    int p = k;
    for (int i = k + 1; i < n; ++i)
      if (std::abs(X(i, k)) > std::abs(X(p, k))) p = i;
    if (p != k) {
      X.row(k).swap(X.row(p));
      Xd.row(k).swap(Xd.row(p));
      d = -d;
    }
    const S piv = X(k, k);
    d *= piv;
    if (piv == S(0)) {
      *det = S(0);
      *trace = S(0);
      return;
    }
    for (int i = k + 1; i < n; ++i) {
      const S f = X(i, k) / piv;
      X(i, k) = f;
      for (int j = k + 1; j < n; ++j) X(i, j) -= f * X(k, j);
      for (int j = 0; j < n; ++j) Xd(i, j) -= f * Xd(k, j);  // forward substitution L^{-1} P Xd
    }
  }
  // Back substitution U Y = L^{-1} P Xd, accumulating the diagonal of Y = X^{-1} Xd.
  S tr = S(0);
  for (int j = 0; j < n; ++j) {
    for (int i = n - 1; i >= 0; --i) {
      S v = Xd(i, j);
      for (int k = i + 1; k < n; ++k) v -= X(i, k) * Xd(k, j);
      Xd(i, j) = v / X(i, i);
    }
    tr += Xd(j, j);
  }
  *det = d;
  *trace = tr;
}

/// det(X) of a small real square matrix (LU with partial pivoting, plain loops, as detAndTrace).
template <typename Mat>
double luDet(Mat X) {
  const int n = static_cast<int>(X.rows());
  double d = 1.0;
  for (int k = 0; k < n; ++k) {
    int p = k;
    for (int i = k + 1; i < n; ++i)
      if (std::fabs(X(i, k)) > std::fabs(X(p, k))) p = i;
    if (p != k) {
      X.row(k).swap(X.row(p));
      d = -d;
    }
    const double piv = X(k, k);
    d *= piv;
    if (piv == 0.0) return 0.0;
    for (int i = k + 1; i < n; ++i) {
      const double f = X(i, k) / piv;
      for (int j = k + 1; j < n; ++j) X(i, j) -= f * X(k, j);
    }
  }
  return d;
}

/// Root of f on [a, b] with f(a) f(b) <= 0 (Brent's zeroin), to |b - a| <= xtol.
double brentRoot(const std::function<double(double)>& f, double a, double b, double fa, double fb, double xtol);

/// Minimum of f on [a, c] given a < b < c, f(b) <= f(a), f(b) <= f(c) (Brent's method); returns x, sets *fmin.
double brentMin(const std::function<double(double)>& f, double a, double b, double c, double fb, double* fmin);

/**
 * The scan for the first conjugate point along the propagation variable x (arc length from the start, scaled; the
 * start x = 0 is the clamp for both ends, the free tip for a cantilever).
 *
 * g(x) is the Jacobi determinant normalised by the frame it spans (|g| <= 1, sign-continuous), sampled with its
 * derivative. A conjugate point is a zero of g. A sign change between two samples brackets one (Brent). Two zeros
 * closer than the sample spacing (or a double zero, where a symmetry makes the null space two-dimensional and g
 * touches 0) leave no sign change: the cubic Hermite interpolant of the interval shows a dip, g is minimised there
 * (Brent); a negative minimum brackets the first zero, a minimum below 1e-6 of the interval's end values is a
 * double zero. Straight rods, whose zeros are all double, are scanned in their complex form instead, where they are
 * simple (constant_coefficient.cpp).
 */
class RootScanner {
 public:
  /// @p eval evaluates g at any x in the last interval added.
  /// @p leading_power: g grows like x^p from g(0) = 0 (both ends: kBothEndsLeadingPower; 0: not used); on an
  /// interval over which x^p grows more than tenfold the dip test runs on g / x^p (see add).
  explicit RootScanner(std::function<double(double)> eval, int leading_power = 0)
      : eval_(std::move(eval)), leading_power_(leading_power) {}
  /// Adds the sample (x, g, g'), x increasing (g' NaN if unknown: only sign changes are then detected). Returns
  /// true once the first zero is located (see root()).
  bool add(double x, double g, double dg);
  double root() const { return root_; }
  bool doubleRoot() const { return double_root_; }

 private:
  bool located(double x, bool is_double);
  /// The cubic Hermite interpolant on [0, 1] of (fa, pa) and (fb, pb) (values, slopes times the interval) dips below
  /// 1/10 of its larger end value inside: *tbest its minimiser, *pbest its minimum.
  static bool hermiteDip(double fa, double fb, double pa, double pb, double* tbest, double* pbest);
  std::function<double(double)> eval_;
  int leading_power_ = 0;
  bool have_ = false;
  double x0_ = 0.0, g0_ = 0.0, d0_ = 0.0;
  double root_ = 0.0;
  bool double_root_ = false;
};

/// What a propagator reports to the verdict builder.
struct ScanOutcome {
  bool ok = false;
  std::string message;          // why not ok
  bool found = false;           // a zero within the horizon
  double x_root = 0.0;          // its scaled distance from the start
  bool double_root = false;
  int steps = 0;
  Eigen::VectorXd combination;  // null combination of the start columns at the root (unit)
};

/// Completes @p out at the end of a scan: ok, and when @p found the zero @p scanner located. Returns @p found.
inline bool completeScan(ScanOutcome* out, const RootScanner& scanner, bool found) {
  out->ok = true;
  if (!found) return false;
  out->found = true;
  out->x_root = scanner.root();
  out->double_root = scanner.doubleRoot();
  return true;
}

}  // namespace stability_detail
}  // namespace helix_rod::core
