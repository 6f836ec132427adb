/**
 * @file shooting.h
 * @brief Reference solver for the clamped rod: shooting over the Cosserat ODE (cosserat.h, GSL odeiv2) with a
 * Levenberg-Marquardt (or damped Newton) solve of the base-wrench unknowns, the method of Till, Aloi & Rucker
 * (2019, "Real-time dynamics of soft and continuum robots based on Cosserat rod models", their static examples:
 * guess the base wrench, integrate to the tip, drive the tip boundary-condition residual to zero).
 *
 * Same conventions as clamped.h: base clamped at the origin with d1 = y, d2 = z, d3 = x; unknowns and residuals
 * scaled by A/L (moments) and A/L^2 (forces); residual
 *  - dead tip load (3 unknowns m(0)): (m(L) - M) L/A with n = F;
 *  - held tip (6 unknowns n, m(0)): ((r(L) - r_T)/L, rotation vector of Q_T^-1 Q(L)).
 * The Jacobian is by forward differences (one integration per unknown; central, two, with central_differences).
 * Independent of the closed form: the benchmark's baseline and a cross-check of clamped.h. ROS-free.
 */
#pragma once

#include <string>

#include "helix_rod/equilibria/helix.h"
#include "helix_rod/reference/cosserat.h"

namespace helix_rod::core {

struct ShootingOptions {
  CosseratOptions ode;            ///< integrator and its tolerances (the accuracy setting)
  int max_iterations = 60;        ///< LM iterations
  double tolerance = 1e-11;       ///< on the scaled residual (inf-norm)
  bool levenberg_marquardt = true;  ///< false: Newton with backtracking
  /// Central differences for the Jacobian (two integrations per unknown) instead of forward ones: a stiff rod's
  /// Jacobian has singular values ~1e-7 of its largest, below a forward difference's error (the multi-start uses them).
  bool central_differences = false;
};

struct ShootingResult {
  bool converged = false;
  std::string message;              ///< why not (or empty)
  Vec3 base_force = Vec3::Zero();   ///< n [N]
  Vec3 base_moment = Vec3::Zero();  ///< m(0) [N m]
  CosseratState tip;                ///< the integrated state at s = L
  double residual = 0.0;            ///< scaled residual (inf-norm)
  int iterations = 0;
  long integrations = 0;            ///< ODE solves
  long evaluations = 0;             ///< right-hand-side evaluations
};

/// The clamp's base state (clamped.h conventions): r = 0, d1 = y, d2 = z, d3 = x, n, m(0) = @p m0.
CosseratState clampBaseState(const Vec3& n, const Vec3& m0);

/// Cantilever under a dead tip load (F, M) from the guess m(0) = @p m0_guess.
ShootingResult shootClampedWrench(const Rod& rod, const Vec3& force, const Vec3& torque, const Vec3& m0_guess,
                                  const ShootingOptions& opt = ShootingOptions());

/// Both ends clamped, tip pose @p tip (material frame x = d3), from the guess (@p n_guess, @p m0_guess).
ShootingResult shootClampedPose(const Rod& rod, const Pose& tip, const Vec3& n_guess, const Vec3& m0_guess,
                                const ShootingOptions& opt = ShootingOptions());

}  // namespace helix_rod::core
