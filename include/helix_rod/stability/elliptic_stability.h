/**
 * @file elliptic_stability.h
 * @brief The stability of a general (elliptic) configuration from the paper's constants (elliptic.h). Its base is
 *        free, so it is read, like a helix branch, as held at its base and tip poses (both ends clamped, Bretl &
 *        McCarthy's conjugate-point test, stability.h), tested along its own closed form. ROS-free.
 */
#pragma once

#include "helix_rod/equilibria/elliptic.h"
#include "helix_rod/stability/stability.h"

namespace helix_rod::core {

/// The exact state of @p curve at any s (evaluateAt): D = [d1 d2 d3] from its material frame, n = F e_z, m(s).
StateEvaluator ellipticEvaluator(const EllipticCurve& curve);

/// The verdict of @p curve on @p rod held at both ends (bothClampedStability along ellipticEvaluator).
StabilityVerdict ellipticStability(const Rod& rod, const EllipticCurve& curve,
                                   const StabilityOptions& opt = StabilityOptions());

}  // namespace helix_rod::core
