/**
 * @file clamped_search.h
 * @brief Every equilibrium of a clamped rod at one target (issue 15): the search of CLAMPED_POSE (tip held at a
 * pose) and CLAMPED_WRENCH (a dead tip load) over an atlas of the closed-form base-wrench chart. ROS-free
 * (Eigen + GSL). Verdicts are not computed here: stability/clamped_stability.h adds them (clampedEquilibria*).
 *
 * ## The box
 * The search covers the base wrenches with |n| L^2/A <= kSearchForceBox (200) and |m(0)| L/A <= kSearchMomentBox
 * (40), dimensionless, so the same box for every rod. It is complete for the **stable** equilibria in the box
 * (measured, docs/clamped.md: against an independent multi-start of the shooting reference); the unstable ones
 * it meets on the way are returned too (not every unstable one: there are arbitrarily many, of growing Morse
 * index, as the box grows).
 *
 * ## The atlas (one per Poisson ratio; built on first use, cached, thread-safe)
 * In units of L, A/L^2, A/L the chart (n, m(0)) -> (tip pose, m(L)) depends on C/A = 1/(1 + nu) alone, so one atlas
 * serves every rod of a Poisson ratio. The rotation about the base tangent x is a symmetry: (n, m(0)) -> (Rx n,
 * Rx m(0)) maps the tip pose (r, Q) to (Rx r, Rx Q Rx^T) and m(L) to Rx m(L). The atlas therefore samples only the
 * 5-D slice n.z = 0, n.y >= 0 of base wrenches and keys every sample in a gauge (the rotation about x that turns a
 * chosen vector of the tip's data onto +y), so a query is rotated into the same gauge and its starts rotated back.
 *
 * Where: the stable equilibria (no conjugate point in (0, L]) fill a small part of the box (about 1 in 4000
 * uniform samples of it), so the atlas is built where they are. A lattice in the slice (held tip: steps 12 A/L^2 in
 * force, 3 A/L in moment, offset by half a step so that no node is straight) is flood-filled, level by level on a
 * few threads, from the nodes around the unloaded rod with the exact verdict (stability.h, horizon 1): along a
 * path of base wrenches the Morse index changes only where det J(L) = 0, and the stable set is (measured) connected
 * on the lattice, so the fill finds it whole. (Cheaper sign tests of det J(s) at a few s leak: twisted rods carry
 * their conjugate points in close pairs.) The dead load has its own fill (steps 8 and 2, the cantilever verdict),
 * seeded there and at the held-stable nodes (a cantilever stable under its dead load is stable held at its tip).
 *
 * Samples: held tip, the filled nodes, then half uniform over their cells, half over those cells and their
 * neighbours with a density proportional to the cell's image volume in pose space (|det J(L)| at the node by forward
 * differences, times the slice's normal part of the orbit over the orbit's speed in pose space, capped at its 99th
 * percentile), so that every sheet of the chart covers pose space about evenly; dead load, the cantilever nodes and
 * cells (three quarters) and their neighbours, plus every held sample. Each sample is keyed twice: held,
 * (r(L)/L, q) with q the tip quaternion (w >= 0) in the gauge of r_yz and in the gauge of q_yz; dead load,
 * (n L^2/A / 2, m(L) L/A) in the gauge of n_yz and of m(L)_yz. A query uses the gauge whose vector is the larger
 * for it (where both are small the target is nearly symmetric and every gauge gives nearly the same key), and a
 * tip rotation near pi (q.w < 0.3) is also looked up as -q. Keys live in k-d trees (geometry/kd_tree.h: our own
 * ~150 lines; the atlas needs exact k-nearest queries on a static set and nothing else, so no dependency).
 *
 * ## A query
 * The nearest samples to the target (neighbours), those of filled (stable) cells first, then the others, each
 * start rotated from its gauge into the target's; a start within a short distance (n L^2/A / 8 and m(0) L/A, 0.75)
 * of an earlier start or solution is skipped (the same basin); Newton on the closed form (clamped.h's solver:
 * Broyden updates with restarts from a fresh Jacobian, exact where the chart has it, when |R| stops decreasing or
 * a Broyden step fails to halve it) at the target from each, up to max_starts runs; converged
 * solutions distinct to 1e-6 (scaled) are returned. A dead-load start takes the sample's tip tangent t and makes
 * m(0) consistent with the rod's first integrals under the target load (m(0).F = M.F, m(0).x = M.t, |m(0)|^2 = |M|^2
 * + 2 (F.t - F.x), scaled; the sign nearer the sample's). Then the target's symmetries: every solution's mirror
 * image in a plane through x that leaves the target in place (a reflection S maps the base wrench (n, m(0)) to
 * (S n, -S m(0)), m a pseudo-vector, and the tip pose (r, Q) to (S r, S Q S)) starts Newton too. A target with a
 * continuous symmetry (tip on the x axis with a pure twist; an exactly axial dead force and moment) has circles of
 * solutions: Newton takes minimum-norm steps and fixes the gauge m(0).y = 0, m(0).z >= 0, so each circle is
 * returned once. A target beside one (|r_yz|/L and |q_yz| below 0.05; a nearly axial load) has its solutions near
 * the circles of the symmetric one, where Newton meets a nearly singular Jacobian: the symmetric target is searched,
 * each circle sampled at 36 turns, each point brought onto the residual's valley by two Gauss-Newton steps across
 * the circle (without its smallest singular direction), and every sign change of the residual's component along
 * the smallest left singular vector around the circle, its angle refined by regula falsi on the valley, starts
 * Newton at the target (each circle start runs, even inside an earlier start's basin); where the circle's breaking is
 * below the residual's resolution, solutions that lie on one flat arc of it (every probe between two neighbours,
 * brought onto the valley, converged by Newton's own test) are listed once, the member of least energy, and a circle
 * flat all around is marked ClampedEquilibrium::unresolved_circle (its verdict: one of a circle). A held tip within
 * 0.05 of the straight pose also starts from the straight rod. A dead load without tip torque has only planar
 * equilibria (the twist is 0 and m(0) is normal to the plane of x and F), so m(0) is also scanned along that
 * normal over the box (spacing 0.05 A/L) and every sign change of the residual starts Newton (a tip torque below
 * 1e-3 A/L: the same starts, Newton at the true load).
 */
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <string>
#include <vector>

#include "helix_rod/equilibria/clamped.h"

namespace helix_rod::core {

/// The searched box: |n| L^2/A <= kSearchForceBox.
constexpr double kSearchForceBox = 200.0;
/// The searched box: |m(0)| L/A <= kSearchMomentBox.
constexpr double kSearchMomentBox = 40.0;

/// What the search found (the equilibria are distinct; no verdicts, see clamped_stability.h).
struct ClampedSearchResult {
  std::vector<ClampedEquilibrium> equilibria;  ///< every distinct equilibrium found, in the order found
  bool symmetric = false;  ///< the target has a continuous symmetry about x (each circle of solutions is one entry)
  int starts = 0;          ///< Newton runs
  long evaluations = 0;    ///< chart evaluations
  double seconds = 0.0;    ///< wall time, atlas build included when this call built it
  std::string message;     ///< empty, or why nothing could be searched (invalid input)
};

/// Size and cost of one atlas (docs, benchmarks).
struct ClampedAtlasInfo {
  double torsion_ratio = 0.0;     ///< C/A = 1/(1 + nu) it was built for
  std::size_t lattice_nodes = 0;  ///< lattice nodes evaluated
  std::size_t held_nodes = 0;     ///< nodes that pass the held test (filled)
  std::size_t dead_nodes = 0;     ///< nodes that pass the cantilever test
  std::size_t held_samples = 0;   ///< samples keyed by tip pose
  std::size_t dead_samples = 0;   ///< samples keyed by tip load
  std::size_t bytes = 0;          ///< memory held by the atlas
  double build_seconds = 0.0;     ///< wall time of its build
  long evaluations = 0;           ///< chart evaluations of its build
};

/// The atlas of @p rod's C/A (built now if not cached yet; blocks while another thread builds it).
ClampedAtlasInfo clampedAtlasInfo(const Rod& rod);

/// Below this relative size (|r_yz| / |r| and |q_yz| / |q|) a tip pose's lateral parts are rounding: the pose is
/// treated as symmetric (and searched exactly on the axis). A tip computed from a chart on the axis comes back with
/// ~1e-17 L off it and its quaternion ~3e-14 off a pure twist; treated as not symmetric, every leg of a continuation
/// from its circle was a new search (minutes).
constexpr double kSymmetricRounding = 1e-12;

/// Whether a tip pose is on the base's x axis with an orientation that is a pure twist about x (to rounding,
/// kSymmetricRounding: then every rotation of a solution about x is one).
bool axisymmetricTarget(const Pose& tip);

/// Whether a dead tip load is exactly axial (force and moment along x: the same symmetry).
bool axisymmetricLoad(const Vec3& force, const Vec3& torque);

/**
 * @brief Every equilibrium the search finds with the tip held at @p tip (CLAMPED_POSE; material frame x = d3).
 * A tip farther than L or invalid input: no equilibria and the reason in message.
 */
ClampedSearchResult searchClampedPose(const Rod& rod, const Pose& tip,
                                      const ClampedSearchOptions& opt = ClampedSearchOptions());

/// Every equilibrium the search finds under the dead tip load (@p force, @p torque about the tip) (CLAMPED_WRENCH).
ClampedSearchResult searchClampedWrench(const Rod& rod, const Vec3& force, const Vec3& torque,
                                        const ClampedSearchOptions& opt = ClampedSearchOptions());

}  // namespace helix_rod::core
