/**
 * @file goal_set.h
 * @brief The goal set of a gripper plan: every equilibrium of the rod held at a tip pose. One function, so that the
 * complete search of issue 15 ("Every stable equilibrium, not just the nearest") drops in here and nowhere else.
 * ROS-free and OMPL-free.
 */
#pragma once

#include <vector>

#include "helix_rod/equilibria/clamped.h"

namespace helix_rod::core {

/**
 * @brief Every equilibrium found of @p rod held with its tip at @p tip (base frame, material frame x = d3), distinct.
 * Today: solveClampedPose with find_others (the continued equilibrium from the straight rod, when the path to the
 * target does not fold, and the documented multi-start search of clamped.h), which is not proven complete. Their
 * verdicts are the caller's (the planner keeps the ones its limits accept). Empty for an invalid pose.
 */
std::vector<ClampedEquilibrium> heldEquilibriaAt(const Rod& rod, const Pose& tip,
                                                 const ClampedSearchOptions& search = ClampedSearchOptions());

}  // namespace helix_rod::core
