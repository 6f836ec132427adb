// Stability of equilibria in error_vs_runtime (docs/stability_of_equilibria.md): the cost per test and the
// stability map of the helical branches over the load plane.
#pragma once

#include <string>

namespace helix_rod::core {
namespace bench {

/**
 * @brief Measures the cost of the stability test (stability/stability.h) per path, against the closed-form solve
 * of the same load (ratio) and the discretised rod's Hessian check; writes DIR/stability_cost.{csv,md}; and the
 * stability map DIR/stability_map.{csv,gp,png} (PNG if gnuplot is installed and @p plot).
 * @param budget seconds of timing per setting; @p quick: fewer settings and a coarser map; @p machine: for the
 * markdown header.
 * @return 0 on success.
 */
int runStabilityReport(const std::string& dir, bool quick, double budget, bool plot, const std::string& machine);

}  // namespace bench
}  // namespace helix_rod::core
