/**
 * @file cosserat.h
 * @brief Reference solver: numerical integration of the static Cosserat (Kirchhoff) rod equations with GSL.
 *
 * Independent of the closed form: it knows only the balance laws and the constitutive law (physics.md §2)
 *   r' = d3,  d_i' = u x d_i,  u = (m - (m.d3) d3)/A + (m.d3)/C d3,  n' = 0,  m' = -d3 x n.
 * Used by the tests (to pin every closed-form relation) and by the error-vs-runtime report.
 */
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <string>
#include <vector>

#include "helix_rod/equilibria/helix.h"
#include "helix_rod/equilibria/state.h"  // CosseratState

namespace helix_rod::core {

enum class Stepper { RK8PD, RKF45, RK4 };

struct CosseratOptions {
  Stepper stepper = Stepper::RK8PD;
  double abs_tol = 1e-13;          ///< adaptive steppers: absolute tolerance (state scaled to O(1), see .cpp)
  double rel_tol = 1e-13;          ///< adaptive steppers: relative tolerance
  std::size_t fixed_steps = 100;   ///< RK4: number of equal steps over the whole span
};

struct CosseratResult {
  bool ok = false;
  std::string message;
  std::vector<double> s;              ///< output arc lengths
  std::vector<CosseratState> states;  ///< state at each s
  std::size_t evaluations = 0;        ///< right-hand-side evaluations
};

/**
 * @brief Integrates from @p start at arc length @p s0 to @p s1 (either direction), returning the state at
 * @p n_out >= 2 arc lengths uniformly spaced from s0 to s1 inclusive.
 */
CosseratResult integrateCosserat(const Stiffness& k, const CosseratState& start, double s0, double s1,
                                 std::size_t n_out, const CosseratOptions& opt = CosseratOptions());

/// The state at the tip of a helix branch: r(L), its frame (d3 = tangent), n = F_vec, m = M_vec.
CosseratState tipState(const HelixBranch& b);

}  // namespace helix_rod::core
