/**
 * @file multistart.h
 * @brief Reference for the search of clamped_search.h: every equilibrium a plain multi-start of the shooting
 * reference (shooting.h: the Cosserat ODE integrated with GSL, Levenberg-Marquardt) finds at one target, from
 * random base wrenches in the search box. Independent of the closed form (no chart, no atlas); used by the tests
 * and by bench/search_coverage to measure the search's completeness. ROS-free.
 *
 * Shooting with central-difference Jacobians (stiff rods, shooting.h). Starts (seeded, deterministic): n = 200 u1^3
 * e1, m(0) = 40 u2^2 e2 (scaled by A/L^2, A/L; u uniform in [0, 1], e uniform on the sphere): every wrench of the box
 * can be drawn, small ones more often (where the stable equilibria are). Each start is solved at a loose ODE tolerance
 * (search), a converged one is polished at the tight one (polish) and kept when its base wrench differs from every
 * kept one by more than 1e-6 (scaled, relative) — for a target with a continuous symmetry about x (axisymmetricTarget
 * / axisymmetricLoad in clamped_search.h), after turning it about x to m(0).y = 0, m(0).z >= 0.
 */
#pragma once

#include <vector>

#include "helix_rod/reference/shooting.h"

namespace helix_rod::core {

/// Settings of the multi-start.
struct MultistartOptions {
  int starts = 200;              ///< random starts
  unsigned seed = 1;             ///< of the starts
  double force_box = 200.0;      ///< |n| L^2/A of the starts at most
  double moment_box = 40.0;      ///< |m(0)| L/A of the starts at most
  double search_tolerance = 1e-9;   ///< ODE tolerance while searching
  double polish_tolerance = 1e-13;  ///< ODE tolerance of the polish
  bool symmetric = false;        ///< the target is invariant under rotations about x: dedup modulo the rotation
};

/// What the multi-start found.
struct MultistartResult {
  std::vector<ShootingResult> solutions;  ///< distinct converged solutions (polished), in the order found
  int converged = 0;                      ///< starts that converged (duplicates included)
  long integrations = 0;                  ///< ODE solves
};

/// Both ends clamped, tip at @p tip: the multi-start over (n, m(0)).
MultistartResult multistartClampedPose(const Rod& rod, const Pose& tip,
                                       const MultistartOptions& opt = MultistartOptions());

/// Cantilever under the dead tip load (@p force, @p torque): the multi-start over m(0) (n = F).
MultistartResult multistartClampedWrench(const Rod& rod, const Vec3& force, const Vec3& torque,
                                         const MultistartOptions& opt = MultistartOptions());

}  // namespace helix_rod::core
