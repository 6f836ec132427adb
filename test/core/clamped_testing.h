// Shared by the clamped-rod tests: the Cosserat integration from a clamp's base wrench (the independent
// reference), frame distances, and rods over six decades of size and stiffness.
#pragma once

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "helix_rod/equilibria/clamped.h"
#include "helix_rod/reference/cosserat.h"
#include "helix_rod/reference/shooting.h"

namespace helix_rod::core {
namespace testing {

/// Angle of the rotation between two frames (quaternions), stable for tiny angles [rad].
inline double frameAngle(const Quat& a, const Quat& b) {
  const Quat d = a.conjugate() * b;
  return 2.0 * std::atan2(d.vec().norm(), std::fabs(d.w()));
}

/// Angle between two director matrices (columns d1, d2, d3) [rad].
inline double frameAngle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  Eigen::Matrix3d R = a.transpose() * b;
  // Re-orthonormalise (the integrator's directors drift by ~its tolerance).
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  R = svd.matrixU() * svd.matrixV().transpose();
  return frameAngle(Quat::Identity(), Quat(R));
}

/// Directors (d1, d2, d3) of a material-frame quaternion (x = d3, y = d1, z = d2).
inline Eigen::Matrix3d directors(const Quat& q) {
  const Eigen::Matrix3d Q = q.toRotationMatrix();
  Eigen::Matrix3d D;
  D << Q.col(1), Q.col(2), Q.col(0);
  return D;
}

/// The clamp's base state: r = 0, d1 = y, d2 = z, d3 = x, base wrench (n, m0).
inline CosseratState clampBase(const Vec3& n, const Vec3& m0) { return clampBaseState(n, m0); }

/// Largest deviations of a clamped rod from the Cosserat integration of its base wrench, over n_out points.
struct ChartErrors {
  bool ok = false;
  double pos = 0.0;     ///< max |r - r_ode| / L
  double frame = 0.0;   ///< max rotation angle between the frames [rad]
  double moment = 0.0;  ///< max |m - m_ode| / (|m0| + |n| L + A/L)
  double tip_pos = 0.0, tip_frame = 0.0;
};

inline ChartErrors compareWithCosserat(const ClampedRod& c, std::size_t n_out = 41, double tol = 1e-14) {
  ChartErrors e;
  CosseratOptions opt;
  opt.abs_tol = opt.rel_tol = tol;
  const double L = c.rod.length;
  const CosseratResult co = integrateCosserat(c.rod.stiffness, clampBase(c.base_force, c.base_moment), 0.0, L,
                                              n_out, opt);
  if (!co.ok) return e;
  const double mscale = c.base_moment.norm() + c.base_force.norm() * L + c.rod.stiffness.A / L;
  for (std::size_t i = 0; i < co.s.size(); ++i) {
    const CosseratState st = clampedState(c, co.s[i]);
    const double dp = (st.r - co.states[i].r).norm() / L;
    const double df = frameAngle(st.D, co.states[i].D);
    e.pos = std::max(e.pos, dp);
    e.frame = std::max(e.frame, df);
    e.moment = std::max(e.moment, (st.m - co.states[i].m).norm() / mscale);
    if (i + 1 == co.s.size()) e.tip_pos = dp, e.tip_frame = df;
  }
  e.ok = true;
  return e;
}

/// A random unit vector (isotropic).
inline Vec3 randomUnit(std::mt19937_64& g) {
  std::normal_distribution<double> N(0.0, 1.0);
  Vec3 v(N(g), N(g), N(g));
  return v / v.norm();
}

/// A log-uniform random number in [lo, hi].
inline double logUniform(std::mt19937_64& g, double lo, double hi) {
  std::uniform_real_distribution<double> U(std::log(lo), std::log(hi));
  return std::exp(U(g));
}

/// A rod by its material and geometry (E [Pa], nu, d [m], L [m]).
inline Rod makeRod(double E, double nu, double d, double L) {
  core::RodParameters p;
  p.youngs_modulus = E;
  p.poisson_ratio = nu;
  p.diameter = d;
  p.length = L;
  return Rod::fromParameters(p);
}

struct NamedRod {
  const char* name;
  Rod rod;
};

/// Six decades of size and stiffness: a 20 um NiTi micro wire (A ~ 6e-10 N m^2 ... ) to a 20 m steel bar.
inline std::vector<NamedRod> decadeRods() {
  return {
      {"micro wire 20um x 2mm", makeRod(75e9, 0.33, 20e-6, 2e-3)},
      {"paper rod 5mm x 40mm", makeRod(3.89e9, 0.25, 5e-3, 0.040)},
      {"silicone 2mm x 0.3m", makeRod(1e6, 0.49, 2e-3, 0.3)},
      {"nitinol 0.5mm x 0.25m", makeRod(75e9, 0.33, 0.5e-3, 0.25)},
      {"steel bar 50mm x 20m", makeRod(200e9, 0.3, 0.05, 20.0)},
  };
}

}  // namespace testing
}  // namespace helix_rod::core
