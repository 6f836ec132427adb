// The gripper-path preview (manipulation/tip_path.h): a path with a known snap, its index and both equilibria
// checked against an independent fine continuation (shooting over the Cosserat integrator, reference/shooting.h),
// the Cosserat integration of the returned base wrenches and the discrete rod's Hessian; the issue's example.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <vector>

#include "helix_rod/manipulation/goal_set.h"
#include "helix_rod/manipulation/tip_path.h"
#include "manipulation_testing.h"

namespace helix_rod::core {
namespace {

using namespace manipulation_testing;  // NOLINT: the shared checks of the manipulation tests

// A rod held with its tip at (0.6, 0.3, 0.1) L, in the least-energy stable equilibrium bent with m(0).z < 0; the gripper then
// turns about z by -1.5 rad in 40 equal steps without moving. Somewhere on the way the equilibrium followed by
// the quasi-static rod reaches a fold and the rod snaps.
TEST(ManipulationPreview, SnapIndexAndBothEquilibriaAgainstAFineContinuationAndTheCosseratIntegrator) {
  const core::RodParameters p = steelRod();
  const Rod rod = Rod::fromParameters(p);
  const double L = rod.length, A = rod.stiffness.A;
  const Pose start_pose = tipPose(L, Vec3(0.6, 0.3, 0.1));
  ClampedEquilibrium start;
  bool found = false;
  for (const ClampedEquilibrium& e : heldEquilibriaAt(rod, start_pose)) {
    if (clampedStability(rod, e, StabilityBoundary::BOTH_CLAMPED).stability == Stability::STABLE &&
        e.base_moment.z() * L / A < -1.0 && (!found || e.energy < start.energy)) {
      start = e;
      found = true;
    }
  }
  ASSERT_TRUE(found) << "no stable equilibrium with m(0).z < -A/L at the start pose";
  const int N = 40;
  const double turn = -1.5;
  auto pose = [&](double f) { return tipPose(L, Vec3(0.6, 0.3, 0.1), Vec3(0.0, 0.0, turn * f)); };
  std::vector<Pose> tips;
  for (int i = 1; i <= N; ++i) tips.push_back(pose(double(i) / N));
  const PathPreview pv = previewTipPath(p, HeldStart::held(start), tips);
  ASSERT_EQ(pv.poses.size(), tips.size());
  EXPECT_FALSE(pv.safe);
  ASSERT_GE(pv.snaps.size(), 1u) << pv.reason;
  const SnapEvent& snap = pv.snaps.front();

  // The independent fine continuation of the start's branch: where it folds.
  const FineBranch fine = fineContinuation(rod, start.base_force, start.base_moment, pose, 0.5, 1.0 / (5 * N));
  ASSERT_GT(fine.fold, 0.0) << "the fine continuation reached f = 0.5 without a fold";
  const int expected = static_cast<int>(std::ceil(fine.fold * N)) - 1;  // the pose whose step contains the fold
  std::printf("[ preview ] fold at path fraction %.7f (fine continuation), snap at pose %zu of %d (expected %d), "
              "energy released %.4g J\n",
              fine.fold, snap.index, N, expected, snap.energy_released);
  EXPECT_EQ(static_cast<int>(snap.index), expected);
  EXPECT_GT(expected, 2);  // an interior snap, not at the first step
  EXPECT_FALSE(snap.from_at_target);  // a fold on the way

  // Before the snap the preview follows the fine branch at every pose.
  for (std::size_t i = 0; i < snap.index; ++i) {
    const double f = double(i + 1) / N;
    std::size_t k = 0;
    while (k + 1 < fine.f.size() && fine.f[k] < f - 1e-12) ++k;
    ASSERT_NEAR(fine.f[k], f, 1e-12) << "the fine continuation did not stop at pose " << i;
    const ChartPoint want = chartPoint(rod, fine.n[k], fine.m[k]);
    EXPECT_LT((chartPoint(rod, pv.poses[i].equilibrium) - want).norm(), 1e-7 * std::max(1.0, want.norm()))
        << "pose " << i;
    EXPECT_FALSE(pv.poses[i].snapped);
  }

  // `from`: the last equilibrium of the followed branch, at the fold's pose (the same fraction as the fine fold).
  const double f_from = poseRotationAngle(Quat::Identity(), snap.from.tip_pose.orientation) / std::fabs(turn);
  EXPECT_NEAR(f_from, fine.fold, 1e-5);
  const TipError ef =
      cosseratTipError(rod, snap.from.base_force, snap.from.base_moment, snap.from.tip_pose);
  ASSERT_TRUE(ef.ok);
  EXPECT_LT(ef.position, 1e-9);
  EXPECT_LT(ef.frame, 1e-9);
  const ChartPoint fine_last = chartPoint(rod, fine.n.back(), fine.m.back());
  EXPECT_LT((chartPoint(rod, snap.from) - fine_last).norm(), 0.02 * fine_last.norm())
      << "the equilibrium left behind is not the fine continuation's branch near its fold";

  // `to`: an equilibrium at the snap's pose (Cosserat), stable (discrete Hessian), on another branch.
  const TipError et =
      cosseratTipError(rod, snap.to.base_force, snap.to.base_moment, tips[snap.index]);
  ASSERT_TRUE(et.ok);
  EXPECT_LT(et.position, 1e-9);
  EXPECT_LT(et.frame, 1e-9);
  EXPECT_EQ(snap.to_verdict.stability, Stability::STABLE);
  EXPECT_GT(discreteHeldMinEigenvalue(rod, snap.to.base_force, snap.to.base_moment, 48), 0.0);
  EXPECT_GT((chartPoint(rod, snap.to) - fine_last).norm(), 1.0) << "the rod did not leave the folding branch";
  EXPECT_GT(snap.energy_released, 0.0);
  EXPECT_TRUE(snap.same_pose);
}

// The issue's example: a steel rod (d = 2 mm, L = 0.5 m) whose tip is carried in a straight line from the straight
// pose to (0.8, 0.1, 0) L with the base's orientation. Pushed in from full reach, the straight rod's buckled shapes
// lie nearly on a circle about the base axis; the pair across the plane of the offset is stable, the in-plane pair
// is not (the discrete rod's Hessian agrees on both, below). Sent as one pose (what the issue measured) the
// continuation from the straight rod used to start at 0.1 % of the way in the in-plane shape, an arbitrary member
// picked where the circle is flat to the residual's resolution, and "fold" at once: a snap the rod does not make.
// Now it settles on the stable shape across the plane as soon as the circle's breaking is resolved, as the preview
// of 100 poses does, and neither snaps; both end in equilibria of the same energy (the pair are mirror images).
TEST(ManipulationPreview, TheIssuesStraightGripperPathFromTheStraightRod) {
  const core::RodParameters p = steelRod();
  const double L = p.length;
  const Vec3 straight(L, 0.0, 0.0);
  const Pose goal = tipPose(L, Vec3(0.8, 0.1, 0.0));
  auto foldFraction = [&](const SnapEvent& s) {
    return (straight - s.from.tip_pose.position).norm() / (straight - goal.position).norm();
  };
  const PathPreview one = previewTipPath(p, HeldStart::straightRod(), {goal});
  for (const SnapEvent& ev : one.snaps)
    ADD_FAILURE() << "one pose: a snap at path fraction " << foldFraction(ev) << ": " << one.reason;
  ASSERT_TRUE(one.poses.front().ok) << one.poses.front().message;
  EXPECT_EQ(one.poses.front().verdict.stability, Stability::STABLE);

  std::vector<Pose> tips;
  for (int i = 1; i <= 100; ++i) {
    Pose q;
    q.position = straight + (goal.position - straight) * (i / 100.0);
    tips.push_back(q);
  }
  const PathPreview pv = previewTipPath(p, HeldStart::straightRod(), tips);
  ASSERT_EQ(pv.poses.size(), tips.size());
  const Rod rod = Rod::fromParameters(p);
  for (std::size_t i : {std::size_t(0), std::size_t(1), std::size_t(10), std::size_t(50), std::size_t(99)}) {
    const PreviewedPose& q = pv.poses[i];
    ASSERT_TRUE(q.ok) << "pose " << i << ": " << q.message;
    const double eig = discreteHeldMinEigenvalue(rod, q.equilibrium.base_force, q.equilibrium.base_moment, 64);
    EXPECT_EQ(q.verdict.stability == Stability::STABLE, eig > 0.0)
        << "pose " << i << ": margin " << q.verdict.margin << ", discrete Hessian " << eig;
  }
  // Where it snaps, it snaps from an equilibrium that is not stable or at a fold.
  for (const SnapEvent& ev : pv.snaps) EXPECT_TRUE(!ev.from_at_target || ev.from_verdict.stability != Stability::STABLE);
  // The four buckled shapes at the first pose: the pair across the plane of the offset (m(0) along y) stable, the
  // in-plane pair (m(0) along z) not, by the chart's verdict and by the discrete Hessian alike.
  int across = 0, in_plane = 0;
  for (const ClampedEquilibrium& e : heldEquilibriaAt(rod, tips.front())) {
    if (e.energy > 1.0) continue;  // the low-energy ones: nearly straight
    const StabilityVerdict v = clampedStability(rod, e, StabilityBoundary::BOTH_CLAMPED);
    const double eig = discreteHeldMinEigenvalue(rod, e.base_force, e.base_moment, 64);
    EXPECT_EQ(v.stability == Stability::STABLE, eig > 0.0) << "margin " << v.margin << ", discrete " << eig;
    if (std::fabs(e.base_moment.y()) > 10.0 * std::fabs(e.base_moment.z())) {
      ++across;
      EXPECT_EQ(v.stability, Stability::STABLE);
    } else if (std::fabs(e.base_moment.z()) > 10.0 * std::fabs(e.base_moment.y())) {
      ++in_plane;
      EXPECT_NE(v.stability, Stability::STABLE);
    }
  }
  EXPECT_EQ(across, 2);
  EXPECT_EQ(in_plane, 2);
  EXPECT_TRUE(pv.snaps.empty()) << pv.reason;
  EXPECT_NEAR(one.poses.front().equilibrium.energy, pv.poses.back().equilibrium.energy,
              1e-9 * pv.poses.back().equilibrium.energy);
  std::printf("[ preview ] 100 poses: %zu snaps, min margin %.3g; one pose: E %.10g J, 100 poses: E %.10g J\n",
              pv.snaps.size(), pv.min_margin, one.poses.front().equilibrium.energy,
              pv.poses.back().equilibrium.energy);
}

// A safe path (small moves around a stable equilibrium with a large margin) is safe, and the limits decide.
TEST(ManipulationPreview, SafeFollowsTheLimits) {
  const core::RodParameters p = steelRod();
  const Rod rod = Rod::fromParameters(p);
  const ClampedEquilibrium e0 = clampedEquilibrium(clampedRod(rod, Vec3(-8.0, 3.0, 1.0) * rod.stiffness.A /
                                                                       (rod.length * rod.length),
                                                              Vec3(0.5, -1.0, 2.0) * rod.stiffness.A / rod.length));
  std::vector<Pose> tips;
  for (int i = 1; i <= 5; ++i) {
    Pose q = e0.tip_pose;
    q.position += Vec3(-0.01, 0.005, 0.0) * rod.length * i;
    tips.push_back(q);
  }
  const PathPreview pv = previewTipPath(p, HeldStart::held(e0), tips);
  ASSERT_TRUE(pv.safe) << pv.reason;
  EXPECT_TRUE(pv.snaps.empty());
  EXPECT_GT(pv.min_margin, 0.1);
  HeldRodLimits strict;
  strict.max_strain = 0.5 * pv.max_strain;
  const PathPreview tight = previewTipPath(p, HeldStart::held(e0), tips, strict);
  EXPECT_FALSE(tight.safe);
  EXPECT_NE(tight.reason.find("strain"), std::string::npos) << tight.reason;
  strict = HeldRodLimits();
  strict.min_margin = pv.min_margin + 0.01;
  EXPECT_FALSE(previewTipPath(p, HeldStart::held(e0), tips, strict).safe);
  // Farther than L: no equilibrium at that pose, the rod stays, not safe.
  tips.push_back(tipPose(rod.length, Vec3(1.2, 0.0, 0.0)));
  const PathPreview far = previewTipPath(p, HeldStart::held(e0), tips);
  EXPECT_FALSE(far.safe);
  EXPECT_FALSE(far.poses.back().ok);
  EXPECT_EQ(far.poses.back().status, Status::INVALID_INPUT);
  EXPECT_EQ(far.first_unsafe, 5);
}

}  // namespace
}  // namespace helix_rod::core
