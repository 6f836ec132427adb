// Internal to src/core/stability: the constant-coefficient (helix / straight rod) propagator of the Jacobi equations.
#pragma once

#include <cstddef>
#include <vector>

#include "jacobi.h"

namespace helix_rod::core {
namespace stability_detail {

/// @p spacing scales the sample spacing (1: h = min(1/4, 1/|A|_inf)); @p horizon: scaled length scanned.

/// Both ends clamped. @p q: scaled coefficients at s = 0 (constant in the frame turning with @p Omega, scaled);
/// @p straight: straight rod at distance L, reduced problem (axial force held), scanned in complex form.
/// Combination: the base-wrench variation (dn, dm(0)) scaled, base-frame components.
ScanOutcome scanConstantBothClamped(const Coefficients& q, double c, const Vec3& Omega, bool straight,
                                    double horizon, double spacing);

/// Cantilever under a dead tip force, backward from the tip (straight rods in complex form). Combination: dphi(L)
/// in the turning frame at s = L.
ScanOutcome scanConstantCantilever(const Coefficients& q, double c, const Vec3& Omega, bool straight,
                                   bool semi_tangential, double horizon, double spacing);

/// Samples the Jacobi field of @p combination at n_samples scaled arc lengths on [0, 1] (spatial components),
/// zero where the mode does not reach (see CriticalMode).
void sampleConstantMode(const Coefficients& q, double c, const Vec3& Omega, bool cantilever, bool semi_tangential,
                        const Eigen::VectorXd& combination, double x_root, std::size_t n_samples,
                        std::vector<double>* s, std::vector<Vec3>* dr, std::vector<Vec3>* dphi);

}  // namespace stability_detail
}  // namespace helix_rod::core
