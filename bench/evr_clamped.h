/**
 * @file evr_clamped.h
 * @brief The clamped rod's error-against-run-time report (issue 9): the closed-form solvers of clamped.h against
 * shooting over the Cosserat ODE (shooting.h), cold and warm, on dead tip loads and held tip poses; how often the
 * shooting converges from its naive start; CSV, markdown table, gnuplot PNGs (error against time, a clamped rod).
 * Called from error_vs_runtime (after its own report) and built alone as `evr_clamped`.
 */
#pragma once

#include <string>

namespace helix_rod::core {
namespace bench {

/// Runs the report; writes DIR/clamped_error_vs_runtime.csv, clamped_naive_shooting.csv, clamped_evr.md, the gnuplot
/// scripts and data, and (with @p plot and gnuplot) clamped_error_vs_runtime.png, clamped_rod.png into
/// @p images_dir (default: DIR). Returns 0 on success.
int runClampedEvr(const std::string& dir, bool quick, bool plot, double budget, const std::string& images_dir = "");

}  // namespace bench
}  // namespace helix_rod::core
