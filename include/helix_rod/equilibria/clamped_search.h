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
 * uniform samples of it), so the atlas is built where they are. A lattice in the slice (steps 8 A/L^2 in force, 2
 * A/L in moment) is flood-filled from a few small loads: a node is kept while det J(s) = det d(pose at s)/d(base
 * wrench) keeps the sign it has on stable equilibria at s = L/2 and s = L (forward differences of the chart). Along
 * a path of base wrenches the Morse index changes only where det J(L) = 0, so the filled set is the stable one (a
 * superset: index-2 regions whose two conjugate points lie close together can be reached). The same lattice is
 * filled for the cantilever (the dead-load fold det d(m(L) - dphi x m(L)/2)/d m(0) of the semi-tangential tip
 * moment, on nodes that pass the held test: a cantilever stable under its dead load is stable held at its tip).
 *
 * Samples: held tip, half uniform over the cells of the filled nodes, half over those cells and their
 * neighbours with a density proportional to the cell's image volume in pose space (|det J(L)| from the node's
 * Jacobian, capped at its 99th percentile), so that every sheet of the chart covers pose space about evenly; dead
 * load, uniform over the cantilever cells (three quarters) and their neighbours. Each sample is keyed twice: held,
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
 * Broyden updates with forward-difference restarts) at the target from each, up to max_starts runs; converged
 * solutions distinct to 1e-6 (scaled) are returned. A target with a continuous symmetry (tip on the x axis with a
 * pure twist; an exactly axial dead force and moment) has circles of solutions: Newton takes minimum-norm steps
 * and fixes the gauge m(0).y = 0, m(0).z >= 0, so each circle is returned once.
 */
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <string>
#include <vector>

#include "helix_rod/equilibria/clamped.h"

namespace helix_rod {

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

/// Whether a tip pose is on the base's x axis with an orientation that is a pure twist about x (exactly: then every
/// rotation of a solution about x is one).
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

}  // namespace helix_rod
