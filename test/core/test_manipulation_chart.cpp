// The chart's validity checks (manipulation/chart_validity.h): the safe ball around the unloaded rod, the segment
// check against an independent fine scan of verdicts (no accepted segment crosses a conjugate point; the crossing
// ones are rejected), the gripper's pose step along a segment, and the conservative self-contact test against a
// brute-force sampling.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "helix_rod/manipulation/chart_validity.h"
#include "helix_rod/stability/clamped_stability.h"
#include "helix_rod/util.h"
#include "manipulation_testing.h"

namespace helix_rod::core {
namespace {

using manipulation_testing::steelRod;

/// The issue's goal equilibrium at (0.8, 0.1, 0) L (stable, margin 0.0034), as a chart point.
ChartPoint issueGoal() {
  ChartPoint x;
  x << -42.912, -6.43482, 0.0, -0.329438, 5.61622, -0.428327;
  return x;
}

/// The mirror image through the base's x-y plane (z -> -z): n' = R n, m' = -R m (a moment is an axial vector).
ChartPoint mirrorZ(const ChartPoint& x) {
  ChartPoint y = x;
  y[2] = -x[2];
  y[3] = -x[3];
  y[4] = -x[4];
  return y;
}

/// An independent fine scan: the verdict (clampedStability, both ends) at @p M interior points of a -> b.
struct Scan {
  bool unstable = false;
  double min_margin = 1.0;
};
Scan fineScan(const Rod& rod, const ChartPoint& a, const ChartPoint& b, int M) {
  Scan s;
  for (int i = 1; i < M; ++i) {
    const ChartPoint x = a + (b - a) * (double(i) / M);
    const StabilityVerdict v =
        clampedStability(rod, clampedEquilibrium(chartRod(rod, x)), StabilityBoundary::BOTH_CLAMPED);
    s.unstable = s.unstable || v.stability != Stability::STABLE;
    s.min_margin = std::min(s.min_margin, v.margin);
  }
  return s;
}

TEST(ManipulationChart, ChartPointsRoundTrip) {
  const Rod rod = Rod::fromParameters(steelRod());
  const ChartPoint x = issueGoal();
  const ClampedRod c = chartRod(rod, x);
  ASSERT_TRUE(c.ok);
  EXPECT_LT((chartPoint(rod, c.base_force, c.base_moment) - x).norm(), 1e-13 * x.norm());
  EXPECT_LT((chartPoint(rod, clampedEquilibrium(c)) - x).norm(), 1e-13 * x.norm());
}

// The premise of not tracking det dT/dx near x = 0: every chart point with |x| <= safe_radius is stable with the
// capped margin 1 (no conjugate point within 2 L), whatever the Poisson ratio (the chart depends on nu alone).
TEST(ManipulationChart, EveryPointOfTheSafeBallIsStableWithTheCappedMargin) {
  const double r = SegmentOptions().safe_radius;
  std::mt19937 g(18);
  std::normal_distribution<double> nd(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (double nu : {-0.5, 0.0, 0.3, 0.5}) {
    core::RodParameters p = steelRod();
    p.poisson_ratio = nu;
    const Rod rod = Rod::fromParameters(p);
    double worst = 1.0;
    for (int i = 0; i < 60; ++i) {
      ChartPoint x;
      for (int k = 0; k < 6; ++k) x[k] = nd(g);
      x *= r * (i < 10 ? 1.0 : std::cbrt(u(g))) / x.norm();  // the sphere itself, then the ball
      const StabilityVerdict v =
          clampedStability(rod, clampedEquilibrium(chartRod(rod, x)), StabilityBoundary::BOTH_CLAMPED);
      ASSERT_EQ(v.stability, Stability::STABLE) << "nu " << nu << " x " << x.transpose() << ": " << v.note;
      worst = std::min(worst, v.margin);
    }
    EXPECT_EQ(worst, 1.0) << "nu " << nu;
  }
}

// Segments whose ends are valid but whose middle may be unstable: the chord between an out-of-plane buckled
// equilibrium and its mirror image passes the planar shapes, unstable when compressed this much. Where an
// independent fine scan of verdicts finds the crossing, checkSegment must reject the segment.
TEST(ManipulationChart, SegmentsThroughAConjugatePointCrossingAreRejected) {
  const core::RodParameters p = steelRod();
  const Rod rod = Rod::fromParameters(p);
  const HeldRodChecker checker(p, HeldRodLimits());
  // The issue's goal at 1.0 and 0.9 of its base wrench, and a shallow pair: the stable buckled equilibrium at
  // (0.95, 0.05, 0) L (margin 5e-4) and its mirror, whose planar middle has margin -5e-4.
  ChartPoint shallow;
  shallow << -40.36, -2.20, 0.0, 0.06, -2.77, -0.04;
  int det_rejections = 0, crossings = 0;
  for (const ChartPoint& a : {issueGoal(), ChartPoint(0.9 * issueGoal()), shallow}) {
    const ChartPoint b = mirrorZ(a);
    // Limits that both ends meet (the shallow pair's ends are below the default 1e-3).
    HeldRodLimits limits;
    const double end_margin = std::min(checker.check(a).verdict.margin, checker.check(b).verdict.margin);
    limits.min_margin = std::min(limits.min_margin, 0.5 * end_margin);
    const HeldRodChecker c(p, limits);
    ASSERT_TRUE(c.check(a).valid && c.check(b).valid) << a.transpose() << ": end margin " << end_margin;
    const Scan s = fineScan(rod, a, b, 100);
    const SegmentCheck seg = c.checkSegment(a, b);
    crossings += s.unstable;
    if (s.unstable) {
      EXPECT_FALSE(seg.valid) << a.transpose();
      EXPECT_LT(seg.fraction, 1.0);
      det_rejections += seg.failure == ChartFailure::CONJUGATE_POINT;
    }
    std::printf("[ chart ] mirror pair |x| = %.1f, end margin %.1e: fine-scan min margin %.2e; checkSegment: %s %s\n",
                a.norm(), end_margin, s.min_margin, seg.valid ? "valid" : toString(seg.failure), seg.message.c_str());
  }
  EXPECT_GE(crossings, 2);
  EXPECT_GE(det_rejections, 1) << "no crossing was caught by the det dT/dx tracking itself";
}

// Random segments between valid points near the stability boundary (margin < 0.1): no segment that checkSegment
// accepts has an unstable point in an independent fine scan; most of the fine-stable ones are accepted.
TEST(ManipulationChart, AcceptedSegmentsNeverCrossAConjugatePoint) {
  const core::RodParameters p = steelRod();
  const Rod rod = Rod::fromParameters(p);
  const HeldRodChecker checker(p, HeldRodLimits());
  std::mt19937 g(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> nd(0.0, 1.0);
  int accepted = 0, fine_stable = 0, crossing = 0, segments = 0;
  while (segments < 8) {
    ChartPoint a, b;
    ChartCheck ca, cb;
    do {
      for (int k = 0; k < 6; ++k) a[k] = (k < 3 ? 45.0 : 8.0) * u(g);
      ca = checker.check(a);
    } while (!ca.valid || ca.verdict.margin > 0.1);
    ChartPoint e;
    for (int k = 0; k < 6; ++k) e[k] = nd(g);
    b = a + (1.0 + 2.0 * (u(g) + 1.0)) * e.normalized();
    cb = checker.check(b);
    if (!cb.valid) continue;
    ++segments;
    const Scan s = fineScan(rod, a, b, 80);
    const SegmentCheck seg = checker.checkSegment(a, b);
    if (seg.valid) {
      ++accepted;
      EXPECT_FALSE(s.unstable) << "accepted a segment that crosses: " << a.transpose() << " -> " << b.transpose();
      EXPECT_GE(s.min_margin, 0.5 * HeldRodLimits().min_margin - 1e-3);
    }
    fine_stable += !s.unstable;
    crossing += s.unstable;
  }
  std::printf("[ chart ] %d random segments near the boundary: %d fine-stable, %d crossing; %d accepted\n", segments,
              fine_stable, crossing, accepted);
  EXPECT_GE(accepted, (3 * fine_stable) / 4);
}

// Successive checkpoints of a segment (the gripper's waypoints) are at most one pose step apart, and the segment's
// end is the last of them.
TEST(ManipulationChart, CheckpointsAreAtMostOnePoseStepApart) {
  const core::RodParameters p = steelRod();
  const HeldRodChecker checker(p, HeldRodLimits());
  SegmentRequest keep;
  keep.keep_checkpoints = true;
  const SegmentCheck seg = checker.checkSegment(ChartPoint::Zero(), issueGoal(), keep);
  ASSERT_TRUE(seg.valid) << seg.message;
  ASSERT_GE(seg.checkpoints.size(), 5u);
  EXPECT_EQ(seg.checkpoints.back().x, issueGoal());
  Pose prev;
  prev.position = Vec3(p.length, 0.0, 0.0);
  double worst = 0.0;
  for (const ChartCheck& c : seg.checkpoints) {
    ASSERT_TRUE(c.valid);
    worst = std::max(worst, poseStepRatio(prev, c.equilibrium.tip_pose, p.length, checker.segmentOptions().pose_step));
    prev = c.equilibrium.tip_pose;
  }
  std::printf("[ chart ] straight rod -> the issue's goal: %zu checkpoints, largest step %.3f pose steps\n",
              seg.checkpoints.size(), worst);
  EXPECT_LE(worst, 1.0);
}

// heldSelfContact is conservative: it never misses a contact that a brute-force sampling at d/4 finds, and a rod
// closed into a circle touches itself, a straight one does not.
TEST(ManipulationChart, SelfContactNeverMissesABruteForceContact) {
  core::RodParameters p = steelRod();
  p.diameter = 0.01;  // L/d = 50: loops touch
  const Rod rod = Rod::fromParameters(p);
  const double L = rod.length, d = p.diameter;
  EXPECT_FALSE(heldSelfContact(chartRod(rod, ChartPoint::Zero()), d).contact);
  ChartPoint circle = ChartPoint::Zero();
  circle[5] = 2.0 * kPi;  // m(0) = 2 pi A/L about z: a closed circle, the tip on the base
  EXPECT_TRUE(heldSelfContact(chartRod(rod, circle), d).contact);
  std::mt19937 g(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int contacts = 0, agree = 0;
  for (int i = 0; i < 60; ++i) {
    // Near the closed circle and the coils of one to two turns (pitch around d): some touch, some do not.
    ChartPoint x;
    for (int k = 0; k < 3; ++k) x[k] = 3.0 * u(g);
    x[3] = 2.0 * u(g);
    x[4] = 2.0 * u(g);
    x[5] = 2.0 * kPi * (1.25 + 0.75 * u(g));
    const ClampedRod c = chartRod(rod, x);
    ASSERT_TRUE(c.ok);
    std::vector<CenterlineSample> smp;
    sampleClamped(c, static_cast<std::size_t>(4.0 * L / d) + 1, &smp);
    std::vector<double> s;
    std::vector<Vec3> r;
    for (const CenterlineSample& q : smp) {
      s.push_back(q.s);
      r.push_back(q.position);
    }
    const SelfContact brute = sampledSelfContact(s, r, d, clampedMaxCurvature(c));
    const SelfContact held = heldSelfContact(c, d);
    if (brute.contact) {
      ++contacts;
      EXPECT_TRUE(held.contact) << "missed: " << x.transpose() << " brute distance " << brute.distance;
    }
    if (held.contact && !brute.contact) {
      // A reported contact is a gap below d + h (h <= d/2) or a fold.
      EXPECT_LT(brute.distance, 1.5 * d + 0.25 * d) << x.transpose();
    }
    agree += held.contact == brute.contact;
  }
  std::printf("[ chart ] self-contact: %d of 60 random rods touch (brute force), %d verdicts agree\n", contacts,
              agree);
  EXPECT_GE(contacts, 3);
}

}  // namespace
}  // namespace helix_rod::core
