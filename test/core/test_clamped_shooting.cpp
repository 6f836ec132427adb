// The shooting reference (shooting.h) and the closed-form clamped solvers (clamped.h) cross-check each other: from
// a start near the closed-form answer the shooting converges to the same base wrench; from the naive start (zero
// base wrench) it reaches it for moderate loads.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "clamped_testing.h"
#include "helix_rod/equilibria/clamped.h"
#include "helix_rod/reference/shooting.h"

using namespace helix_rod::core;
using namespace helix_rod::core::testing;

TEST(ClampedShooting, AgreesWithTheClosedFormOnLoads) {
  const Rod rod = makeRod(3.89e9, 0.25, 5e-3, 0.04);
  const double A = rod.stiffness.A, L = rod.length;
  ClampedOptions copt;
  copt.find_others = false;
  ShootingOptions so;
  so.ode.abs_tol = so.ode.rel_tol = 1e-13;
  for (const auto& ld : std::vector<std::pair<Vec3, Vec3>>{{Vec3(0, -3, 0), Vec3::Zero()},
                                                          {Vec3(1, 2, -1.5), Vec3(0.5, 0.3, 1)},
                                                          {Vec3(-1.5, 0.5, 0.5), Vec3(0.2, 0, 0)},
                                                          {Vec3(0, 0, 8), Vec3(0.4, -0.8, 0.2)}}) {
    const Vec3 F = ld.first * A / (L * L), M = ld.second * A / L;
    const ClampedSolution cf = solveClampedWrench(rod, F, M, copt);
    ASSERT_TRUE(cf.ok());
    const ShootingResult sh = shootClampedWrench(rod, F, M, cf.selected.base_moment * (1.0 + 1e-3), so);
    ASSERT_TRUE(sh.converged) << sh.message;
    const double d = (sh.base_moment - cf.selected.base_moment).norm() * L / A;
    std::printf("  load (%g %g %g | %g %g %g): shooting %d iterations, %ld integrations, |dm0| L/A %.1e\n",
                ld.first.x(), ld.first.y(), ld.first.z(), ld.second.x(), ld.second.y(), ld.second.z(),
                sh.iterations, sh.integrations, d);
    EXPECT_LT(d, 1e-9);
  }
  // The naive start converges for a moderate planar load, to the closed form's equilibrium.
  const Vec3 F = Vec3(0, -1.0, 0) * A / (L * L);
  const ShootingResult naive = shootClampedWrench(rod, F, Vec3::Zero(), Vec3::Zero(), so);
  ASSERT_TRUE(naive.converged) << naive.message;
  const ClampedSolution cf = solveClampedWrench(rod, F, Vec3::Zero(), copt);
  EXPECT_LT((naive.base_moment - cf.selected.base_moment).norm() * L / A, 1e-9);
}

TEST(ClampedShooting, AgreesWithTheClosedFormOnPoses) {
  const Rod rod = makeRod(200e9, 0.3, 1e-3, 0.5);
  const double A = rod.stiffness.A, L = rod.length;
  ClampedOptions copt;
  copt.find_others = false;
  ShootingOptions so;
  so.ode.abs_tol = so.ode.rel_tol = 1e-13;
  for (const auto& pv : std::vector<std::pair<Vec3, Vec3>>{{Vec3(0.6, 0.3, 0.3), Vec3(0.5, 0.3, -0.4)},
                                                          {Vec3(0.5, 0.5, 0.0), Vec3(0, 0, 1.57)},
                                                          {Vec3(0.8, 0.1, -0.2), Vec3(-1.0, 0.2, 0.3)}}) {
    const Pose tip{pv.first * L, Quat(Eigen::AngleAxisd(pv.second.norm(), pv.second.normalized()))};
    const ClampedSolution cf = solveClampedPose(rod, tip, copt);
    ASSERT_TRUE(cf.ok()) << cf.message;
    const ShootingResult sh =
        shootClampedPose(rod, tip, cf.selected.base_force * (1.0 + 1e-3), cf.selected.base_moment * (1.0 - 1e-3), so);
    ASSERT_TRUE(sh.converged) << sh.message;
    const double dn = (sh.base_force - cf.selected.base_force).norm() * L * L / A;
    const double dm = (sh.base_moment - cf.selected.base_moment).norm() * L / A;
    std::printf("  pose: shooting %d iterations, %ld integrations, |dn| L^2/A %.1e, |dm0| L/A %.1e\n", sh.iterations,
                sh.integrations, dn, dm);
    EXPECT_LT(dn, 1e-8);
    EXPECT_LT(dm, 1e-9);
  }
}
