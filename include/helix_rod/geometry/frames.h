/**
 * @file frames.h
 * @brief The axis frame of an equilibrium (the tf frame `axis_frame`): a point of its axis, z along the axis, x
 *        towards the tip. One rule for the helix, the general configuration and the clamped rod. ROS-free.
 */
#pragma once

#include "helix_rod/equilibria/clamped.h"
#include "helix_rod/equilibria/elliptic.h"
#include "helix_rod/equilibria/helix.h"

namespace helix_rod::core {

/// The frame at @p origin with z = @p z and x = @p x (unit and perpendicular), y = z x x.
Pose axisFrame(const Vec3& origin, const Vec3& z, const Vec3& x);

/**
 * @brief The unit direction perpendicular to the unit axis @p k (through @p point) towards @p target; @p fallback
 * when the target is no more than @p min_offset [m] off the axis.
 */
Vec3 offAxisDirection(const Vec3& point, const Vec3& k, const Vec3& target, double min_offset, const Vec3& fallback);

/// A helix branch: on its axis (axis_point), z along it, x = e_rho at the tip.
Pose helixAxisFrame(const HelixBranch& b);

/// A general configuration: on its zeta axis (+z) level with the base, x towards the tip (its part off the axis).
Pose ellipticAxisFrame(const EllipticConfiguration& cf);

/// A clamped rod: on its wrench's central axis at the point nearest the base (clampedAxis), z along it, x towards
/// the tip (any perpendicular when the tip is on the axis, within 1e-12 L).
Pose clampedAxisFrame(const ClampedEquilibrium& e);

}  // namespace helix_rod::core
