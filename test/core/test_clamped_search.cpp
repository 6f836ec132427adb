// The search for every equilibrium of a clamped rod (clamped_search.h, issue 15) against independent computations:
// the k-d tree against brute force; the search's set against a multi-start of the shooting reference (its own
// verdicts along the integrated Cosserat state, and the discrete Hessian); symmetric families against the discrete
// Hessian; the node scenario (a gripper carried past a symmetric pose) and first pose; the buckled
// cantilever past Euler with a bias; self-contact against a dense geometric check. The full coverage run is
// bench/search_coverage (docs/clamped.md).
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "helix_rod/equilibria/general.h"
#include "helix_rod/geometry/kd_tree.h"
#include "jacobi_reference.h"
#include "search_reference.h"

namespace helix_rod::core {
namespace {

using search_reference::steelRod;

Eigen::Matrix<double, 6, 1> scaledWrench(const Rod& rod, const ClampedEquilibrium& e) {
  const double A = rod.stiffness.A, L = rod.length;
  Eigen::Matrix<double, 6, 1> x;
  x << e.base_force * (L * L / A), e.base_moment * (L / A);
  return x;
}

/// The search at target @p t (scaled, search_reference.h) with options @p o.
ClampedSearchResult searchTarget(const Rod& rod, const search_reference::Target& t, const ClampedSearchOptions& o) {
  const double A = rod.stiffness.A, L = rod.length;
  return t.held ? searchClampedPose(rod, Pose{t.tip.position * L, t.tip.orientation}, o)
                : searchClampedWrench(rod, t.force * (A / (L * L)), t.torque * (A / L), o);
}

/// The discrete Hessian (N = 48, held at both ends) of the equilibrium with base wrench (@p n, @p m0), set up from
/// the integrated Cosserat state (no chart); ok false and the reason in message when it cannot be formed.
DiscreteHessian heldDiscreteHessian(const Rod& rod, const Vec3& n, const Vec3& m0) {
  DiscreteHessian H;
  CosseratOptions o;
  o.abs_tol = o.rel_tol = 1e-12;
  const CosseratResult co = integrateCosserat(rod.stiffness, clampBaseState(n, m0), 0.0, rod.length, 49, o);
  if (!co.ok) {
    H.message = "the Cosserat integration failed";
    return H;
  }
  HeldDiscreteRod dr = heldDiscreteRodFrom(rod.stiffness, rod.length, co.states);
  DiscreteRodOptions dopt;
  dopt.tolerance = 1e-10;
  if (!dr.solve(dopt).converged) {
    H.message = "the discrete rod did not converge";
    return H;
  }
  return dr.hessian();
}

TEST(ClampedSearch, KdTreeFindsTheExactNearestNeighbours) {
  std::mt19937 g(7);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<KdTree<7>::Point> pts(3000);
  std::vector<std::uint32_t> ids(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    for (float& c : pts[i]) c = u(g) * (1.0f + static_cast<float>(i % 3));  // anisotropic clusters
    ids[i] = static_cast<std::uint32_t>(i);
  }
  KdTree<7> tree;
  tree.build(pts, ids);
  ASSERT_EQ(tree.size(), pts.size());
  std::vector<KdTree<7>::Neighbour> nn;
  for (int q = 0; q < 60; ++q) {
    KdTree<7>::Point p;
    for (float& c : p) c = 2.0f * u(g);
    tree.knn(p, 16, &nn);
    std::vector<std::pair<float, std::uint32_t>> all;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      float d = 0.0f;
      for (int k = 0; k < 7; ++k) d += (pts[i][k] - p[k]) * (pts[i][k] - p[k]);
      all.emplace_back(d, static_cast<std::uint32_t>(i));
    }
    std::sort(all.begin(), all.end());
    ASSERT_EQ(nn.size(), 16u);
    for (int k = 0; k < 16; ++k) EXPECT_FLOAT_EQ(nn[k].first, all[k].first) << q << " " << k;
  }
}

TEST(ClampedSearch, HeldTipContainsEveryStableEquilibriumOfTheReference) {
  // Hard poses of the issue (steel rod, base orientation): the product's set (selected and others) contains every
  // stable equilibrium an independent multi-start of the shooting reference finds (verdict along the integrated
  // state, confirmed by the discrete Hessian), and the margins of those found by both agree.
  const Rod rod = steelRod();
  int stable = 0;
  for (const search_reference::Target& t :
       {search_reference::pose("(0.3, 0.2, 0) L", Vec3(0.3, 0.2, 0.0)),
        search_reference::pose("(0.99, 0.01, 0) L", Vec3(0.99, 0.01, 0.0)),
        search_reference::pose("beside (0, 0.5, 0.3) L turned", Vec3(0.0, 0.5, 0.3), 1.5, Vec3(1, 1, 0))}) {
    SCOPED_TRACE(t.name);
    const search_reference::Coverage c = search_reference::compare(rod, t, 24, true);
    std::printf("[ search   ] %s: reference %d distinct; stable: both %d, reference only %d, product only %d\n",
                t.name.c_str(), c.reference, c.stable_both, c.stable_reference_only, c.stable_product_only);
    for (const search_reference::Found& f : c.all) {
      if (f.stability != Stability::STABLE || !f.in_reference) continue;
      if (std::fabs(f.margin) > 1e-3) {
        EXPECT_GT(f.hessian, 0.0) << "reference verdict against the discrete Hessian, margin " << f.margin;
      }
      EXPECT_TRUE(f.in_product) << "a stable equilibrium of the reference is missing: margin " << f.margin;
      ++stable;
    }
  }
  EXPECT_GE(stable, 3);  // the reference finds some (else the test says nothing)
}

// The search's budget (scaledSearch, the node's ~search_budget): two stable equilibria (discrete Hessian positive
// definite) of random recall targets (search_coverage's set, targets 66 and 30) beyond the reach of fewer Newton runs
// (docs/clamped.md §7): the clearly stable one (margin 0.28), which 160 runs (the default before, budget 0.5) missed,
// is found by the default's 320; the near-neutral one (margin 5e-4), which 640 runs miss, with budget 4 (1280 runs).
// Each search keeps to the Newton runs its budget allows.
TEST(ClampedSearch, TheBudgetReachesStableEquilibriaBeyondFewerStarts) {
  const Rod rod = steelRod();
  const double A = rod.stiffness.A, L = rod.length;
  auto equilibrium = [&](const Eigen::Matrix<double, 6, 1>& x) {
    const ClampedRod c = clampedRod(rod, x.head<3>() * (A / (L * L)), x.tail<3>() * (A / L));
    EXPECT_TRUE(c.ok);
    const ClampedEquilibrium e = clampedEquilibrium(c);
    const DiscreteHessian H = heldDiscreteHessian(rod, e.base_force, e.base_moment);
    EXPECT_TRUE(H.ok) << H.message;
    EXPECT_GT(H.min_eigenvalue, 0.0);  // stable, independently of the product's verdict
    return e;
  };
  auto found = [&](const ClampedSolution& sol, const Eigen::Matrix<double, 6, 1>& x) {
    bool f = sol.ok() && (scaledWrench(rod, sol.selected) - x).norm() <= 1e-5 * (1.0 + x.norm());
    for (const ClampedEquilibrium& e : sol.others) f = f || (scaledWrench(rod, e) - x).norm() <= 1e-5 * (1.0 + x.norm());
    return f;
  };
  Eigen::Matrix<double, 6, 1> clear, neutral;  // scaled (n L^2/A, m(0) L/A)
  clear << 84.15512946439803, 31.751640203584984, -50.487196382123336, -19.016064313077521, -4.6247752295623101,
      4.4286082969721798;
  neutral << -25.212506730769913, 19.761901126232729, -13.158090827262754, 1.0177304112022929, -0.10270304603575031,
      8.5521545714195248;
  const ClampedEquilibrium ec = equilibrium(clear), en = equilibrium(neutral);
  EXPECT_TRUE(found(solveClampedPose(rod, ec.tip_pose), clear));
  ClampedOptions four;
  four.search = scaledSearch(4.0);
  EXPECT_TRUE(found(solveClampedPose(rod, en.tip_pose, four), neutral));
  const ClampedSearchOptions d;
  for (double b : {0.25, 1.0, 2.0}) {
    const ClampedSearchResult r = searchClampedPose(rod, ec.tip_pose, scaledSearch(b));
    EXPECT_LE(r.starts, static_cast<int>(b * d.max_starts)) << "budget " << b;  // no symmetry here: no image starts
    EXPECT_GT(r.starts, static_cast<int>(b * d.max_starts) / 2) << "budget " << b;  // a hard target uses its budget
  }
  EXPECT_EQ(scaledSearch(0.5).neighbours, d.neighbours);  // never fewer samples than the default's
  EXPECT_EQ(scaledSearch(2.0).neighbours, 2 * d.neighbours);
  EXPECT_EQ(scaledSearch(100.0).max_starts, static_cast<int>(kMaxSearchBudget * d.max_starts));  // clamped
  EXPECT_EQ(scaledSearch(NAN).max_starts, d.max_starts);
}

// The Newton runs' early exits (ClampedSearchOptions::early_exits, src/core/equilibria/clamped_newton.h: a run that
// contracts onto a solution found before, or stalls, stops) cost chart evaluations, not equilibria: on hard held
// poses and dead loads, every stable equilibrium the search finds without them it finds with them.
TEST(ClampedSearch, EarlyExitsLoseNoStableEquilibrium) {
  const Rod rod = steelRod();
  const double A = rod.stiffness.A, L = rod.length;
  ClampedSearchOptions off;
  off.early_exits = false;
  const ClampedSearchOptions on;
  auto stable = [&](const ClampedSearchResult& r, StabilityBoundary b) {
    std::vector<Eigen::Matrix<double, 6, 1>> xs;
    for (const ClampedEquilibrium& e : r.equilibria)
      if (clampedStability(rod, e, b).stability == Stability::STABLE) xs.push_back(scaledWrench(rod, e));
    return xs;
  };
  long evals_on = 0, evals_off = 0;
  int compared = 0;
  std::vector<search_reference::Target> targets;
  for (int i : {0, 7, 11}) targets.push_back(search_reference::hardPoses()[i]);
  for (int i : {0, 6}) targets.push_back(search_reference::hardLoads()[i]);
  // And tip poses of stable equilibria reached from few of the atlas's starts: the clearly stable one of
  // TheBudgetReachesStableEquilibriaBeyondFewerStarts (found from the 160th-320th start: the test fails with
  // exits that stop runs far from a solution found, e.g. stall_window 2 or radius 100), and random ones drawn like
  // bench/search_coverage's recall set (the same box and seed, without its random twist under tension).
  {
    Eigen::Matrix<double, 6, 1> clear;
    clear << 84.15512946439803, 31.751640203584984, -50.487196382123336, -19.016064313077521, -4.6247752295623101,
        4.4286082969721798;
    const ClampedRod c = clampedRod(rod, clear.head<3>() * (A / (L * L)), clear.tail<3>() * (A / L));
    search_reference::Target t;
    t.name = "clearly stable, reached from few starts";
    const Pose p = clampedPose(c, L);
    t.tip = Pose{p.position / L, p.orientation};
    targets.push_back(t);
  }
  std::mt19937 g(11u);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  while (targets.size() < 9) {
    Eigen::Matrix<double, 6, 1> x;
    x << 60.0 * u(g), 60.0 * u(g), 60.0 * u(g), 12.0 * u(g), 12.0 * u(g), 12.0 * u(g);
    if (u(g) > 0.5) x[0] = 100.0 + 100.0 * u(g);
    if (x.head<3>().norm() > kSearchForceBox || x.tail<3>().norm() > kSearchMomentBox) continue;
    const ClampedRod c = clampedRod(rod, x.head<3>() * (A / (L * L)), x.tail<3>() * (A / L));
    if (!c.ok) continue;
    const ClampedEquilibrium e = clampedEquilibrium(c);
    if (clampedStability(rod, e, StabilityBoundary::BOTH_CLAMPED).stability != Stability::STABLE) continue;
    search_reference::Target t;
    t.name = "random stable equilibrium " + std::to_string(targets.size() - 5);
    t.tip = Pose{e.tip_pose.position / L, e.tip_pose.orientation};
    targets.push_back(t);
  }
  for (const search_reference::Target& t : targets) {
    SCOPED_TRACE(t.name);
    const ClampedSearchResult a = searchTarget(rod, t, on), b = searchTarget(rod, t, off);
    evals_on += a.evaluations;
    evals_off += b.evaluations;
    const StabilityBoundary bd = clampedBoundary(t.held);
    const auto with = stable(a, bd);
    for (const auto& x : stable(b, bd)) {
      bool in = false;
      for (const auto& y : with) in = in || (x - y).norm() <= 1e-6 * (1.0 + x.norm());
      EXPECT_TRUE(in) << "a stable equilibrium found only without the early exits: " << x.transpose();
      ++compared;
    }
  }
  std::printf("[ search   ] early exits: %d stable equilibria compared; chart evaluations %ld with, %ld without\n",
              compared, evals_on, evals_off);
  EXPECT_GE(compared, 12);  // the targets have stable equilibria (else the test says nothing)
  EXPECT_LT(evals_on, evals_off);
}

TEST(ClampedSearch, TwoThreadsGiveTheSameEquilibriaAsOne) {
  // The Newton runs from the atlas's starts go in batches on two threads (ClampedSearchOptions::threads): the same
  // runs, the same equilibria in the same order, bit for bit, and the same chart evaluations as on one thread, on
  // hard poses (one near the axis: its circle starts follow the batches) and dead loads.
  const Rod rod = steelRod();
  ClampedSearchOptions one;
  one.threads = 1;
  const ClampedSearchOptions two;
  ASSERT_EQ(two.threads, 2);
  std::vector<search_reference::Target> targets;
  for (int i : {0, 4, 11}) targets.push_back(search_reference::hardPoses()[i]);
  for (int i : {0, 6}) targets.push_back(search_reference::hardLoads()[i]);
  int equilibria = 0;
  for (const search_reference::Target& t : targets) {
    SCOPED_TRACE(t.name);
    const ClampedSearchResult a = searchTarget(rod, t, one), b = searchTarget(rod, t, two);
    EXPECT_EQ(a.starts, b.starts);
    EXPECT_EQ(a.evaluations, b.evaluations);
    ASSERT_EQ(a.equilibria.size(), b.equilibria.size());
    for (std::size_t k = 0; k < a.equilibria.size(); ++k) {
      EXPECT_EQ(scaledWrench(rod, a.equilibria[k]), scaledWrench(rod, b.equilibria[k])) << "equilibrium " << k;
      ++equilibria;
    }
  }
  EXPECT_GE(equilibria, 10);  // the targets have equilibria (else the test says nothing)
}

TEST(ClampedSearch, DeadLoadContainsEveryStableEquilibriumOfTheReference) {
  // The dead loads: axial compression past the Euler load with a lateral bias 1e-3 A/L^2 along a 3-D
  // direction (the buckled cantilever), and a 3-D load.
  const Rod rod = steelRod();
  int stable = 0;
  for (const search_reference::Target& t :
       {search_reference::eulerLoad(1.5, Vec3(0.2, 0.7, -0.4)), search_reference::eulerLoad(6.0, Vec3(0.5, 0.5, 0.5)),
        search_reference::load("3-D", Vec3(-3.0, 2.0, 0.5), Vec3(0.3, -0.8, 0.4))}) {
    SCOPED_TRACE(t.name);
    const search_reference::Coverage c = search_reference::compare(rod, t, 24, false);
    std::printf("[ search   ] %s: reference %d distinct; stable: both %d, reference only %d, product only %d\n",
                t.name.c_str(), c.reference, c.stable_both, c.stable_reference_only, c.stable_product_only);
    for (const search_reference::Found& f : c.all)
      if (f.stability == Stability::STABLE && f.in_reference) {
        EXPECT_TRUE(f.in_product) << "a stable equilibrium of the reference is missing: margin " << f.margin;
        ++stable;
      }
    // Past Euler the product holds a stable (buckled) equilibrium, whatever the reference found.
    int product_stable = 0;
    for (const search_reference::Found& f : c.all) product_stable += f.in_product && f.stability == Stability::STABLE;
    EXPECT_GE(product_stable, 1);
  }
  EXPECT_GE(stable, 1);
}

TEST(ClampedSearch, TheBuckledCantileverPastEulerIsTheAnswer) {
  // The issue: 1.5 x Euler with a bias 1e-3 A/L^2: the service answered with the straight rod, UNSTABLE. The solve
  // with its search and the settle rule (node and service) answer with a stable buckled shape of the same load
  // (the discrete Hessian of the cantilever: no negative eigenvalue beyond its ~0 one of the near-symmetry).
  const Rod rod = steelRod();
  const double A = rod.stiffness.A, L = rod.length;
  for (double f : {1.5, 4.0}) {
    const search_reference::Target t = search_reference::eulerLoad(f, Vec3(0.2, 0.7, -0.4));
    const Vec3 F = t.force * (A / (L * L));
    ClampedSolution sol = solveClampedWrench(rod, F, Vec3::Zero());
    const SettledRod s = settleClamped(rod, &sol, ClampedTarget{false, F, Vec3::Zero(), Pose()});
    ASSERT_TRUE(sol.ok()) << s.note;
    EXPECT_EQ(s.verdict.stability, Stability::STABLE) << f << " " << s.note << " " << s.verdict.note;
    EXPECT_GT(sol.selected.max_curvature * L, 0.5) << "buckled";
    EXPECT_LT(sol.selected.residual, 1e-9);
    EXPECT_LT((sol.selected.base_force - F).norm(), 1e-12 * F.norm());
    const double hess = search_reference::discreteHessian(rod, sol.selected.base_force, sol.selected.base_moment, false);
    EXPECT_GT(hess, -1e-3) << f;
    std::printf("[ search   ] %.1f x Euler: |m(0)| L/A = %.3f, margin %.2e, discrete Hessian min %.2e; %s\n", f,
                sol.selected.base_moment.norm() * L / A, s.verdict.margin, hess, s.note.c_str());
  }
}

TEST(ClampedSearch, SymmetricFamiliesAreListedOnceAndStableModuloTheRotation) {
  // Tip on the base axis with the base's orientation (the (-0.5, 0, 0) L) and twisted about it: every solution
  // lies on a circle. Each circle is listed once (no two entries are turns of each other); a stable one has margin 0
  // exactly, STABLE with the note; the discrete Hessian of it has one ~0 eigenvalue (the turn) and no negative one.
  const Rod rod = steelRod();
  const double L = rod.length;
  int stable = 0;
  for (const Pose& tip : {Pose{Vec3(-0.5 * L, 0, 0), Quat::Identity()},
                          Pose{Vec3(0.6 * L, 0, 0), Quat(Eigen::AngleAxisd(1.0, Vec3::UnitX()))}}) {
    ASSERT_TRUE(axisymmetricTarget(tip));
    const ClampedSolution sol = solveClampedPose(rod, tip);
    std::vector<const ClampedEquilibrium*> all;
    if (sol.ok()) all.push_back(&sol.selected);
    for (const ClampedEquilibrium& e : sol.others) all.push_back(&e);
    ASSERT_GE(all.size(), 1u);
    for (std::size_t i = 0; i < all.size(); ++i)
      for (std::size_t j = 0; j < i; ++j)
        EXPECT_FALSE(search_reference::sameWrench(scaledWrench(rod, *all[i]), scaledWrench(rod, *all[j]), true))
            << "listed twice: " << i << " " << j;
    for (const ClampedEquilibrium* e : all) {
      const StabilityVerdict v = clampedStability(rod, *e, StabilityBoundary::BOTH_CLAMPED);
      ASSERT_NE(v.stability, Stability::UNKNOWN) << v.note;
      if (v.stability != Stability::STABLE) continue;
      ++stable;
      EXPECT_EQ(v.margin, 0.0) << v.note;
      EXPECT_NE(v.note.find("modulo the rotation"), std::string::npos) << v.note;
      const DiscreteHessian H = heldDiscreteHessian(rod, e->base_force, e->base_moment);
      ASSERT_TRUE(H.ok) << H.message;
      EXPECT_LT(std::fabs(H.eigenvalues(0)), 1e-3 * H.eigenvalues(1)) << "the neutral turn about x";
      EXPECT_GT(H.eigenvalues(1), 0.0);
    }
  }
  EXPECT_GE(stable, 1);
}

TEST(ClampedSearch, AGripperCarriedPastASymmetricPoseKeepsItsBranch) {
  // The node scenario: the buckled loop's offset swept through zero at x = 0.5 L, each pose continued from the
  // last and settled by the node's rule. The followed branch stays stable (margins >= 0, falling like the offset
  // squared towards the symmetric pose: margin(y)/margin(2y) ~ 1/4), no fold and no snap, and the base wrench moves
  // by a bounded amount per step (the continued branch, never a far mirror image).
  const Rod rod = steelRod();
  const double A = rod.stiffness.A, L = rod.length;
  ClampedOptions co;
  co.find_others = false;
  ClampedEquilibrium prev;
  bool have = false, was_stable = false;
  std::vector<double> margins;
  for (int k = 0; k <= 8; ++k) {
    const double y = 0.02 * (1.0 - k / 4.0);
    const Pose tip{Vec3(0.5 * L, y * L, 0.0), Quat::Identity()};
    ClampedSolution sol = have ? continueClampedPose(rod, prev, tip, co) : solveClampedPose(rod, tip, co);
    const SettledRod s = settleClamped(rod, &sol, ClampedTarget{true, Vec3::Zero(), Vec3::Zero(), tip}, was_stable);
    ASSERT_TRUE(sol.ok()) << "y = " << y << ": " << sol.message << " / " << s.note;
    EXPECT_EQ(s.verdict.stability, Stability::STABLE) << "y = " << y << ": " << s.verdict.note;
    if (have) {
      EXPECT_FALSE(s.snapped) << "y = " << y << ": " << s.note;
      const double jump = (scaledWrench(rod, sol.selected) - scaledWrench(rod, prev)).norm();
      EXPECT_LT(jump, 2.5) << "y = " << y << ": " << sol.message;
    }
    EXPECT_GE(s.verdict.margin, 0.0);
    margins.push_back(s.verdict.margin);
    prev = sol.selected;
    have = true;
    was_stable = s.verdict.stability == Stability::STABLE;
  }
  EXPECT_EQ(margins[4], 0.0);  // on the axis: one of a circle, stable modulo the rotation
  EXPECT_NEAR(margins[3] / margins[2], 0.25, 0.05);  // y = 0.005 against 0.01: quadratic
  EXPECT_NEAR(margins[5] / margins[6], 0.25, 0.05);
  std::printf("[ search   ] past the symmetric pose: margins %.2e %.2e %.2e %.2e %.2e\n", margins[2], margins[3],
              margins[4], margins[5], margins[6]);
  (void)A;
}

TEST(ClampedSearch, TheFirstPoseNextToTheStraightRodIsAStableEquilibrium) {
  // The issue: the first pose (0.99, 0.01, 0) L from the straight rod was NO_EQUILIBRIUM though stable equilibria
  // exist. A tip closer than L always has a stable (or neutrally stable) equilibrium: the answer is one.
  const Rod rod = steelRod();
  const double L = rod.length;
  const Pose tip{Vec3(0.99 * L, 0.01 * L, 0.0), Quat::Identity()};
  ClampedSolution sol = solveClampedPose(rod, tip);
  const SettledRod s = settleClamped(rod, &sol, ClampedTarget{true, Vec3::Zero(), Vec3::Zero(), tip});
  ASSERT_TRUE(sol.ok()) << sol.message << " / " << s.note;
  EXPECT_EQ(s.verdict.stability, Stability::STABLE) << s.verdict.note;
  EXPECT_LT(sol.selected.residual, 1e-9);
  int stable = 0;
  for (const ClampedEquilibrium& e : sol.others)
    stable += clampedStability(rod, e, StabilityBoundary::BOTH_CLAMPED).stability == Stability::STABLE;
  EXPECT_GE(stable, 1) << "the others hold the rest of the stable ones";
}

/// The least elastic energy [in units of A/L] of a planar rod of unit length, clamped at the origin along +x and at
/// (x, y) along +x: N straight segments of angles theta_i, joint energies (Delta theta)^2 / (2 l) (l = h inside, h/2
/// at the clamps), the tip position a constraint (Lagrange multipliers), Newton from a half-sine bump of the tangent
/// angle. An independent discretisation (no chart, no ODE); O(1/N^2) in the energy.
double discretePlanarEnergy(double x, double y, int N, double bump) {
  const double h = 1.0 / N;
  Eigen::VectorXd z = Eigen::VectorXd::Zero(N + 2);
  for (int i = 0; i < N; ++i) z[i] = bump * std::sin(M_PI * (i + 0.5) * h);
  for (int it = 0; it < 200; ++it) {
    Eigen::VectorXd g = Eigen::VectorXd::Zero(N + 2);
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(N + 2, N + 2);
    auto th = [&](int i) { return i < 0 || i >= N ? 0.0 : z[i]; };
    for (int j = 0; j <= N; ++j) {
      const double l = (j == 0 || j == N) ? h / 2 : h, d = th(j) - th(j - 1);
      if (j < N) g[j] += d / l, H(j, j) += 1 / l;
      if (j > 0) g[j - 1] -= d / l, H(j - 1, j - 1) += 1 / l;
      if (j > 0 && j < N) H(j, j - 1) -= 1 / l, H(j - 1, j) -= 1 / l;
    }
    double cx = 0, cy = 0;
    for (int i = 0; i < N; ++i) {
      const double c = std::cos(z[i]), sn = std::sin(z[i]);
      cx += h * c, cy += h * sn;
      g[i] += z[N] * h * sn - z[N + 1] * h * c;
      H(i, i) += z[N] * h * c + z[N + 1] * h * sn;
      H(i, N) += h * sn, H(N, i) += h * sn, H(i, N + 1) -= h * c, H(N + 1, i) -= h * c;
    }
    g[N] = -(cx - x), g[N + 1] = -(cy - y);
    if (g.norm() < 1e-11) break;
    Eigen::VectorXd dz = H.fullPivLu().solve(-g);
    const double mx = dz.head(N).cwiseAbs().maxCoeff();
    if (mx > 0.3) dz *= 0.3 / mx;
    z += dz;
  }
  double E = 0;
  for (int j = 0; j <= N; ++j) {
    const double l = (j == 0 || j == N) ? h / 2 : h, d = (j < N ? z[j] : 0.0) - (j > 0 ? z[j - 1] : 0.0);
    E += d * d / (2 * l);
  }
  return E;
}

TEST(ClampedSearch, TheStiffPlanarMinimiserBesideTheBaseIsFound) {
  // The issue: tip at (0, 0.9, 0) L with the base's orientation has a stable equilibrium of 5.9299 J (margin
  // +0.075). It is the planar energy minimiser: tension ~130 A/L^2, near the homoclinic orbit (k^2 = 0.99995), whose
  // pose Jacobian has singular values 1e-7 of its largest; Newton with forward differences (the chart has no exact
  // derivative on a planar rod) stalled at |R| = 2e-7. Independent value: a discrete planar minimisation, Richardson-
  // extrapolated from N = 100 and 200 segments.
  const Rod rod = steelRod();
  const double L = rod.length, A = rod.stiffness.A;
  const double e1 = discretePlanarEnergy(0.0, 0.9, 100, 1.7), e2 = discretePlanarEnergy(0.0, 0.9, 200, 1.7);
  const double E_ref = (e2 + (e2 - e1) / 3.0) * A / L;
  std::printf("[ search   ] (0, 0.9, 0) L: discrete planar minimum %.6f J (N = 100: %.6f, 200: %.6f)\n", E_ref,
              e1 * A / L, e2 * A / L);
  EXPECT_NEAR(E_ref, 5.9299, 2e-3) << "the issue's value";
  const ClampedSearchResult r = searchClampedPose(rod, Pose{Vec3(0.0, 0.9 * L, 0.0), Quat::Identity()});
  double best = 1e300, margin = 0.0;
  for (const ClampedEquilibrium& e : r.equilibria) {
    const StabilityVerdict v = clampedStability(rod, e, StabilityBoundary::BOTH_CLAMPED);
    if (v.stability == Stability::STABLE && e.energy < best) best = e.energy, margin = v.margin;
    EXPECT_LT(e.residual, 1e-9);
  }
  std::printf("[ search   ] (0, 0.9, 0) L: least-energy stable equilibrium found %.6f J, margin %.4f (%zu listed)\n",
              best, margin, r.equilibria.size());
  EXPECT_NEAR(best, E_ref, 2e-4) << "the least-energy stable equilibrium is the planar minimiser";
  EXPECT_NEAR(margin, 0.075, 0.002);
}

TEST(ClampedSearch, ATargetOnTheAxisToRoundingIsSymmetricAndSettlesPromptly) {
  // A tip pose computed from a chart on the axis is off it by rounding (~1e-17 L, quaternion ~3e-14); treated as not
  // symmetric, the snap's search at it continued from circles with a new search at every leg (minutes, at the issue's
  // (-0.5, 0, 0) L). Now it is the symmetric target, and the settle at (-0.5, 0, 0) L returns.
  const Rod rod = steelRod();
  const double L = rod.length;
  EXPECT_TRUE(axisymmetricTarget(Pose{Vec3(-0.5 * L, 0.0, -5.6e-17), Quat(1.0, -1e-16, -7.9e-17, 3.2e-14)}));
  EXPECT_FALSE(axisymmetricTarget(Pose{Vec3(-0.5 * L, 1e-9 * L, 0.0), Quat::Identity()}));
  EXPECT_FALSE(axisymmetricTarget(Pose{Vec3(-0.5 * L, 0.0, 0.0), Quat(1.0, 0.0, 1e-9, 0.0)}));
  const Pose tip{Vec3(-0.5 * L, 0.0, 0.0), Quat::Identity()};
  const auto t0 = std::chrono::steady_clock::now();
  ClampedSolution sol = solveClampedPose(rod, tip);
  const SettledRod s = settleClamped(rod, &sol, ClampedTarget{true, Vec3::Zero(), Vec3::Zero(), tip});
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[ search   ] (-0.5, 0, 0) L: settled in %.2f s: %s, %s\n", seconds, toString(s.verdict.stability),
              s.note.c_str());
  EXPECT_TRUE(sol.ok()) << sol.message;
}

TEST(ClampedSearch, TheSymmetricPoseBehindTheBaseHasItsNeutralFamilies) {
  // The (-0.5, 0, 0) L with the base's orientation: two neutrally stable families (circles about x), 10.081 J
  // and 13.879 J by the independent multi-start. The atlas's starts give neither (Newton's basin there is
  // under 1 % of the base wrench); the fallback continues the stable equilibria of probes pulled towards the base
  // and moved off the axis. Every stable equilibrium of this test's own multi-start (shooting, 36 starts) is listed
  // too, and the answer is a stable (neutral) equilibrium, never UNSTABLE or nothing.
  const Rod rod = steelRod();
  const double L = rod.length;
  const Pose tip{Vec3(-0.5 * L, 0.0, 0.0), Quat::Identity()};
  ASSERT_TRUE(axisymmetricTarget(tip));
  const search_reference::Coverage c =
      search_reference::compare(rod, search_reference::pose("(-0.5, 0, 0) L", Vec3(-0.5, 0.0, 0.0)), 36, false);
  std::vector<double> neutral;
  for (const search_reference::Found& f : c.all) {
    if (!f.in_product || f.stability != Stability::STABLE) continue;
    EXPECT_EQ(f.margin, 0.0);
    const ClampedEquilibrium e = clampedEquilibrium(
        clampedRod(rod, f.x.head<3>() * (rod.stiffness.A / (L * L)), f.x.tail<3>() * (rod.stiffness.A / L)));
    neutral.push_back(e.energy);
  }
  std::sort(neutral.begin(), neutral.end());
  std::printf("[ search   ] (-0.5, 0, 0) L: stable (neutral) energies");
  for (double E : neutral) std::printf(" %.4f", E);
  std::printf(" J (solve with its search %.0f ms); reference %d distinct; stable: both %d, reference only %d, "
              "product only %d\n",
              1e3 * c.product_seconds, c.reference, c.stable_both, c.stable_reference_only, c.stable_product_only);
  for (double published : {10.081, 13.879}) {
    bool found = false;
    for (double E : neutral) found = found || std::fabs(E - published) < 1e-3;
    EXPECT_TRUE(found) << "the issue's neutral family at " << published << " J";
  }
  EXPECT_EQ(c.stable_reference_only, 0);
  EXPECT_GE(c.stable_both, 1);  // the reference finds one (else this part says nothing)
  // The answer (the node's and the service's): the quasi-static path from the straight rod ends unstable, the rod
  // snaps to one of the neutral families.
  ClampedSolution sol = solveClampedPose(rod, tip);
  ASSERT_TRUE(sol.ok()) << sol.message;
  const SettledRod settled = settleClamped(rod, &sol, ClampedTarget{true, Vec3::Zero(), Vec3::Zero(), tip});
  EXPECT_EQ(settled.verdict.stability, Stability::STABLE) << settled.note;
  EXPECT_EQ(settled.verdict.margin, 0.0) << settled.verdict.note;
  bool listed = false;
  for (double E : neutral) listed = listed || std::fabs(E - sol.selected.energy) < 1e-9;
  EXPECT_TRUE(listed) << "settled at " << sol.selected.energy << " J";
}

/// The first conjugate point the product reports (l*/L) against an independent scan of @p N samples: @p det(i) the
/// determinant at sample i = 1..N (l*/L = i / N; from the base held, from the tip as a cantilever), @p ratio(l) the
/// scanned fields' smallest / largest singular value at l*/L = l. Never beyond the scan's first sign change (none
/// skipped); before it only at a singular point the scan cannot see by sign (a double root).
template <class Det, class Ratio>
void expectFirstConjugatePoint(const StabilityVerdict& v, int N, Det det, Ratio ratio, const std::string& what) {
  double first = 0.0, prev = det(1);
  for (int i = 2; i < N - 2 && first == 0.0; ++i) {
    const double d = det(i);
    if ((d > 0.0) != (prev > 0.0)) first = double(i) / N;
    prev = d;
  }
  const double p = v.conjugate_point, tol = 3.0 / N;
  if (first > 0.0) {
    EXPECT_GT(p, 0.0) << what << ": the scan's conjugate point at " << first << " is not reported";
    EXPECT_LE(p, first + tol) << what << ": the first conjugate point (scan: " << first << ") is skipped";
  }
  if (p > 0.0 && (first == 0.0 || p < first - tol))
    EXPECT_LT(ratio(p), 1e-6) << what << ": reported at " << p << " where the scanned fields are regular (scan: "
                              << first << ")";
}

TEST(ClampedSearch, NoListedEquilibriumHasItsFirstConjugatePointSkipped) {
  // The issue: "one listed branch has its first conjugate point skipped". Every equilibrium listed on hard held poses
  // and under the hard and random dead loads, against the Jacobi fields integrated by rk8pd along the chart's state
  // (jacobi_reference.h): held, det J(s) from the base; cantilever, the rotation block of the tip-side fields
  // (semi-tangential tip moment) towards the base; 300 samples each.
  const Rod rod = steelRod();
  const double A = rod.stiffness.A, L = rod.length;
  const int N = 300;
  auto sv = [](const auto& M) {
    const Eigen::MatrixXd X = M;
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(X);
    return svd.singularValues().minCoeff() / svd.singularValues().maxCoeff();
  };
  int held = 0, cantilever = 0, reported = 0;
  for (const search_reference::Target& t :
       {search_reference::pose("(0.3, 0.2, 0) L", Vec3(0.3, 0.2, 0.0)),
        search_reference::pose("(0.99, 0.01, 0) L", Vec3(0.99, 0.01, 0.0)),
        search_reference::pose("(0.6, 0, 0) L twisted", Vec3(0.6, 0.0, 0.0), 1.0, Vec3(1, 0, 0))}) {
    const ClampedSolution sol = solveClampedPose(rod, Pose{t.tip.position * L, t.tip.orientation});
    std::vector<const ClampedEquilibrium*> all;
    if (sol.ok()) all.push_back(&sol.selected);
    for (const ClampedEquilibrium& e : sol.others) all.push_back(&e);
    for (const ClampedEquilibrium* e : all) {
      const StabilityVerdict v = clampedStability(rod, *e, StabilityBoundary::BOTH_CLAMPED);
      std::vector<double> s;
      for (int i = 1; i <= N; ++i) s.push_back(L * i / N);
      bool ok = false;
      const auto J = testing::integratedJacobians(e->rod, s, &ok, 1e-11);
      ASSERT_TRUE(ok);
      expectFirstConjugatePoint(
          v, N, [&](int i) { return J[i - 1].determinant(); },
          [&](double l) {
            bool ok2 = false;
            return sv(testing::integratedJacobian(e->rod, l * L, &ok2, 1e-11));
          },
          t.name + " held, E = " + std::to_string(e->energy));
      ++held;
      reported += v.conjugate_point > 0.0;
    }
  }
  std::vector<search_reference::Target> loads = search_reference::hardLoads();
  std::mt19937 g(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 30; ++k) {
    const Vec3 f(u(g), u(g), u(g)), m(u(g), u(g), u(g));
    const double scale = std::pow(10.0, 1.5 * (u(g) + 1.0));
    loads.push_back(search_reference::load("random " + std::to_string(k), f * scale, m * std::sqrt(scale)));
  }
  for (const search_reference::Target& t : loads) {
    const ClampedSolution sol = solveClampedWrench(rod, t.force * (A / (L * L)), t.torque * (A / L));
    std::vector<const ClampedEquilibrium*> all;
    if (sol.ok()) all.push_back(&sol.selected);
    for (const ClampedEquilibrium& e : sol.others) all.push_back(&e);
    for (const ClampedEquilibrium* e : all) {
      const StabilityVerdict v = clampedStability(rod, *e, StabilityBoundary::CANTILEVER);
      std::vector<double> s;
      for (int i = 1; i <= N; ++i) s.push_back(L * (1.0 - double(i) / N));
      bool ok = false;
      const auto P = testing::tipSideRotationFields(e->rod, s, &ok);
      ASSERT_TRUE(ok);
      expectFirstConjugatePoint(
          v, N, [&](int i) { return P[i - 1].determinant(); },
          [&](double l) {
            bool ok2 = false;
            return sv(testing::tipSideRotationFields(e->rod, {L * (1.0 - l)}, &ok2).front());
          },
          t.name + " cantilever, E = " + std::to_string(e->energy));
      ++cantilever;
      reported += v.conjugate_point > 0.0;
    }
  }
  std::printf("[ search   ] first conjugate points: %d held and %d cantilever equilibria, %d with one in (0, L]\n", held,
              cantilever, reported);
  EXPECT_GE(reported, 20);  // the check says something
}

TEST(ClampedSearch, AContinuationThatStallsIsNotCalledAFold) {
  // A tip near the reach (0.946 L) with its end turned by 2.7 rad, solved without the multiple shooting: the
  // continuation from the straight rod slows as the tension grows (|n| L^2/A ~ 110 at path fraction 0.95, the chart's
  // sensitivity to the base wrench like exp(L sqrt(|n|/A))) and stops. The equilibrium where it stopped is clearly
  // stable (the discrete Hessian's least eigenvalue positive, not ~0 as at a fold), so the answer must not claim a
  // fold nor a snap. (With the multiple shooting, the default, the target is reached: the next test.)
  const Rod rod = steelRod();
  const double L = rod.length;
  const Pose tip{Vec3(-0.232195, -0.245451, 0.886107) * L,
                 Quat(Eigen::AngleAxisd(2.684818, Vec3(0.545029, -0.703141, -0.456657).normalized()))};
  ClampedOptions opt;
  opt.multiple_shooting = false;
  opt.find_others = false;
  ClampedSolution sol = solveClampedPose(rod, tip, opt);
  ASSERT_FALSE(sol.ok()) << "the single-chart continuation now reaches the target: this test needs a harder pose";
  ASSERT_TRUE(sol.last.ok()) << sol.message;
  const SettledRod s = settleClamped(rod, &sol, ClampedTarget{true, Vec3::Zero(), Vec3::Zero(), tip});
  // The settle's search at the target (its fallback continues neighbouring poses' equilibria, by multiple shooting
  // where they stall) lands on a stable equilibrium there, without calling it a snap.
  if (sol.ok()) EXPECT_EQ(s.verdict.stability, Stability::STABLE) << s.note;
  std::printf("[ search   ] stalled near the reach: %s\n", s.note.c_str());
  EXPECT_NE(s.note.find("not at a fold"), std::string::npos) << s.note;
  EXPECT_FALSE(s.snapped);
  const DiscreteHessian H = heldDiscreteHessian(rod, sol.last.base_force, sol.last.base_moment);
  ASSERT_TRUE(H.ok) << H.message;
  EXPECT_GT(H.eigenvalues(0), 1e-3 * H.eigenvalues(H.eigenvalues.size() - 1)) << "a fold would be ~0";
  std::printf("[ search   ] stalled near the reach: least / largest discrete Hessian eigenvalue %.3g\n",
              H.eigenvalues(0) / H.eigenvalues(H.eigenvalues.size() - 1));
}

TEST(ClampedSearch, ASnapNeverGainsEnergy) {
  // The rod pulled in from the straight pose towards (0.1, 0.1, 0.1) L (the end's orientation kept), 0.2 % of the
  // way: the first buckled shape, on a circle of equilibria broken only by the tiny lateral offset (margins ~1e-8),
  // two of its members stable and two not. The search also finds stable equilibria of other families from 4.78 J
  // up. The snap from an unstable member took the nearest of those in base wrench, 4.78 J, an impossible jump up in
  // energy (a snap at a fixed tip pose releases energy). Now a landing place at the same pose lies below the start
  // in energy: each unstable member of the low near-circle snaps to a stable equilibrium below it, of its own family.
  // (Until 2026-12-25 the start was the end of the continuation from the straight pose, which wandered round the
  // near-circle and stopped at 93 % of that path; it now gets through, ClampedPose.PushedInWithALateralOffset...)
  const Rod rod = steelRod();
  const double L = rod.length, f = 0.002;
  const Pose tip{((1.0 - f) * Vec3(1.0, 0.0, 0.0) + f * Vec3(0.1, 0.1, 0.1)) * L, Quat::Identity()};
  const ClampedSearchResult res = searchClampedPose(rod, tip);
  int snapped = 0;
  for (const ClampedEquilibrium& e : res.equilibria) {
    if (e.energy > 0.1) continue;
    const StabilityVerdict v = clampedStability(rod, e, StabilityBoundary::BOTH_CLAMPED);
    if (v.stability != Stability::UNSTABLE) continue;
    const SnapResult sn = snapClamped(rod, e, StabilityBoundary::BOTH_CLAMPED, v.mode);
    std::printf("[ search   ] snap from E = %.10g J (margin %.2e) near the straight pose: %s\n", e.energy, v.margin,
                sn.message.c_str());
    ASSERT_TRUE(sn.ok) << sn.message;
    EXPECT_EQ(sn.verdict.stability, Stability::STABLE) << sn.message;
    EXPECT_LT(sn.equilibrium.energy, e.energy) << "a snap gained energy: " << sn.message;
    EXPECT_LT(sn.equilibrium.energy, 0.1) << "landed on a family 200 times higher in energy: " << sn.message;
    ++snapped;
  }
  EXPECT_EQ(snapped, 2);
}

TEST(ClampedSearch, BesideASymmetricPoseTheLeastEnergyIsAStableMemberOfItsCircle) {
  // Tip poses a tiny lateral offset (1.9e-4 to 1e-2 L) from the base's axis, the end's orientation the base's: each
  // equilibrium of the symmetric pose on the axis, a circle of them turned about x, is broken into a few members
  // (two stable, two unstable, margins +-1e-8 to 3e-5). The rod's energy has a minimiser among the equilibria (a tip
  // closer than L), so the complete set's equilibrium of least energy is not unstable. The search missed the stable
  // members of the lowest circle on all five: its starts on the circle skipped as inside an earlier start's basin
  // (an atlas start nearby that had gone elsewhere), and a start between two samples of the circle taken on their
  // chord, off the valley of the residual, from which Newton fails. The least-energy member is checked against the
  // shooting reference (it polishes to the same base wrench) and its verdict along the integrated state.
  const Rod rod = steelRod();
  const double A = rod.stiffness.A, L = rod.length;
  for (const Vec3& r_over_L : {Vec3(0.5, 1.9e-4, 0.0), Vec3(0.9983, 1.9e-4, 1.9e-4),
                               Vec3(0.98, 1.9e-4 * std::cos(0.7), 1.9e-4 * std::sin(0.7)), Vec3(-0.5, 1e-3, 0.0),
                               Vec3(-0.5, 1e-2, 0.0)}) {
    SCOPED_TRACE(::testing::Message() << "tip (" << r_over_L.transpose() << ") L");
    const Pose tip{r_over_L * L, Quat::Identity()};
    const ClampedSearchResult res = searchClampedPose(rod, tip);
    ASSERT_FALSE(res.equilibria.empty()) << res.message;
    const ClampedEquilibrium* least = &res.equilibria.front();
    for (const ClampedEquilibrium& e : res.equilibria)
      if (e.energy < least->energy) least = &e;
    const StabilityVerdict v = clampedStability(rod, *least, StabilityBoundary::BOTH_CLAMPED);
    std::printf("[ search   ] tip (%g, %g, %g) L: %zu equilibria, least energy %.10g J, %s margin %+.2e\n",
                r_over_L.x(), r_over_L.y(), r_over_L.z(), res.equilibria.size(), least->energy,
                toString(v.stability), v.margin);
    EXPECT_EQ(v.stability, Stability::STABLE) << "the least energy listed is not a minimiser: margin " << v.margin;
    ShootingOptions so;
    so.central_differences = true;
    so.ode.abs_tol = so.ode.rel_tol = 1e-13;
    const ShootingResult sh = shootClampedPose(rod, tip, least->base_force, least->base_moment, so);
    ASSERT_TRUE(sh.converged) << sh.message;
    EXPECT_LT((sh.base_force - least->base_force).norm() * L * L / A, 1e-7);
    EXPECT_LT((sh.base_moment - least->base_moment).norm() * L / A, 1e-7);
    const StabilityVerdict rv = search_reference::referenceVerdict(rod, sh.base_force, sh.base_moment, true);
    EXPECT_EQ(rv.stability, Stability::STABLE) << "reference margin " << rv.margin;
  }
}

TEST(ClampedSearch, BesideASymmetricPoseACircleTooFlatToResolveIsListedOnce) {
  // Tip poses 1e-8 to 1e-5 L off the base's axis, the base's orientation. Each circle of equilibria of the pose on
  // the axis is broken only by ~ the offset squared, below the residual's resolution on all of it or on arcs: Newton
  // stopped wherever it landed there, and the search listed 126 to 362 equilibria per pose. A broken circle has an
  // even number of members, 4 for the second-order breaking (E ~ E0 + c d^2 cos 2(theta - theta0)): so beside each
  // circle of the symmetric pose at most 4 entries, or 1 for a circle flat all around. Such an entry is decided as
  // one of a circle (margin 0), and the least energy listed is STABLE (a minimiser exists). Independently, that
  // entry's base wrench turned by 90 deg, polished at the target by the shooting reference (Kirchhoff ODE, no
  // chart), is an equilibrium to the reference's 1e-11 where it starts: the circle is indeed flat at that accuracy.
  const Rod rod = steelRod();
  const double A = rod.stiffness.A, L = rod.length;
  auto key = [&](const ClampedEquilibrium& e) {  // the scaled base wrench turned to m(0)_yz on +y
    Eigen::Matrix<double, 6, 1> x = scaledWrench(rod, e);
    const double a = -std::atan2(x[5], x[4]), c = std::cos(a), s = std::sin(a);
    for (int off : {0, 3}) {
      const double y = x[off + 1], z = x[off + 2];
      x[off + 1] = c * y - s * z, x[off + 2] = s * y + c * z;
    }
    return x;
  };
  int flat_checked = 0;
  for (double x : {0.9983, 0.5, -0.5}) {
    const Pose sym{Vec3(x * L, 0.0, 0.0), Quat::Identity()};
    const ClampedSearchResult rs = searchClampedPose(rod, sym);
    ASSERT_TRUE(rs.symmetric);
    ASSERT_FALSE(rs.equilibria.empty());
    for (double offset : {1e-8, 1e-6, 1e-5}) {
      const Pose tip{Vec3(x, offset * std::cos(0.7), offset * std::sin(0.7)) * L, Quat::Identity()};
      SCOPED_TRACE(::testing::Message() << "tip (" << tip.position.transpose() / L << ") L");
      const ClampedSearchResult res = searchClampedPose(rod, tip);
      ASSERT_FALSE(res.equilibria.empty()) << res.message;
      std::vector<int> beside(rs.equilibria.size(), 0);
      int unresolved = 0;
      for (const ClampedEquilibrium& e : res.equilibria) {
        unresolved += e.unresolved_circle ? 1 : 0;
        for (std::size_t c = 0; c < rs.equilibria.size(); ++c) {
          const Eigen::Matrix<double, 6, 1> kc = key(rs.equilibria[c]), ke = key(e);
          if ((kc - ke).lpNorm<Eigen::Infinity>() < 1e-2 * (1.0 + kc.lpNorm<Eigen::Infinity>())) ++beside[c];
        }
      }
      for (std::size_t c = 0; c < rs.equilibria.size(); ++c) {
        EXPECT_LE(beside[c], 4) << "circle " << c << " (E " << rs.equilibria[c].energy << " J) listed " << beside[c]
                                << " times";
        const StabilityVerdict vc = clampedStability(rod, rs.equilibria[c], StabilityBoundary::BOTH_CLAMPED);
        if (vc.stability == Stability::STABLE)
          EXPECT_GE(beside[c], 1) << "the stable circle " << c << " (E " << rs.equilibria[c].energy
                                  << " J) has no member listed";
      }
      const ClampedEquilibrium* least = &res.equilibria.front();
      for (const ClampedEquilibrium& e : res.equilibria)
        if (e.energy < least->energy) least = &e;
      const StabilityVerdict v = clampedStability(rod, *least, StabilityBoundary::BOTH_CLAMPED);
      std::printf("[ search   ] tip (%g, %g, %g) L: %zu equilibria (%d circles unresolved), least energy %.10g J, "
                  "%s margin %+.2e\n",
                  tip.position.x() / L, tip.position.y() / L, tip.position.z() / L, res.equilibria.size(), unresolved,
                  least->energy, toString(v.stability), v.margin);
      EXPECT_EQ(v.stability, Stability::STABLE) << "margin " << v.margin << ": " << v.note;
      if (!least->unresolved_circle) continue;
      EXPECT_EQ(v.margin, 0.0);
      // The independent flatness check: the shooting reference from the member turned by 90 deg.
      Vec3 n = least->base_force, m0 = least->base_moment;
      const Eigen::AngleAxisd quarter(0.5 * kPi, Vec3::UnitX());
      n = quarter * n, m0 = quarter * m0;
      ShootingOptions so;
      so.central_differences = true;
      so.ode.abs_tol = so.ode.rel_tol = 1e-13;
      const ShootingResult sh = shootClampedPose(rod, tip, n, m0, so);
      ASSERT_TRUE(sh.converged) << sh.message;
      const double turned_by = std::remainder(std::atan2(sh.base_moment.z(), sh.base_moment.y()) -
                                                  std::atan2(m0.z(), m0.y()), 2.0 * kPi);
      EXPECT_LT(std::fabs(turned_by), 0.05) << "the reference moved " << turned_by << " rad along the circle";
      ++flat_checked;
    }
  }
  EXPECT_GE(flat_checked, 3);
}

TEST(ClampedSearch, BesideAnAxialDeadLoadACircleTooFlatToResolveIsListedOnce) {
  // Axial compressions of 3, 12 and 20 Euler loads with a lateral bias of 1e-10 and 1e-11 A/L^2: each circle of the
  // axial load's equilibria is broken by ~ the bias, at or below the residual's resolution, and the search listed 7
  // to 117 equilibria per load. A circle broken at first order has two members (the least and the most potential
  // along it): so beside each circle of the axial load at most 2 entries, at least 1 beside each stable one, and the
  // least total potential listed (E - F . r(L), bounded below) is STABLE.
  const Rod rod = steelRod();
  const double A = rod.stiffness.A, L = rod.length;
  auto key = [&](const ClampedEquilibrium& e) {  // m(0) L/A turned onto +y
    const Vec3 m = e.base_moment * (L / A);
    return Eigen::Vector2d(m.x(), std::hypot(m.y(), m.z()));
  };
  auto potential = [](const ClampedEquilibrium& e, const Vec3& F) { return e.energy - F.dot(e.tip_pose.position); };
  for (double euler : {3.0, 12.0, 20.0}) {
    const Vec3 axial = Vec3(-euler * kPi * kPi / 4.0, 0.0, 0.0) * (A / (L * L));
    const ClampedSearchResult rs = searchClampedWrench(rod, axial, Vec3::Zero());
    ASSERT_TRUE(rs.symmetric);
    for (double bias : {1e-10, 1e-11}) {
      const Vec3 F = axial + Vec3(0.0, 0.6, 0.8) * (bias * A / (L * L));
      SCOPED_TRACE(::testing::Message() << euler << " Euler loads, bias " << bias << " A/L^2");
      const ClampedSearchResult res = searchClampedWrench(rod, F, Vec3::Zero());
      ASSERT_FALSE(res.equilibria.empty()) << res.message;
      for (const ClampedEquilibrium& c : rs.equilibria) {
        int beside = 0;
        for (const ClampedEquilibrium& e : res.equilibria)
          beside += (key(e) - key(c)).norm() < 1e-3 * (1.0 + key(c).norm()) ? 1 : 0;
        EXPECT_LE(beside, 2) << "the circle of potential " << potential(c, axial) << " J is listed " << beside
                             << " times";
        if (clampedStability(rod, c, StabilityBoundary::CANTILEVER).stability == Stability::STABLE)
          EXPECT_GE(beside, 1) << "the stable circle of potential " << potential(c, axial) << " J is not listed";
      }
      const ClampedEquilibrium* least = &res.equilibria.front();
      for (const ClampedEquilibrium& e : res.equilibria)
        if (potential(e, F) < potential(*least, F)) least = &e;
      const StabilityVerdict v = clampedStability(rod, *least, StabilityBoundary::CANTILEVER);
      std::printf("[ search   ] %g Euler loads, bias %g: %zu equilibria (axial: %zu), least potential %.10g J, %s\n",
                  euler, bias, res.equilibria.size(), rs.equilibria.size(), potential(*least, F),
                  toString(v.stability));
      EXPECT_EQ(v.stability, Stability::STABLE) << "margin " << v.margin << ": " << v.note;
    }
  }
}

TEST(ClampedSearch, APoseAHairFromTheStraightRodHasItsEquilibrium) {
  // Chart points on the way out of the straight rod (a gripper plan's first poses, the planner's refinements): tips
  // 1.3e-9 to 1.4e-6 m short of the full length, offset 1e-4 to 5e-3 L, twisted a few mrad. The search found no
  // equilibrium at the two nearest (the tension, set by the end's tiny shortening, is too ill-conditioned for the
  // atlas's starts), though each is the chart of a known base wrench. The shooting reference (the Kirchhoff
  // equations integrated, no chart) confirms the equilibrium found: polished from it, it converges in place.
  const Rod rod = steelRod();
  const double A = rod.stiffness.A, L = rod.length;
  struct Case {
    Vec3 r;
    Quat q;
  };
  for (const Case& c : {Case{Vec3(0.49999997058638523, -0.00014687329699261675, -5.0544174923006224e-05),
                             Quat(0.99999604725041946, 0.0028098465450684938, 0.00010115502666818828,
                                  3.6865420730475175e-06)},
                        Case{Vec3(0.49999999816493623, -3.6702989078374326e-05, -1.2570740306361294e-05),
                             Quat(0.99999975296047838, 0.00070245684216674309, 2.514567669862549e-05,
                                  1.0305151523386322e-06)},
                        Case{Vec3(0.4999921962134749, -0.0023680229705997369, 0.00089313620644904113),
                             Quat(0.99898758536333865, -0.044950570506934073, -0.0018009876063872249,
                                  -8.3334681752898288e-05)}}) {
    const Pose tip{c.r, c.q.normalized()};
    SCOPED_TRACE(::testing::Message() << "tip " << (L - tip.position.norm()) << " m short of the length");
    ASSERT_LT(tip.position.norm(), L);
    const ClampedSearchResult res = searchClampedPose(rod, tip);
    ASSERT_FALSE(res.equilibria.empty()) << "no equilibrium at a reachable pose";
    ShootingOptions so;
    so.central_differences = true;
    so.ode.abs_tol = so.ode.rel_tol = 1e-13;
    const ClampedEquilibrium& e = res.equilibria.front();
    const ShootingResult sh = shootClampedPose(rod, tip, e.base_force, e.base_moment, so);
    ASSERT_TRUE(sh.converged) << sh.message;
    EXPECT_LT((e.base_force - sh.base_force).norm() * L * L / A, 1e-5);
    EXPECT_LT((e.base_moment - sh.base_moment).norm() * L / A, 1e-7);
    EXPECT_EQ(search_reference::referenceVerdict(rod, sh.base_force, sh.base_moment, true).stability,
              Stability::STABLE);
  }
}

TEST(ClampedSearch, ADeadForceWithoutTorqueHasItsStableEquilibrium) {
  // Dead tip forces without a tip torque. (1) Along the rod's axis, compressing by 9, 12 and 20 Euler loads
  // (pi^2 A/(4 L^2)), exactly axial (a symmetric load: one family per circle) or with a lateral bias of 1e-5 A/L^2.
  // (2) Four of 240 random forces (compressions of 1-31 Euler loads with a bias up to 1e-2, forces up to 40 A/L^2 in
  // any direction) on which the search missed the stable equilibrium (it did on 33 of the 240). The total potential
  // E - F . r(L) is bounded below (|r(L)| <= L), so it has a minimiser among the equilibria: the complete set's
  // equilibrium of least potential is stable. The search listed only unstable ones there: the stable cantilever
  // (turned back against an axial compression: |m(0)| L/A = 10.9 at 12 Euler loads) has a basin ~1 wide that none of
  // the atlas's starts reached. Without a tip torque every equilibrium is planar, and the search now scans m(0) in the
  // plane of x and F (clamped_search.cpp). The least-potential one is checked against the shooting reference
  // (polished in place) and its verdict along the integrated state.
  const Rod rod = steelRod();
  const double A = rod.stiffness.A, L = rod.length;
  struct Case {
    Vec3 F;  // scaled, F L^2/A
    bool axial;
    Vec3 M = Vec3::Zero();  // scaled, M L/A
  };
  std::vector<Case> cases;
  for (double f : {9.0, 12.0, 20.0})
    for (double bias : {0.0, 1e-5})
      cases.push_back({Vec3(-f * kPi * kPi / 4.0, 0.0, 0.0) + bias * Vec3(0.0, 0.6, 0.8), true});
  for (const Vec3& F : {Vec3(-48.6668, -0.0014, 0.0038), Vec3(28.6317, -39.7901, 24.0471),
                        Vec3(11.2057, -23.1499, -34.1841), Vec3(27.9756, 39.0571, 26.3467)})
    cases.push_back({F, false});
  // (A tiny tip torque, as a transformed wrench may carry: the torque-free scan's starts, Newton at the true load.)
  cases.push_back({Vec3(28.6317, -39.7901, 24.0471), false, Vec3(2e-4, -3e-4, 1e-4)});
  cases.push_back({Vec3(-12.0 * kPi * kPi / 4.0, 0.0, 0.0), true, Vec3(0.0, 1e-4, -2e-4)});
  for (const Case& c : cases) {
    SCOPED_TRACE(::testing::Message() << "F L^2/A = (" << c.F.transpose() << "), M L/A = (" << c.M.transpose()
                                      << ")");
    const Vec3 F = c.F * (A / (L * L)), M = c.M * (A / L);
    const ClampedSearchResult res = searchClampedWrench(rod, F, M);
    ASSERT_FALSE(res.equilibria.empty()) << res.message;
    // (With a torque the work of a dead moment has no global potential: there the least force potential among the
    // stable equilibria listed, which must not be empty, stands for the minimiser.)
    const bool torque_free = c.M.squaredNorm() == 0.0;
    auto potential = [&](const ClampedEquilibrium& e) { return e.energy - F.dot(e.tip_pose.position); };
    const ClampedEquilibrium* least = nullptr;
    for (const ClampedEquilibrium& e : res.equilibria)
      if ((!least || potential(e) < potential(*least)) &&
          (torque_free || clampedStability(rod, e, StabilityBoundary::CANTILEVER).stability == Stability::STABLE))
        least = &e;
    ASSERT_NE(least, nullptr) << "no stable equilibrium listed";
    const StabilityVerdict v = clampedStability(rod, *least, StabilityBoundary::CANTILEVER);
    std::printf("[ search   ] F L^2/A = (%g, %g, %g): %zu equilibria, least potential %.6f J at r(L) = (%.3f, %.3f, "
                "%.3f) L, %s margin %+.2e\n",
                c.F.x(), c.F.y(), c.F.z(), res.equilibria.size(), potential(*least), least->tip_pose.position.x() / L,
                least->tip_pose.position.y() / L, least->tip_pose.position.z() / L, toString(v.stability), v.margin);
    EXPECT_EQ(v.stability, Stability::STABLE) << "the least potential listed is not a minimiser: " << v.note;
    if (c.axial) EXPECT_LT(least->tip_pose.position.x(), 0.0) << "the minimiser is turned back against the force";
    ShootingOptions so;
    so.central_differences = true;
    so.ode.abs_tol = so.ode.rel_tol = 1e-13;
    const ShootingResult sh = shootClampedWrench(rod, F, M, least->base_moment, so);
    ASSERT_TRUE(sh.converged) << sh.message;
    EXPECT_LT((sh.base_moment - least->base_moment).norm() * L / A, 1e-7);
    const StabilityVerdict rv = search_reference::referenceVerdict(rod, F, sh.base_moment, false);
    if (res.symmetric) EXPECT_NE(rv.stability, Stability::UNSTABLE) << "reference margin " << rv.margin;
    else EXPECT_EQ(rv.stability, Stability::STABLE) << "reference margin " << rv.margin;
  }
}

/// The held discrete rod (N segments, no chart, no shooting) between the base and @p tip, started from chart @p c
/// sampled at its nodes with the chart's force and twist, solved by its own Newton: ok, its force, energy, Hessian.
struct DiscreteCheck {
  bool ok = false;
  Vec3 force = Vec3::Zero();
  double energy = 0.0, min_eigenvalue = 0.0;
};
DiscreteCheck heldDiscreteAt(const Rod& rod, const ClampedRod& c, const Pose& tip, std::size_t N) {
  DiscreteCheck out;
  const double L = rod.length;
  const Eigen::Matrix3d D0 = clampBaseState(Vec3::Zero(), Vec3::Zero()).D;
  HeldDiscreteRod dr(rod.stiffness, L, N);
  dr.setBase(Vec3::Zero(), D0);
  dr.setTip(tip.position, tip.orientation.toRotationMatrix() * D0);
  std::vector<Vec3> nodes(N + 1);
  for (std::size_t j = 0; j <= N; ++j) nodes[j] = clampedPose(c, L * double(j) / double(N)).position;
  dr.setFromNodes(nodes);
  dr.setForce(c.base_force);
  dr.setTwistReference(c.base_moment.dot(D0.col(2)) * L / rod.stiffness.C);
  DiscreteRodOptions o;
  o.tolerance = 1e-10;
  const DiscreteRodResult r = dr.solve(o);
  if (!(r.converged || r.rounding_floor)) return out;
  const DiscreteHessian H = dr.hessian();
  out.ok = H.ok;
  out.force = dr.force();
  out.energy = dr.energy();
  out.min_eigenvalue = H.min_eigenvalue;
  return out;
}

TEST(ClampedSearch, NearTheReachWithTheEndTurnedFarAStableEquilibriumIsFound) {
  // Three random held poses near the reach (0.88-0.95 L) with the end turned by 1-2.7 rad, on which the single-chart
  // continuation stalls (the previous test) and the search finds nothing in its box: their stable equilibria carry
  // 300-600 A/L^2 of tension, where one ulp of the base wrench moves the chart's tip by up to ~1e-7 L. The answer
  // must be a stable equilibrium at the target. Independent check: the held discrete rod (its own Newton on the
  // discretised energy, no chart, no shooting) started from the product's shape converges, as N doubles, to the
  // product's force and energy at the discretisation's O(1/N^2), and its Hessian is positive definite.
  const Rod rod = steelRod();
  const double A = rod.stiffness.A, L = rod.length;
  struct Case {
    Vec3 r;
    double angle;
    Vec3 axis;
  };
  const std::vector<Case> cases = {
      {{-0.232195, -0.245451, 0.886107}, 2.684818, {0.545029, -0.703141, -0.456657}},
      {{0.193462, -0.477928, 0.808954}, 0.994791, {0.638468, -0.240084, -0.731245}},
      {{0.407233, -0.781650, 0.056852}, 2.519659, {0.403833, 0.717013, 0.568165}},
  };
  for (const Case& k : cases) {
    const Pose tip{k.r * L, Quat(Eigen::AngleAxisd(k.angle, k.axis.normalized()))};
    ClampedSolution sol = solveClampedPose(rod, tip);
    const SettledRod s = settleClamped(rod, &sol, ClampedTarget{true, Vec3::Zero(), Vec3::Zero(), tip});
    ASSERT_TRUE(sol.ok()) << sol.message;
    EXPECT_EQ(s.verdict.stability, Stability::STABLE) << s.note;
    EXPECT_FALSE(s.snapped) << s.note;
    const ClampedEquilibrium& e = sol.selected;
    const double T = e.base_force.norm() * L * L / A;
    EXPECT_GT(T, 200.0) << "no longer a stiff case";
    // At the target: one base-wrench chart where its rounding, amplified by ~exp(L sqrt(T/A)), allows 1e-9, else
    // the segmented chart (all three here: 5e-9 .. 2e-6 L for one chart).
    EXPECT_LT(e.residual, 1e-9) << sol.message;
    // The discretisation reaches its O(1/N^2) only once it resolves the tension's boundary layers (width
    // ~ sqrt(A/T) ~ L/20): at N = 64, 256 (and 512, measured: 2.4e-4 / 9.5e-5 / 1.5e-3 of force, 9.5e-5 / 5.3e-5 /
    // 4.7e-4 of energy) its distance to the product's equilibrium falls by 12-32 times from 64 to 256 segments.
    DiscreteCheck d[2];
    double f[2], en[2];
    const std::size_t Ns[2] = {64, 256};
    for (int i = 0; i < 2; ++i) {
      d[i] = heldDiscreteAt(rod, e.rod, tip, Ns[i]);
      ASSERT_TRUE(d[i].ok) << Ns[i];
      f[i] = (d[i].force - e.base_force).norm() / e.base_force.norm();
      en[i] = std::fabs(d[i].energy - e.energy) / e.energy;
      std::printf("[ search   ] near the reach |r| = %.3f L: |n| L^2/A = %.1f, tip %.1e L%s; discrete N = %zu: "
                  "force off by %.2e, energy by %.2e, least Hessian eigenvalue %.3g\n",
                  k.r.norm(), T, e.residual, e.rod.segmented() ? " (segmented)" : "", Ns[i], f[i], en[i],
                  d[i].min_eigenvalue);
      EXPECT_GT(d[i].min_eigenvalue, 0.0) << Ns[i];
    }
    EXPECT_LT(f[1], 0.25 * f[0]);  // converging to the product's force and energy (O(1/N^2): a sixteenth)
    EXPECT_LT(en[1], 0.25 * en[0]);
    EXPECT_LT(f[1], 1e-2);
    EXPECT_LT(en[1], 2e-3);
  }
}

/// A segmented chart (clamped.h) against the Cosserat ODE: each segment integrated (rk8pd, 1e-13) from the chart's
/// state at its start to the next segment's start; the largest mismatch of pose (|dr|/L, |dD|) and of moment
/// (scaled, |dm| L/A) with the chart's state there.
struct SegmentCheck {
  double pose = 0.0, moment = 0.0;
};
SegmentCheck integratedSegments(const Rod& rod, const ClampedRod& c) {
  SegmentCheck out;
  const double A = rod.stiffness.A, L = rod.length;
  const std::size_t K = c.segments->size();
  for (std::size_t k = 0; k < K; ++k) {
    const double s0 = L * double(k) / double(K), s1 = L * double(k + 1) / double(K);
    // (s0 nudged inside the segment: the chart's own start, not the previous segment's end.)
    const CosseratResult r = integrateCosserat(rod.stiffness, clampedState(c, s0 + 1e-15 * L), s0, s1, 2);
    if (!r.ok) return SegmentCheck{1e300, 1e300};
    const CosseratState& a = r.states.back();
    const CosseratState b = clampedState(c, std::min(L, s1 + (k + 1 < K ? 1e-15 * L : 0.0)));
    out.pose = std::max({out.pose, (a.r - b.r).norm() / L, (a.D - b.D).norm()});
    out.moment = std::max(out.moment, (a.m - b.m).norm() * L / A);
  }
  return out;
}

TEST(ClampedSearch, FarBeyondWhatOneChartRepresentsTheSegmentedChartIsTheAnswer) {
  // A held pose at 0.97 L turned by 2 rad: its stable equilibrium carries ~3000 A/L^2 of tension, where one
  // base-wrench chart's tip is off by ~L (its rounding times exp(L sqrt(T/A)) ~ 1e23). The answer is the segmented
  // chart of the multiple shooting (12 charts of L/12, each amplifying by ~exp(4.6)): it meets the target, the node
  // draws it, its verdict integrates the Jacobi equations along it. Independent check as above: the held discrete rod
  // started from the product's shape converges to the product's force and energy as N doubles, Hessian positive.
  const Rod rod = steelRod();
  const double A = rod.stiffness.A, L = rod.length;
  const Pose tip = search_reference::farBeyondOneChartTip(L);
  ClampedSolution sol = solveClampedPose(rod, tip);
  const SettledRod s = settleClamped(rod, &sol, ClampedTarget{true, Vec3::Zero(), Vec3::Zero(), tip});
  ASSERT_TRUE(sol.ok()) << sol.message;
  const ClampedEquilibrium& e = sol.selected;
  std::printf("[ search   ] far beyond one chart: %s\n[ search   ] verdict %s margin %.3g: %s\n", sol.message.c_str(),
              toString(s.verdict.stability), s.verdict.margin, s.note.c_str());
  EXPECT_TRUE(e.rod.segmented());
  EXPECT_LT(e.residual, 1e-9) << sol.message;
  EXPECT_EQ(s.verdict.stability, Stability::STABLE) << s.note;
  EXPECT_FALSE(s.snapped) << s.note;
  const double T = e.base_force.norm() * L * L / A;
  EXPECT_GT(T, 2000.0);
  for (const ClampedEquilibrium& o : sol.others) EXPECT_LT(o.residual, 1e-5) << o.message;
  // Each segment integrated by the Cosserat ODE (rk8pd, 1e-13) from the product's state at its start meets the
  // product's state at the next segment's start (the last: the target), and the shape shows no jump.
  ASSERT_TRUE(e.rod.segments);
  const SegmentCheck sc = integratedSegments(rod, e.rod);
  const Eigen::Matrix3d D0 = clampBaseState(Vec3::Zero(), Vec3::Zero()).D;
  const CosseratState end = clampedState(e.rod, L);
  const double at_tip = std::max((end.r - tip.position).norm() / L,
                                 (end.D - tip.orientation.normalized().toRotationMatrix() * D0).norm());
  std::printf("[ search   ] far beyond one chart: %zu segments; integrated segment by segment they meet the product's "
              "states to %.2e (pose), %.2e (moment, scaled); the tip meets the target to %.2e\n",
              e.rod.segments->size(), sc.pose, sc.moment, at_tip);
  EXPECT_LT(sc.pose, 1e-9);
  EXPECT_LT(sc.moment, 1e-7 * T);
  EXPECT_LT(at_tip, 1e-9);
  // A gripper moving from it: the warm continuation (from the segments themselves) agrees with a cold solve at the
  // next pose, and once pulled in (~170 A/L^2) the answer is one base-wrench chart again.
  const Pose near{0.99 * tip.position, tip.orientation};
  const ClampedSolution w = continueClampedPose(rod, e, near);
  ASSERT_TRUE(w.ok()) << w.message;
  EXPECT_TRUE(w.selected.rod.segmented()) << w.message;
  EXPECT_LT(w.selected.residual, 1e-9) << w.message;
  const ClampedSolution cold = solveClampedPose(rod, near);
  ASSERT_TRUE(cold.ok()) << cold.message;
  EXPECT_LT((w.selected.base_force - cold.selected.base_force).norm() * L * L / A +
                (w.selected.base_moment - cold.selected.base_moment).norm() * L / A,
            1e-6 * T);
  const ClampedSolution in = continueClampedPose(rod, w.selected, Pose{0.9 * tip.position, tip.orientation});
  ASSERT_TRUE(in.ok()) << in.message;
  EXPECT_FALSE(in.selected.rod.segmented()) << in.message;
  EXPECT_LT(in.selected.residual, 1e-9) << in.message;
  EXPECT_LT(in.selected.base_force.norm() * L * L / A, 600.0);
  // The discretisation resolves the tension's boundary layers (width ~ sqrt(A/T) ~ L/55) from N ~ 256 on: measured
  // 7.4e-3 / 3.1e-3 / 9.4e-4 of force and 3.3e-3 / 1.1e-3 / 3.2e-4 of energy at N = 256 / 512 / 1024.
  DiscreteCheck d[2];
  double f[2], en[2];
  const std::size_t Ns[2] = {256, 512};
  for (int i = 0; i < 2; ++i) {
    d[i] = heldDiscreteAt(rod, e.rod, tip, Ns[i]);
    ASSERT_TRUE(d[i].ok) << Ns[i];
    f[i] = (d[i].force - e.base_force).norm() / e.base_force.norm();
    en[i] = std::fabs(d[i].energy - e.energy) / e.energy;
    std::printf("[ search   ] far beyond one chart: |n| L^2/A = %.1f; discrete N = %zu: force off by %.2e, energy by "
                "%.2e, least Hessian eigenvalue %.3g\n", T, Ns[i], f[i], en[i], d[i].min_eigenvalue);
    EXPECT_GT(d[i].min_eigenvalue, 0.0) << Ns[i];
  }
  EXPECT_LT(f[1], 0.5 * f[0]);
  EXPECT_LT(en[1], 0.5 * en[0]);
  EXPECT_LT(f[1], 5e-3);
  EXPECT_LT(en[1], 2e-3);
}

TEST(ClampedSearch, ADeadLoadPullingHardIsAnsweredStable) {
  // A cantilever pulled at 300 and 500 A/L^2 along a direction across it, with a tip moment of 5 A/L: the rod bends
  // at the base and lines up with the force, the most common stable equilibrium there is. The single-chart
  // continuation of the load stalls at ~215 A/L^2 for every direction (the tip moment's residual amplifies the
  // chart's rounding like |F| L^2/A exp(L sqrt(T/A))); the multiple shooting reaches the load. Independent check:
  // the discrete cantilever (its own Newton on the discretised energy, no chart) started from the product's shape,
  // at N = 64 and 128: its tip approaches the product's, and its Hessian (N = 64) is positive definite.
  const Rod rod = steelRod();
  const double A = rod.stiffness.A, L = rod.length;
  const Eigen::Matrix3d D0 = clampBaseState(Vec3::Zero(), Vec3::Zero()).D;
  for (double f : {300.0, 500.0}) {
    const Vec3 F = Vec3(-0.57, 0.51, -0.64).normalized() * (f * A / (L * L));
    const Vec3 M = Vec3(0.3, -0.8, 0.5) * (5.0 * A / L);
    ClampedSolution sol = solveClampedWrench(rod, F, M);
    const SettledRod s = settleClamped(rod, &sol, ClampedTarget{false, F, M, Pose()});
    ASSERT_TRUE(sol.ok()) << sol.message;
    EXPECT_EQ(s.verdict.stability, Stability::STABLE) << s.note;
    const ClampedEquilibrium& e = sol.selected;
    EXPECT_LT(e.residual, 1e-5) << sol.message;
    double err[2];
    const std::size_t Ns[2] = {64, 128};
    for (int i = 0; i < 2; ++i) {
      const std::size_t N = Ns[i];
      DiscreteRod dr(rod.stiffness, L, N);
      dr.setClamp(Vec3::Zero(), D0);
      dr.setLoad(F, M);
      std::vector<Vec3> nodes(N + 1);
      for (std::size_t j = 0; j <= N; ++j) nodes[j] = clampedPose(e.rod, L * double(j) / double(N)).position;
      dr.setFromNodes(nodes);
      const DiscreteRodResult r = dr.solve();
      ASSERT_TRUE(r.converged || r.rounding_floor) << r.message;
      err[i] = (dr.tipPosition() - e.tip_pose.position).norm() / L;
      std::printf("[ search   ] dead load %.0f A/L^2: discrete N = %zu tip off by %.2e L\n", f, N, err[i]);
      if (i > 0) continue;
      const DiscreteHessian H = dr.cantileverHessian();  // (its central differences cost O(N^2) gradients)
      ASSERT_TRUE(H.ok) << H.message;
      EXPECT_GT(H.min_eigenvalue, 0.0) << N;
    }
    EXPECT_LT(err[1], 0.4 * err[0]);  // O(1/N^2): a quarter
    EXPECT_LT(err[1], 1e-3);
  }
}

TEST(ClampedSearch, ADeadLoadPullingFarBeyondOneChartIsAnsweredBySegments) {
  // The same cantilever pulled at 2000 A/L^2: one base-wrench chart meets the tip moment only to ~1e-3 (relative;
  // its rounding times exp(L sqrt(T/A)) ~ 1e19), so the answer is the segmented chart. Independent checks: each
  // segment against the Cosserat ODE, and the discrete cantilever started from the product's shape: its tip
  // approaches the product's as N doubles, and its Hessian (N = 128) is positive definite.
  const Rod rod = steelRod();
  const double A = rod.stiffness.A, L = rod.length;
  const Vec3 F = Vec3(-0.57, 0.51, -0.64).normalized() * (2000.0 * A / (L * L));
  const Vec3 M = Vec3(0.3, -0.8, 0.5) * (5.0 * A / L);
  ClampedSolution sol = solveClampedWrench(rod, F, M);
  const SettledRod s = settleClamped(rod, &sol, ClampedTarget{false, F, M, Pose()});
  ASSERT_TRUE(sol.ok()) << sol.message;
  const ClampedEquilibrium& e = sol.selected;
  EXPECT_TRUE(e.rod.segmented()) << sol.message;
  EXPECT_EQ(s.verdict.stability, Stability::STABLE) << s.note;
  EXPECT_FALSE(s.snapped);
  EXPECT_LT(e.residual, 1e-9) << sol.message;
  for (const ClampedEquilibrium& o : sol.others) EXPECT_LT(o.residual, 1e-5) << o.message;
  const SegmentCheck sc = integratedSegments(rod, e.rod);
  EXPECT_LT(sc.pose, 1e-9);
  EXPECT_LT(sc.moment, 1e-7 * 2000.0);
  const Eigen::Matrix3d D0 = clampBaseState(Vec3::Zero(), Vec3::Zero()).D;
  double err[2];
  const std::size_t Ns[2] = {128, 256};
  for (int i = 0; i < 2; ++i) {
    DiscreteRod dr(rod.stiffness, L, Ns[i]);
    dr.setClamp(Vec3::Zero(), D0);
    dr.setLoad(F, M);
    std::vector<Vec3> nodes(Ns[i] + 1);
    for (std::size_t j = 0; j <= Ns[i]; ++j) nodes[j] = clampedPose(e.rod, L * double(j) / double(Ns[i])).position;
    dr.setFromNodes(nodes);
    const DiscreteRodResult r = dr.solve();
    ASSERT_TRUE(r.converged || r.rounding_floor) << r.message;
    err[i] = (dr.tipPosition() - e.tip_pose.position).norm() / L;
    std::printf("[ search   ] dead load 2000 A/L^2 (segmented, sections %.1e / %.1e): discrete N = %zu tip off by "
                "%.2e L\n", sc.pose, sc.moment, Ns[i], err[i]);
    if (i > 0) continue;
    const DiscreteHessian H = dr.cantileverHessian();
    ASSERT_TRUE(H.ok) << H.message;
    EXPECT_GT(H.min_eigenvalue, 0.0);
  }
  EXPECT_LT(err[1], 0.5 * err[0]);
  EXPECT_LT(err[1], 1e-3);
}

TEST(ClampedSearch, SelfContactBetweenDistantPartsMatchesADenseGeometricCheck) {
  // A chart of the steel rod (d = 2 mm) whose parts about 0.78 L apart along it come 1.76 mm close: the node's
  // adaptive samples (chord deviation 0.01 d) miss it point by point (2.0 mm); curveSelfContact finds it, and its
  // distance agrees with a dense brute force over the chart (every pair more than pi d/2 apart, refined locally).
  const Rod rod = steelRod();
  const double A = rod.stiffness.A, L = rod.length, d = 2e-3;
  const ClampedRod c = clampedRod(rod, Vec3(9.199, 0.594, -1.186) * (A / (L * L)), Vec3(-0.189, -0.075, 6.138) * (A / L));
  ASSERT_TRUE(c.ok);
  std::vector<CenterlineSample> smp;
  sampleClamped(c, clampedSampleCount(c, 0.01 * d, 8, 5000), &smp);
  std::vector<double> s;
  std::vector<Vec3> r;
  for (const CenterlineSample& p : smp) {
    s.push_back(p.s);
    r.push_back(p.position);
  }
  const double kappa = clampedMaxCurvature(c);
  const SelfContact curve = curveSelfContact(s, r, d, kappa, [&](double at) { return clampedPose(c, at).position; });
  // Dense check: 6000 points, every admissible pair, then the best pair on a 200 x 200 grid of +-1 spacing.
  const int N = 6000;
  std::vector<Vec3> p(N + 1);
  for (int i = 0; i <= N; ++i) p[i] = clampedPose(c, L * i / N).position;
  const double sep = 0.5 * 3.14159265358979323846 * d, h = L / N;
  double best = 1e9;
  int bi = 0, bj = 0;
  for (int i = 0; i <= N; ++i)
    for (int j = i + static_cast<int>(std::ceil(sep / h)); j <= N; ++j) {
      const double dd = (p[i] - p[j]).squaredNorm();
      if (dd < best) best = dd, bi = i, bj = j;
    }
  best = std::sqrt(best);
  for (int a = -100; a <= 100; ++a)
    for (int b = -100; b <= 100; ++b) {
      const double sa = (bi + a / 100.0) * h, sb = (bj + b / 100.0) * h;
      if (sb - sa < sep || sa < 0.0 || sb > L) continue;
      best = std::min(best, (clampedPose(c, sa).position - clampedPose(c, sb).position).norm());
    }
  std::printf("[ search   ] self-contact: dense %.4f mm at s = %.3f L, %.3f L; curve %.4f mm; %zu samples point-wise "
              "%.4f mm\n", best * 1e3, bi * h / L, bj * h / L, curve.distance * 1e3, s.size(),
              sampledSelfContact(s, r, d, kappa).distance * 1e3);
  ASSERT_LT(best, d);
  EXPECT_GT((bj - bi) * h, 0.5 * L);
  EXPECT_TRUE(curve.contact);
  EXPECT_TRUE(curve.applies);
  EXPECT_NEAR(curve.distance, best, 1e-6 * L);
}

}  // namespace
}  // namespace helix_rod::core
