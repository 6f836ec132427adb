/**
 * @file stability_reference.h
 * @brief Extended-precision (long double, 64-bit mantissa, eps = 2^-63) reference for solveWrench and solveAxial,
 *        and the comparison of a double Solution against it (docs/stability.md). Header-only, test use.
 *
 * The reference takes the same double inputs (converted exactly), forms F x M exactly (fma), isolates every root
 * of the quartic in sigma = sin(beta) between the critical points of P (physics.md §4), bisects each to long-double
 * precision and polishes it in the angle; the axial problem is solved for u = 1 - cos(theta) (or v = 1 + cos)
 * by bisection. Differences are measured relative to each quantity's natural scale:
 *   sin(beta), cos(beta), R: relative to themselves;  u3: relative to |M| / C;  tip position: relative to L.
 * A branch passes when its worst difference is at most max(1e-12, condition * 2^-52).
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "helix_rod/equilibria/helix.h"

namespace helix_rod::core {
namespace stability {

using LD = long double;
using VL = Eigen::Matrix<LD, 3, 1>;

constexpr double kEpsD = std::numeric_limits<double>::epsilon();
constexpr LD kEpsL = std::numeric_limits<LD>::epsilon();

// Products of two doubles are exact in __float128 (113-bit mantissa >= 106), so cross and dot products of the
// double inputs are formed there with a single relative rounding of 2^-113 in each component / the sum.
using Q128 = __float128;
inline LD diffOfProducts(double a, double b, double c, double d) {
  return static_cast<LD>(static_cast<Q128>(a) * b - static_cast<Q128>(c) * d);
}
inline VL exactCross(const Vec3& u, const Vec3& v) {
  return VL(diffOfProducts(u.y(), v.z(), u.z(), v.y()), diffOfProducts(u.z(), v.x(), u.x(), v.z()),
            diffOfProducts(u.x(), v.y(), u.y(), v.x()));
}
inline LD exactDot(const Vec3& u, const Vec3& v) {
  return static_cast<LD>(static_cast<Q128>(u.x()) * v.x() + static_cast<Q128>(u.y()) * v.y() +
                         static_cast<Q128>(u.z()) * v.z());
}

/// One reference branch.
struct RefBranch {
  LD s = 0, c = 1;  // sin(beta), cos(beta)
  LD R = 0;         // radius [m]
  LD u3 = 0;        // twist rate [rad/m]
  VL tip = VL::Zero();  // r(L) - r(0) [m]
};

/// Tip position of a helix with tip frame (k, e_rho, e_psi), angle (s, c), radius R, rotation rate w = s / R.
inline VL refTip(const VL& k, const VL& e_rho, const VL& e_psi, LD s, LD c, LD R, LD L) {
  VL d0 = -L * c * k;  // r(0) - r(L)
  if (R > 0) {
    const LD phi = -(s / R) * L;
    const LD half = std::sin(phi / 2);
    d0 += R * (-2 * half * half * e_rho + std::sin(phi) * e_psi);
  }
  return -d0;
}

/// Quartic P(s) = s^2 ((Z s - Y)^2 + X^2) - X^2 and h = X c + Z s^2 - Y s in long double.
struct RefQuartic {
  LD X, Y, Z;
  LD P(LD s) const { return s * s * ((Z * s - Y) * (Z * s - Y) + X * X) - X * X; }
  LD mag(LD s) const { return s * s * ((Z * s - Y) * (Z * s - Y) + X * X) + X * X; }
  LD h(LD s, LD c) const { return X * c + Z * s * s - Y * s; }
  LD dh(LD s, LD c) const { return -X * s + 2 * Z * s * c - Y * c; }
};

inline LD bisectP(const RefQuartic& q, LD lo, LD hi) {
  LD plo = q.P(lo);
  for (int it = 0; it < 200; ++it) {
    const LD mid = (lo + hi) / 2;
    if (!(mid > lo && mid < hi)) break;
    const LD pm = q.P(mid);
    if (pm == 0) return mid;
    if ((pm < 0) == (plo < 0)) {
      lo = mid;
      plo = pm;
    } else {
      hi = mid;
    }
  }
  return (lo + hi) / 2;
}

/// Roots (sin, cos) of h, in extended precision.
inline std::vector<std::pair<LD, LD>> refRoots(const RefQuartic& q) {
  std::vector<LD> pts = {-1, 0, 1};
  const LD D = q.Y * q.Y - 8 * q.X * q.X;
  if (D >= 0 && q.Z > 0) {
    const LD qq = 3 * q.Y + std::copysign(std::sqrt(D), q.Y);
    if (qq != 0) {
      for (LD cr : {qq / (4 * q.Z), 2 * (q.X * q.X + q.Y * q.Y) / (q.Z * qq)})
        if (cr > -1 && cr < 1 && cr != 0) pts.push_back(cr);
    }
  }
  if (q.Z > 0 && std::fabs(q.Y / q.Z) < 1 && q.Y != 0) pts.push_back(q.Y / q.Z);  // where cos(beta) changes sign
  std::sort(pts.begin(), pts.end());
  pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
  std::vector<LD> sig;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const LD pv = q.P(pts[i]);
    const bool crit = pts[i] != -1 && pts[i] != 0 && pts[i] != 1 && !(q.Z > 0 && pts[i] == q.Y / q.Z);
    if (pv == 0 || (crit && std::fabs(pv) <= 16 * kEpsL * q.mag(pts[i]) && !((q.P(pts[i - 1]) < 0) != (pv < 0)) &&
                    !((pv < 0) != (q.P(pts[i + 1]) < 0))))
      sig.push_back(pts[i]);
    if (i + 1 < pts.size()) {
      const LD pn = q.P(pts[i + 1]);
      if ((pv < 0 && pn > 0) || (pv > 0 && pn < 0)) sig.push_back(bisectP(q, pts[i], pts[i + 1]));
    }
  }
  std::vector<std::pair<LD, LD>> out;
  for (LD s : sig) {
    const LD w = s * (q.Y - q.Z * s);
    LD c = std::sqrt(std::max<LD>(0, (1 - s) * (1 + s)));
    if (w < 0) c = -c;
    if (w == 0) c = 0;
    LD hv = q.h(s, c);
    for (int it = 0; it < 8; ++it) {
      const LD hd = q.dh(s, c);
      if (hd == 0) break;
      const LD d = -hv / hd;
      if (!(std::fabs(d) < 0.05L)) break;
      LD s2 = s * std::cos(d) + c * std::sin(d), c2 = c * std::cos(d) - s * std::sin(d);
      const LD n = std::hypot(s2, c2);
      s2 /= n;
      c2 /= n;
      const LD h2 = q.h(s2, c2);
      if (!(std::fabs(h2) < std::fabs(hv))) break;
      s = s2;
      c = c2;
      hv = h2;
    }
    out.emplace_back(s, c);
  }
  return out;
}

/// Reference kinds, the same definitions as the solver's (helix.cpp): pure couple if F L <= 1e-15 |M|,
/// straight if |M_perp| <= 4 eps |M|, else helices.
enum class RefKind { INVALID, PURE_COUPLE, STRAIGHT, HELIX };

struct RefWrench {
  RefKind kind = RefKind::INVALID;
  LD F = 0, Mn = 0, mp = 0, Mpar = 0;
  std::vector<RefBranch> branches;
};

inline RefWrench refWrench(const Rod& rod, const Vec3& force, const Vec3& torque) {
  RefWrench r;
  const VL fl = force.cast<LD>(), ml = torque.cast<LD>();
  const LD A = rod.stiffness.A, C = rod.stiffness.C, L = rod.length;
  r.F = fl.norm();
  r.Mn = ml.norm();
  if (!(A > 0 && C > 0 && L > 0) || (r.F == 0 && r.Mn == 0)) return r;
  if (r.F * L <= LD(1e-15) * r.Mn) {
    r.kind = RefKind::PURE_COUPLE;
    return r;
  }
  const VL k = fl / r.F;
  const VL fxm = exactCross(force, torque);
  r.mp = fxm.norm() / r.F;
  r.Mpar = exactDot(force, torque) / r.F;
  if (r.mp <= 4 * LD(kEpsD) * r.Mn) {
    r.kind = RefKind::STRAIGHT;
    return r;
  }
  r.kind = RefKind::HELIX;
  const VL e_psi = fxm.cross(fl).normalized();
  const VL e_rho = e_psi.cross(k);
  const LD R = r.mp / r.F;
  const LD x = r.mp / r.Mn, y = r.Mpar / r.Mn, z = (r.F / r.Mn) * (A / r.Mn);
  RefQuartic q{x * x, x * y, z};
  const LD sc = std::max({q.X, std::fabs(q.Y), q.Z});
  q.X /= sc;
  q.Y /= sc;
  q.Z /= sc;
  for (const auto& sc2 : refRoots(q)) {
    RefBranch b;
    b.s = sc2.first;
    b.c = sc2.second;
    b.R = R;
    b.u3 = (r.Mpar * b.c + r.mp * b.s) / C;
    b.tip = refTip(k, e_rho, e_psi, b.s, b.c, R, L);
    r.branches.push_back(b);
  }
  return r;
}

/// The axial problem (physics.md §5) in extended precision: the helix, or straight (R = 0).
inline RefBranch refAxial(const Rod& rod, double Fd, double Mpard, double M3d, bool* helix) {
  const LD A = rod.stiffness.A, C = rod.stiffness.C, L = rod.length;
  const LD F = Fd, Mpar = Mpard, M3 = M3d;
  const LD Mm = std::max(std::fabs(Mpar), std::fabs(M3));
  const LD fa = Mm > 0 ? F * A / (Mm * Mm) : (F > 0 ? 1 : -1);
  const LD mp = Mm > 0 ? Mpar / Mm : 0, m3 = Mm > 0 ? M3 / Mm : 0;
  const LD D = Mm > 0 ? (Mpar - M3) / Mm : 0, S = Mm > 0 ? (Mpar + M3) / Mm : 0;
  // The same three variables as the solver: g for |g| <= 1/2, u = 1 - g above, v = 1 + g below.
  auto Qv = [&](int var, LD x, LD* s2, LD* p1, LD* p2, LD* g) {
    if (var == 0) {
      *g = x, *s2 = (1 - x) * (1 + x), *p1 = mp - m3 * x, *p2 = m3 - mp * x;
    } else if (var == 1) {
      *g = 1 - x, *s2 = x * (2 - x), *p1 = D + m3 * x, *p2 = mp * x - D;
    } else {
      *g = x - 1, *s2 = x * (2 - x), *p1 = S - m3 * x, *p2 = S - mp * x;
    }
    return fa * *s2 * *s2 - *p1 * *p2;
  };
  LD s2, p1d, p2d, g;
  int var;
  LD lo, hi;
  if (Qv(1, 0.5L, &s2, &p1d, &p2d, &g) <= 0) {
    var = 1, lo = 0, hi = 0.5L;
  } else if (Qv(2, 0.5L, &s2, &p1d, &p2d, &g) >= 0) {
    var = 2, lo = 0, hi = 0.5L;
  } else {
    var = 0, lo = -0.5L, hi = 0.5L;
  }
  const bool increasing = var != 1;
  LD x;
  if (var != 0 && Qv(var, 0, &s2, &p1d, &p2d, &g) == 0 &&
      (var == 1 ? 4 * fa - m3 * mp <= 0 : 4 * fa - m3 * mp >= 0)) {
    x = 0;  // M_par = +-M3 without an interior root: g = +-1
  } else if (var == 0 && Qv(0, lo, &s2, &p1d, &p2d, &g) == 0) {
    x = lo;
  } else {
    for (int it = 0; it < 20000; ++it) {
      // Bisect geometrically while the bracket spans decades (the root may be tiny), then arithmetically.
      const LD mid = (lo > 0 && hi / lo > 4) ? std::sqrt(lo * hi) : (lo == 0 ? hi / 16 : (lo + hi) / 2);
      if (!(mid > lo && mid < hi)) break;
      const LD qm = Qv(var, mid, &s2, &p1d, &p2d, &g);
      if (qm == 0) {
        lo = hi = mid;
        break;
      }
      if ((qm < 0) == increasing) lo = mid; else hi = mid;
      if (lo == 0 && hi < 1e-4000L) break;
    }
    x = (lo + hi) / 2;
    if (var != 0 && x < LD(std::numeric_limits<double>::min())) x = 0;  // beyond double range: the endpoint
  }
  Qv(var, x, &s2, &p1d, &p2d, &g);
  RefBranch b;
  const LD sinT = std::sqrt(std::max<LD>(0, s2));
  // lead = Mm p1 with p1 p2 = fa s2^2 at the root: the smaller factor from the identity (no cancellation).
  const LD lead = Mm * ((std::fabs(p1d) < std::fabs(p2d) && p2d != 0) ? fa * s2 * s2 / p2d : p1d);
  const VL k(0, 0, 1), e_psi(1, 0, 0), e_rho = e_psi.cross(k);
  *helix = sinT != 0 && lead != 0;
  if (!*helix) {
    b.c = g >= 0 ? 1 : -1;
    b.s = 0;
    b.R = 0;
  } else {
    b.s = (lead > 0 ? 1 : -1) * sinT;
    b.c = g;
    b.R = A * sinT * s2 / std::fabs(lead);
  }
  b.u3 = (Mpar * b.c + F * b.R * b.s) / C;
  b.tip = refTip(k, e_rho, e_psi, b.s, b.c, b.R, L);
  return b;
}

/// Worst differences of one comparison (see the file comment for the scales).
struct Comparison {
  bool same_count = true;  ///< as many branches as the reference (or the difference lies in a fold zone)
  double worst = 0.0;      ///< max relative difference over every branch and quantity
  double worst_well = 0.0; ///< the same over branches with condition * eps <= 1e-12 (well conditioned)
  double excess = 0.0;     ///< max over branches of difference / max(1e-12, condition * eps); pass iff <= 1
  double max_condition = 1.0;
  long fold_accepted = 0;  ///< branches accepted under the fold rules (see compareWrench)
  double d_sin = 0, d_cos = 0, d_R = 0, d_u3 = 0, d_tip = 0;  ///< worst per quantity
};

inline double relTo(LD a, LD b, LD scale) {
  if (!(scale > 0)) return a == b ? 0.0 : static_cast<double>(std::fabs(a - b));
  return static_cast<double>(std::fabs(a - b) / scale);
}

inline void noteBranch(const HelixBranch& b, const RefBranch& r, LD u3scale, LD L, Comparison* out) {
  const double ds = relTo(b.sin_beta, r.s, std::fabs(r.s));
  const double dc = relTo(b.cos_beta, r.c, std::fabs(r.c));
  const double dR = relTo(b.radius, r.R, r.R);
  const double du = relTo(b.twist_rate, r.u3, u3scale);
  const double dt = static_cast<double>((b.tip_pose.position.cast<LD>() - r.tip).norm() / L);
  const double worst = std::max({ds, dc, dR, du, dt});
  out->d_sin = std::max(out->d_sin, ds);
  out->d_cos = std::max(out->d_cos, dc);
  out->d_R = std::max(out->d_R, dR);
  out->d_u3 = std::max(out->d_u3, du);
  out->d_tip = std::max(out->d_tip, dt);
  out->worst = std::max(out->worst, worst);
  if (b.condition * kEpsD <= 1e-12) out->worst_well = std::max(out->worst_well, worst);
  const double bound = std::max(1e-12, b.condition * kEpsD);
  out->excess = std::max(out->excess, std::isfinite(worst) ? worst / bound : 1e300);
  out->max_condition = std::max(out->max_condition, b.condition);
}

/// Distance in (sin, cos) between a double branch and a reference branch, relative as in noteBranch.
inline LD branchGap(const HelixBranch& b, const RefBranch& r) {
  return std::max(std::fabs(b.sin_beta - r.s) / std::max(std::fabs(r.s), LD(1e-300)),
                  std::fabs(b.cos_beta - r.c) / std::max(std::fabs(r.c), LD(1e-300)));
}
/// Pairing order: by angle, ties (within 1e-9 rad, e.g. +-(pi - 1e-23) across the cut) by the relative gap.
inline bool closer(LD angle_a, LD gap_a, LD angle_b, LD gap_b) {
  if (std::fabs(angle_a - angle_b) > 1e-9L) return angle_a < angle_b;
  return gap_a < gap_b;
}
/// Angle between the tip tangents of a double and a reference branch [rad]: used to pair them up.
inline LD angleGap(const HelixBranch& b, const RefBranch& r) {
  const LD d = std::atan2(LD(b.sin_beta), LD(b.cos_beta)) - std::atan2(r.s, r.c);
  return std::fabs(std::remainder(d, 2 * 3.141592653589793238462643383279502884L));
}

/// Compares solveWrench's answer with the reference: every double branch against its nearest reference branch
/// and every reference branch against its nearest double branch (so a missed or spurious branch counts).
inline Comparison compareWrench(const Rod& rod, const Vec3& force, const Vec3& torque, const Solution& sol) {
  Comparison out;
  const RefWrench ref = refWrench(rod, force, torque);
  if (ref.kind != RefKind::HELIX || sol.status != Status::OK) {
    // Straight and pure couple are definitions (thresholds), checked by the regime tests; the classification of
    // double and reference must agree except within rounding of the threshold.
    out.same_count = (ref.kind == RefKind::HELIX) == (sol.status == Status::OK) ||
                     std::fabs(static_cast<double>(ref.mp / (4 * LD(kEpsD) * ref.Mn)) - 1.0) < 1e-6 ||
                     std::fabs(static_cast<double>(ref.F * LD(rod.length) / (LD(1e-15) * ref.Mn)) - 1.0) < 1e-6;
    if (!out.same_count) out.excess = 1e300;
    return out;
  }
  const LD u3scale = ref.Mn / LD(rod.stiffness.C), L = rod.length;
  bool fold_zone = false;
  // The reference quartic, to judge a double branch that has no reference root near it.
  const LD x = ref.mp / ref.Mn, y = ref.Mpar / ref.Mn, z = (ref.F / ref.Mn) * (LD(rod.stiffness.A) / ref.Mn);
  RefQuartic q{x * x, x * y, z};
  const LD sc = std::max({q.X, std::fabs(q.Y), q.Z});
  q.X /= sc, q.Y /= sc, q.Z /= sc;
  for (const HelixBranch& b : sol.branches) {
    if (ref.branches.empty()) {
      out.excess = 1e300;
      continue;
    }
    std::size_t j = 0;
    for (std::size_t i = 1; i < ref.branches.size(); ++i)
      if (closer(angleGap(b, ref.branches[i]), branchGap(b, ref.branches[i]), angleGap(b, ref.branches[j]),
                 branchGap(b, ref.branches[j])))
        j = i;
    fold_zone = fold_zone || b.condition * kEpsD > 1e-12;
    // A branch flagged FOLD where the reference sees a near-double root of h just short of a real one: h at the
    // branch is within double rounding of 0 (the pair is born or dies within rounding). Accepted, counted.
    const LD sL = b.sin_beta, cL = b.cos_beta;
    const LD hmag = std::fabs(q.X * cL) + q.Z * sL * sL + std::fabs(q.Y * sL);
    // (Also a branch not flagged FOLD whose condition says its angle is uncertain, condition * eps > 1e-6: the
    // polish may move a near-double root off the exact fold point.)
    const bool ill = b.root_type == RootType::FOLD || b.condition * kEpsD > 1e-6;
    if (ill && branchGap(b, ref.branches[j]) > std::max(1e-12, b.condition * kEpsD) &&
        std::fabs(q.h(sL, cL)) <= 64 * LD(kEpsD) * hmag) {
      ++out.fold_accepted;
      continue;
    }
    noteBranch(b, ref.branches[j], u3scale, L, &out);
  }
  for (const RefBranch& r : ref.branches) {
    if (sol.branches.empty()) {
      out.excess = 1e300;
      continue;
    }
    std::size_t j = 0;
    for (std::size_t i = 1; i < sol.branches.size(); ++i)
      if (closer(angleGap(sol.branches[i], r), branchGap(sol.branches[i], r), angleGap(sol.branches[j], r),
                 branchGap(sol.branches[j], r)))
        j = i;
    // A reference root that the double merged with its fold partner (or could not separate from it): accepted
    // when it lies within the condition of a double branch in beta, condition * eps >= delta beta (absolute).
    const HelixBranch& b = sol.branches[j];
    const LD bb = std::atan2(LD(b.sin_beta), LD(b.cos_beta)), br = std::atan2(r.s, r.c);
    if (branchGap(b, r) > std::max(1e-12, b.condition * kEpsD)) {
      bool covered = false;
      for (const HelixBranch& o : sol.branches) {
        const LD bo = std::atan2(LD(o.sin_beta), LD(o.cos_beta));
        covered = covered || std::fabs(bo - br) <= LD(o.condition * kEpsD);
      }
      if (covered) {
        ++out.fold_accepted;
        continue;
      }
    }
    (void)bb;
    noteBranch(b, r, u3scale, L, &out);
  }
  out.same_count = sol.branches.size() == ref.branches.size() || fold_zone;
  return out;
}

/// Compares solveAxial's answer with the reference.
inline Comparison compareAxial(const Rod& rod, double F, double Mpar, double M3, const Solution& sol) {
  Comparison out;
  bool helix = false;
  const RefBranch r = refAxial(rod, F, Mpar, M3, &helix);
  if (sol.branches.size() != 1) {
    out.same_count = false;
    out.excess = 1e300;
    return out;
  }
  const HelixBranch& b = sol.branches[0];
  const LD u3scale = std::max(std::fabs(LD(Mpar)), std::fabs(LD(M3))) / LD(rod.stiffness.C);
  noteBranch(b, r, u3scale, rod.length, &out);
  return out;
}

}  // namespace stability
}  // namespace helix_rod::core
