/**
 * @file general.h
 * @brief Quantities every configuration reports besides its shape: self-contact and the elastic energy of a
 *        general (elliptic) configuration. ROS-free: Eigen only.
 *
 * Self-contact. A rod of diameter d passes through itself when two parts that are not neighbours along the
 * rod come closer than d, or when its radius of curvature is below d/2 (the tube folds locally). "Not
 * neighbours" means an arc-length separation of at least pi d / 2: on any arc whose radius of curvature is
 * at least d/2, two points that far apart are at least d apart, so a smooth shape is never flagged for its
 * own bending (the threshold is the smallest with this property).
 *  - helix (closed form): the distance between points delta radians of psi apart is
 *      D(delta)^2 = 4 R^2 sin^2(delta/2) + (R cot(theta))^2 delta^2,
 *    minimised over delta in [delta_min, min(delta_max, delta_min + 2 pi)] (beyond that, delta - 2 pi is
 *    always closer), delta_min = (pi d/2) sin(theta)/R, delta_max = L sin(theta)/R.
 *  - sampled curve (general configurations): the same minimum over sample pairs; its error is at most the
 *    sample spacing.
 */
#pragma once

#include <cstddef>
#include <functional>
#include <vector>

#include "helix_rod/equilibria/elliptic.h"
#include "helix_rod/equilibria/helix.h"

namespace helix_rod::core {

struct SelfContact {
  bool contact = false;   ///< distance < d, or curvature > 2/d
  bool applies = false;   ///< the rod has two parts at least pi d/2 apart along it
  double distance = 0.0;  ///< smallest centre-line distance between such parts [m] (0 if !applies)
};

/// Closed-form self-contact test of a helix branch of diameter @p d (straight and pure-couple: none).
SelfContact helixSelfContact(const HelixBranch& b, double d);

/// Self-contact of a sampled curve: positions at increasing arc lengths @p s, curvature bound @p kappa_max.
SelfContact sampledSelfContact(const std::vector<double>& s, const std::vector<Vec3>& positions, double d,
                               double kappa_max);

/**
 * @brief Self-contact of a curve known at every arc length (@p curve, e.g. a clamped rod's chart), sampled at
 * @p s / @p positions (increasing arc lengths, the curve's own points): every pair of parts more than pi d/2 apart
 * along the rod is compared. The sampled polyline locates the closest pairs (segment-to-segment distances, pairs of
 * segments wholly more than pi d/2 apart, or the parts of a segment that are; bounding spheres of runs of 16
 * segments prune the rest). The polyline's distance is within twice its chord deviation dev = kappa_max h^2/8 (h
 * the longest segment) of the curve's; where that cannot decide the contact (|distance - d| <= 2 dev), the closest
 * pairs (up to 4 within 2 dev of the smallest) are refined on the curve itself (alternating golden-section
 * minimisation of |curve(a) - curve(b)| over the two segments and their neighbours, b - a >= pi d/2). So the error is
 * at most 2 dev (the sampled shape's accuracy: the chord tolerance of the node's adaptive sampling), and at a
 * contact decision the refinement's; unlike sampledSelfContact's it does not grow with the sample spacing.
 */
SelfContact curveSelfContact(const std::vector<double>& s, const std::vector<Vec3>& positions, double d,
                             double kappa_max, const std::function<Vec3(double)>& curve);

/// Largest curvature of a general configuration: kappa^2 = a - p g - m^2 + l^2 over g in [g1, g2] [1/m].
double maxCurvature(const EllipticCurve& c);

/// Elastic energy of a general configuration of length L (closed form, physics.md §6):
///   E = (A/2) [(a - m^2 + l^2) L - p zeta(L)] + (C/2) u3^2 L   [J]
double elasticEnergy(const EllipticConfiguration& cf);

}  // namespace helix_rod::core
