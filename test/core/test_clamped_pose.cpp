// CLAMPED_POSE (clamped.h): both ends clamped, the tip pose given. Against the Cosserat integrator started from
// the returned base wrench (the tip must land on the target), over six decades of size and stiffness; the exact-L
// pose, poses beyond reach, a path that reaches a fold, warm continuation along a sweep, bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "clamped_testing.h"
#include "search_reference.h"
#include "helix_rod/equilibria/clamped.h"
#include "helix_rod/equilibria/clamped_search.h"
#include "helix_rod/reference/shooting.h"
#include "helix_rod/stability/clamped_stability.h"
#include "helix_rod/util.h"

using namespace helix_rod::core;
using namespace helix_rod::core::testing;

namespace {

/// A tip pose from a position in units of L and a rotation vector [rad].
Pose tipPose(const Rod& rod, const Vec3& r, const Vec3& rv) {
  const double a = rv.norm();
  return {r * rod.length, a > 0.0 ? Quat(Eigen::AngleAxisd(a, rv / a)) : Quat::Identity()};
}

struct TipCheck {
  double pos = 0.0, frame = 0.0;
};

/// The Cosserat integration of the returned base wrench must land on the target pose.
TipCheck cosseratLanding(const Rod& rod, const ClampedEquilibrium& e, const Pose& target) {
  CosseratOptions opt;
  opt.abs_tol = opt.rel_tol = 1e-14;
  const CosseratResult co = integrateCosserat(rod.stiffness, clampBase(e.base_force, e.base_moment), 0, rod.length, 2, opt);
  EXPECT_TRUE(co.ok);
  const CosseratState& tip = co.states.back();
  return {(tip.r - target.position).norm() / rod.length, frameAngle(tip.D, directors(target.orientation))};
}

ClampedOptions noSearch() {
  ClampedOptions o;
  o.find_others = false;
  return o;
}

const std::vector<std::pair<Vec3, Vec3>>& poses() {
  static const std::vector<std::pair<Vec3, Vec3>> v = {
      {Vec3(0.6, 0.3, 0.3), Vec3(0.5, 0.3, -0.4)},  {Vec3(0.5, 0.5, 0.0), Vec3(0, 0, 1.57)},
      {Vec3(0.2, 0.0, 0.3), Vec3(3.0, 0.0, 0.0)},   {Vec3(0.0, 0.3, 0.0), Vec3(0, 0, 3.14)},
      {Vec3(0.7, -0.2, 0.4), Vec3(0, 1, 0)},        {Vec3(0.3, 0.6, 0.2), Vec3(0.2, -0.5, 2.0)},
      {Vec3(0.8, 0.1, -0.2), Vec3(-1.0, 0.2, 0.3)}, {Vec3(0.85, 0.3, 0.2), Vec3(0.1, -0.4, 0.6)},
      {Vec3(0.5, 0.2, -0.3), Vec3(0, 0, 0.8)},      {Vec3(0.6, 0.0, 0.6), Vec3(0, -1.2, 0)},
      {Vec3(0.05, 0.4, 0.1), Vec3(0.3, 0.3, 2.5)},  {Vec3(-0.3, 0.4, 0.0), Vec3(0, 0, 2.8)},
  };
  return v;
}

}  // namespace

TEST(ClampedPose, TipLandsOnTheTargetOverSixDecades) {
  int n = 0, large = 0;
  const std::vector<NamedRod> rods = decadeRods();
  for (std::size_t ri = 0; ri < rods.size(); ++ri) {
    const Rod& rod = rods[ri].rod;
    for (std::size_t k = 0; k < 4; ++k) {
      const auto& pv = poses()[(3 * ri + k) % poses().size()];
      const Pose target = tipPose(rod, pv.first, pv.second);
      const ClampedSolution sol = solveClampedPose(rod, target, noSearch());
      ASSERT_TRUE(sol.ok()) << rods[ri].name << " pose " << (3 * ri + k) % poses().size() << ": " << sol.message;
      const TipCheck tc = cosseratLanding(rod, sol.selected, target);
      const double defl = (target.position - Vec3(rod.length, 0, 0)).norm() / rod.length;
      large += defl > 0.5;
      ++n;
      std::printf("  %-24s tip (%5.2f %5.2f %5.2f) rot (%4.1f %4.1f %4.1f): ode lands %.1e L %.1e rad, residual "
                  "%.1e, %d steps, %ld evaluations\n", rods[ri].name, pv.first.x(), pv.first.y(), pv.first.z(),
                  pv.second.x(), pv.second.y(), pv.second.z(), tc.pos, tc.frame, sol.selected.residual, sol.steps,
                  sol.evaluations);
      EXPECT_LT(tc.pos, 1e-10);
      EXPECT_LT(tc.frame, 1e-10);
      EXPECT_LT(sol.selected.residual, 1e-12);
      // The equilibrium's own tip pose is the target.
      EXPECT_LT((sol.selected.tip_pose.position - target.position).norm() / rod.length, 1e-12);
    }
  }
  EXPECT_EQ(n, 20);
  EXPECT_GE(large, 8);
}

TEST(ClampedPose, PushedStraightInIsTheBuckledRod) {
  // Tip moved straight in along x, no rotation: the clamped-clamped elastica (first mode; the problem is
  // symmetric about x, so it is any member of a circle of solutions). Its axial force starts at the first buckling
  // load 4 pi^2 A/L^2 and grows with the shortening.
  const Rod rod = makeRod(200e9, 0.3, 1e-3, 0.5);
  const double A = rod.stiffness.A, L = rod.length;
  double prev = 4.0 * kPi * kPi;
  for (double x : {0.999, 0.99, 0.9}) {
    const Pose target = tipPose(rod, Vec3(x, 0, 0), Vec3::Zero());
    const ClampedSolution sol = solveClampedPose(rod, target, noSearch());
    ASSERT_TRUE(sol.ok()) << sol.message;
    const double P = -sol.selected.base_force.x() * L * L / A;
    std::printf("  x_T = %.3f L: axial compression %.6f A/L^2 (4 pi^2 = %.6f)\n", x, P, 4 * kPi * kPi);
    EXPECT_GT(P, prev - 1e-6);
    EXPECT_LT(P, 4.0 * kPi * kPi * 1.2);
    prev = P;
    const TipCheck tc = cosseratLanding(rod, sol.selected, target);
    EXPECT_LT(tc.pos, 1e-10);
    EXPECT_LT(tc.frame, 1e-10);
  }
}

TEST(ClampedPose, AtFullReachTheZeroForceStraightRod) {
  const Rod rod = makeRod(3.89e9, 0.25, 5e-3, 0.04);
  const double L = rod.length, C = rod.stiffness.C;
  const ClampedSolution s = solveClampedPose(rod, tipPose(rod, Vec3(1, 0, 0), Vec3(0.5, 0, 0)));
  EXPECT_EQ(s.status, Status::STRAIGHT);
  EXPECT_NE(s.message.find("indeterminate"), std::string::npos) << s.message;
  EXPECT_EQ(s.selected.base_force, Vec3::Zero());
  EXPECT_NEAR((s.selected.base_moment - Vec3(C * 0.5 / L, 0, 0)).norm(), 0.0, 1e-15);
  EXPECT_LT(s.selected.residual, 1e-15);
  // Untwisted straight pose: the unloaded rod.
  const ClampedSolution u = solveClampedPose(rod, tipPose(rod, Vec3(1, 0, 0), Vec3::Zero()));
  EXPECT_EQ(u.status, Status::STRAIGHT);
  EXPECT_EQ(u.selected.base_moment, Vec3::Zero());
  // At distance L but bent, or off the base tangent: unreachable.
  EXPECT_EQ(solveClampedPose(rod, tipPose(rod, Vec3(1, 0, 0), Vec3(0, 0.3, 0))).status, Status::INVALID_INPUT);
  EXPECT_EQ(solveClampedPose(rod, tipPose(rod, Vec3(0.8, 0.6, 0), Vec3::Zero())).status, Status::INVALID_INPUT);
}

TEST(ClampedPose, BeyondReachIsInvalidWithTheReason) {
  const Rod rod = makeRod(3.89e9, 0.25, 5e-3, 0.04);
  const ClampedSolution s = solveClampedPose(rod, tipPose(rod, Vec3(0.9, 0.5, 0.0), Vec3::Zero()));
  EXPECT_EQ(s.status, Status::INVALID_INPUT);
  EXPECT_NE(s.message.find("farther"), std::string::npos) << s.message;
  EXPECT_FALSE(s.ok());
}

TEST(ClampedPose, AFoldOnThePathIsNoEquilibriumWithTheReason) {
  // A steel rod held at (0.6, 0.3, 0.1) L in a stable equilibrium with m(0).z < -A/L, its end then turned about z by
  // -0.75 rad: the branch folds on the way (test_manipulation_preview pins where, against a fine continuation). The
  // continuation stops there with the reason; the search finds equilibria at the target, each landing there by the
  // Cosserat integrator. (Before 2026-12-25 this test pushed the rod in from the straight pose with a lateral
  // offset, where the continuation followed an arbitrary member of the buckled shapes' near-circle and "folded" at
  // once: no fold of the rod, see PushedInWithALateralOffsetTheRodTakesTheStableBucklingWithoutAFold.)
  const Rod rod = makeRod(200e9, 0.3, 2e-3, 0.5);
  const double A = rod.stiffness.A, L = rod.length;
  const Pose start_pose = tipPose(rod, Vec3(0.6, 0.3, 0.1), Vec3::Zero());
  const ClampedSearchResult at_start = searchClampedPose(rod, start_pose);
  const ClampedEquilibrium* start = nullptr;
  for (const ClampedEquilibrium& e : at_start.equilibria)
    if (clampedStability(rod, e, StabilityBoundary::BOTH_CLAMPED).stability == Stability::STABLE &&
        e.base_moment.z() * L / A < -1.0 && (!start || e.energy < start->energy))
      start = &e;
  ASSERT_NE(start, nullptr) << "no stable equilibrium with m(0).z < -A/L at the start pose";
  const Pose target = tipPose(rod, Vec3(0.6, 0.3, 0.1), Vec3(0.0, 0.0, -0.75));
  const ClampedSolution s = continueClampedPose(rod, *start, target);
  EXPECT_EQ(s.status, Status::NO_EQUILIBRIUM);
  EXPECT_NE(s.message.find("fold"), std::string::npos) << s.message;
  EXPECT_GT(s.stopped_at, 0.0);
  EXPECT_LT(s.stopped_at, 1.0);
  EXPECT_TRUE(s.last.ok());
  EXPECT_LT(s.last.residual, 1e-8);  // next to the fold J is nearly singular: converged to 1e-10 (unknowns) there
  ASSERT_FALSE(s.others.empty());
  for (const ClampedEquilibrium& e : s.others) {
    const TipCheck tc = cosseratLanding(rod, e, target);
    EXPECT_LT(tc.pos, 1e-10);
    EXPECT_LT(tc.frame, 1e-10);
  }
}

TEST(ClampedPose, PushedInWithALateralOffsetTheRodTakesTheStableBucklingWithoutAFold) {
  // From the straight pose in a straight line to a tip pulled in with a lateral offset (the base's orientation kept):
  // the rod buckles at once into the first clamped-clamped mode, whose shapes lie on a near-circle about the base
  // axis, broken only by ~ the offset squared (margins ~1e-9 to 1e-6 near the start). The stable member is the one
  // bent across the plane of the offset. The continuation followed an arbitrary member there (picked where the
  // circle is flat to the residual's resolution) and let its corrector drift along the circle: it stopped with "a
  // fold" at 0.1 % to 24 % of the way, or ended on the unstable in-plane shape. Now at every fraction of the way
  // (paper rod and steel rod) it ends STABLE and the Cosserat integrator lands it on the target; up to a tenth of
  // the way it is the stable equilibrium of least energy the search (an independent computation: atlas starts,
  // Newton, circle starts) finds there.
  struct Case {
    Rod rod;
    Vec3 goal;
  };
  for (const Case& c : {Case{makeRod(3.89e9, 0.25, 5e-3, 0.04), Vec3(0.9, 0.2, 0.0)},
                        Case{makeRod(200e9, 0.3, 2e-3, 0.5), Vec3(0.8, 0.1, 0.0)},
                        Case{makeRod(200e9, 0.3, 2e-3, 0.5), Vec3(0.1, 0.1, 0.1)}}) {
    for (double f : {0.002, 0.01, 0.03, 0.1, 1.0}) {
      const Pose target = tipPose(c.rod, (1.0 - f) * Vec3(1.0, 0.0, 0.0) + f * c.goal, Vec3::Zero());
      SCOPED_TRACE(::testing::Message() << "goal (" << c.goal.transpose() << ") L, fraction " << f);
      ClampedOptions o = noSearch();
      const ClampedSolution s = solveClampedPose(c.rod, target, o);
      ASSERT_TRUE(s.ok()) << s.message;
      EXPECT_EQ(s.message.find("fold"), std::string::npos) << s.message;
      const StabilityVerdict v = clampedStability(c.rod, s.selected, StabilityBoundary::BOTH_CLAMPED);
      EXPECT_EQ(v.stability, Stability::STABLE) << "margin " << v.margin << ": " << v.note;
      const TipCheck tc = cosseratLanding(c.rod, s.selected, target);
      EXPECT_LT(tc.pos, 1e-9);
      EXPECT_LT(tc.frame, 1e-9);
      if (f > 0.1) continue;  // near the start: the buckled family is the lowest there
      double least = std::numeric_limits<double>::infinity();
      for (const ClampedEquilibrium& e : searchClampedPose(c.rod, target).equilibria)
        if (clampedStability(c.rod, e, StabilityBoundary::BOTH_CLAMPED).stability == Stability::STABLE)
          least = std::min(least, e.energy);
      EXPECT_NEAR(s.selected.energy, least, 1e-9 * (1.0 + least));
    }
  }
}

TEST(ClampedPose, PushedInANoiseLevelOffsetTheNearCircleIsDecidedAsOneOfACircle) {
  // As above, a hundredth to a ten-thousandth of the way (offsets 1e-7 to 3e-5 L): the near-circle's breaking (~ the
  // offset squared) stays below the residual's resolution all along the path, so the member the continuation ends on
  // is arbitrary and its plain margin (+-1e-14 to 1e-10) is rounding: it was UNSTABLE on 12 of these 18 and the node
  // then "snapped" to another member. Now such an end is decided as one of a circle (as the search decides a circle
  // flat all around): STABLE with margin 0, said in the message. Independently (Kirchhoff ODE, no chart): the
  // end's base wrench turned by 90 deg about x, polished at the target by the shooting reference, is an equilibrium
  // to 1e-10 within 0.5 rad of where it started (measured: up to 0.39 rad), so the circle has equilibria a quarter
  // turn apart at that accuracy; the reference's conjugate-point margin at the end is below 1e-9 (measured: 1e-14 to
  // 2e-10, of either sign: the reference cannot decide it either); and the end is within 1e-3 (relative) of the
  // least energy of the stable equilibria the search finds there.
  struct Case {
    Rod rod;
    Vec3 goal;
  };
  int flagged = 0;
  for (const Case& c : {Case{makeRod(3.89e9, 0.25, 5e-3, 0.04), Vec3(0.9, 0.2, 0.0)},
                        Case{makeRod(200e9, 0.3, 2e-3, 0.5), Vec3(0.8, 0.1, 0.0)},
                        Case{makeRod(200e9, 0.3, 2e-3, 0.5), Vec3(0.1, 0.1, 0.1)}}) {
    for (double f : {1e-6, 1e-5, 3e-5, 1e-4, 3e-4}) {
      const Pose target = tipPose(c.rod, (1.0 - f) * Vec3(1.0, 0.0, 0.0) + f * c.goal, Vec3::Zero());
      SCOPED_TRACE(::testing::Message() << "goal (" << c.goal.transpose() << ") L, fraction " << f);
      const ClampedSolution s = solveClampedPose(c.rod, target, noSearch());
      ASSERT_TRUE(s.ok()) << s.message;
      const StabilityVerdict v = clampedStability(c.rod, s.selected, StabilityBoundary::BOTH_CLAMPED);
      EXPECT_EQ(v.stability, Stability::STABLE) << "margin " << v.margin << ": " << v.note;
      double least = std::numeric_limits<double>::infinity();
      for (const ClampedEquilibrium& e : searchClampedPose(c.rod, target).equilibria)
        if (clampedStability(c.rod, e, StabilityBoundary::BOTH_CLAMPED).stability == Stability::STABLE)
          least = std::min(least, e.energy);
      EXPECT_NEAR(s.selected.energy, least, 1e-3 * least);
      if (!s.selected.unresolved_circle) continue;
      ++flagged;
      EXPECT_EQ(v.margin, 0.0);
      EXPECT_NE(s.message.find("near-circle"), std::string::npos) << s.message;
      const Eigen::AngleAxisd quarter(0.5 * kPi, Vec3::UnitX());
      const Vec3 n = quarter * s.selected.base_force, m0 = quarter * s.selected.base_moment;
      ShootingOptions so;
      so.central_differences = true;
      so.ode.abs_tol = so.ode.rel_tol = 1e-13;
      const ShootingResult sh = shootClampedPose(c.rod, target, n, m0, so);
      EXPECT_LT(sh.residual, 1e-10) << sh.message;
      const double turned_by =
          std::remainder(std::atan2(sh.base_moment.z(), sh.base_moment.y()) - std::atan2(m0.z(), m0.y()), 2.0 * kPi);
      EXPECT_LT(std::fabs(turned_by), 0.5) << "the reference moved " << turned_by << " rad along the circle";
      const StabilityVerdict rv =
          search_reference::referenceVerdict(c.rod, s.selected.base_force, s.selected.base_moment, true);
      EXPECT_LT(std::fabs(rv.margin), 1e-9) << "the reference resolves the end's margin: " << rv.margin;
    }
  }
  EXPECT_GE(flagged, 12);
}

TEST(ClampedPose, WarmContinuationAlongASweep) {
  // A gripper carrying the tip around a circle while twisting it: each pose continued from the previous one.
  const Rod rod = makeRod(75e9, 0.33, 0.5e-3, 0.25);
  Pose target = tipPose(rod, Vec3(0.7, 0.3, 0.0), Vec3(0.0, 0.0, 0.6));
  ClampedSolution prev = solveClampedPose(rod, target, noSearch());
  ASSERT_TRUE(prev.ok()) << prev.message;
  double worst = 0.0;
  for (int i = 1; i <= 24; ++i) {
    const double a = 2.0 * kPi * i / 24.0;
    target = tipPose(rod, Vec3(0.7, 0.3 * std::cos(a), 0.3 * std::sin(a)), Vec3(0.4 * std::sin(a), 0.0, 0.6));
    const ClampedSolution s = continueClampedPose(rod, prev.selected, target, noSearch());
    ASSERT_TRUE(s.ok()) << i << ": " << s.message;
    EXPECT_LT(s.selected.residual, 1e-12);
    const TipCheck tc = cosseratLanding(rod, s.selected, target);
    worst = std::max({worst, tc.pos, tc.frame});
    prev = s;
  }
  EXPECT_LT(worst, 1e-10);
}

TEST(ClampedPose, BadInputIsRefusedWithAMessage) {
  const Rod rod = makeRod(3.89e9, 0.25, 5e-3, 0.04);
  const double nan = std::nan("");
  Pose p{Vec3(nan, 0, 0), Quat::Identity()};
  EXPECT_EQ(solveClampedPose(rod, p).status, Status::INVALID_INPUT);
  p = Pose{Vec3(0.02, 0.01, 0), Quat(0, 0, 0, 0)};
  const ClampedSolution z = solveClampedPose(rod, p);
  EXPECT_EQ(z.status, Status::INVALID_INPUT);
  EXPECT_FALSE(z.message.empty());
  Rod bad = rod;
  bad.length = 0.0;
  EXPECT_EQ(solveClampedPose(bad, Pose{}).status, Status::INVALID_INPUT);
}
