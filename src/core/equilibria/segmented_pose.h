// Internal to the core (not installed): CLAMPED_POSE and CLAMPED_WRENCH by multiple shooting on the closed-form
// chart, for a held tip or a dead load under a tension so high that the base-wrench chart alone cannot be solved in
// double precision (clamped_solve.cpp calls it where its continuation stalls).
//
// Why: the tip pose's sensitivity to the base wrench grows like exp(L sqrt(T/A)) under a tension T (the Jacobi
// fields of a rod under tension). At T ~ 300 A/L^2 one ulp of the base wrench moves the tip by ~1e-10 L and the
// pose Jacobian's condition number passes 1e7, so the continuation of the base wrench stalls (issue 15: 14 of 100
// random held poses near the reach with the end turned far, whose stable equilibria carry 300-600 A/L^2).
// Cutting the rod into K segments divides the exponent by K: each segment's chart starts at its own pose with the
// local wrench, and Newton solves for the base wrench and the K - 1 inner poses together.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "helix_rod/equilibria/clamped.h"

namespace helix_rod::core {
namespace clamped_internal {

/// The result of segmentedPoseContinuation.
struct SegmentedPoseResult {
  bool ok = false;          ///< reached the end of the path
  double reached = 0.0;     ///< the path fraction reached (0 .. 1 of the path from `from` to `to`)
  Vec3 base_force = Vec3::Zero();   ///< n [N] at the fraction reached
  Vec3 base_moment = Vec3::Zero();  ///< m(0) [N m] at the fraction reached
  double residual = 0.0;    ///< the segments' largest mismatch (scaled pose, as the solver's residual) at the end
  int segments = 0;         ///< K
  int steps = 0, rejected = 0;
  long evaluations = 0;     ///< segment charts evaluated
  std::string why;          ///< why it stopped short (empty when ok)
  /// Every segment's start pose at the fraction reached (starts[0] the base): with the base wrench, the
  /// segmented chart (segmentedClampedRod) of the equilibrium there.
  std::vector<Pose> starts;
};

/**
 * Continuation of the equilibrium with base wrench (@p n, @p m0), whose tip pose is @p from, along the path of
 * tip poses from @p from to @p to (position linear, orientation slerp), solved by multiple shooting with
 * @p segments equal segments of the rod. Each step: secant predictor, Newton on the 6 K unknowns (scaled base
 * wrench, inner positions r_k / L and rotation vectors), Jacobian exact from each segment's chart derivative
 * (central differences of a segment's chart only where it is near a degenerate form). A step is refused when det of the Jacobian changes sign (a fold on the path: as the continuation of
 * clamped_solve.cpp, the quasi-static rod snaps there) or when it moves the unknowns far.
 */
SegmentedPoseResult segmentedPoseContinuation(const Rod& rod, const Vec3& n, const Vec3& m0, const Pose& from,
                                              const Pose& to, int segments = 12, int max_steps = 400,
                                              const std::vector<Pose>* starts = nullptr);

/**
 * CLAMPED_WRENCH likewise: the equilibrium with base moment @p m0 under the dead load (@p F0, @p M0) continued
 * along the load path (F, M)(t) = (1 - t)(F0, M0) + t (F1, M1); the last block of the residual is
 * ((n - F) L^2/A, (m(L) - M) L/A), n an unknown with the rest.
 */
SegmentedPoseResult segmentedWrenchContinuation(const Rod& rod, const Vec3& m0, const Vec3& F0, const Vec3& M0,
                                                const Vec3& F1, const Vec3& M1, int segments = 12,
                                                int max_steps = 400, const std::vector<Pose>* starts = nullptr);

/// The Newton matrix of the multiple shooting, for tests: exact (as the solvers use it) and by central differences
/// of the residual with @p step (scaled unknowns), at the state whose inner poses are the chart's of (@p n, @p m0)
/// moved by @p offset (6 K scaled unknowns as the solver's increments, or empty), against a held tip @p tip or
/// (@p dead) the dead load (@p F, @p M).
/// (@p starts, optional in both continuations: the inner poses to start from, e.g. a segmented chart's, with K =
/// starts.size(); else the base-wrench chart's own at @p segments equal segments.)
struct SegmentedJacobians {
  bool ok = false;
  Eigen::MatrixXd exact, differences;
};
SegmentedJacobians segmentedJacobians(const Rod& rod, const Vec3& n, const Vec3& m0, const Eigen::VectorXd& offset,
                                      bool dead, const Pose& tip, const Vec3& F, const Vec3& M, int segments = 12,
                                      double step = 1e-6);

}  // namespace clamped_internal
}  // namespace helix_rod::core
