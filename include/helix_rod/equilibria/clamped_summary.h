/**
 * @file clamped_summary.h
 * @brief What a clamped equilibrium (clamped.h) reports besides its chart: the central axis of its wrench, the
 *        quantities constant along the rod, the helix fields of an exact helix, and tension and self-contact on
 *        its samples. ROS-free (Eigen only); the node's RodConfiguration copies it (follow/report.h).
 */
#pragma once

#include <vector>

#include "helix_rod/equilibria/clamped.h"
#include "helix_rod/equilibria/general.h"
#include "helix_rod/geometry/centerline.h"

namespace helix_rod::core {

/**
 * @brief The central axis of a clamped rod's wrench: direction k = n/|n| through the point n x m(0)/|n|^2 (the
 * foot of the perpendicular from the base). With a negligible force (COUPLE form) the axis of the couple's helix,
 * along m(0) through (m(0)/A) x x / |m(0)/A|^2; for a straight rod without force the x axis through the base.
 */
void clampedAxis(const ClampedRod& c, Vec3* point, Vec3* direction);

/// The summary of one clamped equilibrium (clampedSummary).
struct ClampedSummary {
  Vec3 axis_point = Vec3::Zero();      ///< the central axis (clampedAxis) [m]
  Vec3 axis_direction = Vec3::UnitX(); ///< unit k
  double axial_force = 0.0;   ///< n . k [N]
  double axial_moment = 0.0;  ///< m . k [N m] (constant along the rod)
  double twist_moment = 0.0;  ///< m . d3 [N m] (isotropic rod: constant; d3(0) = x)
  double twist_rate = 0.0;    ///< m . d3 / C [rad/m]
  /// An exact helix (status OK, the base off the axis): the helix fields from the base, where the tangent is x.
  bool helix = false;
  double radius = 0.0;        ///< distance of the base from the axis [m]
  double theta = 0.0;         ///< angle between tangent and axis [rad]
  double helix_angle = 0.0;   ///< pi/2 - theta [rad]
  double pitch = 0.0;         ///< 2 pi R cot(theta) [m]
  double turns = 0.0;         ///< L sin(theta) / (2 pi R)
  double torsion = 0.0;       ///< chi sin(theta) cos(theta) / R [1/m]
  int chi = 0;                ///< sense of the tangent about k (e_psi = k x e_rho, e_rho from the axis to the base)
  int handedness = 0;         ///< sign of chi cos(theta)
  /// n . t > 0 at every sample (false without samples).
  bool tension = false;
  /// Self-contact on the samples (sampledSelfContact; between samples off by at most their spacing).
  SelfContact contact;
};

/// The summary of @p e of a rod of diameter @p diameter [m], tension and self-contact checked on @p samples (of
/// e.rod: sampleClamped).
ClampedSummary clampedSummary(const ClampedEquilibrium& e, const std::vector<CenterlineSample>& samples,
                              double diameter);

}  // namespace helix_rod::core
