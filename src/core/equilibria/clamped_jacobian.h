// Internal to src/core: the chart's derivative for the solvers (clamped_solve.cpp) and the stability tests, without
// building the double chart first (clamped_jacobian.cpp; the public API is ClampedJacobian in clamped.h).
#pragma once

#include <Eigen/Core>

#include "helix_rod/equilibria/clamped.h"

namespace helix_rod::core {
namespace detail {

/**
 * @brief The pose at arc length @p s of the chart of base wrench (@p n, @p m0) and its exact derivative.
 * @param vary_force true: with respect to (n, m(0)), all six columns of J; false: m(0) alone (n fixed: the
 *        cantilever), columns 3..5 of J (0..2 are zero), at about half the cost.
 * @param J rows dr(s) [m], dphi(s) [rad] (spatial rotation vector, dQ = [dphi]x Q); columns dn [N], dm(0) [N m].
 * @param min_regularity below it (chartRegularity) false, "near a degenerate form".
 * @return false when the chart cannot be built (its message in @p why, if given).
 */
bool chartDerivative(const Rod& rod, const Vec3& n, const Vec3& m0, bool vary_force, double s, Pose* pose,
                     Eigen::Matrix<double, 6, 6>* J, std::string* why = nullptr, double min_regularity = 1e-6);

/// The regularity Newton accepts (chartDerivative's min_regularity in the solvers): the dual derivative's error there
/// is ~1e-15 / regularity, at most ~1e-7 relative, which costs Newton nothing (the degenerate forms themselves,
/// regularity 0, are still refused).
constexpr double kNewtonRegular = 1e-8;

/// How far chart @p c is from the degenerate forms whose dual derivative loses digits (see ClampedJacobian; below
/// kChartRegular the dual path is refused and chartDerivative returns false); 1 for the forms of constant
/// coefficients and for a chart that is not ok. From the double chart, no dual evaluation.
double chartRegularity(const ClampedRod& c);
constexpr double kChartRegular = 1e-6;

}  // namespace detail
}  // namespace helix_rod::core
