// The gripper-path planner (manipulation/planner.h) on start/goal pairs whose straight gripper path snaps: a plan is
// found, previewed safe, every waypoint re-integrated by the Cosserat reference to 1e-9 L and its verdict confirmed
// by the discrete Hessian, the last tip pose on the goal to 1e-9 L; its failures say why.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "helix_rod/manipulation/goal_set.h"
#include "helix_rod/manipulation/planner.h"
#include "manipulation_testing.h"
#include "search_reference.h"

namespace helix_rod::core {
namespace {

using namespace manipulation_testing;  // NOLINT: the shared checks of the manipulation tests

/// The straight gripper path from @p start to @p goal in @p n poses (position linear, orientation slerp).
std::vector<Pose> straightPath(const Pose& start, const Pose& goal, int n) {
  std::vector<Pose> tips;
  for (int i = 1; i <= n; ++i) {
    const double f = double(i) / n;
    Pose q;
    q.position = start.position + (goal.position - start.position) * f;
    q.orientation = start.orientation.slerp(f, goal.orientation);
    tips.push_back(q);
  }
  return tips;
}

/// Every check of a plan that does not trust the planner.
void expectIndependentlySafe(const core::RodParameters& p, const HeldStart& start, const Pose& goal,
                             const PlanOptions& opt, const PlanResult& r) {
  const Rod rod = Rod::fromParameters(p);
  const double L = rod.length;
  ASSERT_TRUE(r.ok) << toString(r.failure) << ": " << r.reason;
  ASSERT_GE(r.goal_index, 0);
  ASSERT_LT(r.goal_index, static_cast<int>(r.goals.size()));
  EXPECT_TRUE(r.goals[r.goal_index].check.valid);
  ASSERT_EQ(r.tip_path.size(), r.equilibria.size());
  ASSERT_EQ(r.tip_path.size(), r.verdicts.size());
  ASSERT_GE(r.tip_path.size(), 2u);
  EXPECT_LE(r.max_pose_step, 1.0 + 1e-12);
  // The quasi-static preview of the gripper path from the start, run again here: safe, no snap, on the plan.
  const PathPreview pv = previewTipPath(p, start, r.tip_path, opt.limits);
  EXPECT_TRUE(pv.safe) << pv.reason;
  EXPECT_TRUE(pv.snaps.empty());
  ASSERT_EQ(pv.poses.size(), r.equilibria.size());
  // (The same equilibrium to 1e-4, scaled, relative: two solves of one equilibrium at a pose next to the straight
  // rod differ by ~1e-6 there, its tension as ill-conditioned as the end's shortening is small.)
  for (std::size_t i = 1; i < pv.poses.size(); ++i) {
    const ChartPoint a = chartPoint(rod, pv.poses[i].equilibrium), b = chartPoint(rod, r.equilibria[i]);
    EXPECT_LT((a - b).norm(), 1e-4 * std::max(1.0, b.norm())) << "the preview follows the plan at pose " << i;
  }
  // Every waypoint: the Cosserat integration of its base wrench lands on its tip pose; the discrete rod's Hessian
  // is positive definite there.
  double worst_pos = 0.0, worst_frame = 0.0, least_eig = 1e300;
  for (std::size_t i = 0; i < r.tip_path.size(); ++i) {
    const ClampedEquilibrium& e = r.equilibria[i];
    const TipError te = cosseratTipError(rod, e.base_force, e.base_moment, r.tip_path[i]);
    ASSERT_TRUE(te.ok) << "waypoint " << i;
    worst_pos = std::max(worst_pos, te.position);
    worst_frame = std::max(worst_frame, te.frame);
    EXPECT_EQ(r.verdicts[i].stability, Stability::STABLE) << "waypoint " << i;
    EXPECT_GE(r.verdicts[i].margin, opt.limits.min_margin) << "waypoint " << i;
    if (i == 0 && start.straight) continue;  // the straight rod at distance L: the reduced problem, no Hessian
    const double eig = discreteHeldMinEigenvalue(rod, e.base_force, e.base_moment, 48);
    EXPECT_GT(eig, 0.0) << "waypoint " << i << " margin " << r.verdicts[i].margin;
    least_eig = std::min(least_eig, eig);
    if (opt.limits.use_box) {
      EXPECT_GE((r.tip_path[i].position - opt.limits.box_min).minCoeff(), 0.0) << "waypoint " << i;
      EXPECT_GE((opt.limits.box_max - r.tip_path[i].position).minCoeff(), 0.0) << "waypoint " << i;
    }
  }
  EXPECT_LT(worst_pos, 1e-9);
  EXPECT_LT(worst_frame, 1e-9);
  // The ends: the start pose, and the goal pose to 1e-9 L (the last equilibrium integrated lands on it).
  EXPECT_LT((r.tip_path.front().position - startTipPose(rod, start).position).norm(), 1e-12 * L);
  EXPECT_LT((r.tip_path.back().position - goal.position).norm(), 1e-9 * L);
  const TipError last =
      cosseratTipError(rod, r.equilibria.back().base_force, r.equilibria.back().base_moment, goal);
  EXPECT_LT(last.position, 1e-9);
  EXPECT_LT(last.frame, 1e-9);
  std::printf("[ planner ] %s: %zu gripper poses, %zu chart vertices, goal %d of %zu, min margin %.4f, "
              "Cosserat %.1e L / %.1e rad, least Hessian eigenvalue %.3g, %.3f s (search %.3f s, %ld verdicts)\n",
              r.direct ? "direct" : "OMPL", r.tip_path.size(), r.chart_path.size(), r.goal_index, r.goals.size(),
              pv.min_margin, worst_pos, worst_frame, least_eig, r.total_time, r.search_time, r.counters.verdicts);
}

// The issue's example: from the straight rod to (0.8, 0.1, 0) L with the base's orientation. The gripper sent
// straight to the goal in one move was said to snap at path fraction 0.001; that was the continuation's artefact
// (test_manipulation_preview: it now settles on the stable buckled shape and does not snap); the plan does not. The
// goal pose has at least two stable equilibria (the in-plane mirror images, margin 0.0034, and others across the
// plane and twisted); the discrete Hessian agrees on every stable one and on the clearly unstable ones.
TEST(ManipulationPlanner, TheIssuesExampleIsPlannedWithoutASnap) {
  const core::RodParameters p = steelRod();
  const Rod rod = Rod::fromParameters(p);
  const Pose goal = tipPose(p.length, Vec3(0.8, 0.1, 0.0));
  const PlanOptions opt;
  const PlanResult r = planTipPath(p, HeldStart::straightRod(), goal, opt);
  expectIndependentlySafe(p, HeldStart::straightRod(), goal, opt, r);
  int valid = 0;
  for (const GoalCandidate& g : r.goals) {
    valid += g.check.valid;
    if (g.check.failure == ChartFailure::UNSTABLE && g.check.verdict.margin < -0.1) {
      const ClampedEquilibrium& e = g.check.equilibrium;
      EXPECT_LT(discreteHeldMinEigenvalue(rod, e.base_force, e.base_moment, 48), 0.0);
    }
  }
  // Every valid goal is stable by the discrete rod's Hessian too (the complete search finds more of them than the
  // two in-plane mirror images the earlier search saw: out-of-plane and twisted shapes).
  for (const GoalCandidate& g : r.goals)
    if (g.check.valid)
      EXPECT_GT(discreteHeldMinEigenvalue(rod, g.check.equilibrium.base_force, g.check.equilibrium.base_moment, 48),
                0.0);
  EXPECT_GE(valid, 2);
}

// A rod held at (0.6, 0.3, 0.1) L whose gripper turns by -1.5 rad about z: the straight gripper path snaps at pose 7
// of 40 (test_manipulation_preview); the planned one does not.
TEST(ManipulationPlanner, TheTurningGripperIsPlannedWithoutASnap) {
  const core::RodParameters p = steelRod();
  const Rod rod = Rod::fromParameters(p);
  const double L = rod.length, A = rod.stiffness.A;
  const Pose start_pose = tipPose(L, Vec3(0.6, 0.3, 0.1));
  // The least-energy stable equilibrium there bent with m(0).z < -A/L (its mirror image has m(0).z > 0).
  ClampedEquilibrium e0;
  for (const ClampedEquilibrium& e : heldEquilibriaAt(rod, start_pose))
    if (clampedStability(rod, e, StabilityBoundary::BOTH_CLAMPED).stability == Stability::STABLE &&
        e.base_moment.z() * L / A < -1.0 && (!e0.ok() || e.energy < e0.energy))
      e0 = e;
  ASSERT_TRUE(e0.ok());
  const HeldStart start = HeldStart::held(e0);
  const Pose goal = tipPose(L, Vec3(0.6, 0.3, 0.1), Vec3(0.0, 0.0, -1.5));
  ASSERT_FALSE(previewTipPath(p, start, straightPath(start_pose, goal, 40)).snaps.empty());
  const PlanOptions opt;
  expectIndependentlySafe(p, start, goal, opt, planTipPath(p, start, goal, opt));
}

// The issue's example with the gripper kept within 0.05 L of the base's x-y plane (a table): the straight chart
// segment leaves the box, so OMPL searches; the plan stays in the box.
TEST(ManipulationPlanner, AGripperKeptNearAPlaneIsPlannedByTheSearch) {
  const core::RodParameters p = steelRod();
  const double L = p.length;
  const Pose goal = tipPose(L, Vec3(0.8, 0.1, 0.0));
  PlanOptions opt;
  opt.limits.use_box = true;
  opt.limits.box_min = Vec3(-2.0 * L, -2.0 * L, -0.05 * L);
  opt.limits.box_max = Vec3(2.0 * L, 2.0 * L, 0.05 * L);
  opt.timeout = 20.0;
  const PlanResult r = planTipPath(p, HeldStart::straightRod(), goal, opt);
  EXPECT_FALSE(r.direct);
  EXPECT_GE(r.chart_path.size(), 3u);
  expectIndependentlySafe(p, HeldStart::straightRod(), goal, opt, r);
  // Too little time: the search's failure says so.
  opt.timeout = 1e-4;
  const PlanResult t = planTipPath(p, HeldStart::straightRod(), goal, opt);
  EXPECT_FALSE(t.ok);
  EXPECT_EQ(t.failure, PlanFailure::TIMEOUT);
  EXPECT_NE(t.reason.find("no path within"), std::string::npos) << t.reason;
}

// Fixed seeds: the same request gives the same plan, with RRTConnect and with PRM.
TEST(ManipulationPlanner, PlansAreDeterministicWithEitherPlanner) {
  const core::RodParameters p = steelRod();
  const Pose goal = tipPose(p.length, Vec3(0.8, 0.1, 0.0));
  for (ChartPlanner planner : {ChartPlanner::RRT_CONNECT, ChartPlanner::PRM}) {
    PlanOptions opt;
    opt.try_direct = false;  // through OMPL
    opt.planner = planner;
    const PlanResult a = planTipPath(p, HeldStart::straightRod(), goal, opt);
    const PlanResult b = planTipPath(p, HeldStart::straightRod(), goal, opt);
    ASSERT_TRUE(a.ok) << a.reason;
    ASSERT_TRUE(b.ok) << b.reason;
    EXPECT_FALSE(a.direct);
    ASSERT_EQ(a.chart_path.size(), b.chart_path.size());
    for (std::size_t i = 0; i < a.chart_path.size(); ++i) EXPECT_EQ(a.chart_path[i], b.chart_path[i]);
    ASSERT_EQ(a.tip_path.size(), b.tip_path.size());
    for (std::size_t i = 0; i < a.tip_path.size(); ++i) EXPECT_EQ(a.tip_path[i].position, b.tip_path[i].position);
  }
}

TEST(ManipulationPlanner, FailuresSayWhy) {
  const core::RodParameters p = steelRod();
  const Rod rod = Rod::fromParameters(p);
  const double L = p.length;
  PlanResult r = planTipPath(p, HeldStart::straightRod(), tipPose(L, Vec3(1.2, 0.0, 0.0)));
  EXPECT_EQ(r.failure, PlanFailure::INVALID_INPUT);
  EXPECT_NE(r.reason.find("farther"), std::string::npos) << r.reason;
  core::RodParameters bad = p;
  bad.diameter = -1.0;
  EXPECT_EQ(planTipPath(bad, HeldStart::straightRod(), tipPose(L, Vec3(0.8, 0.1, 0.0))).failure,
            PlanFailure::INVALID_INPUT);
  // A tip on the base's axis turned about it: every equilibrium lies on a circle of them (neutral, margin 0).
  r = planTipPath(p, HeldStart::straightRod(), tipPose(L, Vec3(0.6, 0.0, 0.0), Vec3(3.0, 0.0, 0.0)));
  EXPECT_EQ(r.failure, PlanFailure::NO_VALID_GOAL) << r.reason;
  EXPECT_FALSE(r.goals.empty());
  EXPECT_NE(r.reason.find("none within the limits"), std::string::npos) << r.reason;
  // An unstable start.
  bool tried = false;
  for (const ClampedEquilibrium& e : heldEquilibriaAt(rod, tipPose(L, Vec3(0.8, 0.1, 0.0)))) {
    if (clampedStability(rod, e, StabilityBoundary::BOTH_CLAMPED).stability != Stability::UNSTABLE) continue;
    r = planTipPath(p, HeldStart::held(e), tipPose(L, Vec3(0.7, 0.1, 0.0)));
    EXPECT_EQ(r.failure, PlanFailure::START_INVALID);
    EXPECT_NE(r.reason.find("unstable"), std::string::npos) << r.reason;
    tried = true;
    break;
  }
  EXPECT_TRUE(tried);
}

TEST(ManipulationPlanner, ASegmentedStartIsRefusedWithTheReason) {
  // The issue's steel rod held at 0.97 L with the end turned by 2 rad: ~3000 A/L^2 of tension, a segmented chart
  // (clamped.h). The planner's points are single charts; from this start, or to this goal, it refuses, saying why.
  const core::RodParameters p = search_reference::steelParameters();
  const Rod rod = Rod::fromParameters(p);
  const Pose tip = search_reference::farBeyondOneChartTip(p.length);
  ClampedOptions o;
  o.find_others = false;
  const ClampedSolution sol = solveClampedPose(rod, tip, o);
  ASSERT_TRUE(sol.ok()) << sol.message;
  ASSERT_TRUE(sol.selected.rod.segmented());
  const PlanResult r = planTipPath(p, HeldStart::held(sol.selected), Pose{0.8 * tip.position, tip.orientation});
  EXPECT_EQ(r.failure, PlanFailure::START_INVALID);
  EXPECT_NE(r.reason.find("segmented chart"), std::string::npos) << r.reason;
  // And as a goal: its only equilibrium is segmented (the search's box is far below its tension).
  const PlanResult g = planTipPath(p, HeldStart::straightRod(), tip);
  EXPECT_EQ(g.failure, PlanFailure::NO_GOAL) << g.reason;
  EXPECT_NE(g.reason.find("segmented charts"), std::string::npos) << g.reason;
}

}  // namespace
}  // namespace helix_rod::core
