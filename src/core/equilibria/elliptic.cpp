// General Kirchhoff configuration from the paper's elliptic solution: physics.md §6-§8, see elliptic.h.
#include "helix_rod/equilibria/elliptic.h"

#include "elliptic_impl.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_sf_ellint.h>
#include <gsl/gsl_sf_elljac.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "helix_rod/util.h"

namespace helix_rod::core {

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kInf = std::numeric_limits<double>::infinity();
using detail::kMaxPhase;
using detail::RD;
using detail::RF;
using detail::RJ;
using detail::apgAndW;

using detail::sqr;
inline double sgn(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }

/// f and the magnitude of its terms (for rounding-noise estimates).
struct FValue {
  double f, mag;
};

FValue fTerms(const EllipticConstants& c, double g) {
  const double s2 = (1.0 - g) * (1.0 + g);
  const double apg = c.a - c.p * g;
  const double w = c.m - c.l * g;
  return {apg * s2 - w * w, (std::fabs(c.a) + std::fabs(c.p * g)) * std::fabs(s2) +
                                2.0 * std::fabs(w) * (std::fabs(c.m) + std::fabs(c.l * g))};
}

/// f'(g) = 3 p g^2 - 2 (a + l^2) g + (2 m l - p), in the structured form.
double fPrime(const EllipticConstants& c, double g) {
  return -c.p * (1.0 - g) * (1.0 + g) - 2.0 * g * (c.a - c.p * g) + 2.0 * c.l * (c.m - c.l * g);
}

/// Root of f in [lo, hi] on which f is monotone with f(lo), f(hi) of opposite signs (or zero).
double bracketRoot(const EllipticConstants& c, double lo, double hi) {
  double flo = fTerms(c, lo).f;
  const double fhi = fTerms(c, hi).f;
  if (flo == 0.0) return lo;
  if (fhi == 0.0) return hi;
  double x = 0.5 * (lo + hi);
  for (int it = 0; it < 300; ++it) {
    const double fx = fTerms(c, x).f;
    if (fx == 0.0) return x;
    if ((fx < 0.0) == (flo < 0.0)) {
      lo = x;
      flo = fx;
    } else {
      hi = x;
    }
    const double d = fPrime(c, x);
    const double mid = 0.5 * (lo + hi);
    double xn = (d != 0.0) ? x - fx / d : mid;
    if (!(xn > lo && xn < hi)) xn = mid;
    if (std::fabs(xn - x) <= 2.0 * kEps * std::max(std::fabs(x), 1e-3) || hi - lo <= 4.0 * kEps) return xn;
    x = xn;
  }
  return x;
}

EllipticCurve fail(EllipticCurve c, const std::string& why) {
  EllipticCurve out;
  out.ok = false;
  out.message = why;
  out.stiffness = c.stiffness;
  if (std::isfinite(c.constants.a) && std::isfinite(c.constants.l) && std::isfinite(c.constants.m) &&
      std::isfinite(c.constants.p))
    out.constants = c.constants;
  return out;
}

std::string fmt(const EllipticConstants& c) {
  std::ostringstream os;
  os.precision(17);
  os << "(a, l, m, p) = (" << c.a << ", " << c.l << ", " << c.m << ", " << c.p << ")";
  return os.str();
}

}  // namespace

double ellipticF(const EllipticConstants& c, double g) { return fTerms(c, g).f; }

void ellipticHalves(EllipticCurve* c) { detail::curveHalves(c); }

EllipticCurve buildEllipticCurve(const Stiffness& k, const EllipticConstants& c, const EllipticRootData& rd,
                                 bool halves) {
  EllipticCurve cv;
  cv.stiffness = k;
  cv.constants = c;
  switch (detail::curveNumbers(&cv, k, c, rd, halves)) {
    case detail::kCurveOk:
      break;
    case detail::kDegenerateRoots:
      return fail(cv, "degenerate roots (g3 = g1): " + fmt(c));
    case detail::kZeroBaseRadius:
      return fail(cv, "degenerate: a - p g1 = 0 (zero radius at the base); " + fmt(c));
    case detail::kIntegralsOutOfRange:
      return fail(cv, "elliptic integrals out of range for " + fmt(c));
    case detail::kOutOfDoubleRange:
      return fail(cv, "constants out of double range for " + fmt(c));
  }
  cv.roots = {cv.g1, cv.g2, cv.g3};
  std::sort(cv.roots.begin(), cv.roots.end());
  cv.ok = true;
  return cv;
}

namespace {

/// The roots of f and their stable differences (prepareElliptic).
struct EllipticRoots {
  bool is_helix = false;  ///< a double root g1 = g2 within rounding
  double g1 = 0.0, g2 = 0.0, g3 = 0.0, dg = 0.0, g31 = 0.0, g32 = 0.0;  ///< g2 - g1, g3 - g1, g3 - g2
  double om1 = 0.0, op1 = 0.0, om2 = 0.0, op2 = 0.0;                    ///< 1 -+ g1, 1 -+ g2
};

/// prepareElliptic's roots g1, g2, g3 and the stable differences (1 -+ g_i, g_j - g_i) they feed, from the local
/// maximum @p gmax of f and the sum @p S = g1 + g2 + g3; @p double_root: f(gmax) is zero within rounding (the helix).
EllipticRoots ellipticRoots(const EllipticConstants& c, double gmax, double S, bool double_root) {
  const double p = c.p, a = c.a, l = c.l, m = c.m;
  const double e = p > 0.0 ? 1.0 : -1.0;  // the end of [-1, 1] beyond which g3 lies
  EllipticRoots r;
  double &g1 = r.g1, &g2 = r.g2, &g3 = r.g3, &dg = r.dg, &g31 = r.g31, &g32 = r.g32;
  double &om1 = r.om1, &op1 = r.op1, &om2 = r.om2, &op2 = r.op2;
  // Helix: a double root within rounding. Its centre g0 (critical point) is well conditioned.
  auto helixRoots = [&] {
    r.is_helix = true;
    g1 = g2 = gmax;
    g3 = S - 2.0 * gmax;
    dg = 0.0;
    g31 = g32 = g3 - gmax;
    om1 = om2 = 1.0 - gmax;
    op1 = op2 = 1.0 + gmax;
  };
  if (double_root) {
    helixRoots();
  } else {
    // g1: the turning point on the far side of the maximum from e; f is monotone on its bracket.
    g1 = p > 0.0 ? bracketRoot(c, -1.0, gmax) : bracketRoot(c, gmax, 1.0);
    om1 = 1.0 - g1;
    op1 = 1.0 + g1;
    double x2 = 0.0, x3 = 0.0;
    for (int pass = 0; pass < 2; ++pass) {
      // Deflate: (g - g2)(g - g3) in x = g - e: x^2 - Bx x + Cx, with
      // Cx = (e - g2)(e - g3) = f(e)/(p (e - g1)) = -(m - e l)^2/(p (e - g1)) <= 0 (full relative precision).
      const double eg1 = p > 0.0 ? om1 : -op1;
      const double Cx = -sqr(m - e * l) / (p * eg1);
      const double Bx = static_cast<double>(((long double)a + (long double)l * l - (long double)p * ((long double)g1 + 2.0L * e)) / p);  // x2 + x3
      const double sq = std::sqrt(Bx * Bx - 4.0 * Cx);
      const double qx = 0.5 * (Bx + (Bx >= 0.0 ? sq : -sq));
      double xa = qx, xb = (qx != 0.0) ? Cx / qx : 0.0;
      // p > 0: x2 = g2 - 1 <= 0 <= x3 = g3 - 1;  p < 0: x2 = g2 + 1 >= 0 >= x3 = g3 + 1.
      x2 = p > 0.0 ? std::min(xa, xb) : std::max(xa, xb);
      x3 = p > 0.0 ? std::max(xa, xb) : std::min(xa, xb);
      if (pass == 1) break;
      // Refine g1 near -e from f(-e) = -(m + e l)^2 = p (-e - g1)(-e - g2)(-e - g3) (relative precision).
      const double far1 = p > 0.0 ? op1 : om1;  // distance of g1 from -e
      if (far1 < 0.25) {
        const double d2 = 2.0 + e * x2, d3 = 2.0 + e * x3;  // |-e - g2|, |-e - g3| (signed: d3 may be < 0 ... )
        // (-e - g2) = -e(2 + e x2),  (-e - g3) = -e(2 + e x3)
        const double prod = p * d2 * d3;  // p (-e - g2)(-e - g3)
        if (prod != 0.0) {
          const double dist = sqr(m + e * l) / std::fabs(prod);  // |g1 + e|
          if (dist < 0.5) {
            if (p > 0.0) {
              op1 = dist;
              g1 = -1.0 + dist;
              om1 = 2.0 - dist;
            } else {
              om1 = dist;
              g1 = 1.0 - dist;
              op1 = 2.0 - dist;
            }
          }
        }
      } else {
        break;
      }
    }
    g2 = e + x2;
    g3 = e + x3;
    g32 = x3 - x2;  // opposite signs: no cancellation
    if (p > 0.0) {
      om2 = -x2;
      op2 = 2.0 + x2;
      g31 = x3 + om1;
      dg = x2 + om1;
    } else {
      op2 = x2;
      om2 = 2.0 - x2;
      g31 = x3 - op1;
      dg = x2 - op1;
    }
    if (!(dg * p > 0.0)) helixRoots();  // the split is below what double precision resolves: the helix
  }
  return r;
}

/// prepareElliptic's root data of the roots @p r: a - p g_i, m - l g_i and p m - l a in their stable forms.
EllipticRootData ellipticRootData(const EllipticConstants& c, const EllipticRoots& r) {
  const double p = c.p, a = c.a, l = c.l, m = c.m;
  const double e = p > 0.0 ? 1.0 : -1.0;  // the end of [-1, 1] beyond which g3 lies
  const double g1 = r.g1, g2 = r.g2, g3 = r.g3, dg = r.dg, g31 = r.g31, g32 = r.g32;
  const double om1 = r.om1, op1 = r.op1, om2 = r.om2, op2 = r.op2;
  EllipticRootData rd;
  rd.is_helix = r.is_helix;
  rd.g1 = g1;
  rd.g2 = g2;
  rd.g3 = g3;
  rd.dg = dg;
  rd.g31 = g31;
  rd.g32 = g32;
  rd.om1 = om1;
  rd.op1 = op1;
  rd.om2 = om2;
  rd.op2 = op2;
  rd.lpm = l + m;
  rd.lmm = l - m;
  // a - p g2 and m - l g2 relative to e (g2 - e = -+(1 -+ g2) exactly), the better-determined of the two.
  apgAndW(p, l, a - p * e, m - e * l, p > 0.0 ? -om2 : op2, om2, op2, &rd.apg2, &rd.w2);
  rd.apg1 = rd.apg2 + p * dg;
  // m - l g1 relative to -e, or from f(g1) = 0 when it cancels.
  const double y1 = p > 0.0 ? op1 : -om1;  // g1 + e
  rd.w1 = (m + e * l) - l * y1;
  if (std::fabs(rd.w1) < 0.25 * (std::fabs(m + e * l) + std::fabs(l * y1)))
    rd.w1 = std::copysign(std::sqrt(std::max(0.0, rd.apg1 * om1 * op1)), rd.w1 != 0.0 ? rd.w1 : 1.0);
  // p m - l a = p w_i - l (a - p g_i) for either turning point: the one with the smaller terms.
  const double c1_ = p * rd.w1 - l * rd.apg1, c2_ = p * rd.w2 - l * rd.apg2;
  rd.pm_la = (std::fabs(p * rd.w1) + std::fabs(l * rd.apg1) < std::fabs(p * rd.w2) + std::fabs(l * rd.apg2)) ? c1_ : c2_;
  return rd;
}

}  // namespace

EllipticCurve prepareElliptic(const Stiffness& k, const EllipticConstants& c) {
  EllipticCurve cv;
  cv.stiffness = k;
  cv.constants = c;
  if (!(std::isfinite(c.a) && std::isfinite(c.l) && std::isfinite(c.m) && std::isfinite(c.p)))
    return fail(cv, "constants are not finite (NaN or Inf): " + fmt(c));
  if (!(std::isfinite(k.A) && k.A > 0.0 && std::isfinite(k.C) && k.C > 0.0))
    return fail(cv, "invalid stiffness: A and C must be finite and > 0");
  if (c.p == 0.0)
    return fail(cv, "p = 0 (no axial force): the elliptic solution needs a force along the zeta axis; " + fmt(c));
  // Range: every product of f (a p, l^2, m^2, (a + l^2)^2, ...) must stay finite and normal, and the fuzzer found
  // NaN orientations for |p| ~ 1e-67. Any physical rod is far inside (|l|, |m| ~ 1e-19..1e35 1/m, |p| ~
  // 1e-16..1e38 1/m^2, A ~ 5e-32..5e6 N m^2 over docs/stability.md's range).
  auto inRange = [](double x, double lim) { return x == 0.0 || (std::fabs(x) <= lim && std::fabs(x) >= 1.0 / lim); };
  if (!(inRange(c.l, 1e50) && inRange(c.m, 1e50) && inRange(c.p, 1e50) && inRange(c.a, 1e100) &&
        inRange(k.A, 1e50) && inRange(k.C, 1e50)))
    return fail(cv, "constants or stiffnesses out of the supported range (|l|, |m|, |p| in [1e-50, 1e50], |a| in "
                    "[1e-100, 1e100], A, C in [1e-50, 1e50]): " + fmt(c));
  const double p = c.p, a = c.a, l = c.l, m = c.m;

  // Local maximum of the cubic f (leading coefficient p): critical points of 3p g^2 - 2B g + Cc.
  const double B = a + l * l, Cc = 2.0 * m * l - p;
  double disc = B * B - 3.0 * p * Cc;
  if (!(disc > 0.0)) disc = 0.0;
  const double q = B + std::copysign(std::sqrt(disc), B);
  double c1 = B / (3.0 * p), c2 = c1;
  if (q != 0.0) {
    c1 = q / (3.0 * p);
    c2 = Cc / q;
  }
  const double cmin_ = std::min(c1, c2), cmax_ = std::max(c1, c2);
  const double gmax = p > 0.0 ? cmin_ : cmax_;   // local max of f
  const double gmin = p > 0.0 ? cmax_ : cmin_;   // local min of f
  if (!(gmax > -1.0 && gmax < 1.0))
    return fail(cv, "no oscillation: f(g) < 0 on all of (-1, 1) (its local maximum lies outside); " + fmt(c));
  const FValue fm = fTerms(c, gmax);
  const double noise = 16.0 * kEps * fm.mag;
  if (fm.f < -noise)
    return fail(cv, "no oscillation: f(g) = (a - p g)(1 - g^2) - (m - l g)^2 < 0 on all of [-1, 1]; " + fmt(c));

  // Roots and the stable differences (1 -+ g_i, g_j - g_i) they feed.
  const double S = B / p;  // g1 + g2 + g3
  const EllipticRoots r = ellipticRoots(c, gmax, S, fm.f <= noise);
  cv.is_helix = r.is_helix;
  (void)gmin;
  (void)gmin;
  if (!(p * r.g31 > 0.0)) return fail(cv, "degenerate roots (g3 = g1): " + fmt(c));
  return buildEllipticCurve(k, c, ellipticRootData(c, r));
}

namespace {

using Cubic = detail::CubicT<double>;

/// The root of P in [lo, hi] where P is monotone with P(lo) = flo, P(hi) = fhi of opposite signs (or zero); the
/// endpoint values are given (they are exact data), only interior points are evaluated. Newton inside the bracket,
/// bisection when Newton leaves it.
double bracketCubic(const Cubic& P, double lo, double hi, double flo, double fhi, double start = NAN) {
  if (flo == 0.0) return lo;
  if (fhi == 0.0) return hi;
  if (!(hi > lo)) return lo;
  const bool rising = flo < 0.0;
  // First point: the caller's guess, else regula falsi (the root is often next to an end: a base near a turning
  // point, a root near a pole), kept away from the ends.
  double x = start;
  if (!(x > lo && x < hi)) {
    const double w = flo / (flo - fhi);
    x = lo + std::min(0.99, std::max(0.01, w)) * (hi - lo);
  }
  for (int it = 0; it < 200; ++it) {
    const double fx = P.val(x);
    if (fx == 0.0) return x;
    if ((fx < 0.0) == rising) lo = x; else hi = x;
    const double d = P.der(x);
    double xn = d != 0.0 ? x - fx / d : 0.5 * (lo + hi);
    if (!(xn > lo && xn < hi)) xn = 0.5 * (lo + hi);
    if (std::fabs(xn - x) <= 2.0 * kEps * std::fabs(x) || hi - lo <= 2.0 * kEps * std::max(std::fabs(lo), std::fabs(hi)))
      return xn;
    x = xn;
  }
  return x;
}

/// prepareEllipticThrough's step 1: the three roots as offsets @p x from g0, in monotone brackets of P0:
/// r1 <= xa <= r2 <= xb <= r3 (p > 0), and the base lies in [r1, r2] (f(g0) >= 0, f(+-1) <= 0). True: the helix
/// through the base (a double root there, x1 = x2 = 0).
bool bracketedRoots(const EllipticBasePoint& b, const Cubic* P, double x[3]) {
  const double p = b.p, l = b.l, g0 = b.g0, om0 = b.om0, op0 = b.op0, mu2 = b.mu2, w0 = b.w0, gp = b.gp;
  const Cubic& Q = P[0];
  double disc = Q.c2 * Q.c2 - 3.0 * p * Q.c1;
  if (!(disc > 0.0)) disc = 0.0;
  const double qq = -(Q.c2 + std::copysign(std::sqrt(disc), Q.c2));
  double xa = qq / (3.0 * p), xb = qq != 0.0 ? Q.c1 / qq : xa;
  if (xa > xb) std::swap(xa, xb);
  double& x1 = x[0];
  double& x2 = x[1];
  double& x3 = x[2];
  bool helix = false;
  // A double root at the base within the rounding of its data (f(g0) = g'(0)^2 and f'(g0)): the helix through it.
  const double gp_noise = 8.0 * kEps * std::sqrt(l * l + mu2);
  const double c1_noise = 16.0 * kEps * (p * om0 * op0 + 2.0 * std::fabs(g0) * mu2 + 2.0 * std::fabs(l * w0));
  if ((Q.c0 == 0.0 && Q.c1 == 0.0) || (std::fabs(gp) <= gp_noise && std::fabs(Q.c1) <= c1_noise)) {
    helix = true;
    x1 = x2 = 0.0;
    x3 = -Q.c2 / p;
  } else {
    if (Q.c0 == 0.0 && Q.c1 > 0.0) {
      x1 = 0.0;
    } else {
      const double hi = std::min(0.0, xa);
      x1 = bracketCubic(Q, -op0, hi, P[1].c0, hi == 0.0 ? Q.c0 : std::max(0.0, Q.val(hi)));
    }
    if (Q.c0 == 0.0 && Q.c1 < 0.0) {
      x2 = 0.0;
    } else {
      const double lo = std::max(0.0, xa), hi = std::max(lo, std::min(om0, xb));
      x2 = bracketCubic(Q, lo, hi, lo == 0.0 ? Q.c0 : std::max(0.0, Q.val(lo)),
                        hi == om0 ? P[2].c0 : std::min(0.0, Q.val(hi)));
    }
    double lo3 = std::max({om0, xb, x2});
    double f3 = lo3 == om0 ? P[2].c0 : std::min(0.0, Q.val(lo3));
    // The sum of the roots, -c2/p, gives x3 up to the rounding of the cancellation; Newton in a bracket polishes it.
    const double guess = -Q.c2 / p - x1 - x2;
    double step = std::max({1e-3 * std::fabs(lo3), 2.0 * (guess - lo3), 1e-300});
    double hi3 = lo3 + step;
    for (int it = 0; it < 2100 && !(Q.val(hi3) > 0.0); ++it) hi3 = lo3 + (step *= 2.0);
    x3 = bracketCubic(Q, lo3, hi3, f3, Q.val(hi3), guess);
  }
  return helix;
}

/// prepareEllipticThrough's step 2: each root relative to its nearest anchor (@p A[i], offset @p y[i]); a pair at
/// one anchor from that anchor's c0, c1 and the third root (y_a y_b = -c0/(p y_f), y_a + y_b = (c1/p - y_a y_b)/y_f),
/// a single one polished by Newton there.
void anchoredRoots(const EllipticBasePoint& b, const detail::Anchors<EllipticBasePoint>& an, bool helix,
                   const double xs[3], int A[3], double y[3]) {
  const Cubic* P = an.P;
  const double* off = an.off;
  const double p = b.p, om0 = b.om0, op0 = b.op0;
  auto anchorDiff = [&](int i, int j) { return an.diff(i, j); };
  for (int i = 0; i < 3; ++i) {
    const double d0 = std::fabs(xs[i]), d1 = std::fabs(xs[i] + op0), d2 = std::fabs(xs[i] - om0);
    A[i] = (d0 <= d1 && d0 <= d2) ? 0 : (d1 <= d2 ? 1 : 2);
    y[i] = xs[i] - off[A[i]];
  }
  if (helix) A[0] = A[1] = 0, y[0] = y[1] = 0.0;
  for (int an = 0; an < 3 && !helix; ++an) {
    int idx[3], cnt = 0;
    for (int i = 0; i < 3; ++i)
      if (A[i] == an) idx[cnt++] = i;
    const Cubic& Pa = P[an];
    if (cnt == 1) {
      double& yi = y[idx[0]];
      if (Pa.c0 == 0.0) {
        yi = 0.0;
      } else if (an != 0) {
        for (int it = 0; it < 6; ++it) {
          const double d = Pa.der(yi);
          if (d == 0.0) break;
          const double st = Pa.val(yi) / d;
          yi -= st;
          if (std::fabs(st) <= kEps * std::fabs(yi)) break;
        }
      }
    } else if (cnt == 2) {
      const int f = 3 - idx[0] - idx[1];
      const double yf = anchorDiff(A[f], an) + y[f];
      if (yf != 0.0) {
        const double pr = -Pa.c0 / (p * yf);
        const double sm = (Pa.c1 / p - pr) / yf;
        const double dq = std::max(0.0, sm * sm - 4.0 * pr);
        const double q = 0.5 * (sm + std::copysign(std::sqrt(dq), sm));
        double ya = q, yb = q != 0.0 ? pr / q : 0.0;
        if (ya > yb) std::swap(ya, yb);
        y[idx[0]] = ya;  // idx ascending, roots ascending
        y[idx[1]] = yb;
      }
    }
  }
}

}  // namespace

EllipticThrough prepareEllipticThrough(const Stiffness& k, const EllipticBasePoint& b) {
  return detail::prepareThrough(k, b, nullptr);
}

EllipticThrough detail::prepareThrough(const Stiffness& k, const EllipticBasePoint& b, AnchoredRoots<double>* roots,
                                       bool roots_only) {
  EllipticThrough out;
  const double p = b.p, l = b.l, m = b.m, g0 = b.g0, om0 = b.om0, op0 = b.op0, mu2 = b.mu2, w0 = b.w0, gp = b.gp;
  EllipticConstants c{mu2 + p * g0, l, m, p};
  out.curve.stiffness = k;
  for (double x : {p, l, m, g0, om0, op0, mu2, w0, gp, b.lpm, b.lmm})
    if (!std::isfinite(x)) {
      out.curve = fail(out.curve, "base point not finite (NaN or Inf)");
      return out;
    }
  if (!(p > 0.0)) {
    out.curve = fail(out.curve, "prepareEllipticThrough needs p > 0 (the force along +k)");
    return out;
  }
  if (!(std::isfinite(k.A) && k.A > 0.0 && std::isfinite(k.C) && k.C > 0.0)) {
    out.curve = fail(out.curve, "invalid stiffness: A and C must be finite and > 0");
    return out;
  }
  auto inRange = [](double x, double lim) { return x == 0.0 || (std::fabs(x) <= lim && std::fabs(x) >= 1.0 / lim); };
  if (!(inRange(l, 1e50) && inRange(m, 1e50) && inRange(p, 1e50) && inRange(c.a, 1e100) && inRange(mu2, 1e100) &&
        inRange(k.A, 1e50) && inRange(k.C, 1e50))) {
    out.curve = fail(out.curve, "constants or stiffnesses out of the supported range: " + fmt(c));
    return out;
  }
  // Taylor coefficients of f about the anchors g0, -1, +1 (index 0, 1, 2), every one from exact data.
  const detail::Anchors<EllipticBasePoint> an(b);
  const Cubic* P = an.P;
  const double* off = an.off;

  // 1. The three roots as offsets x from g0 (bracketedRoots).
  double xs[3];
  const bool helix = bracketedRoots(b, P, xs);

  // 2. Each root relative to its nearest anchor (anchoredRoots).
  int A[3];
  double y[3];
  anchoredRoots(b, an, helix, xs, A, y);
  auto x = [&](int i) { return off[A[i]] + y[i]; };  // g_i - g0
  if (!helix && !(x(0) <= 0.0 && x(1) >= 0.0)) {
    // Refinement moved a root across the base (it can only be by rounding): keep the bracketed values.
    for (int i = 0; i < 3; ++i) A[i] = 0, y[i] = xs[i];
  }

  // 3. Root data.
  detail::AnchoredRoots<double> ar;
  ar.helix = helix;
  for (int i = 0; i < 3; ++i) ar.A[i] = A[i], ar.y[i] = y[i];
  if (roots) *roots = ar;
  if (roots_only) {
    out.curve.ok = true;
    return out;
  }
  const EllipticRootData rd = detail::rootDataOf(b, an, ar);
  out.curve = buildEllipticCurve(k, c, rd, false);
  if (!out.curve.ok) return out;
  // 4. The phase of the base from root differences: sn^2 = (g0 - g1)/(g2 - g1), cn^2 = (g2 - g0)/(g2 - g1).
  if (!out.curve.is_helix) {
    out.u0 = detail::basePhase(b, an, ar);
    if (!std::isfinite(out.u0)) {
      out.curve = fail(out.curve, "the base sits at the saddle of a homoclinic orbit: phase not finite " + fmt(c));
      return out;
    }
  }
  return out;
}

EllipticPhasePoint evaluatePhase(const EllipticCurve& cv, double u) { return detail::phaseAt(cv, u); }

Vec3 ellipticDisplacement(const EllipticCurve& cv, const EllipticPhasePoint& a, const EllipticPhasePoint& b) {
  return detail::displacementOf(cv, a, b);
}

Vec3 ellipticMoment(const EllipticCurve& cv, const EllipticPhasePoint& q) {
  return cv.axial_moment * Vec3::UnitZ() + cv.force * q.rho * Vec3(-std::sin(q.psi), std::cos(q.psi), 0.0);
}

EllipticPoint evaluateAt(const EllipticCurve& cv, double s) {
  EllipticPoint pt;
  if (!cv.ok || !std::isfinite(s)) return pt;  // zeros, never NaN
  const EllipticPhasePoint q = evaluatePhase(cv, cv.lambda * s);
  if (!q.ok) return EllipticPoint{};
  pt.s = s;
  // The base point u = 0: psi = zeta = 0, rho = rho_max, cn^2 = 1.
  EllipticPhasePoint base;
  base.ok = true;
  base.rho = cv.rho_max;
  base.apg = cv.apg1;
  base.cn2 = 1.0;
  pt.position = ellipticDisplacement(cv, base, q);
  pt.orientation = q.frame;
  pt.tangent = q.frame * Vec3::UnitX();
  pt.cos_theta = q.g;
  pt.sin_theta = std::sqrt(q.om * q.op);
  pt.theta = std::atan2(pt.sin_theta, pt.cos_theta);
  pt.dcos_theta = q.dcos;
  pt.rho = std::fabs(q.rho);
  pt.psi = q.rho < 0.0 ? q.psi + kPi : q.psi;
  pt.zeta = q.zeta;
  // Euler angles with theta in [0, pi] (a negative half-angle is a turn of 2 pi in phi +- spin).
  const double sum = q.ch < 0.0 ? q.sum + 2.0 * kPi : q.sum, diff = q.sh < 0.0 ? q.diff + 2.0 * kPi : q.diff;
  pt.phi = 0.5 * (sum + diff);
  pt.spin = 0.5 * (sum - diff);
  pt.moment = ellipticMoment(cv, q);
  return pt;
}

EllipticConfiguration solveConstants(const Stiffness& k, double L, const EllipticConstants& c, std::size_t samples) {
  EllipticConfiguration out;
  if (!(std::isfinite(L) && L > 0.0)) {
    out.message = "invalid length: L must be finite and > 0";
    return out;
  }
  out.curve = prepareElliptic(k, c);
  if (!out.curve.ok) {
    out.message = out.curve.message;
    return out;
  }
  if (!(out.curve.lambda * L <= kMaxPhase)) {
    out.curve = EllipticCurve{};
    out.message = "length beyond double resolution of the phase (lambda L > 1e15)";
    return out;
  }
  const EllipticCurve& cv = out.curve;
  out.length = L;
  out.roots = cv.roots;
  out.k2 = cv.k2;
  out.lambda = cv.lambda;
  out.period = cv.period;
  const std::size_t n = std::max<std::size_t>(samples, 2);
  out.s.resize(n);
  out.position.resize(n);
  out.orientation.resize(n);
  out.theta.resize(n);
  out.rho.resize(n);
  out.psi.resize(n);
  out.zeta.resize(n);
  double res = 0.0;
  const double sp = c.p > 0.0 ? 1.0 : -1.0;
  EllipticPoint pt;
  bool nonfinite = false;
  for (std::size_t i = 0; i < n; ++i) {
    const double s = (i + 1 == n) ? L : L * static_cast<double>(i) / static_cast<double>(n - 1);
    pt = evaluateAt(cv, s);
    out.s[i] = s;
    out.position[i] = pt.position;
    out.orientation[i] = pt.orientation;
    out.theta[i] = pt.theta;
    out.rho[i] = pt.rho;
    out.psi[i] = pt.psi;
    out.zeta[i] = pt.zeta;
    // Residuals: (dg/ds)^2 = f(g); tangent from phi = tangent from (rho', rho psi', zeta').
    const FValue fv = fTerms(c, pt.cos_theta);
    const double r1 = std::fabs(sqr(pt.dcos_theta) - fv.f) / (fv.mag + std::fabs(c.a) + std::fabs(c.p) + 1e-300);
    const double apg = c.a - c.p * pt.cos_theta;
    double r2 = 0.0;
    if (apg > 1e-8 * (std::fabs(c.a) + std::fabs(c.p))) {
      const double inv = 1.0 / std::sqrt(apg);
      const double rho_d = -sp * pt.dcos_theta * inv, rho_psi_d = sp * (c.m - c.l * pt.cos_theta) * inv;
      const double cps = std::cos(pt.psi), sps = std::sin(pt.psi);
      const Vec3 tc(rho_d * cps - rho_psi_d * sps, rho_d * sps + rho_psi_d * cps, pt.cos_theta);
      const Vec3 tq = pt.orientation * Vec3::UnitX();
      r2 = std::max((tc - pt.tangent).norm(), (tq - pt.tangent).norm());
    }
    // A non-finite sample (std::max alone would drop a NaN from the residual) fails the whole configuration.
    const bool finite = pt.position.allFinite() && pt.orientation.coeffs().allFinite() && std::isfinite(pt.psi) &&
                        std::isfinite(pt.theta) && std::isfinite(pt.rho) && std::isfinite(pt.zeta) &&
                        std::isfinite(r1) && std::isfinite(r2);
    if (!finite) {
      nonfinite = true;
      out.position[i] = Vec3::Zero();
      out.orientation[i] = Quat::Identity();
      out.theta[i] = out.rho[i] = out.psi[i] = out.zeta[i] = 0.0;
      continue;
    }
    res = std::max({res, r1, r2});
  }
  if (nonfinite) {
    out.ok = false;
    out.message = "non-finite sample of the closed form (please report the constants): " + fmt(c);
    out.residual = 0.0;
    return out;
  }
  out.residual = res;
  out.axis_point = Vec3(-cv.rho_max, 0.0, 0.0);
  out.tip_force = cv.force * Vec3::UnitZ();
  out.tip_torque = pt.moment;
  out.ok = true;
  return out;
}

}  // namespace helix_rod::core
