// Internal to the core (not installed): Newton on the closed-form chart at one fixed target, the solver of
// clamped_solve.cpp (newton(): Broyden updates, restarts from a fresh Jacobian, exact where available, also after
// every Broyden step that does not halve |R|), for the search of clamped_search.cpp.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "helix_rod/equilibria/clamped.h"

namespace helix_rod::core {
namespace clamped_internal {

using Vec6 = Eigen::Matrix<double, 6, 1>;

/// Rotation vector of a unit quaternion (shortest, continuous at identity) [rad]: the solver's orientation residual.
Vec3 rotationVector(const Quat& q);

/// The inverse of SO(3)'s left Jacobian at the rotation vector @p th: d(log(exp(w) R)) = J_l^-1(log R) w.
Eigen::Matrix3d leftJacobianInverse(const Vec3& th);

/**
 * Early exits of the search's cold starts (issue 15). Measured on 100 random held-tip queries (320 Newton runs each):
 * 19235 of the 20233 runs that converged reached a solution found before (48 % of the chart evaluations), and the
 * runs that used up their 40 iterations without converging took another 24 %. A run stops, as not converged, when
 * - it contracts onto a solution already found: within `radius` of it (in the search's basin metric, the unknowns
 *   weighted by `weight`) and at most half as far as at the previous iterate (Newton's quadratic basin); or
 * - it stalls: over the last `stall_window` iterations min |R| has not fallen below 0.9 of its earlier minimum,
 *   while |R| > 1e-2 (a run on its way to a solution plateaus for up to ~10 iterations, then converges).
 * Simulated on the traces of those 32000 runs, the two rules lost none of the 10-24 distinct solutions per target.
 */
template <int N>
struct ColdStartGuard {
  const std::vector<Eigen::Matrix<double, N, 1>>* known = nullptr;  ///< solutions found so far (gauged as the run)
  Eigen::Matrix<double, N, 1> weight = Eigen::Matrix<double, N, 1>::Ones();
  double radius = 0.3;
  int stall_window = 12;  ///< 0: no stall exit
};

/**
 * CLAMPED_POSE at tip pose @p tip from the scaled unknowns *x = (n L^2/A, m(0) L/A), at most @p max_it iterations;
 * true when converged (to the rounding floor), *x the solution. @p symmetric: the target is invariant under
 * rotations about x (minimum-norm steps, gauge m(0).y = 0, m(0).z >= 0). Adds its chart evaluations to *evals.
 */
bool newtonPose(const Rod& rod, const Pose& tip, bool symmetric, Vec6* x, int max_it, long* evals,
                const ColdStartGuard<6>* guard = nullptr);

/// CLAMPED_WRENCH under the dead load (F, M) from *x = m(0) L/A (n = F); as newtonPose.
bool newtonWrench(const Rod& rod, const Vec3& F, const Vec3& M, bool symmetric, Vec3* x, int max_it, long* evals,
                  const ColdStartGuard<3>* guard = nullptr);

/// The most a run's |R|_inf may exceed the rounding floor when it stops with a step below the unknowns' rounding and
/// still counts as converged (the floor estimate can be low where the closed form is ill-conditioned, near k = 1).
constexpr double kFloorSlack = 1e3;

/// The largest |R|_inf (scaled) at which newtonPose counts x as converged at @p tip: kFloorSlack times its floor.
double poseAcceptance(const Rod& rod, const Pose& tip, const Vec6& x);

/// The same for newtonWrench under (F, M).
double wrenchAcceptance(const Rod& rod, const Vec3& F, const Vec3& M, const Vec3& x);

/// The equilibrium of a converged x of newtonPose: chart, residual and a fresh forward-difference Jacobian.
ClampedEquilibrium poseEquilibrium(const Rod& rod, const Pose& tip, bool symmetric, const Vec6& x, long* evals);

/// The equilibrium of a converged x of newtonWrench.
ClampedEquilibrium wrenchEquilibrium(const Rod& rod, const Vec3& F, const Vec3& M, bool symmetric, const Vec3& x,
                                     long* evals);

}  // namespace clamped_internal
}  // namespace helix_rod::core
