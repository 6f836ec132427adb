// CLAMPED_WRENCH (clamped.h): the cantilever under a dead tip load, against independent references: the classical
// elastica in elliptic integrals (textbook formula, gsl_sf_ellint_*), the circular arc and the straight twisted rod,
// the Cosserat integrator started from the returned base wrench over six decades of size and stiffness, and the
// helices of solveWrench clamped at their base pose (the old world's answers must be in the new answer set).
#include <gtest/gtest.h>

#include <gsl/gsl_sf_ellint.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "clamped_testing.h"
#include "helix_rod/equilibria/clamped.h"
#include "helix_rod/equilibria/helix.h"
#include "helix_rod/util.h"

using namespace helix_rod::core;
using namespace helix_rod::core::testing;

namespace {

/// The classical large-deflection cantilever (Bisshopp & Drucker 1945): clamped along +x at the origin, a dead
/// tip force P perpendicular to the clamp (along -y), no tip moment. With alpha = sqrt(P L^2/A), the modulus k
/// solves alpha = K(k) - F(phi1, k), sin(phi1) = 1/(k sqrt 2), and
///   x_L/L = 2 k cos(phi1)/alpha,  y_L/L = -(1 - 2 (E(k) - E(phi1, k))/alpha),  tip angle asin(2 k^2 - 1).
struct Elastica {
  double x, y, tip_angle;
};

Elastica classicalCantilever(double alpha) {
  auto g = [&](double k) {
    const double phi1 = std::asin(1.0 / (k * std::sqrt(2.0)));
    return gsl_sf_ellint_Kcomp(k, GSL_PREC_DOUBLE) - gsl_sf_ellint_F(phi1, k, GSL_PREC_DOUBLE) - alpha;
  };
  double lo = 1.0 / std::sqrt(2.0) * (1.0 + 1e-15), hi = 1.0 - 1e-16;  // g increases with k
  for (int it = 0; it < 200 && hi - lo > 1e-17; ++it) {
    const double mid = 0.5 * (lo + hi);
    (g(mid) < 0.0 ? lo : hi) = mid;
  }
  const double k = 0.5 * (lo + hi);
  const double phi1 = std::asin(1.0 / (k * std::sqrt(2.0)));
  const double E = gsl_sf_ellint_Ecomp(k, GSL_PREC_DOUBLE) - gsl_sf_ellint_E(phi1, k, GSL_PREC_DOUBLE);
  return {2.0 * k * std::cos(phi1) / alpha, -(1.0 - 2.0 * E / alpha), std::asin(2.0 * k * k - 1.0)};
}

ClampedOptions noSearch() {
  ClampedOptions o;
  o.find_others = false;
  return o;
}

}  // namespace

TEST(ClampedWrench, PlanarCantileverMatchesTheClassicalElastica) {
  for (const NamedRod& nr : {decadeRods()[0], decadeRods()[1], decadeRods()[4]}) {
    const Rod& rod = nr.rod;
    const double A = rod.stiffness.A, L = rod.length;
    for (double a2 : {0.1, 0.5, 1.0, 2.0, 5.0, 10.0, 30.0, 100.0}) {
      const double P = a2 * A / (L * L);
      const ClampedSolution sol = solveClampedWrench(rod, Vec3(0, -P, 0), Vec3::Zero(), noSearch());
      ASSERT_TRUE(sol.ok()) << sol.message;
      const Elastica ref = classicalCantilever(std::sqrt(a2));
      const Vec3 tip = sol.selected.tip_pose.position / L;
      const double err = std::hypot(tip.x() - ref.x, tip.y() - ref.y) + std::fabs(tip.z());
      const Vec3 t = sol.selected.tip_pose.orientation * Vec3::UnitX();
      const double angle_err = std::fabs(std::atan2(-t.y(), t.x()) - ref.tip_angle);
      std::printf("  %-24s P L^2/A = %5.1f: tip (%.6f, %.6f) err %.2e L, tip angle err %.2e, %d steps\n", nr.name, a2,
                  tip.x(), tip.y(), err, angle_err, sol.steps);
      EXPECT_LT(err, 1e-12);
      EXPECT_LT(angle_err, 1e-11);
      EXPECT_LT(sol.selected.residual, 1e-12);  // k -> 1 at large loads: the base wrench is ill-conditioned
    }
  }
}

TEST(ClampedWrench, PureTipMomentGivesTheCircularArc) {
  const Rod rod = makeRod(3.89e9, 0.25, 5e-3, 0.04);
  const double A = rod.stiffness.A, L = rod.length;
  for (double turns : {0.1, 0.5, 1.0, 1.7}) {
    for (const Vec3& axis : {Vec3(0, 0, 1), Vec3(0, -0.6, 0.8)}) {
      const double M = 2.0 * kPi * turns * A / L;  // curvature 2 pi turns / L
      const ClampedSolution sol = solveClampedWrench(rod, Vec3::Zero(), M * axis, noSearch());
      ASSERT_TRUE(sol.ok()) << sol.message;
      const double R = A / M;
      // The arc in the plane of x and axis x x, centre R (axis x x).
      const Vec3 nrm = axis.cross(Vec3::UnitX()).normalized();  // t' = (m x t)/A: the direction the rod curls to
      double err = 0.0;
      for (int i = 0; i <= 10; ++i) {
        const double s = L * i / 10.0;
        const Vec3 expect = R * std::sin(s / R) * Vec3::UnitX() + R * (1.0 - std::cos(s / R)) * nrm;
        err = std::max(err, (clampedPose(sol.selected.rod, s).position - expect).norm() / L);
      }
      EXPECT_LT(err, 1e-13) << turns;
      EXPECT_EQ(sol.selected.status, Status::OK);  // a circle is a helix of zero pitch
    }
  }
}

TEST(ClampedWrench, PureTwistGivesTheStraightTwistedRod) {
  const Rod rod = makeRod(200e9, 0.3, 1e-3, 0.5);
  const double C = rod.stiffness.C, L = rod.length;
  for (double Mt : {1e-3, 0.1, 2.0}) {
    const ClampedSolution sol = solveClampedWrench(rod, Vec3::Zero(), Vec3(Mt, 0, 0), noSearch());
    ASSERT_TRUE(sol.ok());
    EXPECT_EQ(sol.selected.status, Status::STRAIGHT);
    EXPECT_NEAR((sol.selected.tip_pose.position - Vec3(L, 0, 0)).norm(), 0.0, 1e-15 * L);
    const Quat expect(Eigen::AngleAxisd(Mt * L / C, Vec3::UnitX()));
    EXPECT_LT(frameAngle(sol.selected.tip_pose.orientation, expect), 1e-13);
  }
}

TEST(ClampedWrench, AgainstCosseratFromTheReturnedBaseWrench) {
  // Loads as dimensionless (F L^2/A, M L/A): planar and 3-D, tension, compression below and above buckling,
  // twist, large deflections; on every rod of the decade set.
  const std::vector<std::pair<Vec3, Vec3>> loads = {
      {Vec3(0, -3, 0), Vec3::Zero()},           {Vec3(1, 2, -1.5), Vec3(0.5, 0.3, 1)},
      {Vec3(-1.5, 0.5, 0.5), Vec3(0.2, 0, 0)},  {Vec3(0, 0, 8), Vec3(0.4, -0.8, 0.2)},
      {Vec3(2, 0, 0), Vec3(3, 1, 0)},           {Vec3(-6, 0.2, -0.1), Vec3::Zero()},
      {Vec3(0.3, -12, 4), Vec3(-1, 2, 0.5)},    {Vec3(5, 5, 5), Vec3(-2, 0, 3)},
      {Vec3::Zero(), Vec3(1.5, -4, 2)},         {Vec3(-0.5, 1, 0), Vec3(4, 0, 0.5)}};
  int large = 0, cases = 0;
  for (const NamedRod& nr : decadeRods()) {
    const Rod& rod = nr.rod;
    const double A = rod.stiffness.A, L = rod.length;
    for (const auto& ld : loads) {
      const Vec3 F = ld.first * A / (L * L), M = ld.second * A / L;
      const ClampedSolution sol = solveClampedWrench(rod, F, M, noSearch());
      ASSERT_TRUE(sol.ok()) << nr.name << ": " << sol.message;
      const ClampedEquilibrium& e = sol.selected;
      CosseratOptions opt;
      opt.abs_tol = opt.rel_tol = 1e-14;
      const CosseratResult co = integrateCosserat(rod.stiffness, clampBase(e.base_force, e.base_moment), 0, L, 2, opt);
      ASSERT_TRUE(co.ok);
      const CosseratState& tip = co.states.back();
      const double dpos = (tip.r - e.tip_pose.position).norm() / L;
      const double dframe = frameAngle(tip.D, directors(e.tip_pose.orientation));
      const double dmom = (tip.m - M).norm() / (M.norm() + F.norm() * L);  // the boundary condition, independently
      const double defl = (e.tip_pose.position - Vec3(L, 0, 0)).norm() / L;
      large += defl > 0.5;
      ++cases;
      std::printf("  %-24s F^ (%5.1f %5.1f %5.1f) M^ (%4.1f %4.1f %4.1f): defl %.2f L, ode tip %.1e L %.1e rad, "
                  "m(L) %.1e, %d steps\n", nr.name, ld.first.x(), ld.first.y(), ld.first.z(), ld.second.x(),
                  ld.second.y(), ld.second.z(), defl, dpos, dframe, dmom, sol.steps);
      EXPECT_LT(dpos, 1e-10);
      EXPECT_LT(dframe, 1e-10);
      EXPECT_LT(dmom, 1e-9);
      EXPECT_LT(e.residual, 1e-12);
    }
  }
  EXPECT_GE(large, 10);
  EXPECT_EQ(cases, 50);
}

TEST(ClampedWrench, TheHelicesOfTheSameWrenchAreInTheAnswerSet) {
  // A helix branch of solveWrench, clamped at its base_pose: base_pose is x = tangent, y = principal normal,
  // z = binormal; the clamp's material frame is that turned by alpha about the tangent (an isotropic rod's material
  // frame is the Frenet frame turned about the tangent; any alpha is an equilibrium). The load in the clamp's frame
  // is Rc^T (F, M). The answer set (selected and others) must contain the helix: tip position to 1e-10 L, tip frame
  // = Frenet frame at L turned by alpha + (u3 - tau) L.
  const Rod rod = makeRod(3.89e9, 0.25, 5e-3, 0.04);
  int checked = 0;
  for (const auto& w : std::vector<std::pair<Vec3, Vec3>>{{Vec3(0, 0, 47.5), Vec3(0.3, 0, 0.5)},
                                                          {Vec3(1, -2, 10), Vec3(0.02, -0.05, 0.3)},
                                                          {Vec3(0, 0, -8), Vec3(0.05, 0.02, 0.12)}}) {
    const Solution hs = solveWrench(rod, w.first, w.second);
    for (const HelixBranch& b : hs.branches) {
      if (b.status != Status::OK) continue;
      for (double alpha : {0.0, 1.1}) {
        const Eigen::Matrix3d Rc =
            b.base_pose.orientation.toRotationMatrix() * Eigen::AngleAxisd(alpha, Vec3::UnitX()).toRotationMatrix();
        const ClampedSolution sol = solveClampedWrench(rod, Rc.transpose() * w.first, Rc.transpose() * w.second);
        const Vec3 tip = Rc.transpose() * b.tip_pose.position;
        const Quat qtip(Rc.transpose() * frameAt(b, b.length) *
                        Eigen::AngleAxisd(alpha + (b.twist_rate - b.torsion) * b.length, Vec3::UnitX()).toRotationMatrix());
        double best = 1e300, best_frame = 1e300;
        Status st = Status::INVALID_INPUT;
        std::vector<const ClampedEquilibrium*> all;
        if (sol.selected.ok()) all.push_back(&sol.selected);
        for (const auto& o : sol.others) all.push_back(&o);
        for (const ClampedEquilibrium* e : all) {
          const double d = (e->tip_pose.position - tip).norm() / rod.length;
          if (d < best) best = d, best_frame = frameAngle(e->tip_pose.orientation, qtip), st = e->status;
        }
        std::printf("  helix beta %+.4f alpha %.1f: %zu equilibria, nearest tip %.2e L, frame %.2e rad, status %s\n",
                    b.beta, alpha, all.size(), best, best_frame, toString(st));
        EXPECT_LT(best, 1e-10);
        EXPECT_LT(best_frame, 1e-10);
        EXPECT_EQ(st, Status::OK);
        ++checked;
      }
    }
  }
  EXPECT_GE(checked, 8);
}

TEST(ClampedWrench, WarmContinuationFollowsTheColdBranch) {
  const Rod rod = makeRod(75e9, 0.33, 0.5e-3, 0.25);
  const double A = rod.stiffness.A, L = rod.length;
  ClampedSolution prev = solveClampedWrench(rod, Vec3::Zero(), Vec3::Zero(), noSearch());
  ASSERT_TRUE(prev.ok());
  for (int i = 1; i <= 20; ++i) {
    const double t = i / 20.0;
    const Vec3 F = Vec3(-1.0 * t, 4.0 * std::sin(3 * t), 2.0 * t) * A / (L * L), M = Vec3(1.5 * t, 0.0, -t) * A / L;
    const ClampedSolution warm = continueClampedWrench(rod, prev.selected, F, M, noSearch());
    ASSERT_TRUE(warm.ok()) << warm.message;
    const ClampedSolution cold = solveClampedWrench(rod, F, M, noSearch());
    ASSERT_TRUE(cold.ok());
    EXPECT_LT((warm.selected.base_moment - cold.selected.base_moment).norm() * L / A, 1e-9) << i;
    EXPECT_LT(warm.selected.residual, 1e-12);
    prev = warm;
  }
}

TEST(ClampedWrench, OtherEquilibriaAreDistinctAndExact) {
  const Rod rod = makeRod(3.89e9, 0.25, 5e-3, 0.04);
  const double A = rod.stiffness.A, L = rod.length;
  // Beyond the Euler load (pi^2/4) with a small imperfection: the buckled branch is continued, the near-straight
  // one is another equilibrium; a large lateral load has a looped solution too.
  int total = 0;
  for (const auto& ld : std::vector<std::pair<Vec3, Vec3>>{{Vec3(-10, 0.1, 0), Vec3::Zero()}, {Vec3(0, -30, 0), Vec3::Zero()}}) {
    const Vec3 F = ld.first * A / (L * L), M = ld.second * A / L;
    const ClampedSolution sol = solveClampedWrench(rod, F, M);
    ASSERT_TRUE(sol.ok());
    std::vector<const ClampedEquilibrium*> all{&sol.selected};
    for (const auto& o : sol.others) all.push_back(&o);
    for (std::size_t i = 0; i < all.size(); ++i) {
      EXPECT_LT(all[i]->residual, 1e-12);
      const ChartErrors ce = compareWithCosserat(all[i]->rod, 11);
      EXPECT_LT(ce.tip_pos, 1e-10);
      for (std::size_t j = 0; j < i; ++j)
        EXPECT_GT((all[i]->base_moment - all[j]->base_moment).norm() * L / A, 1e-6);
    }
    total += static_cast<int>(sol.others.size());
  }
  EXPECT_GE(total, 2);
}

TEST(ClampedWrench, BadInputIsRefusedWithAMessage) {
  const Rod rod = makeRod(3.89e9, 0.25, 5e-3, 0.04);
  const double nan = std::nan(""), inf = std::numeric_limits<double>::infinity();
  for (const auto& w : std::vector<std::pair<Vec3, Vec3>>{{Vec3(nan, 0, 0), Vec3::Zero()},
                                                          {Vec3::Zero(), Vec3(0, inf, 0)},
                                                          {Vec3(1e20, 0, 0), Vec3::Zero()},
                                                          {Vec3::Zero(), Vec3(0, 0, 1e15)}}) {
    const ClampedSolution s = solveClampedWrench(rod, w.first, w.second);
    EXPECT_EQ(s.status, Status::INVALID_INPUT);
    EXPECT_FALSE(s.message.empty());
    EXPECT_FALSE(s.ok());
  }
  Rod bad = rod;
  bad.stiffness.A = -1.0;
  EXPECT_EQ(solveClampedWrench(bad, Vec3(1, 0, 0), Vec3::Zero()).status, Status::INVALID_INPUT);
  // The unloaded rod: straight, exactly.
  const ClampedSolution z = solveClampedWrench(rod, Vec3::Zero(), Vec3::Zero());
  EXPECT_EQ(z.status, Status::STRAIGHT);
  EXPECT_EQ(z.selected.tip_pose.position, Vec3(rod.length, 0, 0));
}
