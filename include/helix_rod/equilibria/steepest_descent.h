/**
 * @file steepest_descent.h
 * @brief The paper's method: steepest descent on the integral constants (a, l, m, p) of a helix
 *        (physics.md §6), as an alternative to the closed-form solvers of helix.h. ROS-free: Eigen only.
 *
 * The paper's four equations for a helix of radius R and signed tip angle beta (theta0 = |beta|,
 * chi = sign(beta), g0 = cos(theta0), sigma = sin(beta)), with the zeta axis = k:
 *   (E1)  R = (2/|p|) sqrt(a - p g0),            used as  (a - p g0) - (p R / 2)^2 = 0
 *   (E2)  psi' = l/2 - (a l - m p)/(2 (a - p g0)) = sigma / R,   used as  p R (m - l g0) - 2 (a - p g0) sigma = 0
 *   (E3)  f(g0)  = (a - p g0)(1 - g0^2) - (m - l g0)^2 = 0
 *   (E4)  f'(g0) = -p (1 - g0^2) - 2 g0 (a - p g0) + 2 l (m - l g0) = 0
 * (E2 carries the sign chi: f and f' only see g0 = cos(theta0).)
 *
 * Rank deficiency (physics.md §6): for given R and beta the Jacobian of (E1..E4) with respect to (a, l, m, p)
 * has rank 3 (E3 follows from E1 and E2): the one-parameter family left over is the load scale (a helix of given
 * geometry is held by a family of wrenches, A w^2 - M_par w + F cos(theta) = 0 with F free). Descending on all
 * four converges to whichever member the start leads to. Here the missing parameter is fixed explicitly:
 *
 *   p = 2F/A is HELD, always, at the value given by the load's force (the force is the datum every problem below
 *   knows exactly, and it is what the paper varies in its simulation, "with the external force change").
 *
 * Every other constant the load gives directly is held too (it is data, not an unknown); the descent runs on the
 * rest plus the unknown angle:
 *   - wrench problem (physics.md §4): held p = 2F/A, l = M_par/A, and R = |M_perp|/F; descent on (a, m, beta)
 *     (as (Q, D, beta), below); residuals E1, E2, E3, E4 (4 equations, 3 unknowns, consistent). E4 at these constants is h(beta) = 0.
 *   - axial problem (physics.md §5): held p = 2F/A, l = M_par/A, m = M3/A; descent on (a, theta0) (as (Q, theta0));
 *     residuals E3, E4; then R = sin^3(theta0)/|l - m g0| and chi = sign(l - m g0) (physics.md §5).
 *   - geometry problem (the paper's own, physics.md §6): given R, beta and the force, held p = 2F/A; descent on
 *     (a, l, m) (as (Q, l, D)); residuals E1..E4 (rank 3 in 3 unknowns: unique).
 *
 * Method: steepest descent on the least-squares objective 0.5 sum_i (E_i / W_i)^2. Scaling, which decides whether
 * steepest descent converges in 1e2 or 1e8 iterations:
 *  - everything is dimensionless (lengths in R for the wrench and geometry problems, in A/|M| for the axial one);
 *  - the free a and m are represented by the shifted constants Q = a - p g0 and D = m - l g0 (the combinations the
 *    paper's formulas are made of; a = Q + p g0, m = D + l g0 are recovered at the end). In (a, m) the objective's
 *    valley is curved and thin (a ~ p g0, m ~ l g0 to O(p) when F R^2 << A): condition numbers 2e2..2e4 of the
 *    scaled Jacobian on the test loads, against about 10 in (Q, D);
 *  - W_i is the magnitude of E_i's terms at the helix of the load with the current angle (Q = p^2/4, D = p sigma/2;
 *    |sigma| bounded below by 0.1 in E2, E3), a function of the angle only, held fixed within a line search.
 *    (Weights from the current iterate's own terms make the objective scale invariant as Q, D, sigma -> 0 and the
 *    descent then drifts into that degenerate point.)
 * The direction is the gradient scaled by the inverse squared column norms of the weighted Jacobian (diagonal,
 * Jacobi scaling: a steepest-descent direction in scaled variables, no Newton step); the line search starts at the
 * minimiser of the local quadratic model along it (the Cauchy step) and backtracks by halving to the Armijo
 * condition. Converged when max_i |E_i| / max(sum of |terms of E_i|, W_i) <= tolerance. Stops unconverged at
 * max_iterations, at a stalled line search, or when the objective falls by less than 0.1 % over 1000 iterations
 * (no equilibrium near the start). The rate is linear (set by the squared condition number): on the test loads
 * 18 to 1300 iterations (wrench, from a near start), 6 to 24 (axial), 100 to 140 (geometry); every branch without
 * a start (test SteepestDescentBranches, 136 loads): 71 to 18547 a branch, median 273, 1895 a load on average.
 * Near a fold (h(beta) = h'(beta) = 0) far more: 5e3 to 3.5e4 a load at 3 % to 20 % of the fold force (fold
 * measure 0.06 to 0.5); at 1 % and closer (fold measure <= 0.05) the descent stalls short of its tolerance (a
 * fold-measure 4e-2 case does not converge in 1e5). Near-straight loads with p R^2 = 2 F R^2 / A ~ 1e-5 (R << L)
 * stall at their rounding floor, equation residual ~2e-12 > the default tolerance 1e-13 (the angle is right to
 * 1e-12 there).
 *
 * Which branch: the descent converges to whichever equilibrium its start leads to; pass a start (e.g. the branch
 * of the previous load) to follow a branch. Without a start, the wrench problem finds EVERY branch
 * (steepestDescentWrenchBranches): one descent per bracket of the direct solver's root isolation (wrenchBrackets:
 * intervals of the angle that each hold one root of h, not the roots themselves), started inside the bracket at
 * constants consistent with the angle (E1, E2 exact), restarted at other points of the bracket when it lands
 * elsewhere; the converged results are merged as the direct solver merges roots, and selectBranch's default rule
 * picks the answer, so the method never changes which equilibrium is answered (issue 11). Axial: the best of 32
 * theta0 in (0, pi) (E3 exact; the axial problem has one helix); geometry: constants consistent with the given R,
 * beta at l = 0.
 *
 * Straight rods: a torque parallel to the force (M_perp = 0) gives the straight rods t = -k, +k (k along F)
 * directly, with 0 iterations: there is nothing to descend on, every equation holds exactly there (R = 0,
 * sin(beta) = 0, a - p g0 = 0, m = l g0, g0 = +-1: E1..E4 are 0 identically).
 * The pure couple (F L <= 1e-15 |M|, solveWrench's threshold) is not handled (converged = false, a message), because
 * the wrench problem's own variables do not exist there: its axis is k = F/|F| (undefined for F = 0), its length
 * unit the radius R = |M_perp|/F (infinite), and its held constant p = 2F/A = 0 removes R from E1 (a - p g0 = (p R/2)^2
 * reads a = 0 for every R), so no set of (a, l, m, p, beta) of the paper's helix equations describes the answer. That
 * answer, the straight rods along M, is the limit F -> 0 at fixed M of solveWrench's helices (physics.md §4), not
 * a root of E1..E4; copying it here would be the closed form under another name.
 *
 * Result branch: built here from the converged constants and angle (helix.h has no public builder), with the same
 * fields and conventions as solveWrench / solveAxial; its a, l, m, p are the descent's converged values, M3 = m A,
 * u3 = M3/C. Failures (NaN input, invalid rod, max_iterations reached, a stalled line search) give
 * converged = false with a message; every number stays finite.
 */
#pragma once

#include <string>
#include <vector>

#include "helix_rod/equilibria/elliptic.h"
#include "helix_rod/equilibria/helix.h"

namespace helix_rod::core {

/// Controls of the descent.
struct SteepestDescentOptions {
  double tolerance = 1e-13;     ///< converged when max_i |E_i| / max(sum of |terms| of E_i, W_i) <= tolerance
  int max_iterations = 100000;  ///< descent steps (each: one gradient, one line search)
  double armijo = 1e-4;         ///< sufficient-decrease constant of the backtracking line search
  int max_backtracks = 60;      ///< halvings of the step before the line search is declared stalled
  bool record_history = false;  ///< keep the objective after every iteration (SteepestDescentResult::history)
};

/// A starting point. The held constants (see the file comment) are ignored: the load fixes them.
struct DescentStart {
  double beta = 0.0;  ///< signed tip angle [rad] (axial: only |beta| is used; geometry: ignored)
  /// Starting a, l, m, p [1/m^2, 1/m, 1/m, 1/m^2]; used only when has_constants, else the free constants are
  /// made consistent with beta (wrench: E1, E2 exact; axial: E3 exact; geometry: E1, E2 exact at l = 0).
  /// They are carried over as the shifted constants a - p g0 and m - l g0 (g0 = cos(beta), with the start's own
  /// p and l), so the start of a neighbouring load (continuation) is a near start.
  EllipticConstants constants;
  bool has_constants = false;
  /// Start at a branch: its beta and its a, l, m, p.
  static DescentStart fromBranch(const HelixBranch& b) {
    DescentStart s;
    s.beta = b.beta;
    s.constants = constantsOf(b);
    s.has_constants = true;
    return s;
  }
};

/// Outcome of a descent.
struct SteepestDescentResult {
  bool converged = false;
  std::string message;         ///< why not converged; when converged empty, or a note (straight rod)
  int iterations = 0;          ///< descent steps taken
  double objective = 0.0;      ///< final 0.5 sum (E_i / W_i)^2 (dimensionless)
  double equation_residual = 0.0;  ///< final convergence measure (SteepestDescentOptions::tolerance)
  EllipticConstants constants;     ///< final a, l, m, p [SI]
  double beta = 0.0;               ///< final signed tip angle [rad]
  /// The helix of the final iterate (also when not converged, then status NO_EQUILIBRIUM, so it is not used by
  /// mistake); fields as in helix.h. Only meaningful when converged.
  HelixBranch branch;
  double solve_time = 0.0;          ///< wall time [s]
  std::vector<double> history;      ///< objective after each iteration (options.record_history)
  /// Every descent step of the call: equal to `iterations` with a start; without one (every branch searched,
  /// steepestDescentWrenchBranches), the steps of all the descents, of which `iterations` are the answer's own.
  int total_iterations = 0;
  /// The branch as a one-branch Solution (or an empty one with the message), to be used like solveWrench's.
  Solution solution() const;
};

/// Every branch of a tip wrench by the paper's steepest descent (see the file comment, "Which branch").
struct SteepestDescentBranches {
  /// The converged branches, ascending beta (the straight rods t = -k, +k for STRAIGHT); status OK, STRAIGHT,
  /// NO_EQUILIBRIUM (no descent converged), PURE_COUPLE without branches (not handled, see the file comment) or
  /// INVALID_INPUT; message: why, or which brackets yielded no branch.
  Solution solution;
  std::vector<SteepestDescentResult> results;  ///< the descent of each branch (parallel to solution.branches)
  int total_iterations = 0;  ///< descent steps over every start
  int starts = 0;            ///< descents run (one per bracket, more where a start led elsewhere)
  int brackets = 0;          ///< brackets of the direct solver's root isolation
  int missing = 0;           ///< brackets in which no start converged to a branch
  bool missing_tension = false;  ///< one of those holds a tension branch
  /// The default rule of selectBranch is sure to pick from solution what it picks from solveWrench's: no bracket
  /// is missing, or only compression ones while a tension branch was found.
  bool selectionReliable() const;
};

/// Every branch of the wrench problem (physics.md §4) by steepest descent, one descent per bracket of the direct
/// solver's root isolation (wrenchBrackets), started inside it; see the file comment.
SteepestDescentBranches steepestDescentWrenchBranches(const Rod& rod, const Vec3& force, const Vec3& torque,
                                                      const SteepestDescentOptions& options = SteepestDescentOptions());

/**
 * @brief Wrench problem (physics.md §4) by steepest descent: the helix held by tip force @p force and torque
 * @p torque (about the tip, base frame). With @p start: the branch the start leads to. Without: every branch
 * (steepestDescentWrenchBranches) and the one selectBranch's default rule picks, as solveWrench + selectBranch;
 * converged = false when a branch the rule needs was not found (SteepestDescentBranches::selectionReliable).
 * A torque parallel to the force (M_perp = 0) gives the straight rod directly (0 iterations, converged; with a
 * start the branch t = +k or -k nearest to it); the pure couple (F = 0) is not handled: converged = false (see the
 * file comment for why).
 */
SteepestDescentResult steepestDescentWrench(const Rod& rod, const Vec3& force, const Vec3& torque,
                                            const DescentStart* start = nullptr,
                                            const SteepestDescentOptions& options = SteepestDescentOptions());

/**
 * @brief Axial problem (physics.md §5) by steepest descent: axis +z, tip e_psi = +x, as solveAxial.
 * @param axial_force F signed along the axis [N]; @param axial_moment M_par [N m]; @param twist_moment M3 [N m].
 * M_par = M3 = 0 gives the straight rod directly. F = 0 is refused (converged = false, use solveAxial), measured:
 * with p = 0 held, Q(g) = -(M_par - M3 g)(M3 - M_par g) has the two roots g = M3/M_par and M_par/M3, and the
 * objective in (a - p g0, theta0) has a zero at both; for |M3| > |M_par| the descent converges to the one with
 * a - p g0 = 0 (R = 4e12 m on the paper rod instead of the straight rod solveAxial returns), and for
 * |M_par| > |M3| it reaches solveAxial's angle (to 1e-12) but stalls at an equation residual of 1e-8 to 3e-7 (the
 * weights of E3, E4 scale with p).
 */
SteepestDescentResult steepestDescentAxial(const Rod& rod, double axial_force, double axial_moment,
                                           double twist_moment, const DescentStart* start = nullptr,
                                           const SteepestDescentOptions& options = SteepestDescentOptions());

/**
 * @brief The paper's own problem (physics.md §6): the constants of the helix of radius @p radius > 0 and signed
 * tip angle @p beta (theta0 = |beta|, in (0, pi)) under axial force @p axial_force != 0 (p = 2F/A held), axis +z,
 * tip e_psi = +x. The branch's M_par = l A and M3 = m A are then the moments that hold this helix.
 */
SteepestDescentResult steepestDescentGeometry(const Rod& rod, double radius, double beta, double axial_force,
                                              const DescentStart* start = nullptr,
                                              const SteepestDescentOptions& options = SteepestDescentOptions());

/// The paper's four equations (E1..E4 of the file comment) at constants @p c, radius @p R, signed angle @p beta.
struct PaperEquations {
  double e1 = 0.0, e2 = 0.0, e3 = 0.0, e4 = 0.0;  ///< residuals, each [1/m^2]
  double s1 = 0.0, s2 = 0.0, s3 = 0.0, s4 = 0.0;  ///< sum of |terms| of each, expanded in a, l, m, p [1/m^2]
};
PaperEquations paperEquations(const EllipticConstants& c, double R, double beta);

}  // namespace helix_rod::core
