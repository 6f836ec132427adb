// Internal to src/core/stability: the verdict of one equilibrium (stability.cpp), for the public entry points of
// stability.h and clamped_stability.h.
#pragma once

#include "helix_rod/equilibria/clamped.h"
#include "helix_rod/stability/stability.h"

namespace helix_rod::core {
namespace stability_detail {

/**
 * @brief equilibriumStability with two hints: @p helix_omega (scaled: Omega L, or null) when the caller knows the base
 * state is a helix turning at that rate (classify's helix identity is ill-conditioned for a near-straight helix), and
 * @p chart (or null) the clamped chart of the equilibrium, whose own derivative is then scanned
 * (StabilityOptions::chart_derivative) instead of integrating the Jacobi equations along @p exact.
 */
StabilityVerdict stabilityOf(const Rod& rod, const CosseratState& base, StabilityBoundary boundary,
                             const StabilityOptions& opt, const StateEvaluator& exact, const Vec3* helix_omega,
                             const ClampedRod* chart);

}  // namespace stability_detail
}  // namespace helix_rod::core
