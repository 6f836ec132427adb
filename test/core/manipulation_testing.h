// Shared by the manipulation tests (issue 18): the steel rod, and the independent checks of a held
// equilibrium: the Cosserat integration of its base wrench (reference/cosserat.h) and the discrete rod's Hessian
// (reference/discrete_rod.h).
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "clamped_testing.h"
#include "helix_rod/equilibria/clamped.h"
#include "helix_rod/reference/cosserat.h"
#include "helix_rod/reference/discrete_rod.h"
#include "helix_rod/reference/shooting.h"

namespace helix_rod {
namespace manipulation_testing {

/// The rod: steel, E = 200 GPa, nu = 0.3, d = 2 mm, L = 0.5 m.
inline core::RodParameters steelRod() {
  core::RodParameters p;
  p.youngs_modulus = 200e9;
  p.poisson_ratio = 0.3;
  p.diameter = 2e-3;
  p.length = 0.5;
  return p;
}

/// A tip pose from a position in units of L and a rotation vector [rad].
inline Pose tipPose(double L, const Vec3& position_in_L, const Vec3& rotation = Vec3::Zero()) {
  Pose p;
  p.position = position_in_L * L;
  if (rotation.norm() > 0.0) p.orientation = Quat(Eigen::AngleAxisd(rotation.norm(), rotation.normalized()));
  return p;
}

/// Where the Cosserat integration of (n, m(0)) puts the tip, against @p tip: position error / L and frame error.
struct TipError {
  bool ok = false;
  double position = 0.0;
  double frame = 0.0;
};

inline TipError cosseratTipError(const Rod& rod, const Vec3& n, const Vec3& m0, const Pose& tip) {
  CosseratOptions o;
  o.abs_tol = o.rel_tol = 1e-13;
  const CosseratResult r = integrateCosserat(rod.stiffness, clampBaseState(n, m0), 0.0, rod.length, 2, o);
  TipError e;
  if (!r.ok) return e;
  e.ok = true;
  e.position = (r.states.back().r - tip.position).norm() / rod.length;
  e.frame = testing::frameAngle(r.states.back().D, testing::directors(tip.orientation));
  return e;
}

/// The smallest eigenvalue of the discrete held rod's energy Hessian (N segments) set up from the Cosserat
/// integration of (n, m(0)) and solved: > 0 positive definite (stable).
inline double discreteHeldMinEigenvalue(const Rod& rod, const Vec3& n, const Vec3& m0, std::size_t N) {
  const CosseratResult r = integrateCosserat(rod.stiffness, clampBaseState(n, m0), 0.0, rod.length, N + 1);
  EXPECT_TRUE(r.ok) << r.message;
  HeldDiscreteRod held = heldDiscreteRodFrom(rod.stiffness, rod.length, r.states);
  DiscreteRodOptions o;
  o.tolerance = 1e-10;
  const DiscreteRodResult solved = held.solve(o);
  EXPECT_TRUE(solved.converged) << solved.message << " residual " << solved.residual;
  const DiscreteHessian H = held.hessian();
  EXPECT_TRUE(H.ok) << H.message;
  return H.min_eigenvalue;
}

}  // namespace manipulation_testing
}  // namespace helix_rod
