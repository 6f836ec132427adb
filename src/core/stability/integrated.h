// Internal to src/core/stability: the Jacobi equations integrated along a general equilibrium (GSL rk8pd), the
// nonlinear Kirchhoff equations (d3, m) alongside or an exact StateEvaluator re-anchoring them at every step.
#pragma once

#include <cstddef>
#include <vector>

#include "jacobi.h"

namespace helix_rod::core {
namespace stability_detail {

/// What the integrated path needs besides the coefficients: scales and the optional exact state.
struct IntegrationSetup {
  double L = 1.0, A = 1.0, c = 1.0;        ///< length [m], bending stiffness [N m^2], C/A
  double tolerance = 1e-10;                ///< rk8pd abs = rel tolerance (scaled state)
  const StateEvaluator* exact = nullptr;   ///< exact state at physical s, or null
  double spacing = 1.0;                    ///< scales the largest step (sample spacing)
};

/// The largest sample spacing (scaled) that resolves the Jacobi determinant g(x): the constant-coefficient rule
/// h |A|_inf <= 1 with the start's coefficients @p q, |m| allowed to grow by |n| L along the rod, at least 4 samples
/// per unit length, times @p spacing.
double stepCap(const Coefficients& q, double c, double spacing);

/// The scaled coefficients (d3, m; n unchanged) at physical arc length s, from q at s = 0 (integrated) or exact.
bool coefficientsAt(const IntegrationSetup& su, const Coefficients& q0, double s, Coefficients* out,
                    std::string* message);

/// Both ends clamped, forward from the base (q0 at s = 0). Combination: (dn, dm(0)) scaled.
ScanOutcome scanIntegratedBothClamped(const IntegrationSetup& su, const Coefficients& q0, double horizon);

/// Cantilever, backward from the tip (qL at s = L). Combination: dphi(L), spatial.
ScanOutcome scanIntegratedCantilever(const IntegrationSetup& su, const Coefficients& qL, bool semi_tangential,
                                     double horizon);

/// Samples the mode (see sampleConstantMode), integrating one Jacobi field along the equilibrium.
bool sampleIntegratedMode(const IntegrationSetup& su, const Coefficients& q0, const Coefficients& qL, bool cantilever,
                          bool semi_tangential, const Eigen::VectorXd& combination, double x_root,
                          std::size_t n_samples, std::vector<double>* s, std::vector<Vec3>* dr,
                          std::vector<Vec3>* dphi);

}  // namespace stability_detail
}  // namespace helix_rod::core
