/**
 * @file clamped.h
 * @brief The clamped rod (issue 9): the paper's closed form held to real end constraints. ROS-free (Eigen + GSL).
 *
 * ## Conventions (physics.md §10)
 * The base is clamped at the origin of the base frame, where the rod's material frame is the base frame:
 * tangent d3 = +x, d1 = +y, d2 = +z. Unloaded: r(s) = s x, tip pose ((L, 0, 0), identity). Every pose orientation
 * here is the **material frame** as a quaternion with x = d3 (tangent), y = d1, z = d2, so the twist is part of
 * the answer; CosseratState::D has the columns d1, d2, d3. The force n is constant (no distributed load); the
 * base wrench is (n, m(0)): the force and the moment about the base point that the rod beyond s = 0 exerts on
 * [0, s] at s = 0, i.e. what the clamp holds (the load on the clamp is its negative), in base-frame components.
 * Along the rod m(s) = m(0) - r(s) x n; at the tip (n, m(L)) is the load on the tip (torque about the tip).
 *
 * ## The chart (BASE_WRENCH): clampedRod
 * A base wrench fixes the whole rod in closed form, evaluable at any s (cheap: a few microseconds per point,
 * everything that does not depend on s precomputed). With k = n/|n| (the wrench's central axis):
 * p = 2|n|/A > 0, l = m(0).k/A (constant), m = m(0).d3/A (constant), a = |m_perp|^2/A^2 + p cos(theta(0)),
 * theta(0) = angle(d3(0), k). The orbit of g = cos(theta) through g0 = k.x with slope g'(0) = m(0).(x X k)/A is
 * found by prepareEllipticThrough (elliptic.h), every root relative to the nearest of g0, -1, +1, and the base's
 * phase u0 on it (elliptic.h's own base is the turning point g1): sn^2(u0) = (g0 - g1)/(g2 - g1), sign(u0) =
 * sign(g'(0)). The elliptic frame's evaluation at u0 + lambda s is then carried to the clamp by one rigid rotation
 * G (e_z -> k, and the base's tangent and perpendicular moment onto x and m_perp(0), least squares in the plane
 * perpendicular to k, so it stays determined when either is tiny) and one constant spin about d3 (an isotropic
 * rod's symmetry), which together are the relative rotation:
 *   r(s) = G (r_e(u0 + lambda s) - r_e(u0)),  Q(s) = G Q_e(u0 + lambda s) Q_e(u0)^-1 G^-1,
 * so Q(0) = identity and r(0) = 0 hold exactly. The displacement uses ellipticDisplacement's form, exact to
 * rounding as the axis recedes (p -> 0), and n, m(s) = m(0) - r(s) x n exactly.
 *
 * Forms and degenerate cases (each tested in test_clamped_chart.cpp against the Cosserat integrator):
 *  - STRAIGHT: n and m(0) both along d3 (their y, z components exactly 0): r = s x, Q = Rx(u3 s), u3 = m.x/C.
 *  - COUPLE: |n| L^2/A <= kCoupleCut (1e-16): m is constant in space (m' = -d3 x n ~ 0) and
 *    D(s) = exp(s [m/A]x) D0 exp(s c3 [e3]x), c3 = (1/C - 1/A) m.d3, r(s) = s x + b (w x x) + c w x (w x x) with
 *    w = m/A, b = (1 - cos ws)/w^2, c = (ws - sin ws)/w^3 (series-stable as w s -> 0): a helix about m (an arc,
 *    or straight along x). The neglected force changes the shape by at most ~|n| L^3/A (1e-16 L).
 *  - ELLIPTIC otherwise, including: |n| tiny against |m|^2/A (p -> 0, measured in docs/clamped.md: the stable
 *    displacement and psi keep ~1e-15 L down to the COUPLE cut, while the absolute forms lose about a digit per
 *    decade of p: 1e-9 L at p L^2 ~ 1e-6, 6e-2 L at 1e-14; no blend is needed); the exact helix (g'(0) = 0 at a double root: k = 0, status OK); k -> 1 (the base near the
 *    saddle of a homoclinic orbit: the near-straight rod in tension); theta(0) near 0 or pi (n nearly along
 *    +-x); the planar rod (l = m = 0: through the axis and a pole, signed radius and half-angle, elliptic.h); the
 *    base on the axis (m(0) parallel to n, e.g. m(0) = 0).
 * An exponentially unstable orbit (tension, near the separatrix) amplifies every perturbation of the base wrench
 * by ~exp(lambda L): that is the conditioning of the problem (the Cosserat integrator shows the same), not of the
 * closed form.
 *
 * Input limits: non-finite values, an invalid rod, |n| L^2/A > 1e10 or |m(0)| L/A > 1e8 (beyond ~1e7 turns, where
 * double precision has no digits left for the phase) give ok = false, status INVALID_INPUT and a message.
 */
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "helix_rod/equilibria/elliptic.h"
#include "helix_rod/equilibria/helix.h"
#include "helix_rod/equilibria/state.h"
#include "helix_rod/geometry/centerline.h"

namespace helix_rod::core {

/// Which closed form a clamped rod uses (see the file comment).
enum class ClampedForm : std::uint8_t { STRAIGHT = 0, COUPLE = 1, ELLIPTIC = 2 };

/// Below this |n| L^2/A the force is neglected in the shape (COUPLE form).
constexpr double kCoupleCut = 1e-16;

/// An ELLIPTIC chart with k^2 at most this is reported as a helix (status OK): base wrenches carry rounding, so a
/// helix's own base wrench comes back with k^2 ~ 1e-17 .. 1e-15 (theta constant to that relative amount).
constexpr double kHelixK2 = 1e-12;

struct ClampedSegment;

/**
 * @brief The clamped rod defined by one base wrench (the BASE_WRENCH chart), ready to evaluate at any s.
 * Built by clampedRod; all fields are finite (zeros) when ok is false.
 *
 * **Segmented** (segments set; built by segmentedClampedRod): under a tension T the chart's sensitivity to its
 * base wrench grows like exp(L sqrt(T/A)), so beyond ~300 A/L^2 one chart's rounding alone moves its tip by more
 * than 1e-9 L (2 L at 3000). Such a rod is a chain of K charts, each a rod of length L/K started at its own pose (found by the
 * multiple shooting, segments meeting to ~1e-13) with the local wrench (n, m(s_k) = m(0) - r(s_k) x n). The
 * fields above are then the base-wrench chart's (n, m(0), the paper's constants, roots and k^2 are intrinsic and
 * exact); clampedPose, clampedState, sampleClamped, clampedEnergy, clampedMaxCurvature and clampedSampleCount
 * evaluate the segments; the internals (curve, u0, ...) are the single chart's and must not be used for its shape.
 * ClampedJacobian refuses a segmented chart (its derivative would be the single chart's noise); the stability
 * verdicts integrate the Jacobi equations along clampedState instead.
 */
struct ClampedRod {
  bool ok = false;
  std::string message;                    ///< empty when ok, else why not
  Status status = Status::INVALID_INPUT;  ///< GENERAL, OK (an exact helix or COUPLE helix), STRAIGHT
  Rod rod;
  Vec3 base_force = Vec3::Zero();   ///< n [N], base frame
  Vec3 base_moment = Vec3::Zero();  ///< m(0) about the base point [N m], base frame
  ClampedForm form = ClampedForm::STRAIGHT;
  /// The paper's constants with zeta axis k (ELLIPTIC); for STRAIGHT and COUPLE: p = 0, l = |m(0)|/A (axis
  /// along m(0)), m = m(0).x/A, a = |m(0) x x|^2/A^2.
  EllipticConstants constants;
  Vec3 axis = Vec3::UnitX();                  ///< k = n/|n| (COUPLE: m(0)/|m(0)|; STRAIGHT: x)
  std::array<double, 3> roots{{0.0, 0.0, 0.0}};  ///< roots of f, ascending (ELLIPTIC)
  double k2 = 0.0;                            ///< modulus k^2 (ELLIPTIC)
  // Internal (ELLIPTIC): the curve, the base phase and the rotations to the clamp.
  EllipticCurve curve;
  double u0 = 0.0;              ///< phase of the base on the curve
  EllipticPhasePoint base_point;
  Quat to_base = Quat::Identity();      ///< G: elliptic frame -> base frame
  Quat frame_right = Quat::Identity();  ///< Q_e(u0)^-1 G^-1
  // Internal (COUPLE, STRAIGHT): w = m/A [1/m], c3 = (1/C - 1/A) m.x [1/m].
  Vec3 omega = Vec3::Zero();
  double c3 = 0.0;
  /// The segments of a segmented chart (see above), in order from the base; null for one base-wrench chart.
  std::shared_ptr<const std::vector<ClampedSegment>> segments;
  bool segmented() const { return segments != nullptr; }
};

/// One segment of a segmented chart: its own chart (a rod of length L/K, components in its start frame) from
/// arc length s0 on, started at `start` (base frame; orientation the material frame).
struct ClampedSegment {
  double s0 = 0.0;
  Pose start;
  ClampedRod chart;
};

/// The segmented chart of base wrench (@p base_force, @p base_moment) with segment start poses @p starts (K >= 2
/// equal segments; starts[0] the base: position 0, identity); not ok when a segment's chart cannot be built.
ClampedRod segmentedClampedRod(const Rod& rod, const Vec3& base_force, const Vec3& base_moment,
                               const std::vector<Pose>& starts);

/// The chart: the clamped rod of base wrench (@p base_force, @p base_moment) on @p rod (see the file comment).
ClampedRod clampedRod(const Rod& rod, const Vec3& base_force, const Vec3& base_moment);

/// Pose at arc length @p s (any real s): position r(s) and the material frame (x = d3, y = d1, z = d2).
Pose clampedPose(const ClampedRod& c, double s);

/// Full state at @p s: r, D (columns d1, d2, d3), n, m(s) = m(0) - r(s) x n (base frame).
CosseratState clampedState(const ClampedRod& c, double s);

/// @p n >= 2 samples uniform in arc length over [0, L]; orientation = material frame. @p out is reused.
void sampleClamped(const ClampedRod& c, std::size_t n, std::vector<CenterlineSample>* out);

/// Elastic energy over [0, L]: integral of (A |u_perp|^2 + C u3^2)/2, closed form [J].
double clampedEnergy(const ClampedRod& c);

/// Largest curvature over [0, L] [1/m] (kappa^2 = (a - p g) + l^2 - m^2 is largest where g is smallest).
double clampedMaxCurvature(const ClampedRod& c);

/// Samples needed so that the chord deviation of each segment is at most @p tolerance [m] (from the largest
/// curvature), clamped to [min_samples, max_samples].
std::size_t clampedSampleCount(const ClampedRod& c, double tolerance, std::size_t min_samples,
                               std::size_t max_samples);

// ---------------------------------------------------------------------------------------------------------------
// The chart's derivative (issue 17)
// ---------------------------------------------------------------------------------------------------------------

/**
 * @brief J(s) = d(pose at s)/d(base wrench) of a chart, exact to rounding, at any s: the Jacobi fields of Bretl &
 * McCarthy (IJRR 2014) that start at the clamp with no pose variation, i.e. the matrix whose determinant decides the
 * stability of a rod held at both ends, and the Newton matrix of CLAMPED_POSE (at s = L).
 *
 * Rows: dr(s) [m] (3), then dphi(s) [rad] (3), the spatial rotation vector of the frame's variation (dQ = [dphi]x Q);
 * columns: dn [N] (3), then dm(0) [N m] (3); base-frame components.
 *
 * How: ELLIPTIC charts are differentiated in forward mode, with dual numbers (value and six derivatives) through the
 * chart's own code (the same stable forms, branches and special functions, templated over the scalar), the roots of
 * the cubic getting their derivatives by the implicit function theorem on f's Taylor form at their anchor. Charts
 * of constant coefficients (STRAIGHT, COUPLE and the exact helix, k = 0: a perturbation splits the double root, which
 * the helix form cannot see) use the Jacobi equations' matrix exponential in the frame turning with them.
 * docs/clamped.md lists the accuracy measured against the Jacobi equations integrated along the chart and against
 * central differences, zone by zone.
 *
 * The s-independent part is computed once (about one dual chart build); at() costs about one dual evaluation.
 */
class ClampedJacobian {
 public:
  /// Not ok.
  ClampedJacobian() = default;
  /// The derivative of chart @p c (which must be ok). With @p allow_displaced false a chart near a degenerate form
  /// is refused (not ok, quickly: before the displaced charts are built).
  explicit ClampedJacobian(const ClampedRod& c, bool allow_displaced = true);
  /// Whether at() is available; else message() says why (and at() returns zeros).
  bool ok() const;
  /// Why not ok, else empty.
  const std::string& message() const;
  /// Constant coefficients (STRAIGHT, COUPLE, exact helix): the matrix exponential is used.
  bool constantCoefficients() const;
  /// Near a degenerate form: the extrapolation from displaced base wrenches is used (see the class comment).
  bool displaced() const;
  /// J(s) at any real s; @p pose (optional) the pose at s from the same computation; @p ok (optional) whether it
  /// could be evaluated (else zeros).
  Eigen::Matrix<double, 6, 6> at(double s, Pose* pose = nullptr, bool* ok = nullptr) const;

 private:
  struct Impl;
  std::shared_ptr<const Impl> impl_;
};

/// J(s) of chart @p c (ClampedJacobian(c).at(s)); zeros when the chart is not ok.
Eigen::Matrix<double, 6, 6> clampedJacobian(const ClampedRod& c, double s);

/**
 * @brief d m(L)/d m(0) at fixed n (CLAMPED_WRENCH's Newton matrix and the cantilever's tip problem):
 * m(L) = m(0) - r(L) x n, so d m(L)/d m(0) = I + [n]x dr(L)/dm(0). Zeros when the chart is not ok.
 */
Eigen::Matrix3d clampedTipMomentJacobian(const ClampedRod& c);

// ---------------------------------------------------------------------------------------------------------------
// The two boundary-value problems (CLAMPED_WRENCH, CLAMPED_POSE), solved over the chart
// ---------------------------------------------------------------------------------------------------------------

/**
 * @brief One equilibrium of a clamped rod, with everything the node and the stability analysis need: its chart
 * (rod: state, pose and samples at any s), base wrench, tip pose, energy, largest curvature, the paper's constants,
 * and how well it meets its boundary conditions.
 */
struct ClampedEquilibrium {
  Status status = Status::INVALID_INPUT;  ///< GENERAL, OK (exact helix), STRAIGHT; NO_EQUILIBRIUM/INVALID_INPUT
  std::string message;
  ClampedRod rod;                    ///< the chart of the base wrench
  Vec3 base_force = Vec3::Zero();    ///< n [N] (base frame)
  Vec3 base_moment = Vec3::Zero();   ///< m(0) [N m] (base frame)
  Pose tip_pose;                     ///< r(L) and the material frame at L
  Vec3 tip_moment = Vec3::Zero();    ///< m(L) about the tip [N m]
  double energy = 0.0;               ///< elastic energy [J]
  double max_curvature = 0.0;        ///< largest curvature over [0, L] [1/m]
  EllipticConstants constants;       ///< a, l, m, p (see ClampedRod::constants)
  std::array<double, 3> roots{{0.0, 0.0, 0.0}};
  double k2 = 0.0;
  /// Boundary-condition residual: |m(L) - M|/(|M| + |F| L) for a dead load; max(|r(L) - r_T|/L, angle(Q(L), Q_T)
  /// [rad]) for a held tip.
  double residual = 0.0;
  int iterations = 0;   ///< Newton iterations that produced it (all continuation steps)
  /// Jacobian of the scaled boundary residual with respect to the scaled unknowns at this equilibrium (3 x 3 for a
  /// dead load: m(0) L/A; 6 x 6 for a held tip: (n L^2/A, m(0) L/A)): exact, from the chart's derivative
  /// (jacobian_exact), or near a degenerate form of the chart by forward differences or their Broyden update along
  /// the last continuation step (an approximation to ~1e-6): the start of a warm continuation.
  Eigen::Matrix<double, 6, 6> jacobian = Eigen::Matrix<double, 6, 6>::Zero();
  bool has_jacobian = false;
  /// jacobian is exact (from the chart's derivative, ClampedJacobian), not a difference or Broyden approximation.
  bool jacobian_exact = false;
  int jacobian_size = 0;  ///< 3 (dead load) or 6 (held tip)
  /// One of a near-circle of equilibria that the search (clamped_search.h) found flat all around, or that a held
  /// tip's continuation reached without the circle's breaking ever rising above the residual's floor on the way
  /// (docs/clamped.md, "noise-level offsets"): the target's asymmetry breaks the circle below the residual's
  /// resolution, so its members cannot be told apart and its verdict (clampedStability) is that of one of a circle.
  bool unresolved_circle = false;
  bool ok() const { return status != Status::NO_EQUILIBRIUM && status != Status::INVALID_INPUT; }
};

/// Settings of the search for every equilibrium at one target (clamped_search.h; its defaults).
struct ClampedSearchOptions {
  int neighbours = 512;        ///< atlas samples looked at (nearest to the target; dead load: an eighth of it)
  /// Newton runs at most, held tip (320: 992 of 1000 random stable held-tip equilibria found, 160: 977, 640: 994, for
  /// about proportional query times; docs/clamped.md §7)
  int max_starts = 320;
  int max_starts_wrench = 24;  ///< Newton runs at most, dead load
  /// Newton iterations per run (20: 94-97 of 100 random held-tip equilibria found, 40: 98-99; docs/clamped.md §7)
  int max_iterations = 40;
  /// A Newton run stops early where it contracts onto a solution already found or stalls (src/core/equilibria/
  /// clamped_newton.h): 0.75 of the held-tip query's time, the same equilibria found (docs/clamped.md §7).
  bool early_exits = true;
  /// Threads of the Newton runs from the atlas's starts: 2 runs them in batches of 8 on the calling thread and a
  /// helper, 1 on the calling thread alone; the same equilibria either way (clamped_search.cpp, Basins::tryBatched).
  int threads = 2;
  /// When the atlas's starts give no STABLE equilibrium (held tip closer than L, or a dead load): the stable
  /// equilibria of neighbouring targets continued to this one (clamped_search.h). False inside that fallback.
  bool neighbour_fallback = true;
};

/// The range of a search budget (scaledSearch): the node's search_budget and SolveRod's search_budget.
constexpr double kMinSearchBudget = 0.25;
constexpr double kMaxSearchBudget = 16.0;

/**
 * @brief The search's budget scaled by @p budget: the Newton runs (held tip and dead load) are @p budget times the
 * defaults above, the atlas samples looked at too but never fewer than the default's (1: the defaults; 2: 1024
 * samples and 640 runs for a held tip). Recall on 1000 random stable held-tip equilibria (docs/clamped.md §7): 97.7 %
 * at 0.5, 99.2 % at 1, 99.4 % at 2, each query costing about the budget times as much (1.94x from 0.5 to 1, 3.9x to
 * 2). @p budget outside [kMinSearchBudget, kMaxSearchBudget] or not finite: clamped into it (not finite: 1; callers
 * validate it first and say so).
 */
ClampedSearchOptions scaledSearch(double budget);

/// Options of the clamped solvers.
struct ClampedOptions {
  bool find_others = true;   ///< also run the documented search for every other equilibrium (clamped_search.h)
  ClampedSearchOptions search;  ///< its settings
  int max_steps = 400;       ///< continuation steps (accepted and rejected)
  double min_step = 1e-7;    ///< smallest continuation step (fraction of the path)
  int max_iterations = 40;   ///< Newton iterations per solve from a start (search)
  double pose_start = 1e-3;  ///< CLAMPED_POSE: path fraction where the continuation starts (see solveClampedPose)
  /// Newton's Jacobians from the chart's derivative (ClampedJacobian) where the chart is regular; false: forward
  /// differences and Broyden updates only (the solver before it, for cross-checks and benchmarks).
  bool exact_jacobian = true;
  /// Where the exact Jacobian is not available (near a degenerate form of the chart, e.g. a planar rod), central
  /// differences instead of forward ones: accurate in the small singular directions of a stiff rod's Jacobian (the
  /// search's own Newton and its fallback's continuations use them; false keeps the continuation as it was tuned).
  bool central_differences = false;
  /// CLAMPED_POSE: a continuation that stalls under a high tension (|n| L^2/A >= 50, where the base-wrench chart's
  /// sensitivity exp(L sqrt(T/A)) makes it too ill-conditioned; tips near the reach with the end turned far) goes on
  /// by multiple shooting on 12 segments of the chart (src/core/equilibria/segmented_pose.h); false: it stops there
  /// (NO_EQUILIBRIUM, "stalls"), the solver before it. Not on a symmetric path (tip on the axis, a pure twist).
  bool multiple_shooting = true;
};

/// The answer to one clamped problem: the selected equilibrium and every other one the search found.
struct ClampedSolution {
  Status status = Status::INVALID_INPUT;  ///< the selected equilibrium's status, or why there is none
  std::string message;                    ///< how it was found, notes (bifurcation passed, exact-L pose), or errors
  ClampedEquilibrium selected;            ///< the continued equilibrium (status NO_EQUILIBRIUM: none)
  std::vector<ClampedEquilibrium> others; ///< every other equilibrium found (distinct from selected and each other)
  /// When the continuation stops at a fold (NO_EQUILIBRIUM): the last equilibrium reached on the path, at path
  /// fraction `stopped_at` (its own load or tip pose: last.base_force/last.tip_moment or last.tip_pose), where a
  /// quasi-static rod snaps (issue 10 finds the equilibrium it snaps to).
  ClampedEquilibrium last;
  double stopped_at = 1.0;
  /// NO_EQUILIBRIUM where the continuation stopped short of a fold: it stalled under a tension the base-wrench chart
  /// cannot resolve (ClampedOptions::multiple_shooting) and neither the segments nor its own small steps got
  /// through before its step budget ran out; not where steps below min_step fail.
  bool stalled = false;
  /// The multiple shooting reached the target, but neither one base-wrench chart (its tip off by more than 1e-9: a
  /// tension beyond ~300 A/L^2) nor the segmented chart of its segments (segmentedClampedRod, what answers there)
  /// meets it within 1e-9; the message says so. Not seen in the measured sets (docs/clamped.md §7).
  bool beyond_chart = false;
  int steps = 0;           ///< continuation steps accepted
  int rejected = 0;        ///< continuation steps rejected (halved)
  long evaluations = 0;    ///< chart evaluations (closed-form residuals)
  double solve_time = 0.0; ///< wall time [s]
  bool ok() const { return selected.ok(); }
};

/// The equilibrium chart @p c defines at its ends (BASE_WRENCH; no boundary-value problem solved): status, base
/// wrench, tip pose and moment m(L) = m(0) - r(L) x n, energy, largest curvature, constants, roots, k^2; residual,
/// iterations and jacobian 0.
ClampedEquilibrium clampedEquilibrium(const ClampedRod& c);

/**
 * @brief CLAMPED_WRENCH, cold: the cantilever under a dead tip load @p force, @p torque (about the tip, fixed in
 * space, base-frame components). Unknown m(0) (3 numbers), m(L) = M, n = F.
 *
 * Selected: continuation from the unloaded rod (m(0) = 0) along the load ray lambda (F, M), lambda 0 -> 1. Each
 * step: tangent predictor (dx/dlambda = -J^-1 dR/dlambda, J by forward differences), Broyden corrector on the
 * closed form, falling back to full Newton; the unknowns are scaled by A/L (residual likewise). A step is accepted
 * when it converges within a few iterations, moves the unknowns by a bounded amount and keeps the sign of det J,
 * unless it passes smoothly (corrector next to the predictor: a bifurcation crossed, said in the message);
 * otherwise it is quartered. When the step falls below min_step the path has reached a fold (the quasi-static rod
 * snaps there): NO_EQUILIBRIUM, with lambda and the reason.
 *
 * Others (find_others): the search of clamped_search.h (opt.search), then damped Newton at the full load from:
 * m(0) = 0 (the naive start), the straight rod's moment M + L x X F, the base moment of every helix of
 * solveWrench(F, M) clamped at its base pose, and that moment plus +-2 pi A/L about y and z (one more loop) and about
 * x (one more twist); converged solutions distinct (|dm(0)| L/A > 1e-6) from the selected one and from each other.
 *
 * INVALID_INPUT for NaN/Inf, an invalid rod, or loads beyond |F| L^2/A <= 1e8, |M| L/A <= 1e6.
 */
ClampedSolution solveClampedWrench(const Rod& rod, const Vec3& force, const Vec3& torque,
                                   const ClampedOptions& opt = ClampedOptions());

/**
 * @brief CLAMPED_WRENCH, warm: from @p previous (an equilibrium under its own tip load, previous.base_force and
 * previous.tip_moment) along the straight load path to (@p force, @p torque), with previous.jacobian as the first
 * Jacobian. What a node calls for each new wrench (quasi-static loading). From one of a circle of equilibria (an
 * exactly axial load) to a load that is not axial: the equilibrium nearest in base wrench that the search finds
 * under the new load (the continuation has no direction there), said in the message.
 */
ClampedSolution continueClampedWrench(const Rod& rod, const ClampedEquilibrium& previous, const Vec3& force,
                                      const Vec3& torque, const ClampedOptions& opt = ClampedOptions());

/**
 * @brief CLAMPED_POSE, cold: both ends clamped, the tip at @p tip (position, material-frame orientation x = d3).
 * Unknown (n, m(0)) (6 numbers); residual (r(L) - r_T)/L and the rotation vector of Q_T^-1 Q(L).
 *
 * Selected: continuation from the straight rod's tip pose ((L, 0, 0), identity) along the straight path to the
 * target (position linear, orientation slerp). The straight pose at distance exactly L is degenerate (any axial
 * force keeps the rod straight; the Jacobian is singular), and a tip pulled inside the reach at first order makes
 * the rod buckle at once: the path's branch leaves the straight family at a buckling load. So the continuation
 * starts slightly inside, at the path fraction opt.pose_start (1e-3; tenfold larger if nothing converges): there
 * a damped Newton runs from the clamped-clamped buckling mode (n = -4 pi^2 A/L^2, amplitude from the shortening) in
 * four directions about x and in those the end rotation and the lateral offset select, and from the linear
 * (Euler-Bernoulli) answer with no, small compressive and small tensile axial force (in the order of their
 * residuals, until three converge); the equilibrium of least energy there (the one a slightly extensible rod
 * pushed in quasi-statically takes) is continued to the target as for CLAMPED_WRENCH, in sigma = sqrt(path
 * fraction) (the branch grows like the square root of the shortening). A target on the x axis with a pure twist
 * is symmetric about x (a circle of solutions, a singular Jacobian): Newton takes the minimum-norm step and fixes
 * the gauge m(0).y = 0. A path that reaches a fold is NO_EQUILIBRIUM with the reason, `last` and `stopped_at`.
 *
 * A tip farther than L from the base: INVALID_INPUT with that reason. At distance L (to 1e-12): only the straight
 * rod along x fits, with an orientation that is a pure twist about x (else INVALID_INPUT); it gets the zero-force
 * answer n = 0, m(0) = (C phi/L) x, saying so (the axial force is indeterminate). Others (find_others):
 * the search of clamped_search.h (opt.search); distinct ones kept.
 */
ClampedSolution solveClampedPose(const Rod& rod, const Pose& tip, const ClampedOptions& opt = ClampedOptions());

/**
 * @brief CLAMPED_POSE, warm: from @p previous (an equilibrium whose tip is at previous.tip_pose) along the straight
 * path (linear, slerp) to @p tip. A previous straight zero-force answer (degenerate) starts cold. From one of a
 * circle of equilibria (a pose on the x axis with a pure twist) to a pose that is not symmetric: the equilibrium
 * nearest in base wrench that the search finds at the new pose (the rod keeps its bulge), said in the message.
 */
ClampedSolution continueClampedPose(const Rod& rod, const ClampedEquilibrium& previous, const Pose& tip,
                                    const ClampedOptions& opt = ClampedOptions());

}  // namespace helix_rod::core
