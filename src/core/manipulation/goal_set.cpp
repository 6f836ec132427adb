// The goal set of a gripper plan (goal_set.h).
#include "helix_rod/manipulation/goal_set.h"

namespace helix_rod::core {

std::vector<ClampedEquilibrium> heldEquilibriaAt(const Rod& rod, const Pose& tip, const ClampedSearchOptions& search) {
  ClampedOptions co;
  co.find_others = true;
  co.search = search;
  const ClampedSolution sol = solveClampedPose(rod, tip, co);
  std::vector<ClampedEquilibrium> out;
  if (sol.status == Status::INVALID_INPUT) return out;
  if (sol.ok()) out.push_back(sol.selected);
  for (const ClampedEquilibrium& e : sol.others)
    if (e.ok()) out.push_back(e);
  return out;
}

}  // namespace helix_rod::core
