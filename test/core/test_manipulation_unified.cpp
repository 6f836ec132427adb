// The preview is what the node does (issue 18, item 2): previewTipPath runs a copy of the node's own follower
// (follow/rod_follower.h), so a path previewed and the same path fed pose by pose to a follower, as the node feeds
// ~tip_pose and grip_frame poses (RodNode::applyLoad -> RodFollower::follow), give the same equilibria bit for bit,
// the same verdicts, snaps and refusals; also with rules other than the defaults (change_tolerance, labels only),
// and from a start given by holdAt (a plan's start) as from the same equilibrium reached by following.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "helix_rod/follow/rod_follower.h"
#include "helix_rod/manipulation/goal_set.h"
#include "helix_rod/manipulation/tip_path.h"
#include "helix_rod/params/node_parameters.h"
#include "manipulation_testing.h"

namespace helix_rod::core {
namespace {

using namespace manipulation_testing;  // NOLINT: the shared checks of the manipulation tests

/// The issue's straight gripper path from the straight rod to (0.8, 0.1, 0) L in @p n poses, then a pose beyond
/// the reach (refused: the rod stays), then back inside.
std::vector<Pose> issuePathWithATautPull(double L, int n) {
  std::vector<Pose> tips;
  const Vec3 a(L, 0.0, 0.0), b = Vec3(0.8, 0.1, 0.0) * L;
  for (int i = 1; i <= n; ++i) {
    Pose q;
    q.position = a + (b - a) * (double(i) / n);
    tips.push_back(q);
  }
  tips.push_back(tipPose(L, Vec3(1.05, 0.1, 0.0)));  // farther than L: taut
  tips.push_back(tipPose(L, Vec3(0.78, 0.12, 0.02)));
  return tips;
}

/// Every pose of @p pv against what @p node (a copy of the follower the preview started from) does with it.
void expectTheNodesAnswer(RodFollower node, const std::vector<Pose>& tips, const PathPreview& pv) {
  ASSERT_EQ(pv.poses.size(), tips.size());
  const Rod rod = node.rod();
  std::size_t snaps = 0, refused = 0, unchanged = 0;
  for (std::size_t i = 0; i < tips.size(); ++i) {
    const FollowOutcome o = node.follow(Load::tipPose(tips[i]));
    const PreviewedPose& pp = pv.poses[i];
    ASSERT_EQ(pp.ok, o.ok) << "pose " << i << ": " << o.error;
    EXPECT_EQ(pp.unchanged, o.ok && o.unchanged) << "pose " << i;
    // Where the rod rests: the node's held equilibrium, bit for bit (none yet: the straight rod).
    const ChartPoint held = node.heldRod() ? chartPoint(rod, *node.heldRod()) : ChartPoint::Zero();
    EXPECT_EQ(chartPoint(rod, pp.equilibrium), held) << "pose " << i << ": " << pp.message;
    if (node.heldRod()) EXPECT_EQ(pp.equilibrium.tip_pose.position, node.heldRod()->tip_pose.position) << "pose " << i;
    if (!o.ok) {
      ++refused;
      EXPECT_EQ(pp.status, o.error_status) << "pose " << i;
      EXPECT_EQ(pp.message, o.error);
      EXPECT_EQ(pp.report.status, o.error_status);
      continue;
    }
    if (o.unchanged) {
      ++unchanged;
      continue;
    }
    snaps += o.settled.snapped;
    EXPECT_EQ(pp.snapped, o.settled.snapped) << "pose " << i;
    EXPECT_EQ(pp.verdict.stability, o.settled.verdict.stability) << "pose " << i;
    EXPECT_EQ(pp.verdict.margin, o.settled.verdict.margin) << "pose " << i;
    // The configuration the node publishes.
    EXPECT_EQ(pp.report.status, o.report.status);
    EXPECT_EQ(pp.report.message, o.report.message);
    EXPECT_EQ(pp.report.stability, o.report.stability);
    EXPECT_EQ(pp.report.stability_margin, o.report.stability_margin);
    EXPECT_EQ(pp.report.base_force, o.report.base_force);
    EXPECT_EQ(pp.report.base_moment, o.report.base_moment);
    EXPECT_EQ(pp.report.snapped, o.report.snapped);
  }
  EXPECT_EQ(pv.snaps.size(), snaps);
  std::printf("[ unified ] %zu poses: %zu snaps, %zu refused, %zu unchanged: the preview is the node's answer\n",
              tips.size(), snaps, refused, unchanged);
}

core::RodParameters steel() { return steelRod(); }

TEST(ManipulationUnified, PreviewIsTheNodesFollowerPoseByPose) {
  const core::RodParameters p = steel();
  NodeParameters defaults;
  defaults.rod = p;
  const RodFollower node(p, followerOptions(defaults));
  const std::vector<Pose> tips = issuePathWithATautPull(p.length, 20);
  const PathPreview pv = previewTipPath(node, tips);
  ASSERT_EQ(pv.poses.size(), tips.size());
  EXPECT_FALSE(pv.poses[20].ok);  // the taut pull
  EXPECT_EQ(pv.poses[20].status, Status::INVALID_INPUT);
  EXPECT_TRUE(pv.poses[21].ok);
  expectTheNodesAnswer(node, tips, pv);
  // The default-rule entry point is the same follower.
  const PathPreview pd = previewTipPath(p, HeldStart::straightRod(), tips);
  ASSERT_EQ(pd.poses.size(), pv.poses.size());
  for (std::size_t i = 0; i < tips.size(); ++i)
    EXPECT_EQ(chartPoint(node.rod(), pd.poses[i].equilibrium), chartPoint(node.rod(), pv.poses[i].equilibrium));
}

TEST(ManipulationUnified, OtherRulesAreTheNodesToo) {
  const core::RodParameters p = steel();
  NodeParameters rules;
  rules.rod = p;
  rules.prefer_stable = false;             // verdicts are labels: no snap, the unstable branch is followed
  rules.change_tolerance = 2e-3 * p.length;  // small moves publish nothing and the rod stays
  const RodFollower node(p, followerOptions(rules));
  std::vector<Pose> tips = issuePathWithATautPull(p.length, 20);
  // A few tiny moves at the end: below the change tolerance.
  for (int k = 1; k <= 3; ++k) {
    Pose q = tips.back();
    q.position.z() += 1e-5 * p.length * k;
    tips.push_back(q);
  }
  const PathPreview pv = previewTipPath(node, tips);
  EXPECT_TRUE(pv.snaps.empty()) << "prefer_stable false: no snap";
  EXPECT_FALSE(pv.safe);
  EXPECT_TRUE(pv.poses.back().unchanged);
  expectTheNodesAnswer(node, tips, pv);
}

TEST(ManipulationUnified, HoldAtIsTheSameStartAsFollowingThere) {
  const core::RodParameters p = steel();
  NodeParameters defaults;
  defaults.rod = p;
  const double L = p.length;
  // A node that reached a held equilibrium by following, and a follower told to hold it (a plan's start).
  RodFollower reached(p, followerOptions(defaults));
  ASSERT_TRUE(reached.follow(Load::tipPose(tipPose(L, Vec3(0.7, 0.2, 0.1), Vec3(0.0, 0.0, 0.4)))).ok);
  ASSERT_TRUE(reached.follow(Load::tipPose(tipPose(L, Vec3(0.68, 0.22, 0.1), Vec3(0.0, 0.1, 0.45)))).ok);
  ASSERT_TRUE(reached.heldRod() != nullptr);
  const RodFollower told = heldFollower(p, HeldStart::held(*reached.heldRod(), reached.stability()));
  ASSERT_TRUE(told.heldRod() != nullptr);
  std::vector<Pose> tips;
  for (int i = 1; i <= 12; ++i)
    tips.push_back(tipPose(L, Vec3(0.68 - 0.01 * i, 0.22, 0.1 + 0.01 * i), Vec3(0.0, 0.1, 0.45 - 0.15 * i)));
  const PathPreview a = previewTipPath(reached, tips), b = previewTipPath(told, tips);
  ASSERT_EQ(a.poses.size(), b.poses.size());
  for (std::size_t i = 0; i < tips.size(); ++i) {
    EXPECT_EQ(a.poses[i].ok, b.poses[i].ok) << "pose " << i;
    EXPECT_EQ(chartPoint(told.rod(), a.poses[i].equilibrium), chartPoint(told.rod(), b.poses[i].equilibrium))
        << "pose " << i;
    EXPECT_EQ(a.poses[i].snapped, b.poses[i].snapped);
  }
  expectTheNodesAnswer(told, tips, b);
  // holdAt refuses what is not an equilibrium and leaves the follower as it was.
  RodFollower f = told;
  EXPECT_FALSE(f.holdAt(ClampedEquilibrium(), Stability::STABLE));
  EXPECT_EQ(f.heldRod(), told.heldRod());
}

// What a refused held tip tells the node (RodNode::applyGripPose says "the gripper has pulled the rod taut").
TEST(ManipulationUnified, ARefusedTipSaysWhetherTheRodIsTaut) {
  const core::RodParameters p = steel();
  const double L = p.length;
  RodFollower f(p);
  ASSERT_TRUE(f.follow(Load::tipPose(tipPose(L, Vec3(0.8, 0.2, 0.1)))).ok);
  const auto held = f.heldRod();
  const FollowOutcome far = f.follow(Load::tipPose(tipPose(L, Vec3(1.02, 0.1, 0.0))));
  EXPECT_FALSE(far.ok);
  EXPECT_TRUE(far.taut);
  EXPECT_EQ(far.error_status, Status::INVALID_INPUT);
  EXPECT_NE(far.error.find("farther"), std::string::npos) << far.error;
  const FollowOutcome full = f.follow(Load::tipPose(tipPose(1.0, Vec3(L, 0.0, 0.0), Vec3(0.0, 0.0, 0.3))));
  EXPECT_FALSE(full.ok);  // at full reach only a twist about x fits
  EXPECT_TRUE(full.taut);
  Pose nan = tipPose(L, Vec3(0.5, 0.1, 0.0));
  nan.position.y() = std::nan("");
  const FollowOutcome bad = f.follow(Load::tipPose(nan));
  EXPECT_FALSE(bad.ok);
  EXPECT_FALSE(bad.taut);
  EXPECT_EQ(f.heldRod(), held);  // every refusal keeps the rod where it was
  const FollowOutcome back = f.follow(Load::tipPose(tipPose(L, Vec3(0.8, 0.21, 0.1))));
  EXPECT_TRUE(back.ok) << back.error;
  EXPECT_FALSE(back.taut);
}

}  // namespace
}  // namespace helix_rod::core
