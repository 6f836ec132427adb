// The clamped rod's chart (clamped.h, BASE_WRENCH) against the Cosserat integrator started from the same base
// wrench (cosserat.h: it knows only the balance and constitutive laws), over every degenerate zone of the closed
// form: random wrenches, n = 0, |n| -> 0, the exact helix, k -> 1, theta(0) near 0 and pi, straight, planar, the
// base on the axis; plus energy and curvature against quadrature, and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "clamped_testing.h"
#include "helix_rod/equilibria/clamped.h"
#include "helix_rod/equilibria/helix.h"
#include "helix_rod/util.h"

using namespace helix_rod::core;
using namespace helix_rod::core::testing;

namespace {

struct Case {
  std::string name;
  Rod rod;
  Vec3 n, m0;  // base wrench [N, N m]
};

/// Dimensionless base wrench (n L^2/A, m0 L/A) on a rod.
Case dimensionless(const std::string& name, const Rod& rod, const Vec3& nh, const Vec3& mh) {
  const double A = rod.stiffness.A, L = rod.length;
  return {name, rod, nh * A / (L * L), mh * A / L};
}

/// Checks a case against the Cosserat integrator; prints one line.
ChartErrors check(const Case& c, double tol_pos = 1e-10, double tol_frame = 1e-10, Status expect = Status::GENERAL,
                  bool check_status = false) {
  SCOPED_TRACE(c.name);
  const ClampedRod cr = clampedRod(c.rod, c.n, c.m0);
  EXPECT_TRUE(cr.ok) << cr.message;
  if (!cr.ok) return ChartErrors{};
  if (check_status) {
    EXPECT_EQ(toString(cr.status), std::string(toString(expect)));
  }
  // Exact at the base.
  const Pose b = clampedPose(cr, 0.0);
  EXPECT_EQ(b.position.norm(), 0.0);
  EXPECT_LT(frameAngle(b.orientation, Quat::Identity()), 1e-15);
  const ChartErrors e = compareWithCosserat(cr);
  EXPECT_TRUE(e.ok);
  std::printf("  %-40s form %d k2 %-9.3g | pos/L %9.2e frame %9.2e m %9.2e\n", c.name.c_str(),
              static_cast<int>(cr.form), cr.k2, e.pos, e.frame, e.moment);
  EXPECT_LT(e.pos, tol_pos);
  EXPECT_LT(e.frame, tol_frame);
  EXPECT_LT(e.moment, 10.0 * tol_pos);
  return e;
}

}  // namespace

TEST(ClampedChart, UnloadedStraightAndTwisted) {
  const Rod rod = makeRod(3.89e9, 0.25, 5e-3, 0.04);
  const ClampedRod u = clampedRod(rod, Vec3::Zero(), Vec3::Zero());
  ASSERT_TRUE(u.ok);
  EXPECT_EQ(u.status, Status::STRAIGHT);
  for (double s : {0.0, 0.01, 0.04}) {
    const Pose P = clampedPose(u, s);
    EXPECT_NEAR((P.position - Vec3(s, 0, 0)).norm(), 0.0, 1e-18);
    EXPECT_LT(frameAngle(P.orientation, Quat::Identity()), 1e-16);
  }
  // Straight twisted rod under tension: Q = Rx(M3 s / C), position s x, m constant.
  const double M3 = 0.02, F = 30.0;
  const ClampedRod t = clampedRod(rod, Vec3(F, 0, 0), Vec3(M3, 0, 0));
  ASSERT_TRUE(t.ok);
  EXPECT_EQ(t.form, ClampedForm::STRAIGHT);
  EXPECT_EQ(t.status, Status::STRAIGHT);
  const Pose P = clampedPose(t, 0.04);
  EXPECT_NEAR((P.position - Vec3(0.04, 0, 0)).norm(), 0.0, 1e-18);
  const Quat expect(Eigen::AngleAxisd(M3 * 0.04 / rod.stiffness.C, Vec3::UnitX()));
  EXPECT_LT(frameAngle(P.orientation, expect), 1e-15);
  check({"straight twisted, compression", rod, Vec3(-F, 0, 0), Vec3(-M3, 0, 0)}, 1e-12, 1e-12, Status::STRAIGHT, true);
}

TEST(ClampedChart, RandomBaseWrenchesOverSixDecades) {
  std::mt19937_64 g(20240901);
  std::printf("random base wrenches (dimensionless |n| L^2/A in [1e-3, 30], |m0| L/A in [1e-3, 12]):\n");
  int n_cases = 0;
  for (const NamedRod& nr : decadeRods()) {
    for (int i = 0; i < 12; ++i) {
      const Vec3 nh = logUniform(g, 1e-3, 30.0) * randomUnit(g), mh = logUniform(g, 1e-3, 12.0) * randomUnit(g);
      char name[96];
      std::snprintf(name, sizeof name, "%s #%d", nr.name, i);
      check(dimensionless(name, nr.rod, nh, mh));
      ++n_cases;
    }
  }
  EXPECT_EQ(n_cases, 60);
}

TEST(ClampedChart, LargeForcesAndMoments) {
  // Compression-dominated and many-wave shapes (the tension case amplifies base perturbations by exp(sqrt(n) L):
  // there the comparison measures the problem's conditioning, see the k -> 1 test).
  const Rod rod = makeRod(200e9, 0.3, 0.05, 20.0);
  check(dimensionless("compression 1e3 along -x, lateral m", rod, Vec3(-1e3, 2.0, -1.0), Vec3(0.3, 5.0, 2.0)));
  check(dimensionless("compression 1e4 along -x", rod, Vec3(-1e4, 0.0, 0.0), Vec3(0.1, 1.0, 0.0)), 1e-10, 1e-9);
  check(dimensionless("lateral force 300", rod, Vec3(0.0, 300.0, 50.0), Vec3(1.0, -3.0, 8.0)));
  check(dimensionless("large twist and bending 200", rod, Vec3(5.0, 1.0, 0.0), Vec3(200.0, 150.0, -80.0)));
}

TEST(ClampedChart, ZeroForceIsTheHelixAboutTheMoment) {
  std::mt19937_64 g(7);
  for (const NamedRod& nr : decadeRods()) {
    const Vec3 mh = logUniform(g, 0.05, 20.0) * randomUnit(g);
    const Case c = dimensionless(std::string("n = 0, ") + nr.name, nr.rod, Vec3::Zero(), mh);
    check(c, 1e-12, 1e-12, Status::OK, true);
    EXPECT_EQ(clampedRod(c.rod, c.n, c.m0).form, ClampedForm::COUPLE);
  }
  // A moment perpendicular to the tangent: the circular arc of radius A/|M|.
  const Rod rod = makeRod(3.89e9, 0.25, 5e-3, 0.04);
  const double M = 0.5 * rod.stiffness.A / rod.length * kPi;  // half a circle over L
  const ClampedRod arc = clampedRod(rod, Vec3::Zero(), Vec3(0, 0, M));
  const double R = rod.stiffness.A / M;
  for (double s : {0.01, 0.025, 0.04}) {
    const Vec3 r = clampedPose(arc, s).position;
    EXPECT_NEAR((r - Vec3(R * std::sin(s / R), R * (1 - std::cos(s / R)), 0)).norm() / rod.length, 0.0, 1e-15);
  }
}

TEST(ClampedChart, TinyForceIsStable) {
  // |n| -> 0 against |m|^2/A: p L^2 from 1e-2 to 1e-18. The elliptic form (axis at distance ~1/p) must keep its
  // precision down to the COUPLE cut and join the n = 0 helix continuously. Printed: the error against the
  // Cosserat integrator, against the n = 0 form (expected ~ p L^2), and the error the absolute (unstabilised)
  // forms would have: psi with l/2 + c_psi summed naively and r = rho cos(psi) - rho0 cos(psi0).
  const Rod rod = makeRod(3.89e9, 0.25, 5e-3, 0.04);
  const Vec3 mh(1.3, -2.1, 0.7), dir = Vec3(0.3, 0.8, -0.5).normalized();
  const ClampedRod c0 = clampedRod(rod, Vec3::Zero(), mh * rod.stiffness.A / rod.length);
  std::printf("  %-10s %-8s %10s %10s %10s %12s\n", "p L^2", "form", "vs ODE", "vs n = 0", "naive r", "naive psi");
  for (int e = 2; e <= 18; e += 2) {
    const double nh = std::pow(10.0, -e);
    const Case c = dimensionless("tiny force", rod, 0.5 * nh * dir, mh);  // p L^2 = 2 |n| L^2/A = nh
    const ClampedRod cr = clampedRod(c.rod, c.n, c.m0);
    ASSERT_TRUE(cr.ok) << cr.message;
    const ChartErrors ce = compareWithCosserat(cr);
    double d0 = 0.0, naive = 0.0, naive_psi = 0.0;
    for (int i = 0; i <= 20; ++i) {
      const double s = rod.length * i / 20.0;
      d0 = std::max(d0, (clampedPose(cr, s).position - clampedPose(c0, s).position).norm() / rod.length);
      if (cr.form == ClampedForm::ELLIPTIC) {
        const EllipticCurve& cv = cr.curve;
        const EllipticPhasePoint q = evaluatePhase(cv, cr.u0 + cv.lambda * s), b = cr.base_point;
        const Vec3 rn(q.rho * std::cos(q.psi) - b.rho * std::cos(b.psi), q.rho * std::sin(q.psi) - b.rho * std::sin(b.psi),
                      q.zeta - b.zeta);
        naive = std::max(naive, (cr.to_base * rn - clampedPose(cr, s).position).norm() / rod.length);
        const double rate_naive = 0.5 * cv.constants.l + cv.c_psi;  // the paper's linear coefficient of psi
        naive_psi = std::max(naive_psi, std::fabs((rate_naive - cv.psi_rate) * (q.sigma - b.sigma)) *
                                            std::fabs(b.rho) / rod.length);
      }
    }
    std::printf("  %-10.0e %-8s %10.2e %10.2e %10.2e %12.2e\n", nh,
                cr.form == ClampedForm::ELLIPTIC ? "elliptic" : "couple", ce.pos, d0, naive, naive_psi);
    EXPECT_LT(ce.pos, 1e-12);
    EXPECT_LT(ce.frame, 1e-12);
    EXPECT_LT(d0, 2.0 * nh + 1e-14);  // the force's own effect is O(p L^2)
  }
}

TEST(ClampedChart, ExactHelixClampedAtItsBase) {
  // Every helical branch of solveWrench, clamped at its base with its material frame (the Frenet frame turned by
  // alpha about the tangent): the chart is the helix (status OK), its centreline and its material frame, which
  // turns against the Frenet frame at the rate u3 - tau.
  const Rod rod = makeRod(3.89e9, 0.25, 5e-3, 0.04);
  int helices = 0;
  for (const auto& w : std::vector<std::pair<Vec3, Vec3>>{{Vec3(0, 0, 47.5), Vec3(0.3, 0, 0.5)},
                                                          {Vec3(0, 0, -20), Vec3(0.1, 0, 0.2)},
                                                          {Vec3(3, 1, 10), Vec3(0.02, -0.05, 0.3)}}) {
    const Solution sol = solveWrench(rod, w.first, w.second);
    for (const HelixBranch& hb : sol.branches) {
      if (hb.status != Status::OK) continue;
      const double alpha = 0.3;
      const Eigen::Matrix3d Rc =
          hb.base_pose.orientation.toRotationMatrix() * Eigen::AngleAxisd(alpha, Vec3::UnitX()).toRotationMatrix();
      Vec3 F, M;
      branchWrench(hb, &F, &M);
      const Vec3 n = Rc.transpose() * F, m0 = Rc.transpose() * (M + hb.tip_pose.position.cross(F));
      const ClampedRod cr = clampedRod(rod, n, m0);
      ASSERT_TRUE(cr.ok) << cr.message;
      EXPECT_EQ(cr.status, Status::OK) << "beta " << hb.beta;
      double dp = 0.0, df = 0.0;
      for (int i = 0; i <= 16; ++i) {
        const double s = rod.length * i / 16.0;
        const Pose P = clampedPose(cr, s);
        dp = std::max(dp, (P.position - Rc.transpose() * positionAt(hb, s)).norm() / rod.length);
        const Eigen::Matrix3d Fr = Rc.transpose() * frameAt(hb, s);
        const Quat expect(Fr * Eigen::AngleAxisd(alpha + (hb.twist_rate - hb.torsion) * s, Vec3::UnitX()).toRotationMatrix());
        df = std::max(df, frameAngle(P.orientation, expect));
      }
      std::printf("  helix beta %+.4f R %.4g: pos/L %.2e frame %.2e\n", hb.beta, hb.radius, dp, df);
      EXPECT_LT(dp, 1e-12);
      EXPECT_LT(df, 1e-12);
      ++helices;
      check({"helix at its base", rod, n, m0}, 1e-10, 1e-10);
    }
  }
  EXPECT_GE(helices, 4);
}

TEST(ClampedChart, NearHomoclinicKToOne) {
  // A rod in tension below Greenhill's twist with a small lateral base moment: its orbit is near the homoclinic
  // loop of the straight rod (k -> 1), the base near the saddle. Tension amplifies base perturbations by about
  // exp(sqrt(|n| L^2/A)) (here ~ 20): the tolerance allows for it.
  const Rod rod = makeRod(3.89e9, 0.25, 5e-3, 0.04);
  for (int e = 2; e <= 12; e += 2) {
    const double eps = std::pow(10.0, -e);
    const Case c = dimensionless("tension 9, lateral m " + std::to_string(e), rod, Vec3(9.0, 0.0, 0.0),
                                 Vec3(1.0, eps, 0.5 * eps));
    const ClampedRod cr = clampedRod(c.rod, c.n, c.m0);
    ASSERT_TRUE(cr.ok);
    EXPECT_GT(cr.k2, 0.5);
    check(c, 1e-10, 1e-10);
  }
  // The base on the homoclinic loop itself away from the saddle (a localized loop).
  check(dimensionless("tension, big loop", rod, Vec3(9.0, 0.0, 0.0), Vec3(1.0, 5.0, 0.0)));
}

TEST(ClampedChart, BaseTangentNearTheForceAxis) {
  // theta(0) -> 0 (tension along the tangent) and -> pi (compression), with a generic base moment.
  const Rod rod = makeRod(3.89e9, 0.25, 5e-3, 0.04);
  for (double sgn : {1.0, -1.0})
    for (int e = 3; e <= 15; e += 3) {
      const double eps = std::pow(10.0, -e);
      char name[64];
      std::snprintf(name, sizeof name, "theta(0) = %s 1e-%d", sgn > 0 ? "" : "pi -", e);
      check(dimensionless(name, rod, 4.0 * Vec3(sgn * std::cos(eps), std::sin(eps), 0.0), Vec3(0.8, -1.5, 2.0)));
      // Nearly straight: the lateral moment as small as the angle.
      std::snprintf(name, sizeof name, "near straight, theta(0) = %s 1e-%d", sgn > 0 ? "" : "pi -", e);
      check(dimensionless(name, rod, 4.0 * Vec3(sgn * std::cos(eps), std::sin(eps), 0.0), Vec3(0.8, eps, -eps)),
            1e-10, 1e-10);
    }
}

TEST(ClampedChart, PlanarAndBaseOnTheAxis) {
  const Rod rod = makeRod(3.89e9, 0.25, 5e-3, 0.04);
  // Planar: m0 along z, n in the xy-plane (l = m = 0 exactly: the orbit passes through the axis and a pole).
  check(dimensionless("planar, inflectional", rod, Vec3(-2.0, 5.0, 0.0), Vec3(0.0, 0.0, 1.5)));
  check(dimensionless("planar, looping", rod, Vec3(3.0, 1.0, 0.0), Vec3(0.0, 0.0, 6.0)));
  check(dimensionless("planar, base moment 0 (on the axis)", rod, Vec3(1.0, 8.0, 0.0), Vec3::Zero()));
  check(dimensionless("planar, compression through the pole", rod, Vec3(-20.0, 0.0, 0.0), Vec3(0.0, 0.0, 3.0)));
  // Nearly planar: an out-of-plane moment 1e-4 .. 1e-12.
  for (int e = 4; e <= 12; e += 4) {
    const double eps = std::pow(10.0, -e);
    check(dimensionless("nearly planar " + std::to_string(e), rod, Vec3(-2.0, 5.0, 0.0), Vec3(eps, -eps, 1.5)));
  }
  // The base on the axis: m0 parallel to n (the moment along the force).
  check(dimensionless("m0 parallel to n", rod, Vec3(1.0, 3.0, -2.0), 0.4 * Vec3(1.0, 3.0, -2.0)));
  check(dimensionless("m0 antiparallel to n", rod, Vec3(-4.0, 1.0, 2.0), -0.2 * Vec3(-4.0, 1.0, 2.0)));
}

TEST(ClampedChart, EnergyAndCurvatureAgainstQuadrature) {
  std::mt19937_64 g(99);
  const Rod rod = makeRod(3.89e9, 0.25, 5e-3, 0.04);
  const double A = rod.stiffness.A, C = rod.stiffness.C, L = rod.length;
  for (int i = 0; i < 12; ++i) {
    const Vec3 nh = (i % 4 == 0 ? 0.0 : logUniform(g, 0.01, 30.0)) * randomUnit(g);
    const Vec3 mh = logUniform(g, 0.1, 10.0) * randomUnit(g);
    const ClampedRod cr = clampedRod(rod, nh * A / (L * L), mh * A / L);
    ASSERT_TRUE(cr.ok);
    // Simpson's rule on the Cosserat moments (energy density (|m_perp|^2/A + m3^2/C)/2), and the densest sample's
    // curvature.
    const std::size_t N = 2001;
    CosseratOptions opt;
    opt.abs_tol = opt.rel_tol = 1e-14;
    const CosseratResult co = integrateCosserat(rod.stiffness, clampBase(cr.base_force, cr.base_moment), 0, L, N, opt);
    ASSERT_TRUE(co.ok);
    double E = 0.0, kmax = 0.0;
    for (std::size_t j = 0; j < N; ++j) {
      const Vec3& m = co.states[j].m;
      const double m3 = m.dot(co.states[j].D.col(2));
      const double dens = 0.5 * ((m.squaredNorm() - m3 * m3) / A + m3 * m3 / C);
      E += dens * ((j == 0 || j + 1 == N) ? 1.0 : (j % 2 ? 4.0 : 2.0));
      kmax = std::max(kmax, std::sqrt(std::max(0.0, m.squaredNorm() - m3 * m3)) / A);
    }
    E *= L / (N - 1) / 3.0;
    EXPECT_NEAR(clampedEnergy(cr), E, 1e-10 * E) << i;
    const double kc = clampedMaxCurvature(cr);
    EXPECT_GE(kc, kmax * (1 - 1e-12)) << i;
    EXPECT_LE(kc, kmax * (1 + 1e-5) + 1e-12 / L) << i;
  }
}

TEST(ClampedChart, SamplesAndStateAreThePose) {
  const Rod rod = makeRod(3.89e9, 0.25, 5e-3, 0.04);
  const ClampedRod cr = clampedRod(rod, Vec3(3, -20, 4), Vec3(0.01, 0.2, -0.3));
  ASSERT_TRUE(cr.ok);
  std::vector<CenterlineSample> smp;
  sampleClamped(cr, 17, &smp);
  ASSERT_EQ(smp.size(), 17u);
  EXPECT_EQ(smp.back().s, rod.length);
  for (const auto& x : smp) {
    const Pose P = clampedPose(cr, x.s);
    EXPECT_EQ((x.position - P.position).norm(), 0.0);
    const CosseratState st = clampedState(cr, x.s);
    EXPECT_LT(frameAngle(st.D, directors(P.orientation)), 1e-15);
    // Balance: m(s) = m0 - r x n.
    EXPECT_NEAR((st.m - (cr.base_moment - st.r.cross(cr.base_force))).norm(), 0.0, 1e-18);
  }
  const std::size_t cnt = clampedSampleCount(cr, 1e-5 * rod.length, 2, 1000);
  EXPECT_GT(cnt, 2u);
  EXPECT_LE(cnt, 1000u);
}

TEST(ClampedChart, BadInputIsRefusedWithAMessage) {
  const Rod rod = makeRod(3.89e9, 0.25, 5e-3, 0.04);
  const double nan = std::nan(""), inf = std::numeric_limits<double>::infinity();
  for (const auto& w : std::vector<std::pair<Vec3, Vec3>>{{Vec3(nan, 0, 0), Vec3::Zero()},
                                                          {Vec3::Zero(), Vec3(0, inf, 0)},
                                                          {Vec3(1e30, 0, 0), Vec3::Zero()},
                                                          {Vec3::Zero(), Vec3(0, 0, 1e20)}}) {
    const ClampedRod c = clampedRod(rod, w.first, w.second);
    EXPECT_FALSE(c.ok);
    EXPECT_EQ(c.status, Status::INVALID_INPUT);
    EXPECT_FALSE(c.message.empty());
    const Pose P = clampedPose(c, 0.01);
    EXPECT_TRUE(P.position.allFinite());
  }
  Rod bad = rod;
  bad.length = -1.0;
  EXPECT_FALSE(clampedRod(bad, Vec3::Zero(), Vec3::Zero()).ok);
  bad = rod;
  bad.stiffness.C = nan;
  EXPECT_FALSE(clampedRod(bad, Vec3(1, 0, 0), Vec3::Zero()).ok);
}

TEST(ClampedChart, ForceNearMinusZ) {
  // The rotation e_z -> k of the chart, for a force within 1e-2 .. 1e-12 rad of -z (and of +z): Quat::FromTwoVectors
  // divides by sqrt(2 (1 + k.z)) there and lost ~1e-16 / (1 + k.z) (5e-9 L at 1e-8 rad); the chart stays at ~1e-15.
  const Rod rod = makeRod(3.89e9, 0.25, 5e-3, 0.04);
  for (double sz : {-1.0, 1.0})
    for (int e = 2; e <= 12; e += 2) {
      const double eps = std::pow(10.0, -e);
      char name[64];
      std::snprintf(name, sizeof name, "n along %+.0f z, off by 1e-%d", sz, e);
      check(dimensionless(name, rod, 4.0 * Vec3(0.3 * eps, 0.8 * eps, sz), Vec3(1.3, -2.1, 0.7)), 1e-13, 1e-13);
    }
}

TEST(ClampedChart, SegmentedChartOnTheChartsOwnPosesIsTheChart) {
  // A segmented chart (clamped.h) whose segments start at the poses of one chart is that chart: the same pose and
  // state at any s (segment boundaries included), the energy as the sum of its segments', the largest curvature as
  // the largest of theirs; the chart's derivative is refused for it (its base wrench's is not the rod's).
  std::mt19937_64 g(7);
  const Rod rod = makeRod(3.89e9, 0.25, 5e-3, 0.04);
  const double A = rod.stiffness.A, L = rod.length;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 8; ++i) {
    const Vec3 nh = logUniform(g, 0.1, 30.0) * randomUnit(g);
    const Vec3 mh = logUniform(g, 0.1, 10.0) * randomUnit(g);
    const ClampedRod c = clampedRod(rod, nh * A / (L * L), mh * A / L);
    ASSERT_TRUE(c.ok);
    const int K = i % 2 ? 12 : 5;
    std::vector<Pose> starts(K);
    for (int k = 0; k < K; ++k) starts[k] = clampedPose(c, L * k / K);
    const ClampedRod s = segmentedClampedRod(rod, c.base_force, c.base_moment, starts);
    ASSERT_TRUE(s.ok) << s.message;
    ASSERT_TRUE(s.segmented());
    EXPECT_EQ(s.segments->size(), static_cast<std::size_t>(K));
    double worst = 0.0;
    for (int j = 0; j <= 60; ++j) {
      const double at = j <= 2 * K ? L * (j / 2) / K + (j % 2 ? 1e-9 * L : 0.0) : L * u(g);
      const Pose a = clampedPose(c, at), b = clampedPose(s, at);
      worst = std::max({worst, (a.position - b.position).norm() / L, frameAngle(a.orientation, b.orientation)});
      const CosseratState st = clampedState(s, at);
      EXPECT_NEAR((st.m - (c.base_moment - st.r.cross(c.base_force))).norm() * L / A, 0.0, 1e-12);
    }
    EXPECT_LT(worst, 1e-12) << i;
    EXPECT_NEAR(clampedEnergy(s), clampedEnergy(c), 1e-12 * clampedEnergy(c)) << i;
    EXPECT_NEAR(clampedMaxCurvature(s), clampedMaxCurvature(c), 1e-9 * clampedMaxCurvature(c)) << i;
    std::vector<CenterlineSample> smp;
    sampleClamped(s, 9, &smp);
    EXPECT_LT((smp.back().position - clampedPose(c, L).position).norm() / L, 1e-12);
    EXPECT_FALSE(ClampedJacobian(s).ok());
    EXPECT_TRUE(clampedJacobian(s, L).isZero());
  }
}
