/**
 * @file material.h
 * @brief Rod material and geometry: Young's modulus, Poisson ratio, diameter, length -> stiffnesses.
 *
 * ROS-free (physics.md §1). SI units: Pa, 1, m, m; stiffnesses in N m^2.
 */
#pragma once

#include <string>

namespace helix_rod::core {

// The ROS message helix_rod::RodParameters has the same name; this struct is helix_rod::core::RodParameters.
/// Physical description of an isotropic rod with circular cross-section.
struct RodParameters {
  double youngs_modulus = 3.89e9;  ///< E [Pa], > 0 (paper Table 1)
  double poisson_ratio = 0.25;     ///< nu [-], in (-1, 0.5] (paper Table 1)
  double diameter = 0.005;         ///< d [m], > 0 (paper Table 1: 0.5 cm)
  double length = 0.040;           ///< L [m], > 0 (paper Table 1: 40 mm)
};

/// Bending stiffness A = E I and torsional stiffness C = G J [N m^2].
struct Stiffness {
  double A = 0.0;  ///< bending stiffness E pi d^4 / 64
  double C = 0.0;  ///< torsional stiffness G pi d^4 / 32 = A / (1 + nu)
};

/**
 * @brief Checks every field of @p rod.
 * @return an empty string when valid, else a message naming the first invalid parameter, its value and
 *         its valid range (for logs and service responses).
 */
std::string validate(const core::RodParameters& rod);

/// Stiffnesses of a valid rod (physics.md §1). Call validate() first.
Stiffness stiffness(const core::RodParameters& rod);

}  // namespace helix_rod::core
