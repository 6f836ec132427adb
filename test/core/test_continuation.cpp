// Branch following (continuation.h) against a brute-force reference: nearest-branch selection over thousands
// of tiny load steps (selectBranch with the previous branch), and the fold located independently by the
// change of the branch count on a dense scan.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "helix_rod/equilibria/continuation.h"
#include "helix_rod/equilibria/helix.h"

using namespace helix_rod::core;

namespace {

struct Path {
  Vec3 M;
  std::vector<double> F;  // force along +z at each coarse step
};

/// Reference: the branch reached at each coarse step by nearest selection over `fine` tiny steps between them.
std::vector<HelixBranch> fineFollow(const Rod& rod, const Path& p, const HelixBranch& start, int fine) {
  std::vector<HelixBranch> out{start};
  HelixBranch cur = start;
  for (std::size_t k = 1; k < p.F.size(); ++k)
    for (int j = 1; j <= fine; ++j) {
      const double F = p.F[k - 1] + (p.F[k] - p.F[k - 1]) * j / fine;
      const Solution s = solveWrench(rod, Vec3(0, 0, F), p.M);
      cur = s.branches.at(selectBranch(s, &cur));
      if (j == fine) out.push_back(cur);
    }
  return out;
}

}  // namespace

// The paper's Fig. 4 load (launch/paper_fig4.launch) in 12 coarse steps up and back down: the coarse steps
// reach the same branch as 2000 tiny steps, and nothing is reported lost (the fold is beyond the sweep).
TEST(Continuation, CoarseStepsMatchFineFollowing) {
  const Rod rod = Rod::fromParameters(RodParameters{});
  const Vec3 M(0.2375, 0.0, 23.434974);
  Path p{M, {}};
  for (int i = 0; i < 12; ++i) p.F.push_back(47.5 * std::pow(1100.0 / 47.5, i / 11.0));
  for (int i = 10; i >= 0; --i) p.F.push_back(47.5 * std::pow(1100.0 / 47.5, i / 11.0));
  const Solution s0 = solveWrench(rod, Vec3(0, 0, p.F[0]), M);
  const HelixBranch start = s0.branches.at(selectBranch(s0, nullptr));
  ASSERT_NEAR(std::cos(start.theta), 0.2, 1e-6);
  const std::vector<HelixBranch> ref = fineFollow(rod, p, start, 2000);
  HelixBranch cur = start;
  for (std::size_t k = 1; k < p.F.size(); ++k) {
    const Solution s = solveWrench(rod, Vec3(0, 0, p.F[k]), M);
    const ContinuationResult c = followBranch(rod, cur, Vec3(0, 0, p.F[k - 1]), M, Vec3(0, 0, p.F[k]), M, s);
    ASSERT_GE(c.index, 0);
    EXPECT_FALSE(c.lost) << "step " << k;
    cur = s.branches[c.index];
    EXPECT_NEAR(cur.beta, ref[k].beta, 1e-9) << "step " << k << " F " << p.F[k];
  }
  EXPECT_NEAR(cur.beta, start.beta, 1e-9);  // retraced back to the start
  // Nearest selection without refinement jumps to the other tension branch on the way down (why it exists).
  const Solution top = solveWrench(rod, Vec3(0, 0, p.F[11]), M), next = solveWrench(rod, Vec3(0, 0, p.F[12]), M);
  const HelixBranch& at_top = top.branches.at(selectBranch(top, &ref[11]));
  EXPECT_GT(std::fabs(next.branches.at(selectBranch(next, &at_top)).beta - ref[12].beta), 1e-3);
}

// Over the tension branch's fold (near the Greenhill load M_par^2/(4A)): the branch is lost once, at the load
// where the dense scan sees the branch count drop, and the default rule picks the compression branch.
TEST(Continuation, FoldIsReportedWhereTheBranchCountDrops) {
  const Rod rod = Rod::fromParameters(RodParameters{});
  const Vec3 M(0.05, 0.0, 1.0);
  // Independent location of the fold: the first F of a fine scan with fewer branches.
  double F_fold = 0.0;
  std::size_t n_prev = 0;
  for (int i = 0; i <= 20000; ++i) {
    const double F = 1.5 + 1.0 * i / 20000.0;
    const std::size_t n = solveWrench(rod, Vec3(0, 0, F), M).branches.size();
    if (i > 0 && n < n_prev) {
      F_fold = F;
      break;
    }
    n_prev = n;
  }
  ASSERT_GT(F_fold, 0.0);
  const double Fa = 0.5, Fb = 5.0;
  const Solution sa = solveWrench(rod, Vec3(0, 0, Fa), M), sb = solveWrench(rod, Vec3(0, 0, Fb), M);
  const HelixBranch start = sa.branches.at(selectBranch(sa, nullptr));
  ASSERT_TRUE(start.tension);
  const ContinuationResult c = followBranch(rod, start, Vec3(0, 0, Fa), M, Vec3(0, 0, Fb), M, sb);
  EXPECT_TRUE(c.lost);
  const double F_lost = Fa + (Fb - Fa) * c.lost_at;
  EXPECT_NEAR(F_lost, F_fold, 2e-3 * (Fb - Fa) + 1e-4);
  EXPECT_FALSE(sb.branches.at(c.index).tension);
  // Short of the fold nothing is lost, and the branch is the one the fine reference reaches.
  const double Fc = F_fold - 0.05;
  const Solution sc = solveWrench(rod, Vec3(0, 0, Fc), M);
  const ContinuationResult c2 = followBranch(rod, start, Vec3(0, 0, Fa), M, Vec3(0, 0, Fc), M, sc);
  EXPECT_FALSE(c2.lost);
  const std::vector<HelixBranch> ref = fineFollow(rod, Path{M, {Fa, Fc}}, start, 4000);
  EXPECT_NEAR(sc.branches.at(c2.index).beta, ref.back().beta, 1e-9);
}

// A single long step where the followed branch moves further than a neighbour is from it (Fig. 4 load, F from
// 1100 N to 700 N: the followed branch goes from beta 0.0257 to 0.0542 while another sits at 0.0125): the step is
// refined instead of jumping, and ends where 4000 tiny steps end.
TEST(Continuation, LongStepDoesNotJumpToACloserNeighbour) {
  const Rod rod = Rod::fromParameters(RodParameters{});
  const Vec3 M(0.2375, 0.0, 23.434974);
  const Solution s0 = solveWrench(rod, Vec3(0, 0, 1100.0), M), s1 = solveWrench(rod, Vec3(0, 0, 700.0), M);
  // The followed branch at 1100 N: the tension branch reached from the paper's start (47.5 N) by fine steps.
  const Solution sa = solveWrench(rod, Vec3(0, 0, 47.5), M);
  const HelixBranch start = sa.branches.at(selectBranch(sa, nullptr));
  const HelixBranch at_top = fineFollow(rod, Path{M, {47.5, 1100.0}}, start, 4000).back();
  const HelixBranch ref = fineFollow(rod, Path{M, {1100.0, 700.0}}, at_top, 4000).back();
  const ContinuationResult c = followBranch(rod, at_top, Vec3(0, 0, 1100.0), M, Vec3(0, 0, 700.0), M, s1);
  ASSERT_GE(c.index, 0);
  EXPECT_FALSE(c.lost);
  std::printf("[ cont ] 1100 -> 700 N: beta %.5f -> %.5f (fine reference %.5f), %d solves\n", at_top.beta,
              s1.branches[c.index].beta, ref.beta, c.solves);
  EXPECT_NEAR(s1.branches[c.index].beta, ref.beta, 1e-9);
  // The trap is real: the nearest branch to the start at 700 N is another one.
  EXPECT_GT(std::fabs(s1.branches.at(selectBranch(s1, &at_top)).beta - ref.beta), 1e-3);
}

// Property: random single steps between 3-D loads (paper rod, forces 1-1000 N, torques up to 30 N m) end on the
// branch 4000 tiny nearest-branch steps reach, whenever neither reports the branch lost (a fold on the way).
TEST(Continuation, RandomLongStepsMatchFineFollowing) {
  const Rod rod = Rod::fromParameters(RodParameters{});
  std::mt19937 g(2026);
  std::uniform_real_distribution<double> u(-1.0, 1.0), lf(0.0, 3.0);
  int compared = 0, lost = 0;
  for (int k = 0; k < 60 && compared < 25; ++k) {
    const Vec3 F0 = Vec3(0.3 * u(g), 0.3 * u(g), 1.0).normalized() * std::pow(10.0, lf(g));
    const Vec3 M0(30.0 * u(g), 30.0 * u(g), 30.0 * u(g));
    const Vec3 F1 = F0 * std::pow(10.0, 0.7 * u(g)) + Vec3(0.2 * u(g), 0.2 * u(g), 0.0) * F0.norm();
    const Vec3 M1 = M0 + Vec3(5.0 * u(g), 5.0 * u(g), 5.0 * u(g));
    const Solution s0 = solveWrench(rod, F0, M0), s1 = solveWrench(rod, F1, M1);
    if (!s0.ok() || !s1.ok() || s0.branches.size() < 2) continue;
    for (const HelixBranch& b0 : s0.branches) {
      // Reference: 4000 tiny steps, each the nearest branch, lost when a step has to move by more than 0.05 rad.
      HelixBranch cur = b0;
      bool ref_lost = false;
      for (int j = 1; j <= 4000 && !ref_lost; ++j) {
        const double t = j / 4000.0;
        const Solution s = solveWrench(rod, (1 - t) * F0 + t * F1, (1 - t) * M0 + t * M1);
        if (!s.ok()) {
          ref_lost = true;
          break;
        }
        const HelixBranch& nb = s.branches.at(selectBranch(s, &cur));
        if (branchDistance(nb, cur) > 0.05) ref_lost = true;
        cur = nb;
      }
      const ContinuationResult c = followBranch(rod, b0, F0, M0, F1, M1, s1);
      if (ref_lost || c.lost) {
        ++lost;
        continue;
      }
      ASSERT_GE(c.index, 0);
      EXPECT_NEAR(s1.branches[c.index].beta, cur.beta, 1e-9) << "case " << k << " from beta " << b0.beta;
      ++compared;
    }
  }
  std::printf("[ cont ] random long steps: %d compared with the fine reference, %d with a fold on the way\n", compared,
              lost);
  EXPECT_GE(compared, 25);
}

// The demo's cable (150 mm x 0.1 mm, paper material) held by the torque of its start helix (R0 = 5 mm, cos theta0 =
// 0.2 at F0 = 7.6 uN; scripts/load_sweep.py's holding_torque), stretched in one long step 32.4 -> 176 uN where the
// tension branch straightens fast (theta 0.22 -> 0.017): a secant prediction overshoots there, so the end must agree
// with nearest-to-previous too; the step ends where 4000 tiny steps end, and the way back retraces it.
TEST(Continuation, LongStepWhereTheBranchBendsAgreesWithFineFollowing) {
  RodParameters p;
  p.length = 0.15;
  p.diameter = 1e-4;
  const Rod rod = Rod::fromParameters(p);
  const double F0 = 7.6e-6, R0 = 5e-3, c0 = 0.2, s0 = std::sqrt(1.0 - c0 * c0), A = rod.stiffness.A;
  const Vec3 M(F0 * R0, 0.0, (F0 * R0 * R0 * c0 + A * s0 * s0) / (R0 * s0));
  const Solution sa = solveWrench(rod, Vec3(0, 0, F0), M);
  int i0 = -1;
  for (std::size_t i = 0; i < sa.branches.size(); ++i)
    if (sa.branches[i].tension && std::fabs(std::cos(sa.branches[i].theta) - c0) < 1e-6) i0 = static_cast<int>(i);
  ASSERT_GE(i0, 0);
  const HelixBranch at_a = fineFollow(rod, Path{M, {F0, 32.4e-6}}, sa.branches[i0], 4000).back();
  const HelixBranch ref = fineFollow(rod, Path{M, {32.4e-6, 176e-6}}, at_a, 4000).back();
  const Solution s1 = solveWrench(rod, Vec3(0, 0, 176e-6), M);
  const ContinuationResult c = followBranch(rod, at_a, Vec3(0, 0, 32.4e-6), M, Vec3(0, 0, 176e-6), M, s1);
  ASSERT_GE(c.index, 0);
  EXPECT_FALSE(c.lost);
  std::printf("[ cont ] cable 32.4 -> 176 uN: beta %.5f -> %.5f (fine %.5f), turns %.3f (fine %.3f), %d solves\n",
              at_a.beta, s1.branches[c.index].beta, ref.beta, s1.branches[c.index].turns, ref.turns, c.solves);
  EXPECT_NEAR(s1.branches[c.index].beta, ref.beta, 1e-9);
  // And back in one step.
  const Solution s2 = solveWrench(rod, Vec3(0, 0, 32.4e-6), M);
  const ContinuationResult back = followBranch(rod, s1.branches[c.index], Vec3(0, 0, 176e-6), M, Vec3(0, 0, 32.4e-6), M, s2);
  ASSERT_GE(back.index, 0);
  const HelixBranch ref_back = fineFollow(rod, Path{M, {176e-6, 32.4e-6}}, s1.branches[c.index], 4000).back();
  std::printf("[ cont ] and back: beta %.5f (fine %.5f, start %.5f), %d solves, lost %d\n", s2.branches[back.index].beta,
              ref_back.beta, at_a.beta, back.solves, back.lost);
  EXPECT_NEAR(ref_back.beta, at_a.beta, 1e-9);  // the fine path retraces
  EXPECT_NEAR(s2.branches[back.index].beta, ref_back.beta, 1e-9);
}
