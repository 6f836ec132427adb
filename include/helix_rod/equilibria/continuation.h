/**
 * @file continuation.h
 * @brief Quasi-static load following (the paper's §4 "dynamic deformation"): the branch reached from a
 *        previous equilibrium when the tip wrench changes. ROS-free.
 *
 * The load moves along the straight path (F, M)(t) = (1 - t)(F0, M0) + t (F1, M1), t in [0, 1]. The followed
 * branch is carried along it in adaptive sub-steps. A sub-step is accepted when its end's branch is both the
 * unambiguous nearest (branchDistance; at most half as far as the second nearest, within max_jump) to the branch it
 * continues and the nearest to the angle a secant predictor extrapolates; the first sub-step is checked by its two
 * halves (the midpoint's branch the unambiguous nearest to the previous equilibrium, the end agreeing with both the
 * midpoint and the midpoint's secant), later ones against the last accepted sub-step's secant. (Either test alone
 * can be fooled: nearest-to-previous when over a long step the followed branch moves further than a neighbour is
 * from it, the predictor where the path bends.) A rejected sub-step is
 * halved, down to min_step; there the nearest branch within max_jump is taken. When even that fails the branch
 * has ended at a fold (it merged with a neighbour and both disappeared): `lost` is set and the branch is picked by
 * selectBranch's default rule on the final load. A large load step therefore does not count as a fold, and a step
 * that passes close to a fold is resolved by refinement rather than by a guess. Cost: at least one intermediate
 * solve per call (the midpoint), more where the branch turns or neighbours come close.
 */
#pragma once

#include "helix_rod/equilibria/helix.h"

namespace helix_rod::core {

struct ContinuationOptions {
  double max_jump = 0.5;    ///< [rad] largest branchDistance of one accepted sub-step
  double min_step = 1.0 / 4096.0;  ///< smallest sub-step of t
  int max_solves = 200;     ///< cap on the solves of one call
};

struct ContinuationResult {
  int index = -1;      ///< into the final solution's branches (-1: no solution)
  bool lost = false;   ///< the followed branch ended at a fold; index is by the default rule
  int solves = 0;      ///< intermediate solves done (1 when one step with its midpoint check sufficed)
  double lost_at = 1.0;  ///< t where the branch was lost (1 if not lost)
};

/**
 * @brief Follows @p previous (an equilibrium under (F0, M0)) to the load (F1, M1), whose solution @p target
 * the caller has already computed. Needs target.ok().
 */
ContinuationResult followBranch(const Rod& rod, const HelixBranch& previous, const Vec3& F0, const Vec3& M0,
                                const Vec3& F1, const Vec3& M1, const Solution& target,
                                const ContinuationOptions& opt = ContinuationOptions());

}  // namespace helix_rod::core
