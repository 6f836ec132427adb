// CLAMPED_POSE (clamped.h): both ends clamped, the tip pose given. Against the Cosserat integrator started from
// the returned base wrench (the tip must land on the target), over six decades of size and stiffness; the exact-L
// pose, poses beyond reach, a path that reaches a fold, warm continuation along a sweep, bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "clamped_testing.h"
#include "helix_rod/equilibria/clamped.h"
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
  // Pushed in with a lateral offset: the rod buckles at once (first mode) and that branch folds early along the
  // path (the buckled beam snaps under the end offset); the search still finds equilibria at the target.
  const Rod rod = makeRod(3.89e9, 0.25, 5e-3, 0.04);
  const Pose target = tipPose(rod, Vec3(0.9, 0.2, 0.0), Vec3::Zero());
  const ClampedSolution s = solveClampedPose(rod, target);
  EXPECT_EQ(s.status, Status::NO_EQUILIBRIUM);
  EXPECT_NE(s.message.find("fold"), std::string::npos) << s.message;
  EXPECT_LT(s.stopped_at, 0.1);
  EXPECT_TRUE(s.last.ok());
  EXPECT_LT(s.last.residual, 1e-8);  // next to the fold J is nearly singular: converged to 1e-10 (unknowns) there
  ASSERT_FALSE(s.others.empty());
  for (const ClampedEquilibrium& e : s.others) {
    const TipCheck tc = cosseratLanding(rod, e, target);
    EXPECT_LT(tc.pos, 1e-10);
    EXPECT_LT(tc.frame, 1e-10);
  }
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
