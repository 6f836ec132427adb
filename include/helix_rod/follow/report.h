/**
 * @file report.h
 * @brief What one equilibrium reports (the fields of helix_rod/RodConfiguration, ROS-free): built here from a helix
 *        branch, a general configuration or a clamped equilibrium, so that the node's conversion only copies.
 *        Quantities that do not apply are 0, never NaN.
 */
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "helix_rod/equilibria/clamped.h"
#include "helix_rod/equilibria/elliptic.h"
#include "helix_rod/equilibria/general.h"
#include "helix_rod/equilibria/helix.h"
#include "helix_rod/geometry/centerline.h"
#include "helix_rod/stability/stability.h"

namespace helix_rod::core {

/// How the rod is held. Same numbering as RodConfiguration.msg's BOUNDARY_*.
enum class Boundary : std::uint8_t {
  FREE = 0,          ///< the helix modes: the solution places the base
  CLAMPED = 1,       ///< base clamped, dead load on the free tip (cantilever)
  BOTH_CLAMPED = 2,  ///< base and tip clamped (tip pose held)
};

/// One equilibrium as RodConfiguration reports it (see msg/RodConfiguration.msg for each field's meaning and unit).
struct RodReport {
  Status status = Status::OK;
  std::string message;
  double radius = 0.0, theta = 0.0, helix_angle = 0.0, pitch = 0.0, turns = 0.0;
  double curvature = 0.0, torsion = 0.0, twist_rate = 0.0;
  double axial_force = 0.0, axial_moment = 0.0, twist_moment = 0.0;
  int chi = 0, handedness = 0;
  bool tension = false;
  double a = 0.0, l = 0.0, m = 0.0, p = 0.0;  ///< the paper's constants
  std::vector<double> roots;                  ///< of f, ascending
  Vec3 axis_point = Vec3::Zero();
  Vec3 axis_direction = Vec3::Zero();
  Pose tip_pose, base_pose;
  double residual = 0.0;
  double solve_time = 0.0;  ///< [s]
  int branch_index = 0, branch_count = 0;
  std::string method;
  double beta = 0.0, energy = 0.0;
  bool fold = false;
  double fold_measure = 0.0;
  bool branch_lost = false;
  double length = 0.0, diameter = 0.0, bending_strain = 0.0;
  int iterations = 0;
  bool self_contact = false;
  double contact_distance = 0.0;
  double k2 = 0.0, period = 0.0, rho_min = 0.0, rho_max = 0.0;  ///< GENERAL only
  Boundary boundary = Boundary::FREE;
  Vec3 base_force = Vec3::Zero();   ///< n(0) [N]
  Vec3 base_moment = Vec3::Zero();  ///< m(0) about the base point [N m]
  Stability stability = Stability::UNKNOWN;
  double conjugate_point = 0.0, stability_margin = 0.0;
  std::string stability_note;
  bool snapped = false;
  /// Gravity (manipulation/gravity.h; 0 when no density is given): w L^3 / A and the estimated sag relative to L.
  double gravity_number = 0.0, gravity_sag = 0.0;
};

/// The RodReport fields a HelixBranch has under the same name (helixReport copies them).
#define HELIX_ROD_BRANCH_FIELDS(X)                                                                                 \
  X(radius) X(theta) X(helix_angle) X(pitch) X(turns) X(curvature) X(torsion) X(twist_rate) X(axial_force)         \
  X(axial_moment) X(twist_moment) X(chi) X(handedness) X(tension) X(a) X(l) X(m) X(p) X(axis_point)                \
  X(axis_direction) X(tip_pose) X(base_pose) X(residual) X(beta) X(energy) X(fold_measure)

/// The RodReport fields a ClampedSummary has under the same name (clampedReport copies them; the helix fields are 0
/// unless the equilibrium is an exact helix).
#define HELIX_ROD_CLAMPED_SUMMARY_FIELDS(X)                                                                        \
  X(axis_point) X(axis_direction) X(axial_force) X(axial_moment) X(twist_moment) X(twist_rate) X(radius) X(theta)  \
  X(helix_angle) X(pitch) X(turns) X(torsion) X(chi) X(handedness) X(tension)

/// The RodReport fields RodConfiguration has under the same name and type (the node's conversion copies them).
#define HELIX_ROD_REPORT_MESSAGE_FIELDS(X)                                                                         \
  X(message) X(radius) X(theta) X(helix_angle) X(pitch) X(turns) X(curvature) X(torsion) X(twist_rate)             \
  X(axial_force) X(axial_moment) X(twist_moment) X(tension) X(a) X(l) X(m) X(p) X(roots) X(residual) X(solve_time) \
  X(method) X(beta) X(energy) X(fold) X(fold_measure) X(branch_lost) X(length) X(diameter) X(bending_strain)       \
  X(self_contact) X(contact_distance) X(k2) X(period) X(rho_min) X(rho_max) X(conjugate_point) X(stability_margin) \
  X(stability_note) X(snapped) X(gravity_number) X(gravity_sag)

/// A helix branch of a rod of diameter @p diameter: every field of the branch, self-contact in closed form
/// (helixSelfContact), the base wrench n(0) = F, m(0) = M + r(L) x F, boundary FREE, method "direct", no verdict.
/// branch_index, branch_count, solve_time and message are left to the caller.
RodReport helixReport(const HelixBranch& b, double diameter);

/// A general configuration (CONSTANTS): status GENERAL; theta at the base, the helix limit's radius and angle,
/// tension n . t > 0 all along, energy, the largest curvature, @p contact (on the samples), k^2, period, rho range,
/// the base wrench (F e_z, m(0)), no verdict.
RodReport ellipticReport(const EllipticConfiguration& cf, double diameter, const SelfContact& contact);

/**
 * @brief A clamped equilibrium (CLAMPED_WRENCH, CLAMPED_POSE, BASE_WRENCH): status, @p boundary, base wrench, tip
 * pose and base pose (identity) in the material frame, the paper's constants, the summary (clamped_summary.h:
 * central axis, constants along the rod, the helix fields of an exact helix, tension and self-contact on
 * @p samples), energy, the largest curvature, residual and iterations, method "direct", no verdict. k2, period,
 * rho_min, rho_max only for status GENERAL.
 */
RodReport clampedReport(const ClampedEquilibrium& e, Boundary boundary, const std::vector<CenterlineSample>& samples,
                        double diameter);

/// An error: status and message set, every number 0, identity poses.
RodReport errorReport(Status status, const std::string& message);

/// No verdict computed: STABILITY_UNKNOWN with @p why in stability_note, not snapped.
void clearVerdict(RodReport* r, const std::string& why = "not computed (compute_stability false)");

/// The verdict's fields: stability, conjugate point, margin (0 when UNKNOWN) and note.
void applyVerdict(const StabilityVerdict& v, RodReport* r);

}  // namespace helix_rod::core
