// The Jacobi equations, Brent's root and minimum finders, and the conjugate-point scan (jacobi.h).
#include "jacobi.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace helix_rod::core {
namespace stability_detail {

namespace {
constexpr double kEps = std::numeric_limits<double>::epsilon();
}  // namespace

Eigen::Matrix<double, 12, 12> jacobiMatrix(const Coefficients& q, double c, const Vec3& Omega) {
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d K = I + (1.0 / c - 1.0) * q.d3 * q.d3.transpose();
  const Eigen::Matrix3d T = hat(q.d3), W = hat(Omega);
  Eigen::Matrix<double, 12, 12> A = Eigen::Matrix<double, 12, 12>::Zero();
  A.block<3, 3>(0, 3) = -T;                 // dr'   = dphi x d3
  A.block<3, 3>(3, 3) = K * hat(q.m);       // dphi' = K (dm + m x dphi)
  A.block<3, 3>(3, 9) = K;
  A.block<3, 3>(9, 6) = -T;                 // dm'   = dn x d3 + n x (dphi x d3)
  A.block<3, 3>(9, 3) = -hat(q.n) * T;
  for (int b = 0; b < 4; ++b) A.block<3, 3>(3 * b, 3 * b) -= W;  // components in the frame turning with Omega
  return A;
}

Eigen::Matrix<double, 6, 6> cantileverJacobiMatrix(const Coefficients& q, double c, const Vec3& Omega) {
  const Eigen::Matrix<double, 12, 12> F = jacobiMatrix(q, c, Omega);
  Eigen::Matrix<double, 6, 6> A;
  A.block<3, 3>(0, 0) = F.block<3, 3>(3, 3);
  A.block<3, 3>(0, 3) = F.block<3, 3>(3, 9);
  A.block<3, 3>(3, 0) = F.block<3, 3>(9, 3);
  A.block<3, 3>(3, 3) = F.block<3, 3>(9, 9);
  return A;
}

double brentRoot(const std::function<double(double)>& f, double a, double b, double fa, double fb, double xtol) {
  if (fa == 0.0) return a;
  if (fb == 0.0) return b;
  double c = a, fc = fa, d = b - a, e = d;
  for (int it = 0; it < 100; ++it) {
    if ((fb > 0.0) == (fc > 0.0)) {
      c = a;
      fc = fa;
      d = e = b - a;
    }
    if (std::fabs(fc) < std::fabs(fb)) {  // b the best so far: a = b, and b, c exchanged
      a = b;
      fa = fb;
      std::swap(b, c);
      std::swap(fb, fc);
    }
    const double tol = 2.0 * kEps * std::fabs(b) + 0.5 * xtol;
    const double m = 0.5 * (c - b);
    if (std::fabs(m) <= tol || fb == 0.0) return b;
    if (std::fabs(e) >= tol && std::fabs(fa) > std::fabs(fb)) {
      double p, q, r;
      const double s = fb / fa;
      if (a == c) {
        p = 2.0 * m * s;
        q = 1.0 - s;
      } else {
        q = fa / fc;
        r = fb / fc;
        p = s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0));
        q = (q - 1.0) * (r - 1.0) * (s - 1.0);
      }
      if (p > 0.0) q = -q;
      else p = -p;
      if (2.0 * p < std::min(3.0 * m * q - std::fabs(tol * q), std::fabs(e * q))) {
        e = d;
        d = p / q;
      } else {
        d = m;
        e = m;
      }
    } else {
      d = m;
      e = m;
    }
    a = b;
    fa = fb;
    b += std::fabs(d) > tol ? d : (m > 0.0 ? tol : -tol);
    fb = f(b);
  }
  return b;
}

double brentMin(const std::function<double(double)>& f, double a, double b, double c, double fb, double* fmin) {
  constexpr double kGold = 0.3819660112501051;
  const double tol = 1.5e-8;  // ~ sqrt(eps): the best a minimiser can do on a smooth function
  double x = b, w = b, v = b, fx = fb, fw = fb, fv = fb, d = 0.0, e = 0.0;
  for (int it = 0; it < 100; ++it) {
    const double xm = 0.5 * (a + c);
    const double tol1 = tol * std::fabs(x) + 1e-12, tol2 = 2.0 * tol1;
    if (std::fabs(x - xm) <= tol2 - 0.5 * (c - a)) break;
    bool golden = true;
    if (std::fabs(e) > tol1) {
      const double r = (x - w) * (fx - fv);
      double q = (x - v) * (fx - fw);
      double p = (x - v) * q - (x - w) * r;
      q = 2.0 * (q - r);
      if (q > 0.0) p = -p;
      q = std::fabs(q);
      const double etemp = e;
      e = d;
      if (!(std::fabs(p) >= std::fabs(0.5 * q * etemp) || p <= q * (a - x) || p >= q * (c - x))) {
        d = p / q;
        const double u = x + d;
        if (u - a < tol2 || c - u < tol2) d = xm - x >= 0.0 ? tol1 : -tol1;
        golden = false;
      }
    }
    if (golden) {
      e = (x >= xm ? a : c) - x;
      d = kGold * e;
    }
    const double u = std::fabs(d) >= tol1 ? x + d : x + (d >= 0.0 ? tol1 : -tol1);
    const double fu = f(u);
    if (fu <= fx) {
      if (u >= x) a = x;
      else c = x;
      v = w;
      fv = fw;
      w = x;
      fw = fx;
      x = u;
      fx = fu;
    } else {
      if (u < x) a = u;
      else c = u;
      if (fu <= fw || w == x) {
        v = w;
        fv = fw;
        w = u;
        fw = fu;
      } else if (fu <= fv || v == x || v == w) {
        v = u;
        fv = fu;
      }
    }
    if (fx < 0.0) break;  // the caller only needs to know that the minimum is negative (two simple zeros)
  }
  *fmin = fx;
  return x;
}

bool RootScanner::hermiteDip(double fa, double fb, double pa, double pb, double* tbest, double* pbest) {
  // p(t) = fa h00 + pa h10 + fb h01 + pb h11, t in [0, 1]; p'(t) = c2 t^2 + c1 t + c0.
  const double c0 = pa, c1 = -6.0 * fa - 4.0 * pa + 6.0 * fb - 2.0 * pb, c2 = 6.0 * fa + 3.0 * pa - 6.0 * fb + 3.0 * pb;
  auto p = [&](double t) {
    const double t2 = t * t, t3 = t2 * t;
    return fa * (2.0 * t3 - 3.0 * t2 + 1.0) + pa * (t3 - 2.0 * t2 + t) + fb * (-2.0 * t3 + 3.0 * t2) + pb * (t3 - t2);
  };
  *tbest = -1.0;
  *pbest = std::min(fa, fb);
  auto consider = [&](double t) {
    if (t > 0.0 && t < 1.0 && p(t) < *pbest) {
      *pbest = p(t);
      *tbest = t;
    }
  };
  if (std::fabs(c2) > 1e-300) {
    const double disc = c1 * c1 - 4.0 * c2 * c0;
    if (disc >= 0.0) {
      const double r = std::sqrt(disc);
      consider((-c1 + r) / (2.0 * c2));
      consider((-c1 - r) / (2.0 * c2));
    }
  } else if (std::fabs(c1) > 1e-300) {
    consider(-c0 / c1);
  }
  return *tbest >= 0.0 && *pbest < 0.1 * std::max(fa, fb);
}

bool RootScanner::located(double x, bool is_double) {
  root_ = x;
  double_root_ = is_double;
  return true;
}

bool RootScanner::add(double x, double g, double dg) {
  if (!have_) {
    have_ = true;
    x0_ = x;
    g0_ = g;
    d0_ = dg;
    return false;
  }
  const double xa = x0_, ga = g0_, da = d0_;
  x0_ = x;
  g0_ = g;
  d0_ = dg;
  // A simple zero: g changes sign over the interval.
  if ((ga > 0.0 && g <= 0.0) || (ga < 0.0 && g >= 0.0)) return located(brentRoot(eval_, xa, x, ga, g, 1e-12), false);
  if (ga == 0.0 || !std::isfinite(da) || !std::isfinite(dg)) return false;
  // A dip towards 0 inside the interval: minimum of the cubic Hermite interpolant of sg g (sg = sign of g).
  // Where g grows like x^p from its zero at x = 0 (the both-ends determinant) and the interval spans more than a
  // tenfold growth of x^p, the cubic of g undershoots between samples a thousand times apart (a dip that is not
  // there) and can miss one that is: the test then runs on the weighted g / x^p, smooth and O(1) there.
  const double sg = g > 0.0 ? 1.0 : -1.0;
  const double h = x - xa, p = leading_power_;
  const bool weighted = leading_power_ > 0 && xa > 0.0 && std::pow(x / xa, p) > 10.0;
  auto weight = [&](double t) { return weighted ? std::pow(t, -p) : 1.0; };
  const double wa = weight(xa), wb = weight(x);
  const double fa = sg * ga * wa, fb = sg * g * wb;
  const double pa = sg * (da - (weighted ? p * ga / xa : 0.0)) * h * wa;
  const double pb = sg * (dg - (weighted ? p * g / x : 0.0)) * h * wb;
  double tbest = -1.0, pbest = 0.0;
  if (!hermiteDip(fa, fb, pa, pb, &tbest, &pbest)) return false;
  const double side = std::max(fa, fb);
  const std::function<double(double)> fs = [&](double t) { return sg * eval_(t) * weight(t); };
  const double xc = xa + tbest * h, fc = fs(xc);
  if (fc <= 0.0) return located(brentRoot(eval_, xa, xc, ga, sg * fc / weight(xc), 1e-12), false);
  if (!(fc < fa && fc < fb)) return false;
  double fm = 0.0;
  const double xm = brentMin(fs, xa, xc, x, fc, &fm);
  if (fm < 0.0) return located(brentRoot(eval_, xa, xm, ga, sg * fm / weight(xm), 1e-12), false);
  if (fm <= 1e-6 * side) return located(xm, true);
  return false;
}

}  // namespace stability_detail
}  // namespace helix_rod::core
