/**
 * @file stability_regimes.h
 * @brief The named stability regimes of docs/stability.md: load generators and the criteria every answer must
 *        meet, shared by test/core/test_stability.cpp (which asserts them) and bench/stability_table.cpp (which
 *        tabulates them into docs/stability.md). Header-only, test use.
 *
 * Criteria for every case: no NaN/Inf in any output; every returned branch has residual <= 1e-10; in-range input
 * is never INVALID_INPUT; the difference from the long-double reference (stability_reference.h) is at most
 * max(1e-12, condition * eps) and the branch count agrees outside fold zones. Limits also report continuity.
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "helix_rod/geometry/centerline.h"
#include "helix_rod/equilibria/elliptic.h"
#include "helix_rod/equilibria/helix.h"
#include "stability_reference.h"

namespace helix_rod::core {
namespace stability {

constexpr double kPiD = 3.14159265358979323846;

/// splitmix64: small, seeded, identical on every platform.
struct Rng {
  std::uint64_t s;
  explicit Rng(std::uint64_t seed) : s(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double unit() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double a, double b) { return a + (b - a) * unit(); }
  double logU(double lo, double hi) { return lo * std::pow(hi / lo, unit()); }
  double sign() { return (next() & 1) ? 1.0 : -1.0; }
  Vec3 dir() {
    const double z = uniform(-1, 1), ph = uniform(0, 2 * kPiD), r = std::sqrt(std::max(0.0, 1 - z * z));
    return Vec3(r * std::cos(ph), r * std::sin(ph), z);
  }
};

/// A random rod over the range: E 1e3..1e12 Pa, d 1e-8..0.1 m, nu -0.99..0.5; length set by the caller.
inline Rod randomRod(Rng* g) {
  const double E = g->logU(1e3, 1e12), d = g->logU(1e-8, 0.1), nu = g->uniform(-0.99, 0.5);
  Rod r;
  r.stiffness.A = E * kPiD * std::pow(d, 4) / 64.0;
  r.stiffness.C = r.stiffness.A / (1.0 + nu);
  r.length = 1.0;
  return r;
}

inline bool finiteBranch(const HelixBranch& b) {
  bool ok = true;
  for (double x : {b.beta, b.sin_beta, b.cos_beta, b.theta, b.radius, b.omega, b.twist_rate, b.axial_force,
                   b.axial_moment, b.twist_moment, b.curvature, b.torsion, b.pitch, b.turns, b.helix_angle,
                   b.fold_measure, b.a, b.l, b.m, b.p, b.energy, b.residual, b.length, b.condition})
    ok = ok && std::isfinite(x);
  for (double x : b.roots) ok = ok && std::isfinite(x);
  ok = ok && b.axis_point.allFinite() && b.axis_direction.allFinite() && b.e_psi_tip.allFinite() &&
       b.e_rho_tip.allFinite() && b.tip_pose.position.allFinite() && b.tip_pose.orientation.coeffs().allFinite() &&
       b.base_pose.orientation.coeffs().allFinite();
  return ok;
}

/// Accumulated figures of one regime.
struct Stats {
  std::string name, inputs, handling;
  long cases = 0, branches = 0, failures = 0;
  double residual = 0.0;    ///< worst branch residual
  double diff = 0.0;        ///< worst difference from long double, all branches
  double diff_well = 0.0;   ///< the same, branches with condition * eps <= 1e-12
  double condition = 1.0;   ///< largest reported condition
  double continuity = 0.0;  ///< worst continuity defect (regime-specific, 0 if not applicable)
  double zone_residual = 0.0;  ///< worst residual inside a documented ill-conditioned zone (elliptic k -> 1)
  long fold_accepted = 0;   ///< branches that differ from long double only as a fold pair within its condition
  bool has_reference = true;
  std::string first_failure;
  std::vector<std::string> some_failures;  ///< the first few, for diagnosis

  void fail(const std::string& why) {
    if (failures++ == 0) first_failure = why;
    if (some_failures.size() < 8) some_failures.push_back(why);
  }
  void noteSolution(const Solution& sol, const std::string& what) {
    if (sol.status == Status::INVALID_INPUT) fail("INVALID_INPUT for in-range input: " + sol.message + " " + what);
    for (const HelixBranch& b : sol.branches) {
      ++branches;
      if (!finiteBranch(b)) fail("non-finite output " + what);
      if (!(b.residual <= 1e-10)) fail("residual " + std::to_string(b.residual) + " " + what);
      residual = std::max(residual, b.residual);
    }
  }
  void noteComparison(const Comparison& c, const std::string& what) {
    diff = std::max(diff, c.worst);
    diff_well = std::max(diff_well, c.worst_well);
    condition = std::max(condition, c.max_condition);
    fold_accepted += c.fold_accepted;
    if (!c.same_count) fail("branch count differs from long double outside a fold zone " + what);
    if (!(c.excess <= 1.0)) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "difference %.3g > max(1e-12, condition eps) (excess %.3g) ", c.worst, c.excess);
      fail(buf + what);
    }
  }
};

inline std::string describe(const Rod& rod, const Vec3& F, const Vec3& M) {
  char buf[400];
  std::snprintf(buf, sizeof buf, "[A=%.17g C=%.17g L=%.17g F=(%.17g,%.17g,%.17g) M=(%.17g,%.17g,%.17g)]",
                rod.stiffness.A, rod.stiffness.C, rod.length, F.x(), F.y(), F.z(), M.x(), M.y(), M.z());
  return buf;
}
inline std::string describeAxial(const Rod& rod, double F, double Mp, double M3) {
  char buf[300];
  std::snprintf(buf, sizeof buf, "[A=%.17g C=%.17g L=%.17g axial F=%.17g M_par=%.17g M3=%.17g]", rod.stiffness.A,
                rod.stiffness.C, rod.length, F, Mp, M3);
  return buf;
}

/// One wrench case through every criterion.
inline Solution checkWrench(const Rod& rod, const Vec3& F, const Vec3& M, Stats* st) {
  ++st->cases;
  const Solution sol = solveWrench(rod, F, M);
  const std::string what = describe(rod, F, M);
  st->noteSolution(sol, what);
  if (sol.status != Status::INVALID_INPUT) st->noteComparison(compareWrench(rod, F, M, sol), what);
  return sol;
}

/// One axial case through every criterion.
inline Solution checkAxial(const Rod& rod, double F, double Mp, double M3, Stats* st) {
  ++st->cases;
  const Solution sol = solveAxial(rod, F, Mp, M3);
  const std::string what = describeAxial(rod, F, Mp, M3);
  st->noteSolution(sol, what);
  if (sol.status != Status::INVALID_INPUT) st->noteComparison(compareAxial(rod, F, Mp, M3, sol), what);
  return sol;
}

/// Length for a random case: up to 1e4 turns of the load's own length scale.
inline double randomLength(const Rod& rod, double Fm, double Mm, Rng* g) {
  double scale = std::sqrt(rod.stiffness.A / std::max(Fm, 1e-300));
  if (Mm > 0) scale = std::min(scale, rod.stiffness.A / Mm);
  return scale * g->logU(1e-6, 6.3e4);
}

/// The load of a chosen helix: axis k, tip e_psi, force F > 0 along k, radius R, tip angle beta (h(beta) = 0).
inline void loadOfHelix(const Rod& rod, const Vec3& k, const Vec3& e_psi, double F, double R, double s, double c,
                        Vec3* force, Vec3* torque) {
  const double A = rod.stiffness.A;
  const double Mpar = (F * R * R * c + A * s * s) / (R * s);
  *force = F * k;
  *torque = Mpar * k + F * R * e_psi;
}

inline Vec3 perpendicular(const Vec3& k, const Vec3& v) { return (v - v.dot(k) * k).normalized(); }

// ---------------------------------------------------------------------------------------------------------
// The regimes. Each takes a seed and a case count; n is the number of random draws (some run a sweep per draw).

/// Random loads over the whole range, force and torque in any direction (the CI property test).
inline Stats regimeRandom(std::uint64_t seed, long n) {
  Stats st;
  st.name = "random (property test)";
  st.inputs = "|F| 1e-9..1e6 N, |M| 1e-12..1e3 N m log-uniform, E 1e3..1e12 Pa, d 1e-8..0.1 m, L up to 1e4 turns, "
              "uniform directions; 1 in 8 with exactly parallel / perpendicular / zero parts";
  st.handling = "exact F x M and F . M (fma), quartic isolated between critical points, Newton in the angle";
  Rng g(seed);
  for (long i = 0; i < n; ++i) {
    Rod rod = randomRod(&g);
    const double Fm = g.logU(1e-9, 1e6), Mm = g.logU(1e-12, 1e3);
    Vec3 F = Fm * g.dir(), md = g.dir();
    const std::uint64_t shape = g.next() % 16;
    if (shape == 0) md = F.normalized();
    if (shape == 1) md = perpendicular(F.normalized(), md);
    if (shape == 2) md = (F.normalized() + std::pow(10.0, -g.uniform(0, 16)) * md).normalized();
    Vec3 M = Mm * md;
    if (shape == 3) F.setZero();
    if (shape == 4) M.setZero();
    rod.length = randomLength(rod, Fm, Mm, &g);
    checkWrench(rod, F, M, &st);
    const double Fa = g.sign() * g.logU(1e-9, 1e6);
    const double Mp = g.sign() * g.logU(1e-12, 1e3);
    double M3 = g.sign() * g.logU(1e-12, 1e3);
    if (shape == 5) M3 = Mp;
    if (shape == 6) M3 = -Mp;
    if (shape == 7) M3 = Mp * (1 + g.sign() * std::pow(10.0, -g.uniform(0, 16)));
    checkAxial(rod, Fa, Mp, M3, &st);
  }
  return st;
}

/// F -> 0 at fixed torque: the branches approach the pure couple's straight rods along +-M (tip, tangent, u3);
/// the axial problem approaches its F = 0 helix (R, theta, u3).
inline Stats regimePureCouple(std::uint64_t seed, long n) {
  Stats st;
  st.name = "F -> 0 (pure couple)";
  st.inputs = "fixed M, |F| L / |M| = 10^-e, e = 0..20 (threshold 1e-15), random directions; axial F = +-10^-e F_ref";
  st.handling = "F L <= 1e-15 |M|: PURE_COUPLE, straight rod along +-M; above it helices whose tip, tangent and u3 "
                "converge to it linearly in F (continuity = worst tip/L + u3 C/|M| defect x |M|/(F L))";
  Rng g(seed);
  for (long i = 0; i < n; ++i) {
    Rod rod = randomRod(&g);
    const double Mm = g.logU(1e-12, 1e3);
    const Vec3 M = Mm * g.dir(), fd = g.dir();
    rod.length = randomLength(rod, 1.0, Mm, &g);
    const Solution pc = solveWrench(rod, Vec3::Zero(), M);
    st.noteSolution(pc, describe(rod, Vec3::Zero(), M));
    if (pc.branches.size() != 2 || pc.status != Status::PURE_COUPLE) {
      st.fail("F = 0 is not PURE_COUPLE with 2 branches " + describe(rod, Vec3::Zero(), M));
      continue;
    }
    for (int e = 0; e <= 20; ++e) {
      const double ratio = std::pow(10.0, -e);
      const double Fm = ratio * Mm / rod.length;
      if (Fm > 1e6 || Fm < 1e-30) continue;
      const Vec3 F = Fm * fd;
      const Solution sol = checkWrench(rod, F, M, &st);
      // Continuity: each limit branch is continued by a branch within O(F L / |M| + F A / |M|^2) in tip
      // position (over L) and twist (over |M| / C). (Further branches, |sin| ~ M_par A / (F R) ..., exist only
      // while F A / |M|^2 is not small, and leave through folds.)
      const double za = Fm * rod.stiffness.A / (Mm * Mm);
      for (const HelixBranch& lim : pc.branches) {
        double best = 1e300;
        for (const HelixBranch& b : sol.branches) {
          const double dt = (b.tip_pose.position - lim.tip_pose.position).norm() / rod.length;
          const double du = std::fabs(b.twist_rate - lim.twist_rate) * rod.stiffness.C / Mm;
          best = std::min(best, std::max(dt, du));
        }
        const double scale = ratio + za;
        st.continuity = std::max(st.continuity, best > 1e-13 ? best / scale : 0.0);
        if (best > 20.0 * scale + 1e-13) {
          char buf[120];
          std::snprintf(buf, sizeof buf, "pure-couple continuity %.3g at F L/|M| = %.1e, F A/M^2 = %.1e ", best,
                        ratio, za);
          st.fail(buf + describe(rod, F, M));
        }
      }
    }
    // Axial: F -> 0 at fixed M_par, M3 (|M3| < |M_par| so that F = 0 has a helix, cos(theta) = M3 / M_par).
    const double Mp = g.sign() * g.logU(1e-12, 1e3), M3 = Mp * g.uniform(-0.999, 0.999);
    const Solution a0 = checkAxial(rod, 0.0, Mp, M3, &st);
    if (a0.branches.size() != 1 || a0.status != Status::PURE_COUPLE) {
      st.fail("axial F = 0 is not PURE_COUPLE " + describeAxial(rod, 0.0, Mp, M3));
      continue;
    }
    const HelixBranch& h0 = a0.branches[0];
    const double Fref = Mp * Mp / rod.stiffness.A;  // the load scale F A / M^2 = 1
    for (int e = 1; e <= 20; ++e) {
      for (double sg : {1.0, -1.0}) {
        const double ratio = std::pow(10.0, -e);
        const Solution a = checkAxial(rod, sg * ratio * Fref, Mp, M3, &st);
        if (a.branches.size() != 1) continue;
        const HelixBranch& b = a.branches[0];
        const double d = std::max({std::fabs(b.radius - h0.radius) / h0.radius, std::fabs(b.theta - h0.theta),
                                   std::fabs(b.twist_rate - h0.twist_rate) * rod.stiffness.C / std::fabs(Mp)});
        st.continuity = std::max(st.continuity, d > 1e-13 ? d / ratio : 0.0);
        if (d > 1e3 * ratio / (1 - std::fabs(M3 / Mp)) + 1e-12) {
          char buf[100];
          std::snprintf(buf, sizeof buf, "axial F->0 continuity %.3g at F A/M^2 = %.1e ", d, ratio);
          st.fail(buf + describeAxial(rod, sg * ratio * Fref, Mp, M3));
        }
      }
    }
  }
  return st;
}

/// |M_perp| -> 0 at fixed F, M_par: R -> 0, every branch converges to the straight rods t = +-k.
inline Stats regimeStraight(std::uint64_t seed, long n) {
  Stats st;
  st.name = "|M_perp| -> 0 (straight twisted rod)";
  st.inputs = "fixed F, M_par (M_par^2 / 4AF from 1e-4 to 1e4), |M_perp| / |M| = 10^-e, e = 0..18";
  st.handling = "|M_perp| <= 4 eps |M|: STRAIGHT, t = +-k; above it R = |F x M| / F^2 exact, so R -> 0 "
                "continuously (continuity = worst tip/L + u3 C/|M| defect, just above the threshold)";
  Rng g(seed);
  for (long i = 0; i < n; ++i) {
    Rod rod = randomRod(&g);
    const double Fm = g.logU(1e-9, 1e6);
    const Vec3 k = g.dir(), e_perp = perpendicular(k, g.dir());
    const double Mpar = g.sign() * std::sqrt(4 * rod.stiffness.A * Fm) * g.logU(1e-2, 1e2);
    if (std::fabs(Mpar) > 1e3 || std::fabs(Mpar) < 1e-12) continue;
    rod.length = randomLength(rod, Fm, std::fabs(Mpar), &g);
    const Vec3 F = Fm * k;
    const Solution s0 = solveWrench(rod, F, Mpar * k);
    st.noteSolution(s0, describe(rod, F, Mpar * k));
    if (s0.status != Status::STRAIGHT || s0.branches.size() != 2) {
      st.fail("M_perp = 0 is not STRAIGHT " + describe(rod, F, Mpar * k));
      continue;
    }
    double last = 0.0;
    for (int e = 0; e <= 18; ++e) {
      const double ratio = std::pow(10.0, -e);
      const Vec3 M = Mpar * k + ratio * std::fabs(Mpar) * e_perp;
      const Solution sol = checkWrench(rod, F, M, &st);
      if (sol.status != Status::OK) continue;
      double worst = 0.0;
      for (const HelixBranch& b : sol.branches) {
        double best = 1e300;
        for (const HelixBranch& lim : s0.branches)
          best = std::min(best, std::max((b.tip_pose.position - lim.tip_pose.position).norm() / rod.length,
                                         std::fabs(b.twist_rate - lim.twist_rate) * rod.stiffness.C / M.norm()));
        worst = std::max(worst, best);
      }
      last = worst;
      // Geometric bound: |tip - (+-L k)| <= L (1 - |cos|) + 2 R, and both vanish with R.
    }
    st.continuity = std::max(st.continuity, last);
    if (last > 1e-6) st.fail("straight limit not approached: defect " + std::to_string(last) + describe(rod, F, Mpar * k));
  }
  return st;
}

/// Chosen helices with theta near 0, pi/2 or pi (target = 0, 1, 2), solved from their own load.
inline Stats regimeTheta(int target, std::uint64_t seed, long n) {
  Stats st;
  const char* names[] = {"theta -> 0", "theta -> pi/2 (flat ring)", "theta -> pi"};
  st.name = names[target];
  st.inputs = target == 1 ? "helix of cos(theta) = +-10^-e, e = 1..17, tension and compression, load from (2); axial "
                            "problem from the same helix"
                          : "helix of theta (or pi - theta) = 10^-e, e = 1..17, load from (2); axial problem from the "
                            "same helix";
  st.handling = target == 1 ? "u3 from (4), never by dividing (1) by cos(theta); cos(beta) polished in the angle; "
                              "axial: root in u = 1 - g"
                            : "(sin, cos) kept separately, Newton in the angle; axial: root in u = 1 - g or v = 1 + g "
                              "(half-angle forms), lead factor from the product identity";
  Rng g(seed);
  for (long i = 0; i < n; ++i) {
    Rod rod = randomRod(&g);
    const Vec3 k = g.dir(), e_psi = perpendicular(k, g.dir());
    const double Fm = g.logU(1e-9, 1e6);
    const double R = std::sqrt(rod.stiffness.A / Fm) * g.logU(1e-3, 1e3);
    rod.length = R * g.logU(1e-2, 6e4);
    for (int e = 1; e <= 17; ++e) {
      const double small = std::pow(10.0, -e) * g.uniform(0.5, 1.0);
      double s, c;
      if (target == 1) {
        c = g.sign() * small;
        s = g.sign() * std::sqrt((1 - c) * (1 + c));
      } else {
        s = g.sign() * std::sin(small);
        c = (target == 0 ? 1.0 : -1.0) * std::cos(small);
      }
      Vec3 F, M;
      loadOfHelix(rod, k, e_psi, Fm, R, s, c, &F, &M);
      if (!(M.norm() <= 1e3 && M.norm() >= 1e-12)) continue;
      checkWrench(rod, F, M, &st);
      // The axial problem for the same helix: M_par and M3 = M_par c + F R s.
      const double Mpar = M.dot(k), M3 = Mpar * c + Fm * R * s;
      checkAxial(rod, Fm, Mpar, M3, &st);
      checkAxial(rod, -Fm, -Mpar, M3, &st);
    }
  }
  return st;
}

/// Folds: loads at and near a double root h = h' = 0 (two branches coincide), F = F_fold (1 + delta).
inline Stats regimeFold(std::uint64_t seed, long n) {
  Stats st;
  st.name = "folds (coinciding branches)";
  st.inputs = "fold load F = A s^2 c / R^2, M_par = A s (1 + c^2) / R for random beta, R; F scaled by 1 +- 10^-e, "
              "e = 1..16";
  st.handling = "near-double roots at critical points of P accepted within rounding, merged to 1e-8; Newton in the "
                "angle; root_type FOLD and condition ~ 1/sqrt(eps |h''|) report the sqrt(eps) accuracy";
  Rng g(seed);
  for (long i = 0; i < n; ++i) {
    Rod rod = randomRod(&g);
    const Vec3 k = g.dir(), e_psi = perpendicular(k, g.dir());
    const double beta = g.sign() * g.uniform(0.05, kPiD / 2 - 0.05);  // c > 0 so that F > 0
    const double s = std::sin(beta), c = std::cos(beta);
    const double R = g.logU(1e-6, 1e2);
    const double A = rod.stiffness.A;
    const double Ff = A * s * s * c / (R * R), Mpar = A * s * (1 + c * c) / R;
    if (Ff > 1e6 || Ff < 1e-9 || std::fabs(Mpar) > 1e3) continue;
    rod.length = R * g.logU(1e-1, 1e3);
    for (int e = 1; e <= 17; ++e) {
      for (double sg : {1.0, -1.0}) {
        const double F = Ff * (1 + sg * (e == 17 ? 0.0 : std::pow(10.0, -e)));
        checkWrench(rod, F * k, Mpar * k + F * R * e_psi, &st);
      }
    }
  }
  return st;
}

/// The Greenhill point M_par^2 = 4 A F with a small M_perp (where the near-straight tension branches appear).
inline Stats regimeGreenhill(std::uint64_t seed, long n) {
  Stats st;
  st.name = "Greenhill M_par^2 = 4 A F";
  st.inputs = "M_par = +-sqrt(4 A F) (1 +- 10^-e), e = 1..16, |M_perp| / |M_par| = 10^-j, j = 1..12";
  st.handling = "a fold of the near-straight tension pair as M_perp -> 0; as for folds";
  Rng g(seed);
  for (long i = 0; i < n; ++i) {
    Rod rod = randomRod(&g);
    const Vec3 k = g.dir(), e_perp = perpendicular(k, g.dir());
    const double Fm = g.logU(1e-9, 1e6);
    const double Mg = std::sqrt(4 * rod.stiffness.A * Fm);
    if (Mg > 1e3 || Mg < 1e-12) continue;
    rod.length = std::sqrt(rod.stiffness.A / Fm) * g.logU(1e-2, 1e4);
    const double sgn = g.sign();
    const double mperp = std::pow(10.0, -g.uniform(1, 12));
    for (int e = 1; e <= 17; ++e) {
      for (double sg : {1.0, -1.0}) {
        const double Mpar = sgn * Mg * (1 + sg * (e == 17 ? 0.0 : std::pow(10.0, -e)));
        checkWrench(rod, Fm * k, Mpar * k + mperp * Mg * e_perp, &st);
      }
    }
  }
  return st;
}

/// Compression: F < 0 in the axial problem and wrench loads whose branches are mostly compressed (F A >> M^2).
inline Stats regimeCompression(std::uint64_t seed, long n) {
  Stats st;
  st.name = "compression";
  st.inputs = "axial F < 0 with random M_par, M3; wrench loads with F A / |M|^2 = 1e2..1e12 (no tension helix near "
              "straight)";
  st.handling = "as the general case; tension flag from F cos(theta) < 0; axial root side chosen from Q(0)";
  Rng g(seed);
  for (long i = 0; i < n; ++i) {
    Rod rod = randomRod(&g);
    const double Mm = g.logU(1e-12, 1e3);
    const double Fm = std::min(1e6, Mm * Mm / rod.stiffness.A * g.logU(1e2, 1e12));
    if (Fm < 1e-9) continue;
    rod.length = randomLength(rod, Fm, Mm, &g);
    checkWrench(rod, Fm * g.dir(), Mm * g.dir(), &st);
    checkAxial(rod, -g.logU(1e-9, 1e6), g.sign() * g.logU(1e-12, 1e3), g.sign() * g.logU(1e-12, 1e3), &st);
  }
  return st;
}

/// Many turns: up to 1e4 turns, the tip position relative to L.
inline Stats regimeManyTurns(std::uint64_t seed, long n) {
  Stats st;
  st.name = "many turns (1e3..1e4)";
  st.inputs = "random loads, L set to 1e3..1e4 turns of the branch of largest turns";
  st.handling = "tip position from -2 sin^2(phi/2), sin(phi) (no 1 - cos cancellation); error relative to L stays "
                "at eps (the phase error eps phi is multiplied by R)";
  Rng g(seed);
  for (long i = 0; i < n; ++i) {
    Rod rod = randomRod(&g);
    const double Fm = g.logU(1e-9, 1e6), Mm = g.logU(1e-12, 1e3);
    const Vec3 F = Fm * g.dir(), M = Mm * g.dir();
    const Solution s1 = solveWrench(rod, F, M);
    double w = 0;
    for (const auto& b : s1.branches) w = std::max(w, std::fabs(b.omega));
    if (!(w > 0)) continue;
    rod.length = 2 * kPiD / w * g.logU(1e3, 1e4);
    checkWrench(rod, F, M, &st);
  }
  return st;
}

/// Constants of the elliptic solution with prescribed roots (p > 0, g1 < g2 <= 1 <= g3) and signs of l +- m.
inline EllipticConstants constantsFromRoots(double p, double g1, double g2, double g3, int s_plus, int s_minus) {
  const double lp = s_plus * std::sqrt(std::max(0.0, p * (1 + g1) * (1 + g2) * (1 + g3)));   // l + m
  const double lm = s_minus * std::sqrt(std::max(0.0, p * (1 - g1) * (1 - g2) * (g3 - 1)));  // l - m
  EllipticConstants c;
  c.p = p;
  c.l = 0.5 * (lp + lm);
  c.m = 0.5 * (lp - lm);
  c.a = p * (g1 + g2 + g3) - c.l * c.l;
  return c;
}

inline bool finitePoint(const EllipticPoint& q) {
  bool ok = q.position.allFinite() && q.orientation.coeffs().allFinite() && q.moment.allFinite();
  for (double x : {q.cos_theta, q.sin_theta, q.theta, q.dcos_theta, q.rho, q.psi, q.zeta, q.phi, q.spin})
    ok = ok && std::isfinite(x);
  return ok;
}

/// The elliptic solution as k -> 0 (target 0: g2 - g1 = delta, approaching the helix) or k -> 1 (target 1:
/// g3 - g2 = 2 delta about g = 1, approaching the homoclinic orbit l = m).
inline Stats regimeElliptic(int target, std::uint64_t seed, long n) {
  Stats st;
  st.has_reference = false;
  st.name = target == 0 ? "elliptic k -> 0" : "elliptic k -> 1";
  st.inputs = target == 0 ? "roots g1, g2 = g1 + 10^-e (e = 1..15), g3 > 1, p 1e-4..1e4; compared with the k = 0 helix"
                          : "roots g1, g2 = 1 - 10^-e, g3 = 1 + 10^-e (e = 1..15), p 1e-4..1e4; compared with the "
                            "homoclinic k = 1 (l = m)";
  st.handling = target == 0 ? "integral of sn^2 via R_D (not (u - E)/k^2); a double root within rounding is the helix"
                            : "1 - k^2 = (g3 - g2)/(g3 - g1) from the roots; K by R_F; k = 1 evaluated without "
                              "reduction; residual = the closed form's own consistency (no long-double reference)";
  Rng g(seed);
  const Stiffness stf{1.0, 0.8};
  for (long i = 0; i < n; ++i) {
    const double p = g.logU(1e-4, 1e4);
    const double g1 = g.uniform(-0.9, 0.5);
    const double g3 = target == 0 ? 1 + g.logU(1e-2, 1.0) : 1.0;
    const int sp = static_cast<int>(g.sign()), sm = static_cast<int>(g.sign());
    const double L = g.logU(0.3, 30.0) / std::sqrt(p);
    EllipticConstants c0 = target == 0 ? constantsFromRoots(p, g1, g1, g3, sp, sm) : constantsFromRoots(p, g1, 1, 1, sp, sm);
    const EllipticConfiguration ref = solveConstants(stf, L, c0, 9);
    double prev = 1e300;
    bool was_helix = false;
    for (int e = 1; e <= 15; ++e) {
      const double d = std::pow(10.0, -e);
      const EllipticConstants c = target == 0 ? constantsFromRoots(p, g1, g1 + d, g3, sp, sm)
                                              : constantsFromRoots(p, g1, 1 - d, 1 + d, sp, sm);
      ++st.cases;
      const EllipticConfiguration conf = solveConstants(stf, L, c, 9);
      char what[200];
      std::snprintf(what, sizeof what, "[p=%.17g g1=%.17g delta=%.1e g3=%.17g L=%.17g s=%d,%d]", p, g1, d, g3, L, sp,
                    sm);
      if (!conf.ok) {
        st.fail(std::string("not ok: ") + conf.message + what);
        continue;
      }
      ++st.branches;
      bool fin = std::isfinite(conf.residual) && std::isfinite(conf.k2) && std::isfinite(conf.lambda);
      for (const auto& x : conf.position) fin = fin && x.allFinite();
      for (const auto& q : conf.orientation) fin = fin && q.coeffs().allFinite();
      fin = fin && conf.tip_torque.allFinite() && finitePoint(evaluateAt(conf.curve, 0.37 * L));
      if (!fin) st.fail(std::string("non-finite output ") + what);
      // Near the homoclinic orbit (1 - k^2 < 1e-4, physics.md §8: psi ill-conditioned by geometry) the closed
      // form's self-consistency is only ~sqrt(eps): reported separately, bounded by 1e-5.
      // Also where the curve nearly meets the axis (a - p g2 < 1e-6 (a - p g1), n_psi -> 1: psi jumps by pi
      // there, elliptic.h), the other documented ill-conditioned zone of the closed form.
      const bool homoclinic_zone = conf.curve.kp2 < 1e-4 || conf.curve.apg2 < 1e-6 * conf.curve.apg1;
      if (homoclinic_zone) {
        st.zone_residual = std::max(st.zone_residual, conf.residual);
        if (!(conf.residual <= 1e-5)) st.fail("residual in the homoclinic zone " + std::to_string(conf.residual) + what);
      } else {
        st.residual = std::max(st.residual, conf.residual);
        if (!(conf.residual <= 1e-10)) st.fail("residual " + std::to_string(conf.residual) + what);
      }
      if (ref.ok) {
        double dev = 0;
        for (std::size_t j = 0; j < conf.position.size(); ++j)
          dev = std::max(dev, (conf.position[j] - ref.position[j]).norm() / L);
        // Continuity: the defect shrinks with delta (like delta for k -> 0; like delta^(1/2) log for k -> 1 at
        // worst); it must not grow once it is at rounding level.
        // (Where prepareElliptic first takes the double root as the helix, at delta ~ sqrt(eps), the defect
        // may step up once: by O(delta), the accuracy of a double root.)
        const bool switched = conf.curve.is_helix && !was_helix;
        was_helix = conf.curve.is_helix;
        if (e >= 3 && !switched && dev > std::max(1.05 * prev, 1e-9)) {
          char buf[100];
          std::snprintf(buf, sizeof buf, "continuity defect grew to %.3g ", dev);
          st.fail(buf + std::string(what));
        }
        prev = dev;
        if (e == 15) {
          st.continuity = std::max(st.continuity, dev);
          if (dev > 1e-6) st.fail("limit not approached: defect " + std::to_string(dev) + what);
        }
      }
    }
  }
  return st;
}

/// Every regime with its default size (the CI sizes; the doc generator may scale them).
struct RegimeRun {
  const char* id;
  std::function<Stats(std::uint64_t, long)> run;
  long n;
};
inline std::vector<RegimeRun> allRegimes() {
  return {
      {"random", regimeRandom, 100000},
      {"pure_couple", regimePureCouple, 2000},
      {"straight", regimeStraight, 2000},
      {"theta0", [](std::uint64_t s, long n) { return regimeTheta(0, s, n); }, 2000},
      {"theta_half_pi", [](std::uint64_t s, long n) { return regimeTheta(1, s, n); }, 2000},
      {"theta_pi", [](std::uint64_t s, long n) { return regimeTheta(2, s, n); }, 2000},
      {"fold", regimeFold, 3000},
      {"greenhill", regimeGreenhill, 2000},
      {"compression", regimeCompression, 10000},
      {"many_turns", regimeManyTurns, 5000},
      {"elliptic_k0", [](std::uint64_t s, long n) { return regimeElliptic(0, s, n); }, 300},
      {"elliptic_k1", [](std::uint64_t s, long n) { return regimeElliptic(1, s, n); }, 300},
  };
}

}  // namespace stability
}  // namespace helix_rod::core
