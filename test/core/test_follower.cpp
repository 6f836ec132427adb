// The follower (follow/rod_follower.h) without ROS: what the node publishes for each input kind. Its first load
// agrees with the service's one-shot answers (follow/answers.h); later loads are the core's continuation of the
// followed equilibrium (helix, cantilever, held rod); a rejected load, a load below change_tolerance and a refused
// reconfiguration leave the followed state as it was; the snap at a fold, ghosts, axis frames, reconfiguration.
#include <gtest/gtest.h>

#include <cmath>

#include "helix_rod/equilibria/clamped.h"
#include "helix_rod/equilibria/continuation.h"
#include "helix_rod/follow/answers.h"
#include "helix_rod/follow/rod_follower.h"
#include "helix_rod/geometry/frames.h"
#include "helix_rod/stability/clamped_stability.h"
#include "search_reference.h"

using namespace helix_rod::core;
namespace core = helix_rod::core;  // core::RodParameters, as the node writes it

namespace {

const Vec3 kForce(0.0, 0.0, 20.0), kTorque(6.0, 0.0, 0.0);  // README's first load: R = 0.3 m, nearly straight
const Vec3 kFoldTorque(0.05, 0.0, 1.0);                      // test_continuation: a tension fold near F = 2.5 N

FollowerOptions options(bool stability, bool prefer) {
  FollowerOptions o;
  o.compute_stability = stability;
  o.prefer_stable = prefer;
  o.sampling.chord_tolerance = 0.01 * core::RodParameters().diameter;
  return o;
}

Pose readmeTip() {  // README's CLAMPED_POSE example: (30, 10, 5) mm, turned 0.4 rad about z
  return Pose{Vec3(0.03, 0.01, 0.005), Quat(0.98007, 0.0, 0.0, 0.19867).normalized()};
}

}  // namespace

TEST(Follower, FirstWrenchTakesTheServicesBranch) {
  for (const bool prefer : {true, false}) {
    RodFollower f(core::RodParameters(), options(true, prefer));
    const FollowOutcome o = f.follow(Load::wrench(kForce, kTorque));
    ASSERT_TRUE(o.ok) << o.error;
    const Solution sol = solveWrench(f.rod(), kForce, kTorque);
    const HelixAnswer a = answerHelix(f.rod(), sol, f.rodParameters().diameter, "direct", 0, f.options());
    EXPECT_EQ(o.report.branch_index, a.selected);
    EXPECT_EQ(o.report.branch_count, static_cast<int>(sol.branches.size()));
    EXPECT_EQ(o.report.stability, a.branches[a.selected].stability);
    EXPECT_DOUBLE_EQ(o.report.beta, a.branches[a.selected].beta);
    EXPECT_TRUE(o.helix);
    EXPECT_EQ(o.report.boundary, Boundary::FREE);
    ASSERT_NE(f.helixBranch(), nullptr);
    EXPECT_DOUBLE_EQ(f.helixBranch()->beta, o.branch.beta);
    EXPECT_EQ(f.lastLoad().kind, Load::Kind::WRENCH);
  }
}

TEST(Follower, LaterWrenchesAreTheContinuationOfTheFollowedBranch) {
  RodFollower f(core::RodParameters(), options(false, false));
  Vec3 F0(0.0, 0.0, 0.5);
  ASSERT_TRUE(f.follow(Load::wrench(F0, kFoldTorque)).ok);
  HelixBranch prev = *f.helixBranch();
  for (double F = 0.7; F < 2.3; F += 0.2) {
    const Vec3 F1(0.0, 0.0, F);
    const FollowOutcome o = f.follow(Load::wrench(F1, kFoldTorque));
    ASSERT_TRUE(o.ok) << o.error;
    const Solution sol = solveWrench(f.rod(), F1, kFoldTorque);
    const ContinuationResult c = followBranch(f.rod(), prev, F0, kFoldTorque, F1, kFoldTorque, sol);
    EXPECT_EQ(o.report.branch_index, c.index) << "F = " << F;
    EXPECT_FALSE(o.report.branch_lost);
    EXPECT_EQ(o.report.stability, Stability::UNKNOWN);  // compute_stability false
    prev = sol.branches[c.index];
    F0 = F1;
  }
}

TEST(Follower, FoldLosesTheBranchAndSaysSo) {
  RodFollower f(core::RodParameters(), options(false, false));
  ASSERT_TRUE(f.follow(Load::wrench(Vec3(0.0, 0.0, 0.5), kFoldTorque)).ok);
  ASSERT_TRUE(f.helixBranch()->tension);
  const FollowOutcome o = f.follow(Load::wrench(Vec3(0.0, 0.0, 5.0), kFoldTorque));
  ASSERT_TRUE(o.ok);
  EXPECT_TRUE(o.report.branch_lost);
  EXPECT_FALSE(o.report.snapped);
  EXPECT_EQ(o.report.message, "followed branch lost at a fold; picked by the default rule");
  EXPECT_NE(o.warning.find("ended at a fold"), std::string::npos) << o.warning;
  EXPECT_FALSE(o.warning_throttled);
  EXPECT_FALSE(o.branch.tension);  // the default rule's compression branch
}

TEST(Follower, FoldWithStableBranchesPreferredSnapsOrSaysNoneIsStable) {
  RodFollower f(core::RodParameters(), options(true, true));
  ASSERT_TRUE(f.follow(Load::wrench(Vec3(0.0, 0.0, 0.5), kFoldTorque)).ok);
  const FollowOutcome o = f.follow(Load::wrench(Vec3(0.0, 0.0, 5.0), kFoldTorque));
  ASSERT_TRUE(o.ok);
  EXPECT_TRUE(o.report.branch_lost);
  const Solution sol = solveWrench(f.rod(), Vec3(0, 0, 5.0), kFoldTorque);
  const std::vector<StabilityVerdict> v = branchStabilities(f.rod(), sol);
  EXPECT_EQ(o.report.stability, v[o.report.branch_index].stability);
  if (o.report.snapped) {
    EXPECT_EQ(o.report.stability, Stability::STABLE);
    EXPECT_EQ(o.report.message.rfind("snapped: the followed branch ended at a fold", 0), 0u) << o.report.message;
  } else {
    EXPECT_EQ(o.report.message, "the followed branch ended at a fold and no branch of this load is stable");
  }
}

TEST(Follower, ChangeToleranceKeepsThePublishedState) {
  FollowerOptions opt = options(true, false);
  opt.change_tolerance = 1e-4;  // [m]
  RodFollower f(core::RodParameters(), opt);
  ASSERT_TRUE(f.follow(Load::wrench(kForce, kTorque)).ok);
  const double beta = f.helixBranch()->beta;
  const FollowOutcome small = f.follow(Load::wrench(kForce + Vec3(0.0, 0.0, 1e-6), kTorque));
  ASSERT_TRUE(small.ok);
  EXPECT_TRUE(small.unchanged);
  EXPECT_DOUBLE_EQ(f.helixBranch()->beta, beta);  // continued from the published state
  const FollowOutcome large = f.follow(Load::wrench(kForce, kTorque * 3.0));
  ASSERT_TRUE(large.ok);
  EXPECT_FALSE(large.unchanged);
  EXPECT_NE(f.helixBranch()->beta, beta);
}

TEST(Follower, RejectedLoadKeepsTheState) {
  RodFollower f(core::RodParameters(), options(true, true));
  ASSERT_TRUE(f.follow(Load::wrench(kForce, kTorque)).ok);
  const double beta = f.helixBranch()->beta;
  const FollowOutcome o = f.follow(Load::wrench(Vec3::Zero(), Vec3::Zero()));
  EXPECT_FALSE(o.ok);
  EXPECT_EQ(o.error.rfind("INVALID_INPUT: ", 0), 0u) << o.error;
  EXPECT_DOUBLE_EQ(f.helixBranch()->beta, beta);
  EXPECT_DOUBLE_EQ(f.lastLoad().force.z(), kForce.z());
  EXPECT_FALSE(f.follow(Load()).ok);  // NONE
}

TEST(Follower, GhostsAreTheOtherBranchesWithTheirVerdicts) {
  FollowerOptions opt = options(true, true);
  opt.ghosts = true;
  RodFollower f(core::RodParameters(), opt);
  const FollowOutcome o = f.follow(Load::wrench(kForce, kTorque));
  ASSERT_TRUE(o.ok);
  const Solution sol = solveWrench(f.rod(), kForce, kTorque);
  const std::vector<StabilityVerdict> v = branchStabilities(f.rod(), sol);
  ASSERT_EQ(o.ghosts.size(), sol.branches.size() - 1);
  std::size_t g = 0;
  for (std::size_t i = 0; i < sol.branches.size(); ++i) {
    if (static_cast<int>(i) == o.report.branch_index) continue;
    EXPECT_EQ(o.ghosts[g].stable, v[i].stability == Stability::STABLE);
    EXPECT_NEAR((o.ghosts[g].shape->tipPose().position - sol.branches[i].tip_pose.position).norm(), 0.0, 1e-15);
    ++g;
  }
}

TEST(Follower, HelixPosesAreTheTipAndTheAxisFrame) {
  RodFollower f(core::RodParameters(), options(false, false));
  const FollowOutcome o = f.follow(Load::wrench(kForce, kTorque));
  ASSERT_TRUE(o.ok);
  const Eigen::Matrix3d R = o.axis.orientation.toRotationMatrix();
  EXPECT_NEAR((R.col(2) - o.branch.axis_direction).norm(), 0.0, 1e-15);
  EXPECT_NEAR((R.col(0) - o.branch.e_rho_tip).norm(), 0.0, 1e-15);
  EXPECT_EQ((o.axis.position - o.branch.axis_point).norm(), 0.0);
  EXPECT_EQ((o.tip.position - o.branch.tip_pose.position).norm(), 0.0);
  EXPECT_EQ(o.shape, nullptr);  // a helix is drawn from its branch
  EXPECT_NEAR((o.drawable()->tipPose().position - o.tip.position).norm(), 0.0, 1e-15);
}

TEST(Follower, AxialLoadIsTheUniqueHelix) {
  RodFollower f(core::RodParameters(), options(true, true));
  const FollowOutcome o = f.follow(Load::axial(0.5, 0.3, 0.2));
  ASSERT_TRUE(o.ok) << o.error;
  const Solution sol = solveAxial(f.rod(), 0.5, 0.3, 0.2);
  ASSERT_EQ(sol.branches.size(), 1u);
  EXPECT_DOUBLE_EQ(o.report.radius, sol.branches[0].radius);
  EXPECT_NE(o.report.stability, Stability::UNKNOWN);
}

TEST(Follower, ClampedWrenchIsTheCantileverContinuedFromTheLastOne) {
  FollowerOptions opt = options(true, true);
  opt.clamped_wrench = true;
  RodFollower f(core::RodParameters(), opt);
  const Vec3 F1(0.0, 5.0, 0.0), M1(0.1, 0.0, 0.0), F2(0.0, 6.0, 1.0);
  const FollowOutcome a = f.follow(Load::wrench(F1, M1));
  ASSERT_TRUE(a.ok) << a.error;
  EXPECT_EQ(a.report.boundary, Boundary::CLAMPED);
  EXPECT_EQ(a.report.branch_count, 1);
  ASSERT_TRUE(f.cantilever());
  // The service's answer to the same load: the same equilibrium (its search only adds others).
  const ClampedTarget target{false, F1, M1, Pose{}};
  const ClampedAnswer s =
      answerClamped(f.rod(), f.rodParameters().diameter, solveClampedWrench(f.rod(), F1, M1), Boundary::CLAMPED,
                    &target, f.options());
  ASSERT_TRUE(s.ok);
  EXPECT_NEAR((s.selected.base_moment - f.cantilever()->base_moment).norm(), 0.0, 1e-12);
  EXPECT_EQ(s.branches.front().stability, a.report.stability);
  // The next load continues from it.
  ClampedOptions co;
  co.find_others = false;
  const ClampedSolution warm = continueClampedWrench(f.rod(), *f.cantilever(), F2, M1, co);
  const FollowOutcome b = f.follow(Load::wrench(F2, M1));
  ASSERT_TRUE(b.ok) << b.error;
  ASSERT_TRUE(warm.ok());
  EXPECT_NEAR((warm.selected.base_moment - f.cantilever()->base_moment).norm(), 0.0, 1e-12);
  EXPECT_NEAR((b.tip.position - warm.selected.tip_pose.position).norm(), 0.0, 1e-12);
  ASSERT_TRUE(b.clamped);
  const Pose axis = clampedAxisFrame(*b.clamped);
  EXPECT_EQ((b.axis.position - axis.position).norm(), 0.0);
}

TEST(Follower, TipPoseIsTheHeldRodAndBeyondReachIsRefused) {
  RodFollower f(core::RodParameters(), options(false, false));
  const FollowOutcome a = f.follow(Load::tipPose(readmeTip()));
  ASSERT_TRUE(a.ok) << a.error;
  EXPECT_EQ(a.report.boundary, Boundary::BOTH_CLAMPED);
  EXPECT_LT(a.report.residual, 1e-9);
  ASSERT_TRUE(f.heldRod());
  EXPECT_NEAR((a.tip.position - readmeTip().position).norm(), 0.0, 1e-9 * f.rod().length);
  const auto held = f.heldRod();
  const FollowOutcome far = f.follow(Load::tipPose(Pose{Vec3(0.05, 0.0, 0.0), Quat::Identity()}));
  EXPECT_FALSE(far.ok);
  EXPECT_NE(far.error.find("INVALID_INPUT"), std::string::npos) << far.error;
  EXPECT_EQ(f.heldRod(), held);
  EXPECT_EQ(f.lastLoad().kind, Load::Kind::TIP_POSE);
}

TEST(Follower, ConstantsAreTheGeneralConfiguration) {
  RodFollower f(core::RodParameters(), options(true, true));
  const FollowOutcome o = f.follow(Load::elliptic(core::EllipticConstants{12904.3, 36.0, 113.07, 20000.0}));
  ASSERT_TRUE(o.ok) << o.error;
  EXPECT_EQ(o.report.status, Status::GENERAL);
  EXPECT_NE(o.report.stability, Stability::UNKNOWN);
  EXPECT_NEAR((o.axis.orientation * Vec3::UnitZ() - Vec3::UnitZ()).norm(), 0.0, 1e-15);
  EXPECT_EQ(f.helixBranch(), nullptr);
  EXPECT_FALSE(f.follow(Load::elliptic(core::EllipticConstants{NAN, 0, 0, 1})).ok);
}

TEST(Follower, ReconfigureResolvesTheCurrentLoadOrRefusesAsAWhole) {
  RodFollower f(core::RodParameters(), options(false, false));
  bool resolved = true;
  EXPECT_TRUE(f.reconfigure(f.rodParameters(), f.options(), &resolved).ok);  // nothing followed yet
  EXPECT_FALSE(resolved);
  ASSERT_TRUE(f.follow(Load::wrench(kForce, kTorque)).ok);
  const double turns = f.follow(Load::wrench(kForce, kTorque)).report.turns;
  core::RodParameters longer;
  longer.length *= 2.0;
  const FollowOutcome o = f.reconfigure(longer, f.options(), &resolved);
  ASSERT_TRUE(o.ok) << o.error;
  EXPECT_TRUE(resolved);
  EXPECT_NEAR(o.report.turns, 2.0 * turns, 1e-9 * turns);  // R and theta do not depend on L
  EXPECT_DOUBLE_EQ(o.report.length, longer.length);
  // The boundary switched while a wrench is followed: the wrench is a cantilever's dead load now.
  FollowerOptions clamped = f.options();
  clamped.clamped_wrench = true;
  const FollowOutcome c = f.reconfigure(longer, clamped, &resolved);
  ASSERT_TRUE(c.ok) << c.error;
  EXPECT_TRUE(resolved);
  EXPECT_EQ(c.report.boundary, Boundary::CLAMPED);
  EXPECT_TRUE(f.cantilever());
  // A rule that does not change what the load gives: no re-solve.
  FollowerOptions tolerant = f.options();
  tolerant.change_tolerance = 1e-3;
  EXPECT_TRUE(f.reconfigure(longer, tolerant, &resolved).ok);
  EXPECT_FALSE(resolved);
  EXPECT_DOUBLE_EQ(f.options().change_tolerance, 1e-3);
}

TEST(Follower, RefusedReconfigurationChangesNothing) {
  RodFollower f(core::RodParameters(), options(false, false));
  const Pose tip{Vec3(0.039, 0.0, 0.0), Quat::Identity()};
  ASSERT_TRUE(f.follow(Load::tipPose(tip)).ok);
  const auto held = f.heldRod();
  core::RodParameters shorter;
  shorter.length = 0.03;  // the held tip is beyond its reach
  bool resolved = true;
  const FollowOutcome o = f.reconfigure(shorter, f.options(), &resolved);
  EXPECT_FALSE(o.ok);
  EXPECT_FALSE(resolved);
  EXPECT_DOUBLE_EQ(f.rodParameters().length, core::RodParameters().length);
  EXPECT_EQ(f.heldRod(), held);
  core::RodParameters invalid;
  invalid.youngs_modulus = -1.0;
  const FollowOutcome bad = f.reconfigure(invalid, f.options(), &resolved);
  EXPECT_FALSE(bad.ok);
  EXPECT_NE(bad.error.find("youngs_modulus"), std::string::npos) << bad.error;
  EXPECT_DOUBLE_EQ(f.rodParameters().youngs_modulus, core::RodParameters().youngs_modulus);
}

TEST(Follower, AGripperCarriedIntoAHighTensionKeepsItsBranchThroughTheSegmentedChart) {
  // The steel rod held at both ends, its gripper carried from 0.85 to 0.97 L with the end turned by 2 rad
  // and back: the tension grows to ~3000 A/L^2, where the answer is a segmented chart (clamped.h), and falls again.
  // Every pose is answered on the followed branch, STABLE, without a snap; what is drawn ends at the gripper; the
  // way back ends on one chart again, at the equilibrium the way in had there.
  const core::RodParameters p = search_reference::steelParameters();
  RodFollower f(p, options(true, true));
  const double L = p.length, A = f.rod().stiffness.A;
  const Pose far = search_reference::farBeyondOneChartTip(L);
  const Vec3 r = far.position;
  const Quat q = far.orientation;
  std::vector<double> path;
  for (int k = 0; k <= 12; ++k) path.push_back(0.85 + 0.15 * k / 12.0);
  for (int k = 11; k >= 0; --k) path.push_back(0.85 + 0.15 * k / 12.0);
  Eigen::Matrix<double, 6, 1> first = Eigen::Matrix<double, 6, 1>::Zero();
  double largest = 0.0;
  int segmented = 0;
  for (std::size_t i = 0; i < path.size(); ++i) {
    const Pose tip{path[i] * r, q};
    const FollowOutcome o = f.follow(Load::tipPose(tip));
    ASSERT_TRUE(o.ok) << i << ": " << o.error;
    ASSERT_TRUE(o.clamped);
    EXPECT_EQ(o.report.stability, Stability::STABLE) << i << ": " << o.report.stability_note;
    EXPECT_FALSE(o.report.snapped) << i;
    EXPECT_LT(o.report.residual, 1e-9) << i;
    EXPECT_LT((o.drawable()->tipPose().position - tip.position).norm(), 1e-9 * L) << i;
    const double T = o.clamped->base_force.norm() * L * L / A;
    largest = std::max(largest, T);
    segmented += o.clamped->rod.segmented();
    Eigen::Matrix<double, 6, 1> x;
    x << o.clamped->base_force * (L * L / A), o.clamped->base_moment * (L / A);
    if (i == 0) first = x;
    if (i + 1 == path.size()) {
      EXPECT_FALSE(o.clamped->rod.segmented());
      EXPECT_LT((x - first).norm(), 1e-6 * (1.0 + first.norm()));
    }
  }
  EXPECT_GT(largest, 2000.0);
  EXPECT_GT(segmented, 2);
}

TEST(Follower, AFirstHeldPoseANoiseLevelOffsetFromTheAxisIsNotASnap) {
  // The steel rod's first held pose a ten-thousandth and a hundred-thousandth of the way from the straight pose to
  // (0.1, 0.1, 0.1) L (offsets 1.4e-5 and 1.4e-6 L): the near-circle of the first buckled shape is broken below the
  // residual's resolution, the continuation's end is an arbitrary member (plain margins +-4e-11), and the follower
  // reported UNSTABLE and "snapped" along the mode to another member, a jump the rod does not make. Now the end is
  // decided as one of a circle (ClampedPose.PushedInANoiseLevelOffset...): STABLE, margin 0, no snap.
  const core::RodParameters p = search_reference::steelParameters();
  const double L = p.length;
  for (double f : {1e-4, 1e-5}) {
    SCOPED_TRACE(::testing::Message() << "fraction " << f);
    RodFollower fo(p, options(true, true));
    const Pose tip{((1.0 - f) * Vec3(1.0, 0.0, 0.0) + f * Vec3(0.1, 0.1, 0.1)) * L, Quat::Identity()};
    const FollowOutcome o = fo.follow(Load::tipPose(tip));
    ASSERT_TRUE(o.ok) << o.error;
    EXPECT_FALSE(o.report.snapped) << o.report.message;
    EXPECT_EQ(o.report.stability, Stability::STABLE) << o.report.stability_note;
    EXPECT_NE(o.report.stability_note.find("near-circle"), std::string::npos) << o.report.stability_note;
    EXPECT_LT((o.drawable()->tipPose().position - tip.position).norm(), 1e-9 * L);
  }
}
