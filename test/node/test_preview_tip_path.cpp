// rostest: ~preview_tip_path and ~plan_tip_path from the node's held equilibrium (issue 18; test_preview_tip_path.test:
// the steel rod). The node is brought to a rod held at (0.6, 0.3, 0.1) L (~tip_pose from the straight rod); its
// gripper then turns about z by -1.5 rad in 40 steps. The preview finds the snap: its index and both equilibria are
// checked against an independent fine continuation (shooting over the Cosserat integrator, steps down to 1e-7),
// the Cosserat integration of the returned base wrenches and the discrete rod's Hessian. A plan to the turned pose
// from the same held equilibrium is found, previewed safe, every waypoint re-integrated (Cosserat, 1e-9 L) and its
// verdict confirmed (discrete Hessian), the last pose on the goal; the node, fed the plan through ~tip_pose, does
// exactly what the preview said (bit for bit) and ends on the goal without a snap.
#include <visualization_msgs/MarkerArray.h>

#include <functional>

#include "manipulation_node_util.h"

namespace {

using namespace manipulation_node;  // NOLINT: the shared fixture and checks

const Vec3 kStart(0.6, 0.3, 0.1);  // [L]
constexpr int kTurnSteps = 40;
constexpr double kTurn = -1.5;  // [rad] about z

Pose turned(double f) { return tipPose(kStart, Vec3(0.0, 0.0, kTurn * f)); }

TEST_F(ManipulationTest, PreviewFindsTheSnapAndThePlanAvoidsIt) {
  const double L = length(), A = rod().stiffness.A;
  // The node holds the rod at the start pose, reached from the straight rod in 10 steps to (0.8, -0.1, -0.2) L and
  // 20 on (this approach selects the branch below without a snap; the straight one ends in its other shape of equal
  // energy; so did the approach through (0.8, 0, -0.2) L before the continuation settled on the stable buckled shape
  // near the straight pose, 2026-12-25).
  RodConfiguration held;
  const Vec3 via(0.8, -0.1, -0.2);
  for (int i = 1; i <= 30; ++i) {
    const Vec3 p = i <= 10 ? Vec3(1.0, 0.0, 0.0) + (via - Vec3(1.0, 0.0, 0.0)) * (i / 10.0)
                           : via + (kStart - via) * ((i - 10) / 20.0);
    ASSERT_TRUE(hold(tipPose(p), &held)) << "approach step " << i;
  }
  ASSERT_EQ(held.stability, RodConfiguration::STABLE);
  // The branch this test is about: bent with m(0).z < -A/L (test_manipulation_preview.cpp's start).
  ASSERT_LT(baseMoment(held).z() * L / A, -1.0) << "the approach ended on another branch";

  // 1. The preview of the turning gripper, from the node's held equilibrium.
  std::vector<Pose> tips;
  for (int i = 1; i <= kTurnSteps; ++i) tips.push_back(turned(double(i) / kTurnSteps));
  const PreviewTipPath::Response pv = preview(tips, false, true);
  ASSERT_TRUE(pv.success) << pv.message;
  EXPECT_FALSE(pv.safe);
  ASSERT_GE(pv.snap_indices.size(), 1u) << pv.reason;
  ASSERT_EQ(pv.snap_from.size(), pv.snap_indices.size());
  ASSERT_EQ(pv.snap_to.size(), pv.snap_indices.size());
  ASSERT_EQ(pv.configurations.size(), tips.size());
  const std::size_t snap = pv.snap_indices.front();
  EXPECT_EQ(pv.first_unsafe, static_cast<int>(snap));
  // The independent fine continuation of the held branch along the turn: where it folds.
  const helix_rod::core::manipulation_testing::FineBranch fine =
      helix_rod::core::manipulation_testing::fineContinuation(rod(), baseForce(held), baseMoment(held), turned, 0.5,
                                                              1.0 / (5 * kTurnSteps));
  ASSERT_GT(fine.fold, 0.0) << "the fine continuation reached f = 0.5 without a fold";
  const int expected = static_cast<int>(std::ceil(fine.fold * kTurnSteps)) - 1;
  std::printf("[ preview ] fold at path fraction %.7f (fine continuation), snap at pose %zu (expected %d), %.4g J\n",
              fine.fold, snap, expected, pv.energy_released.front());
  EXPECT_EQ(static_cast<int>(snap), expected);
  EXPECT_GT(expected, 2);
  // Before the snap the preview is the fine branch at every pose.
  for (std::size_t i = 0; i < snap; ++i) {
    const double f = double(i + 1) / kTurnSteps;
    std::size_t k = 0;
    while (k + 1 < fine.f.size() && fine.f[k] < f - 1e-12) ++k;
    ASSERT_NEAR(fine.f[k], f, 1e-12);
    const helix_rod::core::ChartPoint want = helix_rod::core::chartPoint(rod(), fine.n[k], fine.m[k]);
    EXPECT_LT((chart(pv.configurations[i]) - want).norm(), 1e-7 * std::max(1.0, want.norm())) << "pose " << i;
    EXPECT_FALSE(pv.configurations[i].snapped);
  }
  // From: the folding branch's last equilibrium, at the fold's pose (Cosserat on its own tip pose).
  const RodConfiguration& from = pv.snap_from.front();
  const double f_from = quat(from.tip_pose.orientation).angularDistance(Quat::Identity()) / std::fabs(kTurn);
  EXPECT_NEAR(f_from, fine.fold, 1e-5);
  expectHeldAt(from, pose(from.tip_pose), false, "the equilibrium left behind");
  const helix_rod::core::ChartPoint fine_last = helix_rod::core::chartPoint(rod(), fine.n.back(), fine.m.back());
  EXPECT_LT((chart(from) - fine_last).norm(), 0.02 * fine_last.norm());
  // To: an equilibrium at the snap's pose, stable (the discrete Hessian too), on another branch.
  const RodConfiguration& to = pv.snap_to.front();
  EXPECT_EQ(to.stability, RodConfiguration::STABLE);
  expectHeldAt(to, tips[snap], true, "the equilibrium it snaps to");
  EXPECT_GT((chart(to) - fine_last).norm(), 1.0);
  EXPECT_EQ(chart(pv.configurations[snap]), chart(to));
  EXPECT_TRUE(pv.configurations[snap].snapped);
  EXPECT_GT(pv.energy_released.front(), 0.0);
  // ~preview shows it: the rods, the tip path and a mark at the snap.
  const auto drawn =
      ros::topic::waitForMessage<visualization_msgs::MarkerArray>("/helix_rod/preview", nh_, ros::Duration(10.0));
  ASSERT_TRUE(drawn != nullptr);
  std::size_t rods = 0, marks = 0;
  for (const auto& m : drawn->markers) {
    rods += m.ns == "preview_rods";
    marks += m.ns == "preview_path_marks" ? m.points.size() : 0;
  }
  EXPECT_GE(rods, pv.snap_indices.size());
  EXPECT_EQ(marks, pv.snap_indices.size());
  // The preview changed nothing the node shows.
  const auto latched = ros::topic::waitForMessage<RodConfiguration>("/helix_rod/configuration", nh_, ros::Duration(10));
  ASSERT_TRUE(latched != nullptr);
  EXPECT_EQ(latched->header.stamp, held.header.stamp);

  // 2. A plan to the turned pose from the node's held equilibrium: safe, checked independently.
  const Pose goal = turned(1.0);
  const PlanTipPath::Response r = plan(goal, false);
  expectSafePlan(r, goal, false);
  const auto planned = ros::topic::waitForMessage<nav_msgs::Path>("/helix_rod/planned_path", nh_, ros::Duration(10));
  ASSERT_TRUE(planned != nullptr);
  EXPECT_EQ(planned->poses.size(), r.path.poses.size());

  // 3. The node fed the plan does what the preview said, and ends on the goal in the planned equilibrium.
  const std::vector<Pose> path = poses(r.path);
  const PreviewTipPath::Response pp = preview(path, false);
  ASSERT_TRUE(pp.safe) << pp.reason;
  expectTheNodeDoesWhatThePreviewSaid(path, pp);
  RodConfiguration last;
  ASSERT_TRUE(hold(goal, &last));
  EXPECT_LT((chart(last) - chart(r.configurations.back())).norm(), 1e-6 * (1.0 + chart(last).norm()));
  EXPECT_FALSE(last.snapped);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_preview_tip_path");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  const int rc = RUN_ALL_TESTS();
  ros::shutdown();
  return rc;
}
