// Numerical stability on stiff and extreme cases (docs/stability.md): one test per named regime, each asserting
//  - no NaN/Inf in any output, in-range input never INVALID_INPUT;
//  - every returned branch has residual <= 1e-10;
//  - the difference from the long-double reference (stability_reference.h) is at most max(1e-12, condition eps),
//    and the branch count agrees outside fold zones;
//  - continuity through the limits (F -> 0, |M_perp| -> 0, k -> 0, k -> 1).
// The regimes themselves (load generators, criteria) live in stability_regimes.h, shared with the generator of
// docs/stability.md (bench/stability_table.cpp). Seeded: every run checks the same loads.
#include <gtest/gtest.h>

#include <cstdio>
#include <limits>

#include "stability_regimes.h"

namespace {

using namespace helix_rod::core;
using namespace helix_rod::core::stability;

constexpr std::uint64_t kSeed = 20240611;

void report(const Stats& st) {
  std::printf("[ stability] %-36s cases %7ld branches %7ld | residual %.2e (zone %.2e) | vs long double %.2e "
              "(well-cond. %.2e) | max condition %.2e | fold-accepted %ld | continuity %.2e\n",
              st.name.c_str(), st.cases, st.branches, st.residual, st.zone_residual, st.diff, st.diff_well,
              st.condition, st.fold_accepted, st.continuity);
}

void expectClean(const Stats& st) {
  report(st);
  EXPECT_GT(st.cases, 0);
  EXPECT_EQ(st.failures, 0) << st.name << ": " << st.failures << " failures; first: " << st.first_failure;
  EXPECT_LE(st.residual, 1e-10) << st.name;
  if (st.has_reference) {
    EXPECT_LE(st.diff_well, 1e-12) << st.name;
  }
}

long sizeOf(const char* id) {
  for (const auto& r : allRegimes())
    if (std::string(r.id) == id) return r.n;
  return 0;
}

}  // namespace

// The CI property test: 1e5 random loads (log-uniform magnitudes, random directions) through every criterion.
TEST(Stability, RandomLoadsProperty) {
  const Stats st = regimeRandom(kSeed, sizeOf("random"));
  EXPECT_GE(st.cases, 200000);  // 1e5 wrench + 1e5 axial
  expectClean(st);
}

TEST(Stability, PureCoupleLimit) { expectClean(regimePureCouple(kSeed + 1, sizeOf("pure_couple"))); }
TEST(Stability, StraightTwistedRodLimit) { expectClean(regimeStraight(kSeed + 2, sizeOf("straight"))); }
TEST(Stability, ThetaNearZero) { expectClean(regimeTheta(0, kSeed + 3, sizeOf("theta0"))); }
TEST(Stability, ThetaNearHalfPi) { expectClean(regimeTheta(1, kSeed + 4, sizeOf("theta_half_pi"))); }
TEST(Stability, ThetaNearPi) { expectClean(regimeTheta(2, kSeed + 5, sizeOf("theta_pi"))); }
TEST(Stability, Folds) {
  const Stats st = regimeFold(kSeed + 6, sizeOf("fold"));
  expectClean(st);
  // At a fold beta is only determined to ~sqrt(eps): the condition estimate must say so.
  EXPECT_GT(st.condition * std::numeric_limits<double>::epsilon(), 1e-9);
}
TEST(Stability, GreenhillPoint) { expectClean(regimeGreenhill(kSeed + 7, sizeOf("greenhill"))); }
TEST(Stability, Compression) { expectClean(regimeCompression(kSeed + 8, sizeOf("compression"))); }
TEST(Stability, ManyTurns) { expectClean(regimeManyTurns(kSeed + 9, sizeOf("many_turns"))); }
TEST(Stability, EllipticKToZero) { expectClean(regimeElliptic(0, kSeed + 10, sizeOf("elliptic_k0"))); }
TEST(Stability, EllipticKToOne) { expectClean(regimeElliptic(1, kSeed + 11, sizeOf("elliptic_k1"))); }

// Hand-picked cases that once failed (regressions of the fixes in helix.cpp, see docs/stability.md).
TEST(Stability, Regressions) {
  Stats st;
  Rod rod;
  // Axial, theta -> 0 with M_par ~ M3: D = M_par - M3 was formed from rounded ratios (7e-7 relative error in sin).
  rod.stiffness = {3.6438292901849725e-29, 3.643829290184969e-27};
  rod.length = 3.6438292901849726e-23;
  checkAxial(rod, 1.0000000000000001e-09, 1.000000000031409e-12, 9.9999999999999998e-13, &st);
  // Axial, theta -> pi with M_par ~ -M3 and tiny F: the factor M_par - M3 g cancelled to noise (residual 1).
  rod.length = 1.8009483447626887e-20;
  checkAxial(rod, 5.817091329374358e-06, 999.99999397661975, -999.99999999999613, &st);
  // Axial, theta -> 0 on a gel-thin rod: g = cos(theta) cannot carry sin(theta) (residual 2.5e-10).
  rod.stiffness = {4.908738521521891e-31, 4.9087385215218867e-29};
  rod.length = 4.908738521367693e-25;
  checkAxial(rod, 1.0000000160833713e-09, 1.0000000321667425e-12, 9.9999999999999998e-13, &st);
  // Wrench, M nearly parallel to F: M - (M.k) k lost |M|/|M_perp| ulps of R (2e-10 relative here).
  rod.stiffness = {0.11928, 0.095424};
  rod.length = 0.04;
  const Vec3 k = Vec3(0.1, 0.2, 0.97).normalized();
  checkWrench(rod, 10.0 * k, 3.0 * k + 1e-7 * perpendicular(k, Vec3::UnitX()), &st);
  // Axial, flat ring with M3 >> M_par on a gel-thin rod (fuzzer): u = 1 - g could not carry cos(theta) ~ 3e-8
  // (residual 1.7e-9); now solved in g itself.
  rod.stiffness = {4.9087385212340521e-31, 4.9087385212340477e-29};
  rod.length = 4.9087385212340522e-25;
  checkAxial(rod, 1.0000000000000001e-09, 9.9999999999999998e-13, 3.1622776699033177e-05, &st);
  // Wrench, M almost parallel to F with a stiff rod: Newton on s^4 = X^2 (X ~ 1e-50) ran out of iterations.
  rod.stiffness = {0.78488876812969255, 0.89450131308206215};
  rod.length = 0.00013955224049227297;
  checkWrench(rod, Vec3(-68.931840187566465, 263.17529828285143, 202.79956842598909),
              Vec3(-1.7504644689719875e-12, 6.6831091046132675e-12, 5.1499196581233516e-12), &st);
  // Wrench, near-straight helix: two branches ~X apart in sin(beta) with opposite cos were merged into one.
  rod.stiffness = {5.7097225838505054e-11, 1.9915901182902522e-10};
  rod.length = 7.7597785977510053e-08;
  const Solution four = checkWrench(rod, Vec3(-0.13714555047261023, 0.073038697503755579, 0.038350078211466396),
                                    Vec3(-0.32167938621875136, 0.17131466024680217, 0.089951366106093278), &st);
  EXPECT_EQ(four.branches.size(), 4u);
  expectClean(st);
  // Beyond double range: INVALID_INPUT with a message, never Inf (fuzzer: 1e190 everywhere).
  Rod huge;
  huge.stiffness = {1.3034546188519292e+190, 1.3034546188519292e+190};
  huge.length = 1.3034546188519292e+190;
  const double h = 1.3034546188519292e+190;
  const Solution ax = solveAxial(huge, h, h, h);
  EXPECT_TRUE(ax.status == Status::INVALID_INPUT || ax.status == Status::NO_EQUILIBRIUM) << toString(ax.status);
  EXPECT_FALSE(ax.message.empty());
  for (const auto& b : ax.branches) EXPECT_TRUE(finiteBranch(b));
  const Solution wr = solveWrench(huge, Vec3(h, h, h), Vec3(h, h, h));
  EXPECT_EQ(wr.status, Status::INVALID_INPUT);
  EXPECT_FALSE(wr.message.empty());
  // Elliptic, near-homoclinic with n_psi rounding to 1 (fuzzer / k -> 1 regime): psi and positions were NaN.
  const EllipticConstants c = constantsFromRoots(140.39662419583433, -0.015345123548123007, 1 - 1e-13, 1 + 1e-13, 1, 1);
  const EllipticConfiguration conf = solveConstants(Stiffness{1.0, 0.8}, 0.059568997237170129, c, 9);
  ASSERT_TRUE(conf.ok) << conf.message;
  for (const auto& x : conf.position) EXPECT_TRUE(x.allFinite());
  EXPECT_TRUE(std::isfinite(conf.residual));
}
