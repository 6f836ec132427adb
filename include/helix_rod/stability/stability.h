/**
 * @file stability.h
 * @brief Which equilibrium a real rod shows: the exact second-variation (conjugate-point) stability test of a
 * static, isotropic Kirchhoff rod (docs/stability_of_equilibria.md). ROS-free: Eigen + GSL.
 *
 * Input: the rod (stiffnesses A, C and length L) and the equilibrium's state at the base s = 0 (state.h
 * CosseratState: position r, material frame D = [d1 d2 d3], internal force n, internal moment m(0) about r(0);
 * physics.md §2, §10). The equilibrium along s is either integrated (the nonlinear Kirchhoff equations together
 * with their linearisation, GSL rk8pd) or, when a StateEvaluator is given, taken from it (a closed form).
 * Helices and straight rods (recognised from the base state) have constant coefficients in a frame turning about
 * the helix axis: their linearised equations are propagated exactly by a matrix exponential.
 *
 * Two boundary problems:
 *  - BOTH_CLAMPED: base and tip pose held (CLAMPED_POSE; a free-base helix branch read as "held at the base and
 *    tip poses where the solution puts it"). Bretl & McCarthy (IJRR 2014): with J(s) = d(pose at s)/d(base
 *    wrench), the equilibrium is stable iff det J(s) != 0 for all s in (0, L] (no conjugate point).
 *    A straight rod with its tip at distance L (n and m along the tangent) is degenerate (the axial force is
 *    indeterminate, det J = 0 everywhere): it gets the verdict of the reduced problem (axial force held, tip free
 *    to slide along the axis: J restricted to the transverse position and the rotation), said in the note.
 *  - CANTILEVER: base clamped, tip free under a dead (fixed in space) force n. Jacobi test with the natural
 *    boundary condition at the free tip: Jacobi fields start at the tip with dn = 0 and the tip-moment rate of the
 *    load model, are continued towards the base, and the equilibrium is stable iff no sub-rod [sigma, L] with
 *    sigma in [0, L) carries a field with d(rotation)(sigma) = 0. A tip moment fixed in space is not conservative
 *    for finite rotations: see TipMomentModel.
 *
 * Verdict (StabilityVerdict): Stability, the first conjugate point, a dimensionless margin, a note and the
 * critical mode. Lengths are measured from the clamped base (both ends) or from the free tip (cantilever): in
 * both cases "l* = length of the shortest sub-rod that is neutrally stable".
 */
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "helix_rod/equilibria/helix.h"
#include "helix_rod/equilibria/state.h"

namespace helix_rod::core {

/// Same numbering as RodConfiguration.msg (STABILITY_UNKNOWN = 0, STABILITY_STABLE = 1, STABILITY_UNSTABLE = 2).
enum class Stability : std::uint8_t {
  UNKNOWN = 0,   ///< no verdict (see the note): invalid input, a non-conservative load model, a failed integration
  STABLE = 1,    ///< strict local minimum of the energy: no conjugate point in (0, L]
  UNSTABLE = 2,  ///< a conjugate point in (0, L]: not a local minimum (or a neutral one at exactly L)
};

/// "UNKNOWN", "STABLE", "UNSTABLE".
const char* toString(Stability s);

/// Which boundary problem the test answers.
enum class StabilityBoundary : std::uint8_t {
  BOTH_CLAMPED = 0,  ///< base and tip pose held
  CANTILEVER = 1,    ///< base clamped, tip free under a dead force (and a tip moment, see TipMomentModel)
};

/// "BOTH_CLAMPED", "CANTILEVER".
const char* toString(StabilityBoundary b);

/**
 * @brief How a cantilever's tip moment M = m(L) is applied.
 *
 * A moment fixed in space does work M . dphi on a spin dphi of the tip, which is not exact on SO(3): the load is
 * not conservative, the energy criterion does not apply. The conservative model used by default is the
 * semi-tangential moment (Ziegler; Argyris et al. 1979): under a small rotation dphi of the tip frame the applied
 * moment becomes M + (1/2) dphi x M. Equivalently its potential is V(R) = -M . theta(R), theta the rotation vector
 * of the tip frame R relative to its equilibrium attitude. It is exactly the moment for which the linearised tip
 * condition is the natural (self-adjoint) one, dmu(L) = 0 with the canonical momentum dmu = dm - (1/2) dphi x m.
 * Without a tip moment every model is the same (dm(L) = 0).
 */
enum class TipMomentModel : std::uint8_t {
  SEMI_TANGENTIAL = 0,  ///< conservative, dm(L) = (1/2) dphi(L) x m(L)  (default)
  DEAD = 1,             ///< fixed in space: not conservative; a nonzero tip moment gives UNKNOWN with that reason
};

/// Settings of the test (defaults are what the node uses).
struct StabilityOptions {
  /// The solution is continued to horizon * L (beyond the tip for both ends, beyond the base for a cantilever) to
  /// find the first conjugate point l*_1 for the margin; in [1, 10]. 1 = no continuation (margin capped at 0).
  double horizon = 2.0;
  TipMomentModel tip_moment = TipMomentModel::SEMI_TANGENTIAL;  ///< cantilever only
  double tolerance = 1e-10;       ///< integrated path: GSL rk8pd absolute = relative tolerance on the scaled state
  std::size_t mode_samples = 0;   ///< > 1: sample the critical mode at this many arc lengths on [0, L]
  /// Use the matrix-exponential propagator for helices and straight rods (false: integrate them like any other
  /// equilibrium; for cross-checks and benchmarks).
  bool closed_form = true;
  /// Clamped charts held at both ends (clampedStability): scan the chart's own derivative J(s) (ClampedJacobian, no
  /// integration; 1.9 x faster, 3.6 x fewer instructions); false: integrate the Jacobi equations along the chart
  /// (rk8pd, the path before; for cross-checks). Charts of constant coefficients use the matrix exponential either
  /// way, and near a degenerate form of the chart the integrated path is taken (ClampedJacobian::displaced()).
  bool chart_derivative = true;
  /// The same for clamped cantilevers (the tip-side fields from the chart's derivative). Off by default: measured
  /// slower than the integrated path (52-66 us against 30-53 us in one run, docs/stability_of_equilibria.md: a dual
  /// evaluation costs ~5 chart evaluations and the cantilever's scan is short); true for cross-checks.
  bool chart_derivative_cantilever = false;
  /// Scales the sample spacing of the scan (default 1: at most 1/4 L and 1 / |rates|, see the doc); smaller is
  /// finer and slower (cross-checks), in [0.01, 1].
  double spacing = 1.0;
};

/**
 * @brief The null direction at the first conjugate point (of the solution continued to the horizon), so that a
 * "snap" step can perturb an equilibrium along the direction in which it loses (or has lost) stability.
 *
 * Both ends: a variation (dn, dm(0)) of the base wrench whose Jacobi field returns to the unperturbed pose at s*:
 * (dr, dphi)(s*) = 0. Cantilever: the Jacobi field with the load's tip condition that vanishes in rotation at
 * sigma* = L - l* (and, choosing its free translation, in position there). Scale: unit norm in the scaled
 * variables (dn L^2/A, dm L/A; dphi in rad).
 */
struct CriticalMode {
  bool found = false;          ///< a conjugate point within the horizon
  double arc_length = 0.0;     ///< s of the conjugate point [m] (both ends: s*; cantilever: sigma* = L - l*)
  Eigen::Matrix<double, 6, 1> base_wrench = Eigen::Matrix<double, 6, 1>::Zero();  ///< both ends: (dn [N], dm(0) [N m])
  Vec3 tip_rotation = Vec3::Zero();  ///< cantilever: dphi(L) [rad], base-frame components
  /// Sampled field (mode_samples > 1): s_i uniform on [0, L]; dr [m] and dphi [rad] in base-frame components,
  /// scaled so that max_i max(|dr_i|/L, |dphi_i|) = 1; zero on the part of the rod the mode does not reach
  /// (beyond s* for both ends, before sigma* for a cantilever), so it satisfies the rod's boundary conditions.
  std::vector<double> s;
  std::vector<Vec3> dr;
  std::vector<Vec3> dphi;
};

/// The answer of the test.
struct StabilityVerdict {
  Stability stability = Stability::UNKNOWN;
  StabilityBoundary boundary = StabilityBoundary::BOTH_CLAMPED;
  /// l*/L of the first conjugate point in (0, L] (RodConfiguration.conjugate_point); 0 when there is none.
  /// Both ends: l* = s*, from the base. Cantilever: l* = L - sigma*, measured from the free tip.
  double conjugate_point = 0.0;
  /// l*_1/L of the first conjugate point of the solution continued to the horizon; 0 when none within it.
  double critical_length = 0.0;
  /**
   * Dimensionless margin (RodConfiguration.stability_margin): min(l*_1/L, horizon) - 1, in (-1, horizon - 1].
   * > 0 stable (the rod could be l*_1/L times as long before losing stability), < 0 unstable, horizon - 1 when no
   * conjugate point appears within the horizon. A ratio of lengths of the same dimensionless problem, so it reads
   * the same for a micro wire and a steel bar under the same dimensionless load.
   */
  double margin = 0.0;
  std::string note;            ///< which test and path, or why UNKNOWN
  bool reduced = false;        ///< straight rod held at distance L: verdict of the reduced problem
  bool closed_form = false;    ///< constant coefficients (helix / straight): matrix-exponential propagator
  /// Tested along the equilibrium's exact state: a caller-supplied StateEvaluator integrated, or the clamped chart's
  /// own derivative (chart).
  bool evaluator = false;
  bool chart = false;          ///< scanned on the clamped chart's own derivative (StabilityOptions::chart_derivative)
  CriticalMode mode;           ///< the critical mode (found = false when no conjugate point within the horizon)
  int steps = 0;               ///< propagation steps (exponential steps or accepted ODE steps)
};

/**
 * @brief The exact equilibrium state at arc length s (r, D = [d1 d2 d3], n, m about r(s)), for s in
 * [-(horizon - 1) L, horizon L] (the closed forms are valid at any s). Only d3 and m are used as coefficients
 * (isotropy); n must be the base's. A closed-form solution (elliptic.h / clamped solver) supplies it so that the
 * coefficients of the linearised equations do not drift (see stability_of_equilibria.md, "Plugging in a closed
 * form").
 */
using StateEvaluator = std::function<CosseratState(double s)>;

/**
 * @brief The stability test of the equilibrium with base state @p base (at s = 0) of @p rod.
 * @param exact optional exact state along s (empty: the nonlinear equations are integrated from @p base)
 * Helices and straight rods use the constant-coefficient propagator whatever @p exact is.
 */
StabilityVerdict equilibriumStability(const Rod& rod, const CosseratState& base, StabilityBoundary boundary,
                                      const StabilityOptions& opt = StabilityOptions(),
                                      const StateEvaluator& exact = StateEvaluator());

/// Both ends clamped (equilibriumStability with BOTH_CLAMPED).
StabilityVerdict bothClampedStability(const Rod& rod, const CosseratState& base,
                                      const StabilityOptions& opt = StabilityOptions(),
                                      const StateEvaluator& exact = StateEvaluator());

/// Cantilever under its dead tip force (equilibriumStability with CANTILEVER).
StabilityVerdict cantileverStability(const Rod& rod, const CosseratState& base,
                                     const StabilityOptions& opt = StabilityOptions(),
                                     const StateEvaluator& exact = StateEvaluator());

/**
 * @brief A helix branch (helix.h) held at the base and tip poses where the solution puts it (default), or, with
 * CANTILEVER, clamped at its base pose under its tip wrench (dead force, moment per opt.tip_moment).
 * Straight (STRAIGHT, PURE_COUPLE) branches are straight rods at distance L: reduced problem for both ends.
 */
StabilityVerdict helixStability(const Rod& rod, const HelixBranch& branch,
                                const StabilityOptions& opt = StabilityOptions(),
                                StabilityBoundary boundary = StabilityBoundary::BOTH_CLAMPED);

/// The branch's state at its base s = 0: r(0), D(0) = [normal, binormal, tangent], n = F_vec, m(0).
CosseratState helixBaseState(const HelixBranch& branch);

/// The branch's exact state at any s (closed form), D = [normal, binormal, tangent] (the Frenet frame; the
/// material frame differs by a rotation about d3, which does not matter for an isotropic rod's stability).
StateEvaluator helixEvaluator(const HelixBranch& branch);

/// Empty if @p st is a valid state (finite, D orthonormal and right-handed to 1e-9), else why not.
std::string stateError(const CosseratState& st);

}  // namespace helix_rod::core
