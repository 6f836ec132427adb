// Self-contact and energy of configurations: see general.h.
#include "helix_rod/equilibria/general.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "helix_rod/util.h"

namespace helix_rod::core {

SelfContact helixSelfContact(const HelixBranch& b, double d) {
  SelfContact out;
  if (b.status != Status::OK || !(b.radius > 0.0) || !(d > 0.0)) return out;
  const double R = b.radius, st = std::fabs(b.sin_beta), ct = b.cos_beta;
  if (!(st > 0.0)) return out;
  const bool folds = b.curvature * d > 2.0;
  const double dmin = 0.5 * kPi * d * st / R, dmax = b.length * st / R;
  if (!(dmax >= dmin)) {
    out.contact = folds;
    return out;
  }
  const double c = R * ct / st;  // axial advance per radian of psi
  // Squared distance between the points psi and psi + x apart on the helix: f(x) = 2 R^2 (1 - cos x) + c^2 x^2,
  // minimised over x in [dmin, hi] (hi <= dmin + 2 pi: one turn past the separation suffices, f grows beyond).
  // With f1 = f'/2 = R^2 sin x + c^2 x, f2 = f''/2 = R^2 cos x + c^2 and f'''/2 = -R^2 sin x: for x > 0 the only
  // local minima are one per k >= 1 in (x_k, 2 k pi), x_k = 2 k pi - acos(-c^2/R^2), where f2 > 0 and (sin x < 0)
  // f1 is increasing and convex with f1(2 k pi) > 0; none when c^2 >= R^2 (f convex). So the minimum is at an end
  // of the interval or at such a root, found by Newton from 2 k pi (monotone for an increasing convex function).
  auto D2 = [&](double x) {
    const double sh = std::sin(0.5 * x);
    return 4.0 * R * R * sh * sh + c * c * x * x;
  };
  const double hi = std::min(dmax, dmin + 2.0 * kPi);
  double best = std::min(D2(dmin), D2(hi));
  const double q = (c * c) / (R * R);
  if (q < 1.0) {
    const double ac = std::acos(-q);
    for (int k = 1; 2.0 * kPi * k - ac < hi; ++k) {
      const double xk = 2.0 * kPi * k - ac, top = 2.0 * kPi * k;
      if (top <= dmin) continue;
      if (!(R * R * std::sin(xk) + c * c * xk < 0.0)) continue;  // f1(x_k) >= 0: no root, no local minimum
      double x = top;
      for (int it = 0; it < 60; ++it) {
        const double f1 = R * R * std::sin(x) + c * c * x, f2 = R * R * std::cos(x) + c * c;
        if (!(f2 > 0.0)) break;
        const double step = f1 / f2;
        x = std::max(xk, x - step);
        if (std::fabs(step) <= 1e-15 * x) break;
      }
      if (x >= dmin && x <= hi) best = std::min(best, D2(x));
    }
  }
  out.applies = true;
  out.distance = std::sqrt(best);
  out.contact = folds || out.distance < d;
  return out;
}

SelfContact sampledSelfContact(const std::vector<double>& s, const std::vector<Vec3>& positions, double d,
                               double kappa_max) {
  SelfContact out;
  const bool folds = kappa_max * d > 2.0;
  out.contact = folds;
  const std::size_t n = std::min(s.size(), positions.size());
  if (n < 2 || !(d > 0.0)) return out;
  const double sep = 0.5 * kPi * d;
  double best2 = 0.0;
  std::size_t j0 = 0;  // first j with s[j] - s[i] >= sep (monotone in i)
  for (std::size_t i = 0; i < n; ++i) {
    j0 = std::max(j0, i + 1);
    while (j0 < n && s[j0] - s[i] < sep) ++j0;
    for (std::size_t j = j0; j < n; ++j) {
      const double d2 = (positions[j] - positions[i]).squaredNorm();
      if (!out.applies || d2 < best2) best2 = d2;
      out.applies = true;
    }
  }
  if (out.applies) out.distance = std::sqrt(best2);
  out.contact = folds || (out.applies && out.distance < d);
  return out;
}

namespace {

/// Closest points of segments p0 + a u and q0 + b v (a, b in [0, 1]); squared distance, *a, *b.
double segmentDistance2(const Vec3& p0, const Vec3& u, const Vec3& q0, const Vec3& v, double* pa, double* pb) {
  const Vec3 w = p0 - q0;
  const double uu = u.squaredNorm(), vv = v.squaredNorm(), uv = u.dot(v), uw = u.dot(w), vw = v.dot(w);
  const double den = uu * vv - uv * uv;
  double a = 0.0, b = 0.0;
  if (uu <= 0.0 && vv <= 0.0) {
    a = b = 0.0;
  } else if (uu <= 0.0) {
    b = std::clamp(vw / vv, 0.0, 1.0);
  } else if (vv <= 0.0) {
    a = std::clamp(-uw / uu, 0.0, 1.0);
  } else {
    a = den > 1e-14 * uu * vv ? std::clamp((uv * vw - vv * uw) / den, 0.0, 1.0) : 0.0;
    b = (uv * a + vw) / vv;
    if (b < 0.0) {
      b = 0.0;
      a = std::clamp(-uw / uu, 0.0, 1.0);
    } else if (b > 1.0) {
      b = 1.0;
      a = std::clamp((uv - uw) / uu, 0.0, 1.0);
    }
  }
  *pa = a;
  *pb = b;
  return (w + a * u - b * v).squaredNorm();
}

/// Minimum of f over [lo, hi] by golden section (unimodal near the minimum).
template <class F>
double goldenMin(F f, double lo, double hi, int iterations, double* x_out) {
  const double g = 0.6180339887498949;
  double a = lo, b = hi, c = b - g * (b - a), d = a + g * (b - a);
  double fc = f(c), fd = f(d);
  for (int i = 0; i < iterations; ++i) {
    if (fc < fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - g * (b - a);
      fc = f(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + g * (b - a);
      fd = f(d);
    }
  }
  *x_out = fc < fd ? c : d;
  return std::min(fc, fd);
}

}  // namespace

SelfContact curveSelfContact(const std::vector<double>& s, const std::vector<Vec3>& positions, double d,
                             double kappa_max, const std::function<Vec3(double)>& curve) {
  SelfContact out;
  out.contact = kappa_max * d > 2.0;
  const std::size_t n = std::min(s.size(), positions.size());
  if (n < 2 || !(d > 0.0) || !curve) return out;
  const double sep = 0.5 * kPi * d;
  const std::size_t m = n - 1;  // segments
  double hmax = 0.0;
  for (std::size_t i = 0; i < m; ++i) hmax = std::max(hmax, s[i + 1] - s[i]);
  // Runs of kRun segments with a bounding sphere of their points.
  constexpr std::size_t kRun = 16;
  const std::size_t runs = (m + kRun - 1) / kRun;
  std::vector<Vec3> centre(runs);
  std::vector<double> radius(runs, 0.0);
  for (std::size_t k = 0; k < runs; ++k) {
    const std::size_t b = k * kRun, e = std::min(m, b + kRun);
    Vec3 c = Vec3::Zero();
    for (std::size_t i = b; i <= e; ++i) c += positions[i];
    c /= double(e - b + 1);
    double r = 0.0;
    for (std::size_t i = b; i <= e; ++i) r = std::max(r, (positions[i] - c).norm());
    centre[k] = c;
    radius[k] = r;
  }
  // Admissible parts of segment pair (i, j), j > i: the parts of i and j whose points are >= sep apart along the rod
  // from every point of the other segment (two sub-rectangles of the admissible set).
  struct Candidate {
    double d2;
    std::size_t i, j;
  };
  std::vector<Candidate> cands;
  double best2 = std::numeric_limits<double>::infinity();
  auto pairDistance = [&](std::size_t i, std::size_t j) {
    const double hi = s[i + 1] - s[i], hj = s[j + 1] - s[j];
    if (s[j + 1] - s[i] < sep) return std::numeric_limits<double>::infinity();
    const Vec3 u = positions[i + 1] - positions[i], v = positions[j + 1] - positions[j];
    double a, b, r2 = std::numeric_limits<double>::infinity();
    if (s[j] - s[i + 1] >= sep) return segmentDistance2(positions[i], u, positions[j], v, &a, &b);
    // Part of i wholly beyond sep from j: a in [0, amax]; part of j: b in [bmin, 1].
    const double amax = hi > 0.0 ? (s[j] - sep - s[i]) / hi : -1.0;
    const double bmin = hj > 0.0 ? (s[i + 1] + sep - s[j]) / hj : 2.0;
    if (amax > 0.0) r2 = std::min(r2, segmentDistance2(positions[i], std::min(1.0, amax) * u, positions[j], v, &a, &b));
    if (bmin < 1.0) {
      const double b0 = std::max(0.0, bmin);
      r2 = std::min(r2, segmentDistance2(positions[i], u, positions[j] + b0 * v, (1.0 - b0) * v, &a, &b));
    }
    return r2;
  };
  // Chord deviation of the polyline from the curve: the polyline distance is within 2 dev of the curve's.
  const double dev = 0.125 * kappa_max * hmax * hmax + 1e-12 * (s[n - 1] - s[0]);
  for (std::size_t I = 0; I < runs; ++I)
    for (std::size_t J = I; J < runs; ++J) {
      const std::size_t ib = I * kRun, ie = std::min(m, ib + kRun), jb = J * kRun, je = std::min(m, jb + kRun);
      if (s[je] - s[ib] < sep) continue;
      const double lb = (centre[I] - centre[J]).norm() - radius[I] - radius[J];
      if (lb > std::sqrt(best2) + 2.0 * dev) continue;
      for (std::size_t i = ib; i < ie; ++i)
        for (std::size_t j = std::max(jb, i + 1); j < je; ++j) {
          const double r2 = pairDistance(i, j);
          if (!std::isfinite(r2)) continue;
          out.applies = true;
          if (r2 < best2) best2 = r2;
          const double keep = std::sqrt(best2) + 2.0 * dev;
          if (r2 <= keep * keep) cands.push_back(Candidate{r2, i, j});
        }
    }
  if (!out.applies) return out;
  out.distance = std::sqrt(best2);
  // Where the polyline cannot decide (its distance within 2 dev of d), the curve itself: the closest pairs refined.
  if (std::fabs(out.distance - d) <= 2.0 * dev) {
    const double keep = out.distance + 2.0 * dev;
    std::sort(cands.begin(), cands.end(), [](const Candidate& x, const Candidate& y) { return x.d2 < y.d2; });
    double best = std::numeric_limits<double>::infinity();
    std::size_t refined = 0;
    for (const Candidate& c : cands) {
      if (std::sqrt(c.d2) > keep || refined >= 4) break;
      ++refined;
      const double a_lo = s[c.i > 0 ? c.i - 1 : 0], a_hi = s[std::min(m, c.i + 2)];
      const double b_lo = s[c.j > 0 ? c.j - 1 : 0], b_hi = s[std::min(m, c.j + 2)];
      double a = std::min(0.5 * (s[c.i] + s[c.i + 1]), s[c.j + 1] - sep), b = std::max(0.5 * (s[c.j] + s[c.j + 1]), a + sep);
      double f = (curve(a) - curve(b)).squaredNorm();
      for (int round = 0; round < 4; ++round) {
        const double ah = std::min(a_hi, b - sep);
        if (ah > a_lo) {
          const Vec3 pb = curve(b);
          double x;
          const double fa = goldenMin([&](double t) { return (curve(t) - pb).squaredNorm(); }, a_lo, ah, 32, &x);
          if (fa < f) f = fa, a = x;
        }
        const double bl = std::max(b_lo, a + sep);
        if (b_hi > bl) {
          const Vec3 pa = curve(a);
          double x;
          const double fb = goldenMin([&](double t) { return (curve(t) - pa).squaredNorm(); }, bl, b_hi, 32, &x);
          if (fb < f) f = fb, b = x;
        }
      }
      best = std::min(best, std::sqrt(f));
    }
    if (std::isfinite(best)) out.distance = best;
  }
  out.contact = out.contact || out.distance < d;
  return out;
}

double maxCurvature(const EllipticCurve& c) {
  if (!c.ok) return 0.0;
  const EllipticConstants& k = c.constants;
  const double base = k.a - k.m * k.m + k.l * k.l;
  // Linear in g: the maximum is at an end of [g1, g2].
  const double v = std::max(base - k.p * c.g1, base - k.p * c.g2);
  return std::sqrt(std::max(0.0, v));
}

double elasticEnergy(const EllipticConfiguration& cf) {
  if (!cf.ok || cf.zeta.empty()) return 0.0;
  const EllipticCurve& c = cf.curve;
  const EllipticConstants& k = c.constants;
  const double A = c.stiffness.A, C = c.stiffness.C, L = cf.length;
  const double bend = 0.5 * A * ((k.a - k.m * k.m + k.l * k.l) * L - k.p * cf.zeta.back());
  return std::max(0.0, bend) + 0.5 * C * c.twist_rate * c.twist_rate * L;
}

}  // namespace helix_rod::core
