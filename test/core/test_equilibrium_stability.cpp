// Stability of equilibria (stability.h): the classical critical loads, the three propagation paths against each
// other (matrix exponential, integration, integration along an exact state), the scan against a finer one, scale
// invariance of the margin, bad input. The discretised rod's Hessian checks are in
// test_equilibrium_stability_discrete.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "helix_rod/stability/stability.h"
#include "helix_rod/util.h"
#include "stability_test_util.h"

namespace helix_rod::core {
namespace {

using stability_test::paperRod;
using stability_test::straight;

/// x1 = 4.4934094579090641753..., the first positive root of tan x = x.
double tanRoot() {
  double x = 4.49;
  for (int i = 0; i < 60; ++i) x -= (std::tan(x) - x) / (1.0 / (std::cos(x) * std::cos(x)) - 1.0);
  return x;
}

Vec3 randomUnit(std::mt19937* g) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec3 v;
  do v = Vec3(n(*g), n(*g), n(*g));
  while (v.norm() < 1e-3);
  return v.normalized();
}

/// Every branch of a few seeded wrenches (dimensionless magnitudes F L^2/A in [0.3, 30], |M| L/A in [0.3, 12]).
std::vector<HelixBranch> sampleBranches(const Rod& rod, int n_wrenches, unsigned seed) {
  std::mt19937 g(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double A = rod.stiffness.A, L = rod.length;
  std::vector<HelixBranch> out;
  for (int i = 0; i < n_wrenches; ++i) {
    const double f = 0.3 * std::pow(100.0, u(g)), m = 0.3 * std::pow(40.0, u(g));
    const Solution s = solveWrench(rod, f * A / (L * L) * randomUnit(&g), m * A / L * randomUnit(&g));
    for (const HelixBranch& b : s.branches)
      if (b.status == Status::OK) out.push_back(b);
  }
  return out;
}

// ---------------------------------------------------------------------------------------------------------------
// Classical values

TEST(EquilibriumStability, EulerCantileverLoad) {
  const Rod rod = paperRod();
  const double A = rod.stiffness.A, L = rod.length;
  const double Pcr = kPi * kPi * A / (4.0 * L * L);
  for (double f : {0.5, 0.9, 0.999, 1.001, 1.1, 2.0, 4.0, 9.0}) {
    const StabilityVerdict v = cantileverStability(rod, straight(-f * Pcr, 0.0));
    SCOPED_TRACE(v.note);
    EXPECT_EQ(v.stability, f < 1.0 ? Stability::STABLE : Stability::UNSTABLE) << f;
    // The sub-rod of length l from the tip buckles at P = pi^2 A / (4 l^2): l*/L = 1/sqrt(f).
    EXPECT_NEAR(v.critical_length, 1.0 / std::sqrt(f), 1e-10) << f;
    EXPECT_NEAR(v.margin, 1.0 / std::sqrt(f) - 1.0, 1e-10) << f;
    EXPECT_EQ(v.conjugate_point, f < 1.0 ? 0.0 : v.critical_length);
  }
  // Tension never buckles: capped margin.
  const StabilityVerdict t = cantileverStability(rod, straight(10.0 * Pcr, 0.0));
  EXPECT_EQ(t.stability, Stability::STABLE);
  EXPECT_DOUBLE_EQ(t.margin, 1.0);
  EXPECT_FALSE(t.mode.found);
}

TEST(EquilibriumStability, GreenhillConstantClampedClamped) {
  // docs/stability_of_equilibria.md: the clamped-clamped twisted rod (axial force 0) has its first conjugate point
  // at M3 s / A = 2 x1, x1 the first root of tan x = x: M_cr = 8.98681891581813 A / L.
  const double x1 = tanRoot();
  EXPECT_NEAR(2.0 * x1, 8.986818916, 1e-9);
  const Rod rod = paperRod();
  const double A = rod.stiffness.A, L = rod.length;
  for (double f : {0.6, 0.99, 0.999999, 1.000001, 1.01, 3.0, 7.0}) {
    const double M = f * 2.0 * x1 * A / L;
    for (double sign : {1.0, -1.0}) {
      const StabilityVerdict v = bothClampedStability(rod, straight(0.0, sign * M));
      SCOPED_TRACE(v.note);
      EXPECT_TRUE(v.reduced);
      EXPECT_EQ(v.stability, f < 1.0 ? Stability::STABLE : Stability::UNSTABLE) << f;
      EXPECT_NEAR(v.critical_length, 1.0 / f, 1e-9) << f;
    }
  }
  // The critical twisting moment itself, to 1e-6: bisection on M over the verdict at s = L.
  double lo = 8.0, hi = 10.0;
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    const StabilityVerdict v = bothClampedStability(rod, straight(0.0, mid * A / L));
    (v.stability == Stability::STABLE ? lo : hi) = mid;
  }
  EXPECT_NEAR(0.5 * (lo + hi), 2.0 * x1, 1e-6);
  std::printf("[ greenhill] critical M L/A = %.12f (2 x1 = %.12f)\n", 0.5 * (lo + hi), 2.0 * x1);
}

TEST(EquilibriumStability, StraightRodsUnderForceAndTwist) {
  // Straight rods in complex form (constant_coefficient.cpp): the half-twist phase identity holds for every axial
  // force and twist (else the verdict would be UNKNOWN); the cantilever's double conjugate points agree with the
  // integrated path (real 3 x 3 determinant, double roots found as dips).
  const Rod rod = paperRod();
  const double A = rod.stiffness.A, L = rod.length;
  std::mt19937 g(99);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  StabilityOptions integ;
  integ.closed_form = false;
  int unstable = 0;
  for (int i = 0; i < 40; ++i) {
    const double F = 30.0 * u(g) * A / (L * L), M = 20.0 * u(g) * A / L;
    const StabilityVerdict b = bothClampedStability(rod, straight(F, M));
    ASSERT_NE(b.stability, Stability::UNKNOWN) << b.note;
    EXPECT_TRUE(b.reduced);
    const StabilityVerdict c = cantileverStability(rod, straight(F, M));
    ASSERT_NE(c.stability, Stability::UNKNOWN) << c.note;
    const StabilityVerdict ci = cantileverStability(rod, straight(F, M), integ);
    ASSERT_FALSE(ci.closed_form);
    EXPECT_EQ(c.stability, ci.stability) << F << " " << M;
    EXPECT_NEAR(c.critical_length, ci.critical_length, 1e-6) << F << " " << M;
    unstable += (b.stability == Stability::UNSTABLE) + (c.stability == Stability::UNSTABLE);
  }
  EXPECT_GT(unstable, 10);
}

TEST(EquilibriumStability, SemiTangentialTwistedCantilever) {
  // A straight cantilever under a semi-tangential twisting moment M (no force): the Jacobi field from the tip is
  // w(sigma) = w(L) e^{i q (sigma - L)/2} cos(q (L - sigma)/2), q = M/A: critical at M l / A = pi.
  const Rod rod = paperRod();
  const double A = rod.stiffness.A, L = rod.length;
  for (double f : {0.5, 0.99, 1.01, 2.5}) {
    const StabilityVerdict v = cantileverStability(rod, straight(0.0, f * kPi * A / L));
    SCOPED_TRACE(v.note);
    EXPECT_EQ(v.stability, f < 1.0 ? Stability::STABLE : Stability::UNSTABLE) << f;
    EXPECT_NEAR(v.critical_length, 1.0 / f, 1e-9) << f;
  }
  // The same load as a dead moment: no verdict.
  StabilityOptions dead;
  dead.tip_moment = TipMomentModel::DEAD;
  const StabilityVerdict d = cantileverStability(rod, straight(0.0, 0.5 * kPi * A / L), dead);
  EXPECT_EQ(d.stability, Stability::UNKNOWN);
  EXPECT_NE(d.note.find("not a conservative"), std::string::npos) << d.note;
}

/// The base state of the helix of curvature kappa, torsion tau (> 0: right-handed) and twisting moment M3 about +z:
/// w = sqrt(kappa^2 + tau^2) = psi', theta = atan2(kappa, tau); physics.md §3 (2), (4) give
/// F = w (M3 - A w cos(theta)), M_par = A w + F cos(theta) / w.
CosseratState helixState(double A, double kappa, double tau, double M3) {
  const double w = std::hypot(kappa, tau), th = std::atan2(kappa, tau), R = std::sin(th) / w;
  const double F = w * (M3 - A * w * std::cos(th)), M_par = A * w + F * std::cos(th) / w;
  const Vec3 k = Vec3::UnitZ(), e_rho = Vec3::UnitX(), e_psi = k.cross(e_rho);
  const Vec3 t = std::sin(th) * e_psi + std::cos(th) * k;
  CosseratState st;
  st.r = R * e_rho;
  st.D.col(0) = -e_rho;
  st.D.col(1) = t.cross(-e_rho);
  st.D.col(2) = t;
  st.n = F * k;
  st.m = M_par * k + F * R * e_psi;
  return st;
}

TEST(EquilibriumStability, MichellTwistedRing) {
  // An arc of a circle (tau = 0) bent by its end moments and twisted by M3, held at both ends. Untwisted (and up to
  // the threshold) its first conjugate point is the closed circle, arc angle 2 pi: there the rotation of the ring
  // about the clamp's tangent keeps both end poses. The closure loses stability, the conjugate point moving below
  // 2 pi, exactly at Michell's criterion for a twisted ring, M3 = sqrt(3) A kappa (Michell 1889/90).
  const Rod rod = paperRod(1.0);
  const double A = rod.stiffness.A;
  StabilityOptions opt;
  opt.horizon = 10.0;
  for (double mu : {0.0, 0.5, -1.0, 1.7}) {
    const StabilityVerdict v = bothClampedStability(rod, helixState(A, 1.0, 0.0, mu * A), opt);
    EXPECT_NEAR(v.critical_length, 2.0 * kPi, 1e-8) << mu << " " << v.note;
  }
  double lo = 1.5, hi = 2.0;
  for (int it = 0; it < 40; ++it) {
    const double mid = 0.5 * (lo + hi);
    const StabilityVerdict v = bothClampedStability(rod, helixState(A, 1.0, 0.0, mid * A), opt);
    (v.critical_length > 2.0 * kPi - 1e-6 ? lo : hi) = mid;
  }
  std::printf("[ michell  ] ring threshold M3 / (A kappa) = %.9f (sqrt 3 = %.9f)\n", 0.5 * (lo + hi), std::sqrt(3.0));
  EXPECT_NEAR(0.5 * (lo + hi), std::sqrt(3.0), 1e-6);
}

TEST(EquilibriumStability, HelixStabilityDependsOnThreeParametersOnly) {
  // Borum & Bretl (PRL 2020; Tong, Borum & Jawed 2021: "the stability of a helical rod can be described using only
  // three parameters"): at fixed kappa L, tau L and M3 L/A the conjugate point does not depend on the stiffness ratio
  // C/A (Poisson ratio), although C enters the Jacobi equations; nor on the rod's size.
  for (double kL : {4.0, 8.0})
    for (double tL : {-6.0, 2.0, 6.0})
      for (double mL : {-3.0, 0.0, 8.0}) {
        double ref = -1.0;
        for (double nu : {-0.5, 0.0, 0.25, 0.5}) {
          for (double L : {1e-3, 20.0}) {
            RodParameters p;
            p.poisson_ratio = nu;
            p.length = L;
            const Rod rod = Rod::fromParameters(p);
            const double A = rod.stiffness.A;
            const StabilityVerdict v = bothClampedStability(rod, helixState(A, kL / L, tL / L, mL * A / L));
            ASSERT_TRUE(v.closed_form) << v.note;
            if (ref < 0.0) ref = v.critical_length;
            EXPECT_NEAR(v.critical_length, ref, 1e-9) << kL << " " << tL << " " << mL << " nu " << nu << " L " << L;
          }
        }
      }
}

// ---------------------------------------------------------------------------------------------------------------
// The propagators against each other

TEST(EquilibriumStability, HelixPropagatorMatchesIntegration) {
  const Rod rod = paperRod();
  const std::vector<HelixBranch> branches = sampleBranches(rod, 8, 7);
  ASSERT_GE(branches.size(), 16u);
  StabilityOptions integ;
  integ.closed_form = false;
  int unstable = 0, stable = 0;
  for (const HelixBranch& b : branches) {
    for (StabilityBoundary bd : {StabilityBoundary::BOTH_CLAMPED, StabilityBoundary::CANTILEVER}) {
      const StabilityVerdict e = helixStability(rod, b, StabilityOptions(), bd);
      const StabilityVerdict i = helixStability(rod, b, integ, bd);
      const StabilityVerdict x =
          equilibriumStability(rod, helixBaseState(b), bd, integ, helixEvaluator(b));
      SCOPED_TRACE(e.note + " | " + i.note);
      ASSERT_TRUE(e.closed_form);
      ASSERT_FALSE(i.closed_form);
      ASSERT_TRUE(x.evaluator);
      EXPECT_EQ(e.stability, i.stability) << b.beta;
      EXPECT_EQ(e.stability, x.stability) << b.beta;
      EXPECT_NEAR(e.critical_length, i.critical_length, 1e-7) << b.beta;
      EXPECT_NEAR(e.critical_length, x.critical_length, 1e-8) << b.beta;
      (e.stability == Stability::STABLE ? stable : unstable) += 1;
    }
  }
  EXPECT_GT(stable, 4);
  EXPECT_GT(unstable, 4);
}

/// The helix verdict of @p b (matrix exponential) against the Jacobi equations integrated along its closed form
/// (@p integ): the same verdict and first conjugate point to 1e-8 L. Returns the closed form's verdict.
StabilityVerdict closedFormAgainstIntegrated(const Rod& rod, const HelixBranch& b, StabilityBoundary bd,
                                            const StabilityOptions& integ, const std::string& where) {
  const StabilityVerdict e = helixStability(rod, b, StabilityOptions(), bd);
  const StabilityVerdict x = equilibriumStability(rod, helixBaseState(b), bd, integ, helixEvaluator(b));
  SCOPED_TRACE(where + ", beta " + std::to_string(b.beta) + ": " + e.note + " | " + x.note);
  EXPECT_TRUE(e.closed_form);
  EXPECT_EQ(e.stability, x.stability);
  EXPECT_NEAR(e.critical_length, x.critical_length, 1e-8);
  return e;
}

TEST(EquilibriumStability, HelixVerdictsMatchIntegrationOnRandomWrenches) {
  // Every branch of random 3-D wrenches (|F| L^2/A log-uniform in [0.01, 50], |M| L/A in [0.025, 23]), both
  // boundaries: the matrix-exponential scan (its dip test skips the x^12 growth of the both-ends determinant at the
  // clamp) gives the verdict and first conjugate point of the Jacobi equations integrated along the closed form.
  const Rod rod = paperRod();
  const double A = rod.stiffness.A, L = rod.length;
  std::mt19937 g(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0), lg(-2.0, 1.7);
  StabilityOptions integ;
  integ.closed_form = false;
  integ.tolerance = 1e-12;
  int n = 0, roots = 0;
  for (int i = 0; i < 120; ++i) {
    const Vec3 F = Vec3(u(g), u(g), u(g)).normalized() * std::pow(10.0, lg(g)) * A / (L * L);
    const Vec3 M = Vec3(u(g), u(g), u(g)).normalized() * std::pow(10.0, 0.8 * lg(g)) * A / L;
    const Solution sol = solveWrench(rod, F, M);
    for (const HelixBranch& b : sol.branches) {
      if (b.status != Status::OK) continue;
      for (StabilityBoundary bd : {StabilityBoundary::BOTH_CLAMPED, StabilityBoundary::CANTILEVER}) {
        const StabilityVerdict e =
            closedFormAgainstIntegrated(rod, b, bd, integ, "wrench " + std::to_string(i));
        ++n;
        roots += e.mode.found;
      }
    }
  }
  EXPECT_GT(n, 300);
  EXPECT_GT(roots, n / 4);
  std::printf("[ random helices] %d verdicts, %d with a conjugate point within the horizon\n", n, roots);
}

TEST(EquilibriumStability, NearStraightHelixBranchesUseTheClosedForm) {
  // A helix branch whose tangent is nearly parallel to the force (the nearly straight branches of a coiling load:
  // the paper's Fig. 4 start, 47.5 N with its holding torque, and steeper ones) is still tested with the matrix
  // exponential (its rate psi' from the branch, not from the ill-conditioned helix identity at the base state),
  // and gives the verdict of the integrated equations along its closed form.
  const Rod rod = paperRod();
  StabilityOptions integ;
  integ.closed_form = false;
  int n = 0;
  for (double Mz : {23.434974, 5.0, 80.0})
    for (double Mx : {0.2375, 0.02, 2.0}) {
      const Solution sol = solveWrench(rod, Vec3(0.0, 0.0, 47.5), Vec3(Mx, 0.0, Mz));
      ASSERT_TRUE(sol.ok()) << sol.message;
      for (const HelixBranch& b : sol.branches) {
        if (b.status != Status::OK) continue;
        for (StabilityBoundary bd : {StabilityBoundary::BOTH_CLAMPED, StabilityBoundary::CANTILEVER}) {
          closedFormAgainstIntegrated(rod, b, bd, integ, "Mz " + std::to_string(Mz));
          n += std::fabs(b.sin_beta) < 0.05;
        }
      }
    }
  EXPECT_GE(n, 6) << "near-straight branches met";
}

TEST(EquilibriumStability, ScanAgreesWithTenTimesFinerSampling) {
  // The default sample spacing against one ten times finer: the same first conjugate point on every branch
  // (close pairs of conjugate points and near-straight helices included).
  StabilityOptions fine;
  fine.spacing = 0.1;
  int n = 0;
  for (double L : {0.04, 0.2}) {
    const Rod rod = paperRod(L);
    for (const HelixBranch& b : sampleBranches(rod, 12, 11 + static_cast<unsigned>(L * 100))) {
      for (StabilityBoundary bd : {StabilityBoundary::BOTH_CLAMPED, StabilityBoundary::CANTILEVER}) {
        const StabilityVerdict a = helixStability(rod, b, StabilityOptions(), bd);
        const StabilityVerdict f = helixStability(rod, b, fine, bd);
        EXPECT_EQ(a.stability, f.stability) << b.beta << " " << toString(bd);
        EXPECT_NEAR(a.critical_length, f.critical_length, 1e-8) << b.beta << " " << toString(bd);
        ++n;
      }
    }
  }
  EXPECT_GT(n, 60);
}

TEST(EquilibriumStability, NearStraightHelixTendsToTheReducedStraightVerdict) {
  // Helices of vanishing radius under a twisting moment and tension: their full conjugate points (two simple ones,
  // split by the broken symmetry) tend to the straight rod's double one (reduced problem).
  const Rod rod = paperRod();
  const double A = rod.stiffness.A, L = rod.length;
  const double M = 12.0 * A / L, F = 3.0 * A / (L * L);
  const StabilityVerdict s = bothClampedStability(rod, straight(F, M));
  ASSERT_TRUE(s.reduced);
  ASSERT_EQ(s.stability, Stability::UNSTABLE);
  for (double eps : {1e-3, 1e-5, 1e-7}) {
    const Solution sol = solveWrench(rod, Vec3(0, 0, F), Vec3(eps * M, 0, M));
    bool seen = false;
    for (const HelixBranch& b : sol.branches) {
      if (!(b.tension && b.theta < 0.1)) continue;
      const StabilityVerdict v = helixStability(rod, b);
      EXPECT_FALSE(v.reduced);
      EXPECT_EQ(v.stability, Stability::UNSTABLE) << eps;
      EXPECT_NEAR(v.critical_length, s.critical_length, 50.0 * eps) << eps;
      seen = true;
    }
    EXPECT_TRUE(seen) << eps;
  }
}

// ---------------------------------------------------------------------------------------------------------------
// Scale invariance, the mode, bad input

TEST(EquilibriumStability, MarginReadsTheSameForAMicroWireAndASteelBar) {
  RodParameters micro;
  micro.youngs_modulus = 200e9;
  micro.poisson_ratio = 0.3;
  micro.diameter = 50e-6;
  micro.length = 0.01;
  RodParameters bar = micro;
  bar.diameter = 0.1;
  bar.length = 20.0;
  const Rod a = Rod::fromParameters(micro), b = Rod::fromParameters(bar);
  std::mt19937 g(3);
  for (int i = 0; i < 6; ++i) {
    const Vec3 f = 4.0 * randomUnit(&g), m = 3.0 * randomUnit(&g);  // F L^2/A, M L/A
    const auto branchesOf = [&](const Rod& r) {
      const double A = r.stiffness.A, L = r.length;
      return solveWrench(r, f * A / (L * L), m * A / L).branches;
    };
    const std::vector<HelixBranch> ba = branchesOf(a), bb = branchesOf(b);
    ASSERT_EQ(ba.size(), bb.size());
    for (std::size_t k = 0; k < ba.size(); ++k) {
      ASSERT_NEAR(ba[k].beta, bb[k].beta, 1e-9);
      for (StabilityBoundary bd : {StabilityBoundary::BOTH_CLAMPED, StabilityBoundary::CANTILEVER}) {
        const StabilityVerdict va = helixStability(a, ba[k], StabilityOptions(), bd);
        const StabilityVerdict vb = helixStability(b, bb[k], StabilityOptions(), bd);
        EXPECT_EQ(va.stability, vb.stability);
        EXPECT_NEAR(va.margin, vb.margin, 1e-8);
      }
    }
  }
}

TEST(EquilibriumStability, CriticalModeIsANullDirection) {
  // Both ends: perturbing the base wrench along the mode leaves the pose at s* unchanged to first order; the
  // Cosserat integrator (independent of the Jacobi equations) confirms it by finite differences.
  const Rod rod = paperRod();
  const double A = rod.stiffness.A, L = rod.length;
  StabilityOptions opt;
  opt.mode_samples = 41;
  int checked = 0;
  for (const HelixBranch& b : sampleBranches(rod, 6, 5)) {
    const StabilityVerdict v = helixStability(rod, b, opt);
    if (!v.mode.found) continue;
    const CosseratState base = helixBaseState(b);
    const double eps = 1e-6;
    auto poseAt = [&](double sign) {
      CosseratState p = base;
      p.n += sign * eps * v.mode.base_wrench.head<3>();
      p.m += sign * eps * v.mode.base_wrench.tail<3>();
      const CosseratResult r = integrateCosserat(rod.stiffness, p, 0.0, v.mode.arc_length, 2);
      return r.states.back();
    };
    const CosseratState plus = poseAt(1.0), minus = poseAt(-1.0);
    // Unit-norm scaled wrench variation -> first-order pose change relative to eps.
    const double scale = std::sqrt(v.mode.base_wrench.head<3>().squaredNorm() * std::pow(L * L / A, 2) +
                                   v.mode.base_wrench.tail<3>().squaredNorm() * std::pow(L / A, 2));
    EXPECT_NEAR(scale, 1.0, 1e-9);
    const double dr = (plus.r - minus.r).norm() / (2.0 * eps * L);
    const Eigen::Matrix3d dR = plus.D * minus.D.transpose();
    const double dphi = Eigen::AngleAxisd(dR).angle() / (2.0 * eps);
    EXPECT_LT(dr, 1e-4) << v.note;
    EXPECT_LT(dphi, 1e-4) << v.note;
    // The sampled field: zero at the clamp, unit maximum, zero beyond s*.
    ASSERT_EQ(v.mode.s.size(), 41u);
    EXPECT_LT(v.mode.dr.front().norm() + v.mode.dphi.front().norm(), 1e-14);
    double mx = 0.0;
    for (std::size_t i = 0; i < v.mode.s.size(); ++i) mx = std::max({mx, v.mode.dr[i].norm() / L, v.mode.dphi[i].norm()});
    EXPECT_NEAR(mx, 1.0, 1e-12);
    ++checked;
  }
  EXPECT_GT(checked, 3);
}

TEST(EquilibriumStability, BadInputGivesUnknownWithAReason) {
  const Rod rod = paperRod();
  CosseratState st = straight(-1.0, 0.0);
  st.n.x() = std::nan("");
  StabilityVerdict v = bothClampedStability(rod, st);
  EXPECT_EQ(v.stability, Stability::UNKNOWN);
  EXPECT_NE(v.note.find("NaN"), std::string::npos) << v.note;
  st = straight(-1.0, 0.0);
  st.D(0, 0) = 2.0;
  v = cantileverStability(rod, st);
  EXPECT_EQ(v.stability, Stability::UNKNOWN);
  EXPECT_NE(v.note.find("orthonormal"), std::string::npos) << v.note;
  Rod bad = rod;
  bad.length = -1.0;
  v = bothClampedStability(bad, straight(0.0, 0.0));
  EXPECT_EQ(v.stability, Stability::UNKNOWN);
  EXPECT_NE(v.note.find("invalid rod"), std::string::npos) << v.note;
  StabilityOptions o;
  o.horizon = 0.5;
  v = bothClampedStability(rod, straight(0.0, 0.0), o);
  EXPECT_EQ(v.stability, Stability::UNKNOWN);
  EXPECT_NE(v.note.find("horizon"), std::string::npos) << v.note;
  // Absurd load: a clear refusal, not hours of integration.
  v = bothClampedStability(rod, straight(1e30, 0.0));
  EXPECT_EQ(v.stability, Stability::UNKNOWN);
  EXPECT_NE(v.note.find("too large"), std::string::npos) << v.note;
  // Every number finite.
  EXPECT_TRUE(std::isfinite(v.margin) && std::isfinite(v.conjugate_point) && std::isfinite(v.critical_length));
  // Unloaded straight rod held at both ends: stable (reduced problem), capped margin.
  v = bothClampedStability(rod, straight(0.0, 0.0));
  EXPECT_EQ(v.stability, Stability::STABLE);
  EXPECT_TRUE(v.reduced);
  EXPECT_DOUBLE_EQ(v.margin, 1.0);
}

}  // namespace
}  // namespace helix_rod::core
