// Shared by the elliptic-solution tests: constant sets built from chosen roots (so the roots are known
// independently of the solver) and the Cosserat state at a configuration's tip.
#pragma once

#include <gsl/gsl_sf_ellint.h>

#include <cmath>
#include <vector>

#include "helix_rod/reference/cosserat.h"
#include "helix_rod/equilibria/elliptic.h"

namespace helix_rod::core {
namespace testing {

inline Stiffness paperStiffness() { return stiffness(core::RodParameters{}); }

/// A test case: p and the roots in physics.md §7 order, signs of l + m and l - m, length in periods.
struct Design {
  const char* name;
  double p_hat;           // p * ell^2
  double g1, g2, g3;      // p (g3 - g1) > 0
  int s_plus, s_minus;    // signs of l + m and l - m
  double periods;         // L / period
};

constexpr double kEll = 0.01;  // length scale of the designs [m]

/// Constants whose f has exactly the design roots: f = p (g - g1)(g - g2)(g - g3) requires
/// (l + m)^2 = p (1 + g1)(1 + g2)(1 + g3), (l - m)^2 = -p (1 - g1)(1 - g2)(1 - g3), a = p (g1 + g2 + g3) - l^2.
inline EllipticConstants constantsFromRoots(const Design& d) {
  const double p = d.p_hat / (kEll * kEll);
  const double Pp = p * (1 + d.g1) * (1 + d.g2) * (1 + d.g3);
  const double Pm = -p * (1 - d.g1) * (1 - d.g2) * (1 - d.g3);
  const double lpm = d.s_plus * std::sqrt(Pp), lmm = d.s_minus * std::sqrt(Pm);
  EllipticConstants c;
  c.p = p;
  c.l = 0.5 * (lpm + lmm);
  c.m = 0.5 * (lpm - lmm);
  c.a = p * (d.g1 + d.g2 + d.g3) - c.l * c.l;
  return c;
}

inline double designK2(const Design& d) { return (d.g2 - d.g1) / (d.g3 - d.g1); }

inline double designPeriod(const Design& d) {
  const double p = d.p_hat / (kEll * kEll);
  const double lambda = 0.5 * std::sqrt(p * (d.g3 - d.g1));
  const double K = gsl_sf_ellint_Kcomp(std::sqrt(designK2(d)), GSL_PREC_DOUBLE);
  return 2.0 * K / lambda;
}

inline const std::vector<Design>& designs() {
  static const std::vector<Design> v = {
      {"tension_k2_0.003", 4.0, 0.3, 0.3 + 0.003 * 1.3, 1.6, +1, +1, 5.0},
      {"tension_k2_0.3", 2.0, -0.5, -0.5 + 0.3 * 1.7, 1.2, +1, -1, 4.3},
      {"tension_k2_0.9", 3.0, -0.8, -0.8 + 0.9 * 1.85, 1.05, -1, +1, 3.7},
      {"tension_k2_0.999", 5.0, -0.3, 1.0005 - 0.001 * 1.3005, 1.0005, +1, +1, 3.2},
      {"compression_k2_0.05", -3.0, 0.4, 0.4 - 0.05 * 1.7, -1.3, -1, -1, 5.5},
      {"compression_k2_0.7", -1.5, 0.9, 0.9 - 0.7 * 2.0, -1.1, +1, +1, 4.1},
      {"compression_k2_0.999", -4.0, 0.2, -1.0008 + 0.001 * 1.2008, -1.0008, +1, -1, 3.4},
      {"tension_k2_1e-6", 2.5, 0.1, 0.1 + 1e-6 * 1.4, 1.5, -1, -1, 3.0},
      {"tension_k2_0.5_long", 1.0, -0.6, -0.6 + 0.5 * 2.2, 1.6, +1, +1, 40.5},
  };
  return v;
}

/// Cosserat state at the tip of a configuration: D = [y z x] of the orientation (d3 = tangent).
inline CosseratState tipOf(const EllipticConfiguration& cf) {
  CosseratState st;
  st.r = cf.position.back();
  const Eigen::Matrix3d Q = cf.orientation.back().toRotationMatrix();
  st.D.col(0) = Q.col(1);
  st.D.col(1) = Q.col(2);
  st.D.col(2) = Q.col(0);
  st.n = cf.tip_force;
  st.m = cf.tip_torque;
  return st;
}

}  // namespace testing
}  // namespace helix_rod::core
