// Scene planning (scene.h): the adaptive sample count meets the chord tolerance without gross oversampling, a
// straight rod becomes one cylinder, and a many-turn rod stays within the vertex budget with a warning.
// The chord deviation is measured independently on a dense resampling of the closed-form centerline.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "helix_rod/geometry/centerline.h"
#include "helix_rod/equilibria/helix.h"
#include "helix_rod/geometry/scene.h"

using namespace helix_rod::core;

namespace {

/// Largest distance of the curve from the polyline through n uniform samples, each chord checked against 64
/// points of the arc between its ends.
double chordDeviation(const HelixBranch& b, std::size_t n) {
  double worst = 0.0;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double s0 = b.length * i / (n - 1), s1 = b.length * (i + 1) / (n - 1);
    const Vec3 p0 = positionAt(b, s0), p1 = positionAt(b, s1);
    const Vec3 d = (p1 - p0).normalized();
    for (int j = 1; j < 64; ++j) {
      const Vec3 q = positionAt(b, s0 + (s1 - s0) * j / 64.0) - p0;
      worst = std::max(worst, (q - q.dot(d) * d).norm());
    }
  }
  return worst;
}

HelixBranch selected(const Rod& rod, const Vec3& F, const Vec3& M) {
  const Solution s = solveWrench(rod, F, M);
  EXPECT_FALSE(s.branches.empty());
  return s.branches.at(selectBranch(s, nullptr));
}

}  // namespace

TEST(Scene, AdaptiveCountMeetsChordTolerance) {
  const Rod rod = Rod::fromParameters(RodParameters{});
  const std::vector<std::pair<Vec3, Vec3>> loads = {
      {Vec3(0, 0, 20.0), Vec3(6.0, 0, 0)},      // a few turns
      {Vec3(0, 0, 475.0), Vec3(6.0, 0, 0)},     // tight, many turns
      {Vec3(0, 0, 4.75), Vec3(0.3, 0, 0.2)},    // loose
      {Vec3(1.0, 2.0, -3.0), Vec3(0.5, -0.2, 0.1)}};
  for (const auto& [F, M] : loads) {
    const HelixBranch b = selected(rod, F, M);
    for (double tol : {5e-5, 1e-5, 1e-6}) {
      SceneOptions o;
      o.chord_tolerance = tol;
      o.max_samples = 1000000;
      const ScenePlan plan = planScene(b, o);
      if (plan.cylinder) {
        EXPECT_LE(chordDeviation(b, 2), tol);
        continue;
      }
      const double dev = chordDeviation(b, plan.samples);
      EXPECT_LE(dev, tol) << "samples " << plan.samples << " kappa " << b.curvature;
      // Not grossly oversampled: with half the segments the tolerance is exceeded (unless at min_samples).
      if (plan.samples > 2 * o.min_samples) {
        const std::size_t half = (plan.samples - 1) / 2 + 1;
        EXPECT_GT(chordDeviation(b, half), tol) << "samples " << plan.samples;
      }
    }
  }
}

TEST(Scene, StraightRodIsOneCylinder) {
  const Rod rod = Rod::fromParameters(RodParameters{});
  SceneOptions o;
  o.chord_tolerance = 5e-5;
  const HelixBranch straight = selected(rod, Vec3(0, 0, 10.0), Vec3(0, 0, 0.1));
  EXPECT_TRUE(planScene(straight, o).cylinder);
  // Nearly straight: a tiny perpendicular torque bends it by far less than the tolerance.
  const HelixBranch nearly = selected(rod, Vec3(0, 0, 100.0), Vec3(1e-7, 0, 0));
  EXPECT_LE(chordDeviation(nearly, 2), o.chord_tolerance);
  EXPECT_TRUE(planScene(nearly, o).cylinder);
  // A visibly bent rod is not.
  EXPECT_FALSE(planScene(selected(rod, Vec3(0, 0, 20.0), Vec3(6.0, 0, 0)), o).cylinder);
}

TEST(Scene, ManyTurnRodStaysWithinVertexBudget) {
  RodParameters p;
  const Rod rod0 = Rod::fromParameters(p);
  // A helix of the paper's rod with its length raised to 1e4 turns.
  HelixBranch b = selected(rod0, Vec3(0, 0, 20.0), Vec3(6.0, 0, 0));
  p.length = 1e4 * 2.0 * 3.14159265358979 * b.radius / std::fabs(b.sin_beta);
  const HelixBranch big = selected(Rod::fromParameters(p), Vec3(0, 0, 20.0), Vec3(6.0, 0, 0));
  ASSERT_GT(big.turns, 9000.0);
  SceneOptions o;
  o.chord_tolerance = 5e-5;
  o.max_samples = 100000;
  o.max_vertices = 300000;
  const ScenePlan plan = planScene(big, o);
  EXPECT_FALSE(plan.cylinder);
  EXPECT_LE(plan.vertices(), o.max_vertices);
  EXPECT_GE(plan.sides, 3);
  EXPECT_FALSE(plan.warning.empty());
  EXPECT_NE(plan.warning.find("max_tube_vertices"), std::string::npos) << plan.warning;
  // Within budget nothing is simplified and nothing is said.
  const ScenePlan small = planScene(b, o);
  EXPECT_TRUE(small.warning.empty()) << small.warning;
  EXPECT_EQ(small.sides, o.tube_sides);
}
