// Quasi-static branch following along a load path: see continuation.h.
#include "helix_rod/equilibria/continuation.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "helix_rod/util.h"

namespace helix_rod::core {

namespace {

/// The nearest branch of a solution (index) and the distances of the nearest and the second nearest.
struct Nearest {
  int index = -1;
  double d1 = std::numeric_limits<double>::infinity(), d2 = std::numeric_limits<double>::infinity();
};

/// Nearest and second-nearest branch of @p sol by the distance @p dist(branch).
template <class Distance>
Nearest nearestBy(const Solution& sol, Distance dist) {
  Nearest n;
  for (std::size_t i = 0; i < sol.branches.size(); ++i) {
    const double d = dist(sol.branches[i]);
    if (d < n.d1) {
      n.d2 = n.d1;
      n.d1 = d;
      n.index = static_cast<int>(i);
    } else if (d < n.d2) {
      n.d2 = d;
    }
  }
  return n;
}

/// ... to the branch @p b (branchDistance).
Nearest nearest(const Solution& sol, const HelixBranch& b) {
  return nearestBy(sol, [&b](const HelixBranch& x) { return branchDistance(x, b); });
}

/// ... to the angle @p beta (the predictor's point).
Nearest nearestAngle(const Solution& sol, double beta) {
  return nearestBy(sol,
                   [beta](const HelixBranch& x) { return std::fabs(std::remainder(x.beta - beta, 2.0 * kPi)); });
}

double angleStep(double from, double to) { return std::remainder(to - from, 2.0 * kPi); }

/// The branch of @p sol accepted as the continuation of @p from: the unambiguous nearest to @p from (at most half as
/// far as the second nearest, within @p max_jump) that is also the nearest to the predicted angle @p predicted.
/// Either test alone can be fooled: nearest-to-previous when the followed branch moves further than a neighbour is
/// from it, the predictor when the path bends (a linear extrapolation overshoots). Where the path bends strongly
/// both can pick the same wrong branch, so the corrector's distance (found - predicted) must also be small against
/// the predicted move (at most half of it, plus 1e-4 rad): second order in the step for the followed branch, so a
/// halved step always passes eventually. -1 otherwise.
int agreed(const Solution& sol, const HelixBranch& from, double predicted, double max_jump) {
  if (!sol.ok()) return -1;
  const Nearest nc = nearest(sol, from), np = nearestAngle(sol, predicted);
  if (nc.index < 0 || nc.index != np.index || nc.d1 > 0.5 * nc.d2 || nc.d1 > max_jump) return -1;
  const double correction = std::fabs(angleStep(predicted, sol.branches[nc.index].beta));
  if (correction > 0.5 * std::fabs(angleStep(from.beta, predicted)) + 1e-4) return -1;
  return nc.index;
}

}  // namespace

ContinuationResult followBranch(const Rod& rod, const HelixBranch& previous, const Vec3& F0, const Vec3& M0,
                                const Vec3& F1, const Vec3& M1, const Solution& target,
                                const ContinuationOptions& opt) {
  ContinuationResult res;
  if (!target.ok()) return res;
  auto solveAt = [&](double t, Solution* local) -> const Solution* {
    if (t >= 1.0) return &target;
    *local = solveWrench(rod, (1.0 - t) * F0 + t * F1, (1.0 - t) * M0 + t * M1);
    ++res.solves;
    return local;
  };
  HelixBranch cur = previous;
  double t = 0.0, dt = 1.0;
  bool have_slope = false;
  double slope = 0.0;  // d beta / d t of the followed branch, secant of the last accepted sub-step
  while (t < 1.0) {
    const double t1 = std::min(1.0, t + dt);
    if (res.solves >= opt.max_solves && t1 < 1.0) break;
    Solution local, local_mid;
    int accepted = -1;
    const Solution* sol = nullptr;
    if (have_slope) {
      // Predictor: the branch nearest to the extrapolated angle, unambiguous there and within max_jump of cur.
      sol = solveAt(t1, &local);
      accepted = agreed(*sol, cur, cur.beta + slope * (t1 - t), opt.max_jump);
    } else {
      // No slope yet: a sub-step is accepted when its two halves agree — the midpoint's branch is the unambiguous
      // nearest to cur, and the end's the unambiguous nearest to the midpoint's secant prediction. (Nearest to cur
      // alone is not enough: over a long step the followed branch can move further than a neighbour is from it.)
      const double tm = 0.5 * (t + t1);
      if (res.solves < opt.max_solves) {
        const Solution* mid = solveAt(tm, &local_mid);
        const Nearest nm = mid->ok() ? nearest(*mid, cur) : Nearest();
        if (nm.index >= 0 && nm.d1 <= 0.5 * nm.d2 && nm.d1 <= opt.max_jump) {
          const HelixBranch& bm = mid->branches[nm.index];
          sol = solveAt(t1, &local);
          accepted = agreed(*sol, bm, bm.beta + angleStep(cur.beta, bm.beta), opt.max_jump);
        }
      }
    }
    if (accepted < 0 && dt <= opt.min_step) {
      // Smallest sub-step: the nearest branch if it is close enough (a fold otherwise).
      if (!sol) sol = solveAt(t1, &local);
      const Nearest n = sol->ok() ? nearest(*sol, cur) : Nearest();
      if (n.index >= 0 && n.d1 <= opt.max_jump) accepted = n.index;
    }
    if (accepted >= 0) {
      const HelixBranch& nb = sol->branches[accepted];
      slope = angleStep(cur.beta, nb.beta) / (t1 - t);
      have_slope = true;
      cur = nb;
      t = t1;
      if (t >= 1.0) res.index = accepted;
      dt = std::min(2.0 * dt, 1.0);
      continue;
    }
    if (dt > opt.min_step) {
      dt *= 0.5;
      continue;
    }
    // Not even the smallest sub-step continues the branch: it ended at a fold.
    res.lost = true;
    res.lost_at = t;
    break;
  }
  if (res.index < 0 && !res.lost) {
    // Out of budget: the nearest branch of the final load if it is close enough.
    const Nearest n = nearest(target, cur);
    if (n.index >= 0 && n.d1 <= opt.max_jump) {
      res.index = n.index;
    } else {
      res.lost = true;
      res.lost_at = t;
    }
  }
  if (res.lost) res.index = selectBranch(target, nullptr);
  return res;
}

}  // namespace helix_rod::core
