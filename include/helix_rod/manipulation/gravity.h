/**
 * @file gravity.h
 * @brief Gravity, honestly: the closed form has no distributed load, so a heavy or long cable is modelled wrongly.
 * From the rod's density, the gravity number gamma = w L^3 / A (w = rho g pi d^2/4, the weight per length) and the
 * sag it would cause relative to L, with the bound beyond which this model is the wrong one (docs/manipulation.md
 * §5). ROS-free.
 */
#pragma once

#include <string>

#include "helix_rod/follow/report.h"
#include "helix_rod/material.h"

namespace helix_rod::core {

/// Standard gravity [m/s^2].
constexpr double kStandardGravity = 9.80665;

/// The documented bound on the estimated sag relative to L beyond which the weightless model is the wrong one.
constexpr double kGravitySagBound = 0.01;

/// What gravity would do to the rod (gravityEstimate).
struct GravityEstimate {
  bool given = false;              ///< a density > 0 was given (else every number is 0)
  double weight_per_length = 0.0;  ///< w = rho g pi d^2 / 4 [N/m]
  /// gamma = w L^3 / A: the rod's weight w L in units of the natural force A / L^2 (dimensionless).
  double gravity_number = 0.0;
  /// Linear (small-deflection) sag of the straight rod held at both ends, horizontal, relative to L:
  /// w L^4 / (384 A) / L = gamma / 384 (clamped-clamped beam under a uniform load).
  double sag_held = 0.0;
  /// The same rod held by one end only (a cantilever, horizontal): gamma / 8 (tip deflection / L).
  double sag_cantilever = 0.0;
  /// sag_held > the bound: the weightless closed form is the wrong model for this rod held at both ends.
  bool beyond_bound = false;
  std::string note;  ///< one line for a user: the numbers and what they mean
};

/**
 * @brief The gravity estimate of @p rod with density @p density [kg/m^3] (0 = not given) under gravity @p g
 * [m/s^2], against @p bound (sag relative to L). The estimate is linear and for the straight rod: it does not see
 * the shape (a bent rod's sag differs by a factor of order one) nor the amplification near a loss of stability
 * (where a small margin lets a small distributed load move the rod much more, or make it snap earlier); the note
 * says so. Invalid rod or negative density: given false, the note says why.
 */
GravityEstimate gravityEstimate(const core::RodParameters& rod, double density, double g = kStandardGravity,
                                double bound = kGravitySagBound);

/// The estimate's fields of a configuration: gravity_number, and gravity_sag by how @p r is held (sag_held for
/// BOTH_CLAMPED, sag_cantilever for a rod held by one end: CLAMPED and the free rod's helices). 0 when not given.
void applyGravity(const GravityEstimate& g, RodReport* r);

}  // namespace helix_rod::core
