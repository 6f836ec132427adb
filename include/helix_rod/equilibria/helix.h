/**
 * @file helix.h
 * @brief Helical equilibria of an isotropic Kirchhoff rod under an end wrench (physics.md §2–6, §8).
 *
 * ROS-free: Eigen only. All vectors are expressed in the base frame; the rod's base (s = 0) is at the
 * origin of that frame, its tip at s = L. SI units.
 *
 * Conventions (physics.md §2): the load (F_vec, M_vec) acts ON the rod at its tip, the moment taken about
 * the tip point. A branch is a signed angle beta between the tip tangent and the helix axis k, with
 * theta = |beta|, chi = sign(beta); t = sin(beta) e_psi + cos(beta) k at the tip.
 */
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "helix_rod/material.h"

namespace helix_rod::core {

using Vec3 = Eigen::Vector3d;
using Quat = Eigen::Quaterniond;

/// Same numbering as RodConfiguration.msg.
enum class Status : std::uint8_t {
  OK = 0,              ///< a helix with positive radius
  STRAIGHT = 1,        ///< |M_perp| = 0 (to rounding): straight twisted rod along +-F
  NO_EQUILIBRIUM = 2,  ///< the load admits no equilibrium of the requested kind
  INVALID_INPUT = 3,   ///< NaN/Inf, zero load, invalid rod: see message
  PURE_COUPLE = 4,     ///< F = 0 (to rounding): pure couple, axis along M, straight rod along +-M
  GENERAL = 5,         ///< a non-helical elliptic configuration (see elliptic.h)
};

/// Human-readable status name ("OK", "STRAIGHT", ...).
const char* toString(Status s);

/// Whether a branch is a simple root of h(beta) or (nearly) a fold h(beta) = h'(beta) = 0.
enum class RootType : std::uint8_t { SIMPLE = 0, FOLD = 1 };

/// The roots of f (physics.md §6) of one branch, ascending: fixed storage for up to three, so that a branch
/// carries no heap allocation. Iterates and indexes like a std::vector<double>.
struct RootList {
  std::array<double, 3> values{{0.0, 0.0, 0.0}};  ///< the first `count` are the roots, ascending
  std::size_t count = 0;                           ///< number of roots (2 or 3)
  std::size_t size() const { return count; }
  bool empty() const { return count == 0; }
  const double* begin() const { return values.data(); }
  const double* end() const { return values.data() + count; }
  double operator[](std::size_t i) const { return values[i]; }
};

/// A rigid pose in the base frame.
struct Pose {
  Vec3 position = Vec3::Zero();
  Quat orientation = Quat::Identity();
};

/**
 * @brief One helical equilibrium branch, fully described.
 *
 * Quantities that do not apply to a status are 0 (never NaN): e.g. pitch and turns of a straight rod.
 */
struct HelixBranch {
  Status status = Status::OK;
  double beta = 0.0;       ///< signed tip angle between tangent and axis [rad], in (-pi, pi]
  double sin_beta = 0.0;   ///< sin(beta), kept separately for precision near 0 and pi
  double cos_beta = 1.0;   ///< cos(beta)
  double theta = 0.0;      ///< |beta| [rad], angle between tangent and axis
  int chi = 0;             ///< rotation sense about k, +-1 (0 for a straight rod)
  double radius = 0.0;     ///< R [m]
  double omega = 0.0;      ///< psi' = chi sin(theta)/R [rad/m], signed rotation rate about k
  double twist_rate = 0.0;     ///< u3 = M3 / C [rad/m]
  double axial_force = 0.0;    ///< F signed along k [N]
  double axial_moment = 0.0;   ///< M_par = m . k [N m]
  double twist_moment = 0.0;   ///< M3 = m . t [N m]
  double curvature = 0.0;      ///< kappa = sin^2(theta)/R [1/m]
  double torsion = 0.0;        ///< tau = chi sin(theta) cos(theta)/R [1/m]
  double pitch = 0.0;          ///< signed pitch along k, 2 pi R cot(theta) [m]
  double turns = 0.0;          ///< L sin(theta) / (2 pi R) [-]
  double helix_angle = 0.0;    ///< alpha = pi/2 - theta [rad]
  int handedness = 0;          ///< +1 right (chi cos(theta) > 0), -1 left, 0 undefined
  bool tension = false;        ///< F cos(theta) > 0 (n . t > 0)
  RootType root_type = RootType::SIMPLE;
  double fold_measure = 1.0;   ///< |h'(beta)| normalised; near 0 at a fold
  Vec3 axis_point = Vec3::Zero();      ///< a point of the helix axis [m]
  Vec3 axis_direction = Vec3::UnitZ(); ///< unit k
  Vec3 e_psi_tip = Vec3::UnitX();      ///< e_psi at the tip (unit)
  Vec3 e_rho_tip = Vec3::UnitY();      ///< e_rho at the tip (unit, from axis to tip)
  Pose tip_pose;   ///< position r(L); orientation: x = tangent, y = principal normal (-e_rho), z = binormal
  Pose base_pose;  ///< position 0 (base at the origin); orientation as tip_pose at s = 0
  // The paper's integral constants (physics.md §6) with zeta axis = k.
  double a = 0.0, l = 0.0, m = 0.0, p = 0.0;
  RootList roots;              ///< roots of f, ascending; the helix's double root appears twice
  double energy = 0.0;         ///< elastic energy L/2 (A kappa^2 + C u3^2) [J]
  double residual = 0.0;       ///< max relative error of equations (1), (2), (4)
  double length = 0.0;         ///< L [m] used to build this branch
  /// Condition estimate (>= 1, docs/stability.md): the branch's angles, radius, twist rate and tip position,
  /// each relative to its natural scale, are within condition * 2^-52 of the exact solution for these double
  /// inputs. About 1 for well-conditioned loads; large near folds (coinciding branches), where beta is only
  /// determined to ~sqrt(eps), and near the flat ring / straight limits of the axial problem.
  double condition = 1.0;
};

/// Result of an equilibrium solve: every branch, ascending beta.
struct Solution {
  Status status = Status::INVALID_INPUT;  ///< overall status (status of the branches or the error)
  std::string message;                    ///< empty on success, else why not
  std::vector<HelixBranch> branches;      ///< ascending beta
  double solve_time = 0.0;                ///< wall time of the solve [s]
  bool ok() const { return !branches.empty(); }
};

/// A rod ready to solve: stiffnesses and length.
struct Rod {
  Stiffness stiffness;
  double length = 0.0;
  static Rod fromParameters(const core::RodParameters& p) { return Rod{core::stiffness(p), p.length}; }
};

/**
 * @brief What defines one helical branch; buildBranch derives every field of HelixBranch from it (the direct
 * solvers and the steepest descent share it, so a branch means the same whichever method made it).
 * By default the twisting moment follows from (4) and the paper's constants from physics.md §6; a method that
 * has its own values (the steepest descent's converged constants) passes them.
 */
struct HelixSeed {
  Vec3 k = Vec3::UnitZ();       ///< unit axis
  Vec3 e_psi = Vec3::UnitX();   ///< unit, perpendicular to k, at the tip
  double F = 0.0;               ///< signed along k [N]
  double M_par = 0.0;           ///< m . k [N m]
  double R = 0.0;               ///< radius >= 0 [m]
  double sigma = 0.0;           ///< sin(beta)
  double c = 1.0;               ///< cos(beta)
  double omega = 0.0;           ///< sigma / R (or its limit) [1/m]
  Status status = Status::OK;
  double fold_measure = 1.0;
  double condition = 1.0;
  bool has_twist_moment = false;  ///< use twist_moment instead of (4)
  double twist_moment = 0.0;      ///< M3 [N m]
  bool has_constants = false;     ///< use a, l, m, p instead of physics.md §6
  double a = 0.0, l = 0.0, m = 0.0, p = 0.0;
};

/// Every field of the branch defined by @p seed on @p rod (geometry, poses, constants, energy, residual).
HelixBranch buildBranch(const Rod& rod, const HelixSeed& seed);

/// Empty if @p rod is valid (finite positive A, C and length), else why not.
std::string rodError(const Rod& rod);


/**
 * @brief Inverse problem A (physics.md §4): the full tip wrench -> every helical branch.
 * @param force  F_vec on the tip [N], base-frame components
 * @param torque M_vec on the tip about the tip point [N m], base-frame components
 */
Solution solveWrench(const Rod& rod, const Vec3& force, const Vec3& torque);

/**
 * @brief The branch the branch rule picks for a tip wrench, built alone (the node's path).
 *
 * Equal, field for field, to `solveWrench(rod, force, torque).branches[selectBranch(sol, previous)]`, with the
 * same status and message: the two share the root isolation, the per-branch scalars, the checks and the rule
 * (helix.cpp), and only the selected branch's poses are built (sin/cos of its base angle, two quaternions).
 */
struct SelectedBranch {
  Status status = Status::INVALID_INPUT;  ///< as Solution::status of solveWrench
  std::string message;                    ///< as Solution::message of solveWrench (empty on success)
  HelixBranch branch;                     ///< the selected branch (meaningful when ok())
  int index = -1;                         ///< its index in solveWrench's branches (ascending beta); -1: none
  int branch_count = 0;                   ///< number of branches solveWrench returns for this load
  double solve_time = 0.0;                ///< wall time of the solve [s]
  bool ok() const { return index >= 0; }
};

/**
 * @brief The selected branch of inverse problem A: with @p previous, the branch nearest to it (continuation: the
 * shape changes continuously with the load); without, the default rule of selectBranch. See SelectedBranch.
 */
SelectedBranch solveWrenchSelected(const Rod& rod, const Vec3& force, const Vec3& torque,
                                   const HelixBranch* previous = nullptr);

/// An interval of the signed tip angle that holds exactly one root of h(beta) (one helical branch) of a wrench.
struct BetaBracket {
  double lo = 0.0, hi = 0.0;  ///< lo <= beta <= hi [rad], within one half circle (cos(beta) of one sign)
  bool tension = false;       ///< the branch in it is under tension (n . t = F cos(beta) > 0)
};

/**
 * @brief The direct solver's root isolation for inverse problem A: one bracket per root of h it isolates (the
 * intervals of sin(beta) between -1, 0, 1, Y/Z and the critical points of the quartic, on the half circle of the
 * cos(beta) sign), ascending. For methods that need one start per branch (the steepest descent); they do not
 * contain the roots' values. Empty for straight rods, pure couples and invalid input. Near a fold two brackets can
 * hold a pair that solveWrench returns as one branch (roots within 1e-8 rad are merged).
 */
std::vector<BetaBracket> wrenchBrackets(const Rod& rod, const Vec3& force, const Vec3& torque);

/**
 * @brief Inverse problem B (physics.md §5): axial load -> the unique helix.
 *
 * The axis is the base frame's +z; the tip's e_psi is +x, so the tip wrench is F z + M_par z + F R x.
 * @param axial_force F signed along the axis [N]; @param axial_moment M_par [N m]; @param twist_moment M3 [N m]
 */
Solution solveAxial(const Rod& rod, double axial_force, double axial_moment, double twist_moment);

/**
 * @brief The branch rule. With @p previous: the branch nearest to it (smallest |beta - beta_prev|,
 * then tip-tangent angle), so shapes change continuously as the load changes. Without: the tension branch
 * of lowest elastic energy, else the branch of lowest energy.
 * @return index into sol.branches, or -1 if there are none.
 */
int selectBranch(const Solution& sol, const HelixBranch* previous = nullptr);

/// Distance used by selectBranch between two branches: |beta_a - beta_b| (wrapped to [0, pi]) plus 1e-3 times
/// the angle between the tip tangents sin(beta) e_psi_tip + cos(beta) axis_direction [rad].
double branchDistance(const HelixBranch& a, const HelixBranch& b);

/// The tip wrench (base frame) that holds branch @p b: F k and M_par k + F R e_psi.
void branchWrench(const HelixBranch& b, Vec3* force, Vec3* torque);

/// Position r(s) of the centerline of @p b in the base frame, s in [0, L].
Vec3 positionAt(const HelixBranch& b, double s);

/// Frame at s: columns tangent, principal normal (-e_rho), binormal.
Eigen::Matrix3d frameAt(const HelixBranch& b, double s);

}  // namespace helix_rod::core
