/**
 * @file clamped_stability.h
 * @brief What the node calls (issue 10): the stability verdict of a clamped equilibrium (clamped.h) and of every
 * helix branch of a Solution (helix.h), the branch rule that prefers stable equilibria, and the "snap" of a
 * quasi-static rod whose followed equilibrium has lost stability. ROS-free (Eigen + GSL); the test itself is
 * stability.h's (docs/stability_of_equilibria.md).
 *
 * Boundary kinds: CLAMPED_POSE (both ends held) -> StabilityBoundary::BOTH_CLAMPED; CLAMPED_WRENCH (base clamped,
 * dead tip load) -> StabilityBoundary::CANTILEVER, the dead force with the tip moment per
 * StabilityOptions::tip_moment (default semi-tangential; DEAD with a nonzero tip moment gives UNKNOWN and says why).
 * A clamped equilibrium is tested along its own closed form (the chart clampedState as StateEvaluator), so the
 * coefficients of the linearised equations are exact; helices and straight rods use the matrix exponential.
 */
#pragma once

#include <string>
#include <vector>

#include "helix_rod/equilibria/clamped.h"
#include "helix_rod/equilibria/helix.h"
#include "helix_rod/stability/stability.h"

namespace helix_rod::core {

/// The boundary problem a clamped request poses: CLAMPED_POSE (@p held_tip = true) -> BOTH_CLAMPED, CLAMPED_WRENCH
/// (false) -> CANTILEVER.
inline StabilityBoundary clampedBoundary(bool held_tip) {
  return held_tip ? StabilityBoundary::BOTH_CLAMPED : StabilityBoundary::CANTILEVER;
}

/// The exact state of a clamped rod at any s (clampedState of its chart), for equilibriumStability.
StateEvaluator clampedEvaluator(const ClampedRod& c);

/**
 * @brief The stability of clamped equilibrium @p eq for the boundary kind @p boundary (see clampedBoundary), tested
 * along its closed form. UNKNOWN with the reason when @p eq is not an equilibrium (status NO_EQUILIBRIUM /
 * INVALID_INPUT) or its chart is not valid. One of a circle of equilibria (its target invariant under rotations
 * about x, to 1e-9; docs/stability_of_equilibria.md §2b; or a near-circle the search found flat all around,
 * ClampedEquilibrium::unresolved_circle) is decided with the turn's zero mode removed: a conjugate
 * point before (1 - 1e-6) L is an instability; else STABLE modulo the rotation (margin 0, conjugate point 1, a note)
 * when the turn is the only null direction of the boundary residual's Jacobian, UNSTABLE (neutral, margin 0)
 * otherwise.
 */
StabilityVerdict clampedStability(const Rod& rod, const ClampedEquilibrium& eq, StabilityBoundary boundary,
                                  const StabilityOptions& opt = StabilityOptions());

/**
 * @brief One verdict per branch of @p sol (same order as sol.branches) into @p out (resized, reused): each branch
 * held at its base and tip poses (default; a free-base branch read as "held where the solution puts it"), or with
 * CANTILEVER clamped at its base pose under its tip wrench. Empty when sol has no branches.
 */
void branchStabilities(const Rod& rod, const Solution& sol, std::vector<StabilityVerdict>* out,
                       const StabilityOptions& opt = StabilityOptions(),
                       StabilityBoundary boundary = StabilityBoundary::BOTH_CLAMPED);

/// The same, returned by value.
std::vector<StabilityVerdict> branchStabilities(const Rod& rod, const Solution& sol,
                                                const StabilityOptions& opt = StabilityOptions(),
                                                StabilityBoundary boundary = StabilityBoundary::BOTH_CLAMPED);

/**
 * @brief The branch rule that prefers stable equilibria (issue 10, without continuation): the STABLE tension
 * branch of lowest elastic energy; else the STABLE branch of lowest energy; else today's rule, selectBranch(sol)
 * (the tension branch of lowest energy, else the branch of lowest energy). selectBranch itself is unchanged.
 * @param verdicts one per branch (branchStabilities); a size mismatch falls back to selectBranch(sol).
 * @return index into sol.branches, or -1 if there are none.
 */
int selectStableBranch(const Solution& sol, const std::vector<StabilityVerdict>& verdicts);

/// Settings of snapClamped.
struct SnapOptions {
  /// Perturbation amplitudes tried in turn, both signs: the step along the unit mode in the scaled unknowns
  /// x (m(0) L/A; held tip also n L^2/A) is amplitude * max(1, |x_start|).
  std::vector<double> amplitudes{0.05, 0.1, 0.2, 0.4, 0.8, 1.6, 3.2};
  StabilityOptions stability;  ///< for the verdicts of the candidates (mode_samples is set to 0 internally)
  ClampedSearchOptions search;  ///< the fallback search's budget (scaledSearch, clamped.h)
};

/// The equilibrium a rod snaps to.
struct SnapResult {
  bool ok = false;              ///< a stable equilibrium distinct from the start was found
  std::string message;          ///< how it was found, or why not
  ClampedEquilibrium equilibrium;  ///< the stable equilibrium (meaningful when ok)
  StabilityVerdict verdict;        ///< its verdict (STABLE when ok)
  double amplitude = 0.0;       ///< signed perturbation amplitude that led to it (scaled units)
  int attempts = 0;             ///< re-solves run
};

/**
 * @brief The snap of a quasi-static rod: @p start is the followed equilibrium that has just become unstable (or the
 * last one before a fold, ClampedSolution::last) and @p mode its critical mode (StabilityVerdict::mode, found =
 * true). The rod is perturbed along the mode and re-solved at the same load (CLAMPED_WRENCH: start.base_force,
 * start.tip_moment) or tip pose (CLAMPED_POSE: start.tip_pose), and the stable equilibrium it settles in is
 * returned.
 *
 * The mode in the unknowns: BOTH_CLAMPED, the mode's base-wrench variation (dn, dm(0)) itself (exactly the unknowns
 * of CLAMPED_POSE); CANTILEVER, the variation dm(0) whose chart rotation field dphi(s) (n fixed) fits the mode's in
 * least squares (its samples, else its tip rotation). For each amplitude (ascending) and sign, the perturbed unknowns
 * start a damped Gauss-Newton iteration on the boundary residual at the start's own load / tip pose (the residual
 * of clamped.h, scaled; forward-difference Jacobian; SVD pseudo-inverse, so that a symmetric target, whose solutions
 * form a family with a singular Jacobian, e.g. the buckled shapes of an axially loaded straight rod turned about
 * its axis, is still reached; step capped at max(1, |x|/4) in the scaled unknowns, backtracking on |R|, at most 100
 * iterations, |R| <= 1e-11). The
 * result is kept when it differs from the start (scaled unknowns by more than 1e-4 max(1, |x0|)) and its verdict
 * is STABLE and below the start in total potential (a snap at a fixed load or tip pose releases energy; 1e-9 A/L of
 * slack for the members of a nearly neutral circle; not applied to a cantilever with a tip moment, whose work has no
 * global potential). The first amplitude that gives one wins (of its two signs, the lower total potential: elastic energy,
 * minus F . r(L) for a cantilever; the tip moment's work is left out, it has no global potential). A small amplitude
 * typically leads back to the start (inside its basin), larger ones over the saddle. Not dynamics: which stable
 * equilibrium a real rod reaches after the snap depends on its inertia and damping; this one is the nearest along
 * the mode. When the re-solves reach only unstable equilibria (a start of Morse index >= 2), the one of lowest
 * potential below the start's is snapped from in turn (at most 3 snaps: down the energy landscape). When nothing
 * stable is reached along the mode (or there is no mode), the stable equilibrium nearest in base wrench (scaled)
 * among those below the start in potential that the search (clamped_search.h) finds at the start's own load / tip
 * pose (amplitude = that distance).
 * ok = false with the reason when neither gives a stable equilibrium, or the input is not usable (start not an
 * equilibrium). The caller continues from the result to its target load (clamped.h).
 */
SnapResult snapClamped(const Rod& rod, const ClampedEquilibrium& start, StabilityBoundary boundary,
                       const CriticalMode& mode, const SnapOptions& opt = SnapOptions());

/// The load or pose a clamped rod is brought to quasi-statically (settleClamped): CLAMPED_WRENCH's dead tip load
/// (force, torque about the tip, base frame) or, with @p held_tip, CLAMPED_POSE's tip pose (material frame).
struct ClampedTarget {
  bool held_tip = false;
  Vec3 force = Vec3::Zero();
  Vec3 torque = Vec3::Zero();
  Pose tip;
};

/// Where the rod rests (settleClamped).
struct SettledRod {
  /// Of the equilibrium sol->selected holds after the call (of the start without a snap); UNKNOWN when the path
  /// ended neither in an equilibrium nor at a fold.
  StabilityVerdict verdict;
  bool snapped = false;        ///< sol->selected is a stable equilibrium the rod snapped to
  std::string note;            ///< what happened when the followed equilibrium was unstable or at a fold, else empty
  bool left_at_target = false; ///< the equilibrium left behind is one at the target (not the fold's, on the way)
  ClampedEquilibrium left;     ///< the equilibrium left behind (meaningful when snapped)
  StabilityVerdict left_verdict;
};

/**
 * @brief The stable equilibrium a quasi-static path ends in (issue 10), for the node's ~wrench / ~tip_pose and the
 * service's CLAMPED_WRENCH / CLAMPED_POSE alike. @p sol is the continuation's result towards @p target. The followed
 * equilibrium (sol->selected, or sol->last at a fold) is tested; when it is STABLE (and no fold), nothing changes.
 * Otherwise the rod snaps: snapClamped along the critical mode of that equilibrium; at a fold the rest of the path
 * from the equilibrium it snapped to (continueClamped*). When that fails, the fallback: of the equilibria the search
 * (clamped_search.h) finds at the target, the STABLE one nearest in base wrench to where the rod was (the one it
 * snapped to at the fold, else the one left behind). With no quasi-static path at all (sol not ok and no `last`:
 * nothing to continue from the unloaded or straight rod), the STABLE one of least potential (elastic energy, minus
 * F . r(L) for a cantilever) that the search finds at the target, said in the note (snapped stays false). On a
 * snap, sol->selected and sol->status are replaced. @p was_stable (the followed equilibrium was STABLE at the
 * previous load) words the note ("lost stability" rather than "is unstable"). Nothing stable found: sol unchanged,
 * the note says why. @p search: the budget of every search it runs (that of the snap's fallback too).
 */
SettledRod settleClamped(const Rod& rod, ClampedSolution* sol, const ClampedTarget& target, bool was_stable = false,
                         const ClampedSearchOptions& search = ClampedSearchOptions());

}  // namespace helix_rod::core
