// rostest: the issue's example through the node (issue 18; test_plan_tip_path.test: the steel rod). The straight
// gripper motion from the straight rod to (0.8, 0.1, 0) L is not safe from its first step (near-neutral buckled
// shapes next to the straight rod, or a snap): the preview says so, and the node fed the same poses through ~tip_pose
// does exactly what the preview said (bit for bit). A plan
// from the straight rod to the same pose is found, previewed safe, every waypoint re-integrated by the Cosserat
// reference (1e-9 L) with its verdict confirmed by the discrete Hessian, the last pose on the goal (1e-9 L), and the
// node fed the plan follows it without a snap. Bad requests say why; the node keeps running.
#include "manipulation_node_util.h"

namespace {

using namespace manipulation_node;  // NOLINT: the shared fixture and checks

TEST_F(ManipulationTest, TheIssuesStraightMotionIsNotSafeAndThePlanIs) {
  const double L = length();
  const Pose goal = tipPose(Vec3(0.8, 0.1, 0.0));
  straighten();
  // The straight gripper motion, 5 poses (finer, the first poses have no stable equilibrium the node finds: it
  // refuses them, and the preview says so; expectTheNodeDoesWhatThePreviewSaid checks that too).
  std::vector<Pose> tips;
  const Vec3 a(L, 0.0, 0.0);
  for (int i = 1; i <= 5; ++i) tips.push_back(Pose{a + (goal.position - a) * (i / 5.0), Quat::Identity()});
  const PreviewTipPath::Response pv = preview(tips, true);
  ASSERT_TRUE(pv.success) << pv.message;
  // Not safe: next to the straight rod the buckled shapes are near-neutral (margins below the requested 1e-3), or
  // the rod snaps; where it snaps, it lands held at that pose.
  EXPECT_FALSE(pv.safe);
  EXPECT_EQ(pv.first_unsafe, 0);
  for (std::size_t k = 0; k < pv.snap_indices.size(); ++k)
    expectHeldAt(pv.snap_to[k], tips[pv.snap_indices[k]], true, "where a snap lands");
  // From the straight rod, the node does what the preview said; also on a finer path, where it refuses poses.
  straighten();
  expectTheNodeDoesWhatThePreviewSaid(tips, pv);
  std::vector<Pose> fine;
  for (int i = 1; i <= 12; ++i) fine.push_back(Pose{a + (goal.position - a) * (i / 60.0), Quat::Identity()});
  const PreviewTipPath::Response pf = preview(fine, true);
  ASSERT_TRUE(pf.success) << pf.message;
  straighten();
  expectTheNodeDoesWhatThePreviewSaid(fine, pf);

  // The plan from the straight rod.
  const PlanTipPath::Response r = plan(goal, true);
  expectSafePlan(r, goal, true);
  // The node, straightened, follows it: the preview of the plan, pose by pose, and no snap.
  straighten();
  const std::vector<Pose> path = poses(r.path);
  const PreviewTipPath::Response pp = preview(path, true);
  ASSERT_TRUE(pp.safe) << pp.reason;
  expectTheNodeDoesWhatThePreviewSaid(path, pp);
  for (const RodConfiguration& c : pp.configurations) EXPECT_FALSE(c.snapped);
}

TEST_F(ManipulationTest, BadRequestsSayWhy) {
  const Pose goal = tipPose(Vec3(0.8, 0.1, 0.0));
  // A margin no equilibrium has (the margin is at most 1): the start is refused with the reason.
  PlanTipPath::Response r = plan(goal, true, 1.5);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.failure, "START_INVALID") << r.message;
  EXPECT_NE(r.message.find("margin"), std::string::npos) << r.message;
  // A goal beyond the reach.
  r = plan(tipPose(Vec3(1.2, 0.0, 0.0)), true);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.failure, "INVALID_INPUT") << r.message;
  // A path in a frame tf does not know, an empty path, a NaN: success false with the reason.
  PreviewTipPath srv;
  srv.request.path = pathMsg({goal});
  srv.request.path.poses[0].header.frame_id = "no_such_frame";
  ASSERT_TRUE(preview_.call(srv));
  EXPECT_FALSE(srv.response.success);
  EXPECT_NE(srv.response.message.find("no_such_frame"), std::string::npos) << srv.response.message;
  srv.request.path.poses.clear();
  ASSERT_TRUE(preview_.call(srv));
  EXPECT_FALSE(srv.response.success);
  srv.request.path = pathMsg({goal});
  srv.request.path.poses[0].pose.position.y = std::nan("");
  ASSERT_TRUE(preview_.call(srv));
  EXPECT_FALSE(srv.response.success);
  EXPECT_NE(srv.response.message.find("NaN"), std::string::npos) << srv.response.message;
  // A pose beyond the reach is answered (the rod stays, INVALID_INPUT there), not safe.
  const PreviewTipPath::Response far = preview({goal, tipPose(Vec3(1.1, 0.0, 0.0))}, true);
  ASSERT_TRUE(far.success) << far.message;
  EXPECT_FALSE(far.safe);
  ASSERT_EQ(far.configurations.size(), 2u);
  EXPECT_EQ(far.configurations[1].status, RodConfiguration::INVALID_INPUT);
  EXPECT_EQ(chart(far.configurations[1]), chart(far.configurations[0])) << "the rod stays where it was";
  // The node still answers.
  RodConfiguration c;
  EXPECT_TRUE(hold(goal, &c));
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_plan_tip_path");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  const int rc = RUN_ALL_TESTS();
  ros::shutdown();
  return rc;
}
