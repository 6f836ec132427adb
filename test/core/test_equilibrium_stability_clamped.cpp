// The node's stability API (clamped_stability.h) against independent computations: the discretised rod's energy
// Hessian (discrete_rod.h) for clamped equilibria of both boundary kinds and for helix branches, the Euler load
// through the clamped solver, the stable branch rule, the snap-through of a laterally loaded compressed cantilever
// at its fold, and why a compressed cantilever with a dead axial twist past Euler has nothing to snap to.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "helix_rod/reference/discrete_rod.h"
#include "helix_rod/stability/clamped_stability.h"
#include "helix_rod/util.h"

namespace helix_rod::core {
namespace {

Rod paperRod(double L = 0.04) {
  RodParameters p;
  p.length = L;
  return Rod::fromParameters(p);
}

/// The chart of @p eq sampled at N+1 uniform nodes (closed form, not the integrator).
std::vector<CosseratState> chartSamples(const ClampedEquilibrium& eq, std::size_t N) {
  std::vector<CosseratState> st(N + 1);
  for (std::size_t j = 0; j <= N; ++j) st[j] = clampedState(eq.rod, eq.rod.rod.length * double(j) / double(N));
  return st;
}

/// Discrete cantilever (dead force, semi-tangential tip moment) set up from the chart, solved; its Hessian.
DiscreteHessian discreteCantilever(const Rod& rod, const ClampedEquilibrium& eq, std::size_t N) {
  const std::vector<CosseratState> st = chartSamples(eq, N);
  DiscreteRod dr(rod.stiffness, rod.length, N);
  dr.setClamp(st.front().r, st.front().D);
  dr.setLoad(st.back().n, st.back().m);
  std::vector<Vec3> x(st.size());
  for (std::size_t j = 0; j < st.size(); ++j) x[j] = st[j].r;
  dr.setFromNodes(x);
  const DiscreteRodResult res = dr.solve();
  EXPECT_TRUE(res.converged || res.residual < 1e-8) << res.message << " residual " << res.residual;
  return dr.cantileverHessian();
}

/// Discrete rod held at both ends set up from the chart, solved; its Hessian. Where N segments are too coarse for the
/// shape (Newton from the chart's nodes does not converge: a tightly curled equilibrium), with 2N, then 4N.
DiscreteHessian discreteHeld(const Rod& rod, const ClampedEquilibrium& eq, std::size_t N) {
  DiscreteRodOptions o;
  o.tolerance = 1e-10;
  for (std::size_t n = N;; n *= 2) {
    HeldDiscreteRod dr = heldDiscreteRodFrom(rod.stiffness, rod.length, chartSamples(eq, n));
    const DiscreteRodResult res = dr.solve(o);
    if (res.converged) return dr.hessian();
    if (n >= 4 * N) {
      ADD_FAILURE() << res.message << " residual " << res.residual << " at N = " << n;
      return dr.hessian();
    }
  }
}

TEST(EquilibriumStabilityClamped, EulerLoadThroughTheCantileverSolver) {
  // A straight cantilever under a dead axial compression f pi^2 A / (4 L^2), solved by solveClampedWrench (straight
  // chart): stable below f = 1, unstable above, first conjugate point l*/L = 1/sqrt(f) from the tip.
  const Rod rod = paperRod();
  const double A = rod.stiffness.A, L = rod.length, Pcr = kPi * kPi * A / (4.0 * L * L);
  for (double f : {0.8, 0.99, 1.01, 1.3}) {
    const ClampedSolution sol = solveClampedWrench(rod, Vec3(-f * Pcr, 0.0, 0.0), Vec3::Zero());
    ASSERT_TRUE(sol.ok()) << sol.message;
    const StabilityVerdict v = clampedStability(rod, sol.selected, clampedBoundary(false));
    SCOPED_TRACE(v.note);
    EXPECT_EQ(v.boundary, StabilityBoundary::CANTILEVER);
    EXPECT_EQ(v.stability, f < 1.0 ? Stability::STABLE : Stability::UNSTABLE) << f;
    EXPECT_NEAR(v.critical_length, 1.0 / std::sqrt(f), 1e-9) << f;
  }
  // Not an equilibrium: UNKNOWN with the reason.
  ClampedEquilibrium none;
  none.status = Status::NO_EQUILIBRIUM;
  const StabilityVerdict u = clampedStability(rod, none, StabilityBoundary::CANTILEVER);
  EXPECT_EQ(u.stability, Stability::UNKNOWN);
  EXPECT_FALSE(u.note.empty());
}

TEST(EquilibriumStabilityClamped, CantileverVerdictsMatchTheHessian) {
  // Every equilibrium the cantilever solver finds for a few 3-D dead loads (tip moment semi-tangential), tested along
  // the chart: the verdict agrees with the discrete Hessian (N = 32; near-critical |margin| < 0.03 skipped) and,
  // for the general ones, with the test integrated from the base state alone.
  const Rod rod = paperRod();
  const double A = rod.stiffness.A, L = rod.length;
  const Vec3 loads[][2] = {{Vec3(-3.0, 2.0, 0.5), Vec3(0.3, -0.8, 0.4)},
                           {Vec3(-6.0, 0.5, -1.0), Vec3(1.0, 0.5, 0.2)},
                           {Vec3(1.0, -4.0, 2.0), Vec3(-0.5, 1.5, -2.0)},
                           {Vec3(-12.0, 1.0, 0.0), Vec3(2.5, 0.0, 0.3)}};
  int stable = 0, unstable = 0, skipped = 0;
  for (const auto& ld : loads) {
    const ClampedSolution sol = solveClampedWrench(rod, ld[0] * A / (L * L), ld[1] * A / L);
    // A path that reaches a fold: its last equilibrium (under its own load) is tested too.
    ASSERT_TRUE(sol.ok() || sol.last.ok()) << sol.message;
    std::vector<const ClampedEquilibrium*> all{sol.ok() ? &sol.selected : &sol.last};
    for (const ClampedEquilibrium& e : sol.others) all.push_back(&e);
    for (const ClampedEquilibrium* e : all) {
      const StabilityVerdict v = clampedStability(rod, *e, StabilityBoundary::CANTILEVER);
      ASSERT_NE(v.stability, Stability::UNKNOWN) << v.note;
      if (e->status == Status::GENERAL) {
        EXPECT_TRUE(v.evaluator) << v.note;
        const StabilityVerdict vi = cantileverStability(rod, clampedState(e->rod, 0.0));
        EXPECT_NEAR(vi.margin, v.margin, 1e-5) << v.note << " / " << vi.note;
      }
      if (std::fabs(v.margin) < 0.03) {
        ++skipped;
        continue;
      }
      const DiscreteHessian H = discreteCantilever(rod, *e, 32);
      ASSERT_TRUE(H.ok) << H.message;
      EXPECT_EQ(H.min_eigenvalue > 0.0, v.stability == Stability::STABLE)
          << "margin " << v.margin << " lambda_min " << H.min_eigenvalue << " " << v.note;
      (v.stability == Stability::STABLE ? stable : unstable) += 1;
    }
  }
  std::printf("[ clamped  ] cantilever equilibria: %d stable, %d unstable agree with the Hessian (%d skipped)\n",
              stable, unstable, skipped);
  EXPECT_GE(stable, 2);
  EXPECT_GE(unstable, 2);
}

TEST(EquilibriumStabilityClamped, HeldVerdictsMatchTheHessianAndUnstableOnesSnap) {
  // Both ends clamped (CLAMPED_POSE): every equilibrium found for a few tip poses inside the reach; verdicts against
  // the held discrete Hessian (N = 48). Unstable ones are snapped at their own tip pose; each successful snap lands
  // on a STABLE equilibrium that the Hessian confirms and that meets the same tip pose (at least one succeeds).
  const Rod rod = paperRod();
  const double L = rod.length;
  const Pose poses[] = {
      // (Not a target on the x axis with a pure twist: there the solutions form circles about x, each neutral.)
      Pose{Vec3(0.8 * L, 0.05 * L, 0.0), Quat(Eigen::AngleAxisd(0.3, Vec3::UnitZ()))},
      Pose{Vec3(0.6 * L, 0.2 * L, 0.1 * L), Quat(Eigen::AngleAxisd(0.8, Vec3(0.2, 0.3, 1.0).normalized()))},
      Pose{Vec3(0.7 * L, -0.1 * L, 0.3 * L), Quat(Eigen::AngleAxisd(2.0, Vec3(1.0, 0.1, 0.0).normalized()))}};
  int stable = 0, unstable = 0, skipped = 0, snapped = 0;
  for (const Pose& p : poses) {
    const ClampedSolution sol = solveClampedPose(rod, p);
    ASSERT_TRUE(sol.ok()) << sol.message;
    std::vector<const ClampedEquilibrium*> all{&sol.selected};
    for (const ClampedEquilibrium& e : sol.others) all.push_back(&e);
    for (const ClampedEquilibrium* e : all) {
      StabilityOptions o;
      o.mode_samples = 16;
      const StabilityVerdict v = clampedStability(rod, *e, clampedBoundary(true), o);
      ASSERT_NE(v.stability, Stability::UNKNOWN) << v.note;
      if (std::fabs(v.margin) < 0.03) {
        ++skipped;
        continue;
      }
      const DiscreteHessian H = discreteHeld(rod, *e, 48);
      ASSERT_TRUE(H.ok) << H.message;
      EXPECT_EQ(H.min_eigenvalue > 0.0, v.stability == Stability::STABLE)
          << "margin " << v.margin << " lambda_min " << H.min_eigenvalue << " " << v.note;
      if (v.stability == Stability::STABLE) {
        ++stable;
        continue;
      }
      ++unstable;
      // The snap: perturb-and-Newton is not a descent method, so from a saddle it may land on other saddles only
      // (docs: not yet robust for held rods); when it succeeds, the result must hold.
      const SnapResult sn = snapClamped(rod, *e, StabilityBoundary::BOTH_CLAMPED, v.mode);
      if (!sn.ok) continue;
      EXPECT_EQ(sn.verdict.stability, Stability::STABLE);
      EXPECT_LT(sn.equilibrium.residual, 1e-8);
      EXPECT_LT((sn.equilibrium.tip_pose.position - p.position).norm(), 1e-8 * L);
      const DiscreteHessian Hs = discreteHeld(rod, sn.equilibrium, 48);
      EXPECT_GT(Hs.min_eigenvalue, 0.0) << sn.message;
      ++snapped;
    }
  }
  std::printf("[ clamped  ] held equilibria: %d stable, %d unstable agree with the Hessian (%d skipped), %d snapped\n",
              stable, unstable, skipped, snapped);
  EXPECT_GE(stable, 2);
  EXPECT_GE(unstable, 1);
  EXPECT_GE(snapped, 1);
}

/// The discrete Hessian's smallest eigenvalue of helix branch @p b (held at both ends, or as a cantilever), N = 40.
double branchHessian(const Rod& rod, const HelixBranch& b, StabilityBoundary bd) {
  const CosseratResult r = integrateCosserat(rod.stiffness, helixBaseState(b), 0.0, rod.length, 41);
  EXPECT_TRUE(r.ok);
  if (bd == StabilityBoundary::CANTILEVER) {
    DiscreteRod dr = discreteRodFor(rod, b, 40);
    const DiscreteRodResult res = dr.solve();
    EXPECT_TRUE(res.converged || res.residual < 1e-8) << res.message;
    return dr.cantileverHessian().min_eigenvalue;
  }
  HeldDiscreteRod dr = heldDiscreteRodFrom(rod.stiffness, rod.length, r.states);
  EXPECT_TRUE(dr.solve().converged);
  return dr.hessian().min_eigenvalue;
}

TEST(EquilibriumStabilityClamped, BranchVerdictsAndTheStableBranchRule) {
  // branchStabilities is helixStability per branch; selectStableBranch picks the stable tension branch of lowest
  // energy, else the stable branch of lowest energy, else selectBranch. Over seeded wrenches (both boundary kinds),
  // the picks are checked against the discrete Hessian (N = 40) where they override today's unstable pick.
  const Rod rod = paperRod();
  const double A = rod.stiffness.A, L = rod.length;
  std::mt19937 g(41);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> nd(0.0, 1.0);
  int differ = 0, fallback = 0, checked = 0;
  for (int w = 0; w < 150; ++w) {
    const double f = 0.3 * std::pow(100.0, u(g)), m = 0.3 * std::pow(40.0, u(g));
    const Vec3 fd = Vec3(nd(g), nd(g), nd(g)).normalized(), md = Vec3(nd(g), nd(g), nd(g)).normalized();
    const Solution s = solveWrench(rod, f * A / (L * L) * fd, m * A / L * md);
    if (!s.ok()) continue;
    for (StabilityBoundary bd : {StabilityBoundary::BOTH_CLAMPED, StabilityBoundary::CANTILEVER}) {
      const std::vector<StabilityVerdict> v = branchStabilities(rod, s, StabilityOptions(), bd);
      ASSERT_EQ(v.size(), s.branches.size());
      for (std::size_t i = 0; i < v.size(); ++i) {
        const StabilityVerdict h = helixStability(rod, s.branches[i], StabilityOptions(), bd);
        EXPECT_EQ(v[i].stability, h.stability);
        EXPECT_EQ(v[i].margin, h.margin);
      }
      const int pick = selectStableBranch(s, v), today = selectBranch(s);
      ASSERT_GE(pick, 0);
      bool any_stable = false, stable_tension = false;
      for (std::size_t i = 0; i < v.size(); ++i) {
        if (v[i].stability != Stability::STABLE) continue;
        any_stable = true;
        stable_tension = stable_tension || s.branches[i].tension;
      }
      if (!any_stable) {
        EXPECT_EQ(pick, today);
        ++fallback;
        continue;
      }
      const HelixBranch& b = s.branches[std::size_t(pick)];
      EXPECT_EQ(v[std::size_t(pick)].stability, Stability::STABLE);
      EXPECT_EQ(b.tension, stable_tension);
      for (std::size_t i = 0; i < v.size(); ++i)
        if (v[i].stability == Stability::STABLE && s.branches[i].tension == b.tension) {
          EXPECT_LE(b.energy, s.branches[i].energy);
        }
      if (v[std::size_t(today)].stability == Stability::STABLE) {
        EXPECT_EQ(pick, today);  // today's pick is the stable tension branch of lowest energy when it is stable
        continue;
      }
      ++differ;
      if (checked < 4 && v[std::size_t(pick)].margin > 0.03 && v[std::size_t(today)].margin < -0.03) {
        ++checked;
        EXPECT_GT(branchHessian(rod, b, bd), 0.0) << toString(bd);
        EXPECT_LT(branchHessian(rod, s.branches[std::size_t(today)], bd), 0.0) << toString(bd);
      }
    }
  }
  std::printf("[ clamped  ] stable rule: overrides today's unstable pick %d times (%d Hessian-checked), %d without "
              "a stable branch\n", differ, checked, fallback);
  // Overrides are rare (a search over 20000 random wrenches found 2 held at both ends, 6 as cantilevers): two of
  // the cantilever ones, dimensionless (F L^2/A, direction; M L/A, direction).
  const double cases[2][8] = {{2.37177, -0.870826, 0.388546, -0.301156, 2.9799, 0.960389, -0.273699, 0.0523557},
                              {34.1874, -0.515675, -0.328909, -0.791137, 11.8679, -0.547967, -0.190258, -0.814576}};
  for (const auto& c : cases) {
    const Solution s = solveWrench(rod, c[0] * A / (L * L) * Vec3(c[1], c[2], c[3]).normalized(),
                                   c[4] * A / L * Vec3(c[5], c[6], c[7]).normalized());
    ASSERT_TRUE(s.ok());
    const std::vector<StabilityVerdict> v = branchStabilities(rod, s, StabilityOptions(), StabilityBoundary::CANTILEVER);
    const int pick = selectStableBranch(s, v), today = selectBranch(s);
    ASSERT_NE(pick, today);
    EXPECT_EQ(v[std::size_t(pick)].stability, Stability::STABLE);
    EXPECT_EQ(v[std::size_t(today)].stability, Stability::UNSTABLE);
    EXPECT_GT(branchHessian(rod, s.branches[std::size_t(pick)], StabilityBoundary::CANTILEVER), 0.0);
    EXPECT_LT(branchHessian(rod, s.branches[std::size_t(today)], StabilityBoundary::CANTILEVER), 0.0);
  }
  // Mismatched verdicts: today's rule.
  const Solution s = solveWrench(rod, Vec3(0, 0, 5.0 * A / (L * L)), Vec3(0.01, 0.0, 3.0 * A / L));
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(selectStableBranch(s, {}), selectBranch(s));
}

TEST(EquilibriumStabilityClamped, LaterallyLoadedCantileverSnapsThroughAtTheFold) {
  // A cantilever under axial compression 1.3 pi^2 A/(4 L^2) bent to +y by a small lateral force, then the lateral
  // force turned to -y quasi-statically: the followed branch (bent against the force) reaches a fold; its last
  // equilibrium is unstable, and the snap lands on the shape bent with the force, STABLE,
  // the discrete Hessian positive definite, under the same dead load.
  const Rod rod = paperRod();
  const double A = rod.stiffness.A, L = rod.length, P = 1.3 * kPi * kPi * A / (4.0 * L * L);
  ClampedOptions co;
  co.find_others = false;
  const ClampedSolution s1 = solveClampedWrench(rod, Vec3(-P, 0.02 * A / (L * L), 0.0), Vec3::Zero(), co);
  ASSERT_TRUE(s1.ok()) << s1.message;
  ASSERT_GT(s1.selected.tip_pose.position.y(), 0.5 * L);
  const ClampedSolution s2 = continueClampedWrench(rod, s1.selected, Vec3(-P, -A / (L * L), 0.0), Vec3::Zero(), co);
  ASSERT_FALSE(s2.ok()) << "expected a fold: " << s2.message;
  const ClampedEquilibrium& e0 = s2.last;
  ASSERT_TRUE(e0.ok());
  StabilityOptions o;
  o.mode_samples = 16;
  const StabilityVerdict v = clampedStability(rod, e0, StabilityBoundary::CANTILEVER, o);
  // (No discrete Hessian here: next to the continuum's fold the discretised rod's own fold, O(1/N^2) away, may leave
  // it without an equilibrium at this load.)
  ASSERT_EQ(v.stability, Stability::UNSTABLE) << v.note;
  const SnapResult sn = snapClamped(rod, e0, StabilityBoundary::CANTILEVER, v.mode);
  ASSERT_TRUE(sn.ok) << sn.message;
  std::printf("[ clamped  ] fold at lateral F L^2/A = %.4f: %s; tip y %.4f L -> %.4f L\n",
              e0.base_force.y() * L * L / A, sn.message.c_str(), e0.tip_pose.position.y() / L,
              sn.equilibrium.tip_pose.position.y() / L);
  const ClampedEquilibrium& e = sn.equilibrium;
  EXPECT_EQ(sn.verdict.stability, Stability::STABLE);
  EXPECT_LT((e.base_force - e0.base_force).norm(), 1e-12 * e0.base_force.norm());
  EXPECT_LT(e.residual, 1e-9);
  EXPECT_LT(e.tip_pose.position.y(), -0.5 * L);  // bent with the force
  const DiscreteHessian H = discreteCantilever(rod, e, 32);
  ASSERT_TRUE(H.ok) << H.message;
  EXPECT_GT(H.min_eigenvalue, 0.0);
}

TEST(EquilibriumStabilityClamped, CompressedTwistedCantileverPastEulerHasNoBentEquilibrium) {
  // The brief's case: a straight cantilever under axial compression 1.05 pi^2 A/(4 L^2) and a small twisting moment
  // 0.05 A/L, both dead (fixed in space). The straight rod is unstable (the conjugate-point test and the discrete
  // Hessian agree). But no bent equilibrium exists under this load: with m(L) = M x and n = F x, the first integrals
  // m . d3 (isotropy) and m . n give d3(L) = x, and H = m K^-1 m / 2 + n . d3 then gives |m_perp(0)| = 0: the rod is
  // straight. So the snap must fail honestly, not return a shape; checked here, and the residual the re-solves leave
  // shows it is no numerical miss.
  const Rod rod = paperRod();
  const double A = rod.stiffness.A, L = rod.length, Pcr = kPi * kPi * A / (4.0 * L * L);
  const Vec3 F(-1.05 * Pcr, 0.0, 0.0), M(0.05 * A / L, 0.0, 0.0);
  ClampedOptions co;
  co.find_others = false;
  const ClampedSolution sol = solveClampedWrench(rod, F, M, co);
  ASSERT_TRUE(sol.ok()) << sol.message;
  ASSERT_LT(sol.selected.max_curvature * L, 1e-9) << "not the straight rod";
  StabilityOptions o;
  o.mode_samples = 16;
  const StabilityVerdict v = clampedStability(rod, sol.selected, StabilityBoundary::CANTILEVER, o);
  ASSERT_EQ(v.stability, Stability::UNSTABLE) << v.note;
  ASSERT_TRUE(v.mode.found);
  EXPECT_LT(v.critical_length, 1.0);
  EXPECT_LT(discreteCantilever(rod, sol.selected, 32).min_eigenvalue, 0.0);
  const SnapResult sn = snapClamped(rod, sol.selected, StabilityBoundary::CANTILEVER, v.mode);
  EXPECT_FALSE(sn.ok) << sn.message;
  EXPECT_NE(sn.message.find("no stable equilibrium"), std::string::npos) << sn.message;
  // The first integrals along bent charts of this force: the tip moment can never be parallel to x with M3 = M.
  for (double b : {0.3, 1.0, 2.0}) {
    const ClampedRod c = clampedRod(rod, F, M + b * (A / L) * Vec3(0.0, 0.6, 0.8));
    ASSERT_TRUE(c.ok);
    const Vec3 mL = clampedState(c, L).m;
    EXPECT_GT((mL - M).norm() * L / A, 1e-3) << b;
  }
  // Honest failures on unusable input.
  EXPECT_FALSE(snapClamped(rod, sol.selected, StabilityBoundary::CANTILEVER, CriticalMode()).ok);
  EXPECT_FALSE(snapClamped(rod, ClampedEquilibrium(), StabilityBoundary::CANTILEVER, v.mode).ok);
}

TEST(EquilibriumStabilityClamped, SettleEndsEveryQuasiStaticPathInAStableEquilibrium) {
  // settleClamped, what the node and the service both call: (1) the straight cantilever pushed to 1.3 x the Euler
  // load (the path from the unloaded rod stays straight, unstable) rests in a buckled shape, an equilibrium of the
  // requested dead load, not unstable by the conjugate-point test and by the discrete Hessian (neutral only along
  // the turn about the load axis); (2) the laterally
  // loaded path past its fold rests in the shape bent with the force, the same one the cold solve from the unloaded
  // rod reaches at that load; (3) a dead axial twist past Euler (no bent equilibrium exists, see below) is not
  // snapped and the note says why; (4) a stable path is left alone.
  const Rod rod = paperRod();
  const double A = rod.stiffness.A, L = rod.length, P = 1.3 * kPi * kPi * A / (4.0 * L * L);
  ClampedOptions co;
  co.find_others = false;
  {
    ClampedSolution sol = solveClampedWrench(rod, Vec3(-P, 0.0, 0.0), Vec3::Zero(), co);
    ASSERT_TRUE(sol.ok()) << sol.message;
    ASSERT_LT(sol.selected.max_curvature * L, 1e-9) << "the path should stay straight";
    ClampedTarget t;
    t.force = Vec3(-P, 0.0, 0.0);
    const SettledRod r = settleClamped(rod, &sol, t, true);
    ASSERT_TRUE(r.snapped) << r.note;
    std::printf("[ clamped  ] settle past Euler: %s\n", r.note.c_str());
    EXPECT_NE(r.note.find("lost stability"), std::string::npos) << r.note;
    EXPECT_TRUE(r.left_at_target);
    EXPECT_EQ(r.left_verdict.stability, Stability::UNSTABLE);
    // The buckled shapes of an axial load form a circle (turned about the load's axis): one neutral direction, so
    // the margin is ~0 and the verdict must not be UNSTABLE; the discrete Hessian has that one ~zero eigenvalue
    // and is positive on everything else.
    EXPECT_NE(r.verdict.stability, Stability::UNSTABLE) << r.verdict.note;
    const ClampedEquilibrium& e = sol.selected;
    EXPECT_LT(e.residual, 1e-9);
    EXPECT_LT((e.base_force - t.force).norm(), 1e-9 * P);
    EXPECT_GT(e.max_curvature * L, 0.1) << "buckled";
    const DiscreteHessian H = discreteCantilever(rod, e, 32);
    ASSERT_TRUE(H.ok) << H.message;
    std::printf("[ clamped  ] buckled: discrete Hessian eigenvalues %.3g %.3g %.3g (A/L^2 units)\n", H.eigenvalues(0),
                H.eigenvalues(1), H.eigenvalues(2));
    EXPECT_LT(std::abs(H.eigenvalues(0)), 1e-5) << "the neutral turn about the load axis";
    EXPECT_GT(H.eigenvalues(1), 0.1);  // (so no negative eigenvalue)
  }
  {
    const ClampedSolution s1 = solveClampedWrench(rod, Vec3(-P, 0.02 * A / (L * L), 0.0), Vec3::Zero(), co);
    ASSERT_TRUE(s1.ok()) << s1.message;
    ClampedTarget t;
    t.force = Vec3(-P, -A / (L * L), 0.0);
    ClampedSolution s2 = continueClampedWrench(rod, s1.selected, t.force, Vec3::Zero(), co);
    ASSERT_FALSE(s2.ok()) << "expected a fold: " << s2.message;
    const SettledRod r = settleClamped(rod, &s2, t);
    ASSERT_TRUE(r.snapped) << r.note;
    EXPECT_NE(r.note.find("fold"), std::string::npos) << r.note;
    EXPECT_FALSE(r.left_at_target);
    EXPECT_EQ(r.verdict.stability, Stability::STABLE);
    ASSERT_TRUE(s2.ok());
    EXPECT_LT((s2.selected.base_force - t.force).norm(), 1e-9 * t.force.norm());
    const ClampedSolution cold = solveClampedWrench(rod, t.force, Vec3::Zero(), co);
    ASSERT_TRUE(cold.ok()) << cold.message;
    EXPECT_LT((s2.selected.tip_pose.position - cold.selected.tip_pose.position).norm(), 1e-8 * L);
    EXPECT_LT(s2.selected.tip_pose.position.y(), -0.5 * L);
    // (4) from here on the path is stable: nothing changes.
    ClampedSolution s3 = continueClampedWrench(rod, s2.selected, 1.1 * t.force, Vec3::Zero(), co);
    ASSERT_TRUE(s3.ok()) << s3.message;
    const Vec3 tip = s3.selected.tip_pose.position;
    t.force *= 1.1;
    const SettledRod r3 = settleClamped(rod, &s3, t, true);
    EXPECT_FALSE(r3.snapped);
    EXPECT_TRUE(r3.note.empty()) << r3.note;
    EXPECT_EQ(r3.verdict.stability, Stability::STABLE);
    EXPECT_EQ(s3.selected.tip_pose.position, tip);
  }
  {
    const double Pcr = kPi * kPi * A / (4.0 * L * L);
    ClampedTarget t;
    t.force = Vec3(-1.05 * Pcr, 0.0, 0.0);
    t.torque = Vec3(0.05 * A / L, 0.0, 0.0);
    ClampedSolution sol = solveClampedWrench(rod, t.force, t.torque, co);
    ASSERT_TRUE(sol.ok()) << sol.message;
    const SettledRod r = settleClamped(rod, &sol, t);
    EXPECT_FALSE(r.snapped);
    EXPECT_EQ(r.verdict.stability, Stability::UNSTABLE);
    EXPECT_NE(r.note.find("no stable equilibrium found"), std::string::npos) << r.note;
    EXPECT_LT(sol.selected.max_curvature * L, 1e-9) << "the straight rod stays the answer";
  }
}

}  // namespace
}  // namespace helix_rod::core
