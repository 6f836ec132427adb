// Internal to src/core/stability: the conjugate-point scans of a clamped equilibrium on its chart's own derivative
// (clamped.h ClampedJacobian), with no integration: the Jacobi fields at any s are J(s) (both ends) or a fixed
// combination of J(s) and the rigid rotations (cantilever). Same scan (RootScanner), samples and outcome as the
// integrated path (integrated.h), which stays selectable (StabilityOptions::chart_derivative = false).
#pragma once

#include <cstddef>
#include <vector>

#include "helix_rod/equilibria/clamped.h"
#include "jacobi.h"

namespace helix_rod::core {
namespace stability_detail {

/// Both ends clamped, from the base: the six fields of J(s), columns the unit base-wrench variations. @p spacing
/// scales the sample spacing (stepCap). Combination: (dn, dm(0)) scaled.
ScanOutcome scanChartBothClamped(const ClampedJacobian& J, const ClampedRod& c, double horizon, double spacing);

/// Cantilever under a dead tip force, from the free tip towards the base (s = L (1 - x), x up to horizon): the three
/// fields with dphi(L) = e_i, dn = 0 and the tip-moment rate of the load model. Combination: dphi(L), spatial.
ScanOutcome scanChartCantilever(const ClampedJacobian& J, const ClampedRod& c, bool semi_tangential, double horizon,
                                double spacing);

/// Samples the field of @p combination (see sampleConstantMode) on the chart.
bool sampleChartMode(const ClampedJacobian& J, const ClampedRod& c, bool cantilever, bool semi_tangential,
                     const Eigen::VectorXd& combination, double x_root, std::size_t n_samples, std::vector<double>* s,
                     std::vector<Vec3>* dr, std::vector<Vec3>* dphi);

}  // namespace stability_detail
}  // namespace helix_rod::core
