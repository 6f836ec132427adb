// The independent check of the conjugate-point test (stability.h): the discretised rod's energy Hessian
// (discrete_rod.h), for a cantilever under a dead force (and a semi-tangential tip moment) and for a rod held at
// both ends (tip position and frame held by constraints). Positive definite exactly where the conjugate-point test
// says stable; the crossing (critical load or critical length) located to 1 % as N grows; the classical values.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <vector>

#include "helix_rod/reference/cosserat.h"
#include "helix_rod/reference/discrete_rod.h"
#include "helix_rod/stability/stability.h"
#include "helix_rod/util.h"
#include "stability_test_util.h"

namespace helix_rod::core {
namespace {

using stability_test::paperRod;
using stability_test::straight;

Vec3 randomUnit(std::mt19937* g) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec3 v;
  do v = Vec3(n(*g), n(*g), n(*g));
  while (v.norm() < 1e-3);
  return v.normalized();
}

/// The continuum equilibrium from @p base sampled at N+1 uniform nodes over [0, length] (Cosserat integrator).
std::vector<CosseratState> sampled(const Rod& rod, const CosseratState& base, double length, std::size_t N) {
  const CosseratResult r = integrateCosserat(rod.stiffness, base, 0.0, length, N + 1);
  EXPECT_TRUE(r.ok) << r.message;
  return r.states;
}

/// Discrete held rod of length @p length from the continuum solution, solved; its Hessian.
DiscreteHessian heldHessian(const Rod& rod, const CosseratState& base, double length, std::size_t N) {
  HeldDiscreteRod dr = heldDiscreteRodFrom(rod.stiffness, length, sampled(rod, base, length, N));
  DiscreteRodOptions o;
  o.tolerance = 1e-10;
  const DiscreteRodResult res = dr.solve(o);
  EXPECT_TRUE(res.converged) << res.message << " residual " << res.residual;
  return dr.hessian();
}

/// Discrete cantilever of length @p length clamped at @p base under the continuum's tip wrench, solved.
DiscreteHessian cantileverHessian(const Rod& rod, const CosseratState& base, double length, std::size_t N) {
  const std::vector<CosseratState> st = sampled(rod, base, length, N);
  DiscreteRod dr(rod.stiffness, length, N);
  dr.setClamp(base.r, base.D);
  dr.setLoad(st.back().n, st.back().m);
  std::vector<Vec3> x(st.size());
  for (std::size_t j = 0; j < st.size(); ++j) x[j] = st[j].r;
  dr.setFromNodes(x);
  const DiscreteRodResult res = dr.solve();
  // At a symmetric critical point the equilibrium belongs to a continuous family (singular Newton matrix): there the
  // iteration may stop at a tiny residual without declaring convergence.
  EXPECT_TRUE(res.converged || res.residual < 1e-8) << res.message << " residual " << res.residual;
  return dr.cantileverHessian();
}

/// Root of a smooth function on a bracket (Illinois regula falsi), to |dx| < tol.
double bracketRoot(const std::function<double(double)>& f, double a, double b, double tol) {
  double fa = f(a), fb = f(b);
  EXPECT_LT(fa * fb, 0.0) << "no bracket [" << a << ", " << b << "]: " << fa << " " << fb;
  int side = 0;
  for (int it = 0; it < 60 && std::fabs(b - a) > tol; ++it) {
    const double c = (a * fb - b * fa) / (fb - fa), fc = f(c);
    if (fc * fb > 0.0) {
      b = c;
      fb = fc;
      if (side == -1) fa *= 0.5;
      side = -1;
    } else {
      a = c;
      fa = fc;
      if (side == 1) fb *= 0.5;
      side = 1;
    }
    if (fc == 0.0) return c;
  }
  return 0.5 * (a + b);
}

// ---------------------------------------------------------------------------------------------------------------
// The discrete models themselves

TEST(EquilibriumStabilityDiscrete, HeldLagrangianGradientMatchesFiniteDifferences) {
  // The analytic gradient (bending + twist through the holonomy of the Bishop transport - lambda . constraint)
  // against central differences of the Lagrangian evaluated from scratch (twist by transport and atan2).
  const Rod rod = paperRod();
  const Solution s = solveWrench(rod, Vec3(3.0, -20.0, 40.0), Vec3(0.05, 0.1, -0.02));
  ASSERT_TRUE(s.ok());
  const HelixBranch& b = s.branches.back();
  HeldDiscreteRod dr = heldDiscreteRodFrom(rod.stiffness, rod.length, sampled(rod, helixBaseState(b), rod.length, 9));
  Eigen::VectorXd pert = Eigen::VectorXd::Random(18) * 0.05;
  dr.retract(pert);
  dr.setForce(Vec3(5.0, 1.0, -3.0));
  const Eigen::VectorXd g = dr.lagrangianGradient();
  const std::vector<Vec3> t0 = dr.tangents();
  const Vec3 lam = dr.force();
  auto lagrangian = [&](const Eigen::VectorXd& xi) {
    dr.setTangents(t0);
    dr.retract(xi);
    const double v = dr.energy() - lam.dot(dr.tipPosition());
    dr.setTangents(t0);
    return v;
  };
  for (int k = 0; k < 18; ++k) {
    Eigen::VectorXd e = Eigen::VectorXd::Zero(18);
    e[k] = 1e-6;
    const double fd = (lagrangian(e) - lagrangian(-e)) / 2e-6;
    EXPECT_NEAR(g[k], fd, 1e-6 * (std::fabs(fd) + rod.stiffness.A / rod.length)) << k;
  }
}

TEST(EquilibriumStabilityDiscrete, HeldSolveConvergesToTheContinuumSecondOrder) {
  const Rod rod = paperRod();
  const Solution s = solveWrench(rod, Vec3(0.0, 0.0, 40.0), Vec3(0.12, 0.0, 0.08));
  ASSERT_TRUE(s.ok());
  const CosseratState base = helixBaseState(s.branches.back());
  std::vector<double> err;
  for (std::size_t N : {16u, 32u, 64u}) {
    const std::vector<CosseratState> st = sampled(rod, base, rod.length, N);
    HeldDiscreteRod dr = heldDiscreteRodFrom(rod.stiffness, rod.length, st);
    dr.retract(Eigen::VectorXd::Constant(2 * N, 0.01));
    const DiscreteRodResult res = dr.solve();
    ASSERT_TRUE(res.converged) << res.message;
    EXPECT_LT(dr.constraintResidual(), 1e-12);
    EXPECT_LT(res.iterations, 12);
    // Internal force and twist against the continuum.
    err.push_back((dr.force() - base.n).norm() / base.n.norm());
  }
  // A nearly straight compressed helix (0.12 turn): the axial force is sensitive to the shape, so the constant is
  // large, the order is 2.
  EXPECT_LT(err.back(), 0.02);
  EXPECT_GT(std::log2(err[0] / err[1]), 1.8);
  EXPECT_GT(std::log2(err[1] / err[2]), 1.8);
}

// ---------------------------------------------------------------------------------------------------------------
// Classical values through the discrete Hessian

TEST(EquilibriumStabilityDiscrete, EulerCantileverLoadFromTheHessian) {
  const Rod rod = paperRod();
  const double A = rod.stiffness.A, L = rod.length;
  const double Pcr = kPi * kPi * A / (4.0 * L * L);
  std::vector<double> rel;
  for (std::size_t N : {16u, 32u, 64u}) {
    DiscreteRod dr(rod.stiffness, L, N);
    dr.setClamp(Vec3::Zero(), straight(0, 0).D);
    dr.setStraight();
    auto lmin = [&](double f) {
      dr.setLoad(Vec3(-f * Pcr, 0.0, 0.0), Vec3::Zero());
      const DiscreteHessian H = dr.cantileverHessian();
      EXPECT_TRUE(H.ok);
      EXPECT_LT(H.asymmetry, 1e-6);
      return H.min_eigenvalue;
    };
    const double fc = bracketRoot(lmin, 0.5, 1.5, 1e-7);
    rel.push_back(std::fabs(fc - 1.0));
    std::printf("[ discrete ] Euler cantilever N = %3zu: P_cr / (pi^2 A / 4 L^2) = %.6f\n", N, fc);
  }
  EXPECT_LT(rel[1], 0.01);
  EXPECT_LT(rel[2], rel[1]);
  EXPECT_GT(std::log2(rel[1] / rel[2]), 1.6);  // second order
}

TEST(EquilibriumStabilityDiscrete, GreenhillConstantFromTheHessian) {
  const Rod rod = paperRod();
  const double A = rod.stiffness.A, L = rod.length;
  const double x1 = 4.493409457909064;  // tan x = x
  std::vector<double> rel;
  for (std::size_t N : {16u, 32u, 64u}) {
    auto lmin = [&](double mu) {
      HeldDiscreteRod dr = heldDiscreteRodFrom(rod.stiffness, L, sampled(rod, straight(0.0, mu * A / L), L, N));
      const DiscreteHessian H = dr.hessian();  // straight: exact equilibrium, axial force kept (reduced problem)
      EXPECT_TRUE(H.ok);
      return H.min_eigenvalue;
    };
    const double mc = bracketRoot(lmin, 7.0, 11.0, 1e-7);
    rel.push_back(std::fabs(mc / (2.0 * x1) - 1.0));
    std::printf("[ discrete ] Greenhill N = %3zu: M_cr L/A = %.6f (2 x1 = %.6f)\n", N, mc, 2.0 * x1);
  }
  EXPECT_LT(rel[1], 0.01);
  EXPECT_LT(rel[2], rel[1]);
}

TEST(EquilibriumStabilityDiscrete, SemiTangentialTwistedCantileverFromTheHessian) {
  // The conjugate-point test's critical semi-tangential twisting moment of a cantilever, pi A / L, reproduced by
  // the discrete Hessian with the tip moment's potential V = -M . theta. The discrete tip frame is the last
  // segment's, at L - h/2: first-order convergence, M_cr(N) ~ pi A / (L - h/2); Richardson removes it.
  const Rod rod = paperRod();
  const double A = rod.stiffness.A, L = rod.length;
  std::vector<double> rel, mcs;
  for (std::size_t N : {12u, 24u, 48u}) {
    DiscreteRod dr(rod.stiffness, L, N);
    dr.setClamp(Vec3::Zero(), straight(0, 0).D);
    dr.setStraight();
    auto lmin = [&](double mu) {
      dr.setLoad(Vec3::Zero(), Vec3(mu * A / L, 0.0, 0.0));
      EXPECT_LT(dr.residualNorm(), 1e-14);
      const DiscreteHessian H = dr.cantileverHessian();
      EXPECT_TRUE(H.ok);
      return H.min_eigenvalue;
    };
    const double mc = bracketRoot(lmin, 2.0, 4.5, 1e-6);
    rel.push_back(std::fabs(mc / kPi - 1.0));
    mcs.push_back(mc);
    std::printf("[ discrete ] semi-tangential twisted cantilever N = %3zu: M_cr L/A = %.6f (pi)\n", N, mc);
    EXPECT_NEAR(mc, kPi / (1.0 - 0.5 / N), 0.4 / N);
  }
  EXPECT_LT(rel[2], rel[1]);
  const double richardson = 2.0 * mcs[2] - mcs[1];
  std::printf("[ discrete ] semi-tangential twisted cantilever, Richardson (24, 48): %.6f\n", richardson);
  EXPECT_LT(std::fabs(richardson / kPi - 1.0), 0.003);
}

// ---------------------------------------------------------------------------------------------------------------
// Helices: verdicts and crossings

TEST(EquilibriumStabilityDiscrete, HelixBranchesHeldAtBothEndsLabelledLikeTheHessian) {
  // Every helix branch of a few wrenches, held at its base and tip poses: the discrete Hessian (N = 48) is positive
  // definite exactly when the conjugate-point test says STABLE (branches within 3 % of critical are skipped: there
  // the O(1/N^2) discretisation error may flip the sign; the crossing test below covers them).
  const Rod rod = paperRod();
  const double A = rod.stiffness.A, L = rod.length;
  std::mt19937 g(17);
  int stable = 0, unstable = 0, skipped = 0;
  for (int w = 0; w < 6; ++w) {
    const double f = 0.5 + 12.0 * std::uniform_real_distribution<double>(0, 1)(g);
    const double m = 1.0 + 14.0 * std::uniform_real_distribution<double>(0, 1)(g);
    const Solution s = solveWrench(rod, f * A / (L * L) * randomUnit(&g), m * A / L * randomUnit(&g));
    for (const HelixBranch& b : s.branches) {
      if (b.status != Status::OK) continue;
      const StabilityVerdict v = helixStability(rod, b);
      ASSERT_NE(v.stability, Stability::UNKNOWN) << v.note;
      if (std::fabs(v.margin) < 0.03) {
        ++skipped;
        continue;
      }
      const DiscreteHessian H = heldHessian(rod, helixBaseState(b), L, 48);
      ASSERT_TRUE(H.ok) << H.message;
      EXPECT_EQ(H.min_eigenvalue > 0.0, v.stability == Stability::STABLE)
          << "beta " << b.beta << " margin " << v.margin << " lambda_min " << H.min_eigenvalue << " " << v.note;
      (v.stability == Stability::STABLE ? stable : unstable) += 1;
    }
  }
  std::printf("[ discrete ] helix branches held at both ends: %d stable, %d unstable agree (%d near-critical skipped)\n",
              stable, unstable, skipped);
  EXPECT_GE(stable, 3);
  EXPECT_GE(unstable, 3);
}

TEST(EquilibriumStabilityDiscrete, HelixConjugatePointIsTheHessianCrossingLength) {
  // Sub-rods [0, l] of a helix held at both ends: the discrete Hessian loses positive definiteness at l*(N), which
  // tends to the conjugate point s*: within 1 % for N >= 32, second order. The helix: 1.5 turns, tangent at 0.6 rad
  // to the axis, axial tension F L^2/A = 1 (designed by equation (2) of physics.md §3).
  const Rod rod = paperRod(0.1);
  const double A = rod.stiffness.A, L = rod.length;
  const double theta = 0.6, w = 2.0 * kPi * 1.5 / L, F = 1.0 * A / (L * L);
  const double R = std::sin(theta) / w, M_par = A * w + F * std::cos(theta) / w;
  const Solution s = solveWrench(rod, Vec3(0.0, 0.0, F), Vec3(F * R, 0.0, M_par));
  ASSERT_TRUE(s.ok());
  const HelixBranch* pick = nullptr;
  for (const HelixBranch& b : s.branches)
    if (std::fabs(b.beta - theta) < 1e-9) pick = &b;
  ASSERT_NE(pick, nullptr);
  const StabilityVerdict v = helixStability(rod, *pick);
  ASSERT_EQ(v.stability, Stability::UNSTABLE) << v.note;
  ASSERT_GT(v.conjugate_point, 0.3) << v.note;
  const CosseratState base = helixBaseState(*pick);
  const double sstar = v.conjugate_point * L;
  std::vector<double> rel;
  for (std::size_t N : {16u, 32u, 64u}) {
    auto lmin = [&](double l) { return heldHessian(rod, base, l, N).min_eigenvalue; };
    const double lc = bracketRoot(lmin, 0.85 * sstar, 1.15 * sstar, 1e-6 * L);
    rel.push_back(std::fabs(lc / sstar - 1.0));
    std::printf("[ discrete ] helix held at both ends, N = %3zu: crossing l*/L = %.6f, conjugate point %.6f\n", N,
                lc / L, v.conjugate_point);
  }
  EXPECT_LT(rel[1], 0.01);
  EXPECT_LT(rel[2], 0.01);
  EXPECT_LT(rel[2], rel[1]);
}

TEST(EquilibriumStabilityDiscrete, HelixBranchesAsCantileversLabelledLikeTheHessian) {
  // The same branches clamped at their base pose under their tip wrench (dead force, semi-tangential moment).
  const Rod rod = paperRod();
  const double A = rod.stiffness.A, L = rod.length;
  std::mt19937 g(23);
  int stable = 0, unstable = 0, skipped = 0;
  for (int w = 0; w < 4; ++w) {
    const double f = 0.5 + 6.0 * std::uniform_real_distribution<double>(0, 1)(g);
    const double m = 0.3 + 3.0 * std::uniform_real_distribution<double>(0, 1)(g);
    const Solution s = solveWrench(rod, f * A / (L * L) * randomUnit(&g), m * A / L * randomUnit(&g));
    for (const HelixBranch& b : s.branches) {
      if (b.status != Status::OK) continue;
      const StabilityVerdict v = helixStability(rod, b, StabilityOptions(), StabilityBoundary::CANTILEVER);
      ASSERT_NE(v.stability, Stability::UNKNOWN) << v.note;
      if (std::fabs(v.margin) < 0.03) {
        ++skipped;
        continue;
      }
      const DiscreteHessian H = cantileverHessian(rod, helixBaseState(b), L, 32);
      ASSERT_TRUE(H.ok) << H.message;
      EXPECT_EQ(H.min_eigenvalue > 0.0, v.stability == Stability::STABLE)
          << "beta " << b.beta << " margin " << v.margin << " lambda_min " << H.min_eigenvalue << " " << v.note;
      (v.stability == Stability::STABLE ? stable : unstable) += 1;
    }
  }
  std::printf("[ discrete ] helix branches as cantilevers: %d stable, %d unstable agree (%d near-critical skipped)\n",
              stable, unstable, skipped);
  EXPECT_GE(stable + unstable, 8);
}

// ---------------------------------------------------------------------------------------------------------------
// General (non-helical) equilibria: the integrated path

TEST(EquilibriumStabilityDiscrete, GeneralHeldRodsLabelledLikeTheHessian) {
  // Base wrenches drawn at random (3-D, large deflections): the rod they define, held at both ends.
  const Rod rod = paperRod();
  const double A = rod.stiffness.A, L = rod.length;
  std::mt19937 g(5);
  int stable = 0, unstable = 0, skipped = 0;
  for (int i = 0; i < 10; ++i) {
    CosseratState base = straight(0, 0);
    base.n = (1.0 + 20.0 * std::uniform_real_distribution<double>(0, 1)(g)) * A / (L * L) * randomUnit(&g);
    base.m = (1.0 + 12.0 * std::uniform_real_distribution<double>(0, 1)(g)) * A / L * randomUnit(&g);
    const StabilityVerdict v = bothClampedStability(rod, base);
    ASSERT_NE(v.stability, Stability::UNKNOWN) << v.note;
    ASSERT_FALSE(v.closed_form) << v.note;
    if (std::fabs(v.margin) < 0.03) {
      ++skipped;
      continue;
    }
    const DiscreteHessian H = heldHessian(rod, base, L, 48);
    ASSERT_TRUE(H.ok) << H.message;
    EXPECT_EQ(H.min_eigenvalue > 0.0, v.stability == Stability::STABLE)
        << "margin " << v.margin << " lambda_min " << H.min_eigenvalue << " " << v.note;
    (v.stability == Stability::STABLE ? stable : unstable) += 1;
  }
  std::printf("[ discrete ] general rods held at both ends: %d stable, %d unstable agree (%d near-critical skipped)\n",
              stable, unstable, skipped);
  EXPECT_GE(stable, 2);
  EXPECT_GE(unstable, 2);
}

/// Bent cantilevers built from the free tip: tip frame fixed, tip moment M (semi-tangential), force lambda F0,
/// integrated back to the base where the clamp lands.
struct TipBuilt {
  Rod rod;
  CosseratState tip;
  Vec3 F0;
  CosseratState base(double lambda) const {
    CosseratState t = tip;
    t.n = lambda * F0;
    const CosseratResult back = integrateCosserat(rod.stiffness, t, rod.length, 0.0, 2);
    EXPECT_TRUE(back.ok);
    return back.states.back();
  }
};

TipBuilt tipBuilt(const Vec3& tip_moment) {
  TipBuilt tb;
  tb.rod = paperRod();
  const double A = tb.rod.stiffness.A, L = tb.rod.length;
  tb.tip.D = Eigen::AngleAxisd(0.7, Vec3(0.3, 1.0, 0.2).normalized()).toRotationMatrix();
  tb.tip.m = tip_moment * A / L;
  tb.F0 = A / (L * L) * Vec3(-0.9, 0.2, -0.1).normalized();
  return tb;
}

TEST(EquilibriumStabilityDiscrete, DeadForceCantileverLosesStabilityWhereTheClampPointsAlongTheForce) {
  // No tip moment: the tangent moves like a spherical pendulum released from rest at the tip, and the lateral
  // Jacobi field (the rotation of the whole rod about the force line) vanishes where the tangent passes the force
  // line. So the first conjugate point is the sub-rod whose clamp points along -F: there the rotation about the
  // force axis is an exact symmetry, of the continuum and of the discrete rod alike, and the Hessian's crossing
  // coincides with the conjugate-point test for every N. Checked along a load family.
  const TipBuilt tb = tipBuilt(Vec3::Zero());
  const Rod& rod = tb.rod;
  auto margin = [&](double lambda) { return cantileverStability(rod, tb.base(lambda)).margin; };
  ASSERT_GT(margin(0.5), 0.0);
  ASSERT_LT(margin(9.0), 0.0);
  const double lstar = bracketRoot(margin, 0.5, 9.0, 1e-12);
  const CosseratState b = tb.base(lstar);
  ASSERT_FALSE(cantileverStability(rod, b).closed_form);
  EXPECT_NEAR(b.D.col(2).dot(tb.F0.normalized()), -1.0, 1e-9);
  for (std::size_t N : {12u, 32u}) {
    auto lmin = [&](double lambda) { return cantileverHessian(rod, tb.base(lambda), rod.length, N).min_eigenvalue; };
    const double lc = bracketRoot(lmin, 0.95 * lstar, 1.05 * lstar, 1e-9 * lstar);
    EXPECT_NEAR(lc / lstar, 1.0, 1e-6) << N;
  }
}

TEST(EquilibriumStabilityDiscrete, GeneralCantileverCrossingLoad) {
  // With a semi-tangential tip moment the symmetry is broken: the discrete Hessian (with the moment's potential)
  // crosses at lambda*(N) -> lambda* of the conjugate-point test, first order (the discrete tip frame sits at
  // L - h/2); Richardson extrapolation within 1 %.
  const TipBuilt tb = tipBuilt(Vec3(0.4, -0.3, 0.6));
  const Rod& rod = tb.rod;
  auto margin = [&](double lambda) { return cantileverStability(rod, tb.base(lambda)).margin; };
  const double m05 = margin(0.5), m9 = margin(9.0);
  ASSERT_GT(m05, 0.0);
  ASSERT_LT(m9, 0.0);
  const double lstar = bracketRoot(margin, 0.5, 9.0, 1e-12);
  ASSERT_FALSE(cantileverStability(rod, tb.base(lstar)).closed_form);
  std::vector<double> lcs;
  for (std::size_t N : {12u, 24u, 48u}) {
    auto lmin = [&](double lambda) { return cantileverHessian(rod, tb.base(lambda), rod.length, N).min_eigenvalue; };
    const double lc = bracketRoot(lmin, 0.7 * lstar, 1.3 * lstar, 1e-7 * lstar);
    lcs.push_back(lc);
    std::printf("[ discrete ] bent cantilever with tip moment, N = %3zu: Hessian crossing F L^2/A = %.6f, "
                "conjugate-point test %.6f\n", N, lc, lstar);
  }
  EXPECT_LT(std::fabs(lcs[2] - lstar), std::fabs(lcs[1] - lstar));
  const double richardson = 2.0 * lcs[2] - lcs[1];
  std::printf("[ discrete ] bent cantilever with tip moment, Richardson (24, 48): %.6f\n", richardson);
  EXPECT_LT(std::fabs(richardson / lstar - 1.0), 0.01);
}

}  // namespace
}  // namespace helix_rod::core
