// Shared by the manipulation tests (issue 18; the core's and test/node/test_manipulation.cpp): the steel
// rod, and the independent checks of a held equilibrium: the Cosserat integration of its base wrench
// (reference/cosserat.h), the discrete rod's Hessian (reference/discrete_rod.h), and a fine natural-parameter
// continuation by shooting over the Cosserat integrator (reference/shooting.h).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "clamped_testing.h"
#include "helix_rod/equilibria/clamped.h"
#include "helix_rod/manipulation/chart_validity.h"
#include "helix_rod/reference/cosserat.h"
#include "helix_rod/reference/discrete_rod.h"
#include "helix_rod/reference/shooting.h"

namespace helix_rod::core {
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

/// The branch an independent natural-parameter continuation follows along pose(f), f from 0: shooting over the
/// Cosserat integrator from the previous solution, steps halved where it fails or jumps, until the steps fall
/// below 1e-7 (the fold) or f reaches f_end.
struct FineBranch {
  std::vector<double> f;
  std::vector<Vec3> n, m;
  double fold = -1.0;  ///< the last f reached when the steps collapsed (-1: reached f_end)
};

inline FineBranch fineContinuation(const Rod& rod, const Vec3& n0, const Vec3& m0,
                                   const std::function<Pose(double)>& pose, double f_end, double df0) {
  FineBranch b;
  b.f = {0.0};
  b.n = {n0};
  b.m = {m0};
  ShootingOptions o;
  o.ode.abs_tol = o.ode.rel_tol = 1e-12;
  o.tolerance = 1e-11;
  double df = df0;
  while (b.f.back() < f_end) {
    if (df < 1e-7) {
      b.fold = b.f.back();
      break;
    }
    const double f1 = std::min(f_end, b.f.back() + df);
    const ShootingResult r = shootClampedPose(rod, pose(f1), b.n.back(), b.m.back(), o);
    const double jump = (chartPoint(rod, r.base_force, r.base_moment) - chartPoint(rod, b.n.back(), b.m.back())).norm();
    if (!r.converged || jump > 0.5) {
      df *= 0.5;
      continue;
    }
    b.f.push_back(f1);
    b.n.push_back(r.base_force);
    b.m.push_back(r.base_moment);
    df = std::min(df0, 2.0 * df);
  }
  return b;
}

}  // namespace manipulation_testing
}  // namespace helix_rod::core
