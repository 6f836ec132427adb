// The verdicts of clamped equilibria on the chart's own derivative (StabilityOptions::chart_derivative, the default)
// against the path before it, the Jacobi equations integrated by rk8pd along the chart (chart_derivative = false):
// the same verdicts, first conjugate points and margins, over random charts on rods over six decades (both boundary
// kinds) and over the equilibria the clamped solvers return; the critical mode is a null direction of the pose at s*
// (Cosserat integrator, central differences).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "clamped_testing.h"
#include "helix_rod/stability/clamped_stability.h"

namespace helix_rod::core {
namespace {

using testing::decadeRods;
using testing::makeRod;
using testing::NamedRod;
using testing::randomUnit;

struct Tally {
  int chart = 0, other = 0, unstable = 0, found = 0;
  double worst_lstar = 0.0;
};

/// Both paths on the equilibrium of chart @p c under its own tip load / at its own tip pose.
void compareVerdicts(const Rod& rod, const ClampedRod& c, StabilityBoundary bd, Tally* t, const std::string& name) {
  SCOPED_TRACE(name + " " + toString(bd));
  const ClampedEquilibrium e = clampedEquilibrium(c);
  StabilityOptions on_chart, integrated;
  on_chart.chart_derivative_cantilever = true;  // (both ends: the default)
  integrated.chart_derivative = false;
  const StabilityVerdict a = clampedStability(rod, e, bd, on_chart), b = clampedStability(rod, e, bd, integrated);
  ASSERT_NE(a.stability, Stability::UNKNOWN) << a.note;
  ASSERT_NE(b.stability, Stability::UNKNOWN) << b.note;
  EXPECT_FALSE(b.chart);
  EXPECT_EQ(a.stability, b.stability) << a.note << " | " << b.note;
  EXPECT_EQ(a.mode.found, b.mode.found);
  // A margin within the horizon: both find the same first conjugate point of the continued solution.
  if (a.mode.found && b.mode.found) {
    EXPECT_NEAR(a.critical_length, b.critical_length, 1e-7) << a.note << " | " << b.note;
    EXPECT_NEAR(a.margin, b.margin, 1e-7);
    t->worst_lstar = std::max(t->worst_lstar, std::fabs(a.critical_length - b.critical_length));
    ++t->found;
  }
  (a.chart ? t->chart : t->other) += 1;
  t->unstable += a.stability == Stability::UNSTABLE;
}

}  // namespace

TEST(EquilibriumStabilityChart, VerdictsOnTheChartsDerivativeMatchTheIntegratedJacobiEquations) {
  std::mt19937_64 g(77);
  std::uniform_real_distribution<double> U(std::log(0.05), std::log(20.0));
  Tally t;
  for (const NamedRod& nr : decadeRods()) {
    const double A = nr.rod.stiffness.A, L = nr.rod.length;
    for (int i = 0; i < 8; ++i) {
      const Vec3 nh = std::exp(U(g)) * randomUnit(g), mh = std::exp(U(g)) * randomUnit(g);
      const ClampedRod c = clampedRod(nr.rod, nh * A / (L * L), mh * A / L);
      ASSERT_TRUE(c.ok) << c.message;
      for (StabilityBoundary bd : {StabilityBoundary::BOTH_CLAMPED, StabilityBoundary::CANTILEVER})
        compareVerdicts(nr.rod, c, bd, &t, std::string(nr.name) + " #" + std::to_string(i));
    }
  }
  std::printf("[ chart    ] random charts: %d verdicts on the chart's derivative, %d on the other paths; %d unstable; "
              "first conjugate point within the horizon %d times, worst |l*_chart - l*_integrated|/L = %.2e\n",
              t.chart, t.other, t.unstable, t.found, t.worst_lstar);
  EXPECT_GE(t.chart, 60);
  EXPECT_GE(t.unstable, 10);
  EXPECT_GE(t.found, 20);
}

TEST(EquilibriumStabilityChart, ManyRandomChartsOnThreeRods) {
  // The chart's scan samples at twice the integrated path's largest step (exact g, g' at every sample): 600 charts of
  // three rods, |n| L^2/A and |m(0)| L/A log-uniform in [0.05, 40], both boundary kinds, against the integrated path.
  std::mt19937_64 g(12345);
  std::normal_distribution<double> Nd(0.0, 1.0);
  std::uniform_real_distribution<double> U(std::log(0.05), std::log(40.0));
  const Rod rods[] = {makeRod(3.89e9, 0.25, 5e-3, 0.04), makeRod(200e9, 0.3, 0.05, 20.0), makeRod(1e6, 0.49, 2e-3, 0.3)};
  Tally t;
  for (int i = 0; i < 300; ++i) {
    const Rod& rod = rods[i % 3];
    const double A = rod.stiffness.A, L = rod.length;
    const Vec3 nh = std::exp(U(g)) * randomUnit(g), mh = std::exp(U(g)) * randomUnit(g);
    const ClampedRod c = clampedRod(rod, nh * A / (L * L), mh * A / L);
    ASSERT_TRUE(c.ok);
    for (StabilityBoundary bd : {StabilityBoundary::BOTH_CLAMPED, StabilityBoundary::CANTILEVER})
      compareVerdicts(rod, c, bd, &t, "random " + std::to_string(i));
  }
  std::printf("[ chart    ] 600 verdicts: %d on the chart's derivative, %d unstable, worst |dl*|/L = %.2e\n", t.chart,
              t.unstable, t.worst_lstar);
  EXPECT_GE(t.chart, 550);
}

TEST(EquilibriumStabilityChart, SolvedEquilibriaAndTheirCriticalModes) {
  // Every equilibrium the solvers find for a few dead loads and tip poses (the verdicts the node attaches), both
  // paths; the chart path's critical mode is a null direction of the pose at s* (held) by central differences of the
  // Cosserat integrator started from the perturbed base wrench.
  const Rod rod = makeRod(3.89e9, 0.25, 5e-3, 0.04);
  const double A = rod.stiffness.A, L = rod.length;
  Tally t;
  const Vec3 loads[][2] = {{Vec3(-3.0, 2.0, 0.5), Vec3(0.3, -0.8, 0.4)}, {Vec3(1.0, -4.0, 2.0), Vec3(-0.5, 1.5, -2.0)},
                           {Vec3(-12.0, 1.0, 0.3), Vec3(2.5, 0.2, 0.3)}};
  for (const auto& ld : loads) {
    const ClampedSolution s = solveClampedWrench(rod, ld[0] * A / (L * L), ld[1] * A / L);
    if (s.ok()) compareVerdicts(rod, s.selected.rod, StabilityBoundary::CANTILEVER, &t, "wrench");
    for (const ClampedEquilibrium& e : s.others) compareVerdicts(rod, e.rod, StabilityBoundary::CANTILEVER, &t, "other");
  }
  const Pose poses[] = {
      Pose{Vec3(0.6 * L, 0.2 * L, 0.1 * L), Quat(Eigen::AngleAxisd(0.8, Vec3(0.2, 0.3, 1.0).normalized()))},
      Pose{Vec3(0.7 * L, -0.1 * L, 0.3 * L), Quat(Eigen::AngleAxisd(2.0, Vec3(1.0, 0.1, 0.0).normalized()))}};
  int modes = 0;
  for (const Pose& p : poses) {
    const ClampedSolution s = solveClampedPose(rod, p);
    ASSERT_TRUE(s.ok()) << s.message;
    std::vector<const ClampedEquilibrium*> all{&s.selected};
    for (const ClampedEquilibrium& e : s.others) all.push_back(&e);
    for (const ClampedEquilibrium* e : all) {
      compareVerdicts(rod, e->rod, StabilityBoundary::BOTH_CLAMPED, &t, "pose");
      StabilityOptions o;
      o.mode_samples = 11;
      const StabilityVerdict v = clampedStability(rod, *e, StabilityBoundary::BOTH_CLAMPED, o);
      if (!v.chart || !v.mode.found) continue;
      const double eps = 1e-6;
      auto at = [&](double sg) {
        CosseratState b = clampedState(e->rod, 0.0);
        b.n += sg * eps * v.mode.base_wrench.head<3>();
        b.m += sg * eps * v.mode.base_wrench.tail<3>();
        return integrateCosserat(rod.stiffness, b, 0.0, v.mode.arc_length, 2).states.back();
      };
      const CosseratState plus = at(1.0), minus = at(-1.0);
      EXPECT_LT((plus.r - minus.r).norm() / (2.0 * eps * L), 1e-4) << v.note;
      EXPECT_LT(Eigen::AngleAxisd(plus.D * minus.D.transpose()).angle() / (2.0 * eps), 1e-4) << v.note;
      ASSERT_EQ(v.mode.s.size(), 11u);
      EXPECT_LT(v.mode.dr.front().norm() + v.mode.dphi.front().norm(), 1e-14);
      ++modes;
    }
  }
  std::printf("[ chart    ] solved equilibria: %d verdicts on the chart's derivative, %d on the other paths; %d modes "
              "checked\n", t.chart, t.other, modes);
  EXPECT_GE(t.chart, 4);
  EXPECT_GE(modes, 1);
}

}  // namespace helix_rod::core
