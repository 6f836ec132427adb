#include "helix_rod/follow/report.h"

#include <algorithm>
#include <cmath>

#include "helix_rod/equilibria/clamped_summary.h"
#include "helix_rod/util.h"

namespace helix_rod::core {

namespace {

/// The fields every equilibrium has: status, length, diameter, method "direct", no verdict.
RodReport baseReport(Status status, double length, double diameter) {
  RodReport r;
  r.status = status;
  r.length = length;
  r.diameter = diameter;
  r.method = "direct";
  clearVerdict(&r);
  return r;
}

}  // namespace

RodReport helixReport(const HelixBranch& b, double diameter) {
  RodReport c = baseReport(b.status, b.length, diameter);
#define HELIX_ROD_COPY(field) c.field = b.field;
  HELIX_ROD_BRANCH_FIELDS(HELIX_ROD_COPY)
#undef HELIX_ROD_COPY
  c.roots.assign(b.roots.begin(), b.roots.end());
  c.fold = b.root_type == RootType::FOLD;
  c.bending_strain = 0.5 * b.curvature * diameter;
  const SelfContact sc = helixSelfContact(b, diameter);
  c.self_contact = sc.contact;
  c.contact_distance = sc.distance;
  // The base wrench n(0) = F_vec, m(0) = M_vec + (r(L) - r(0)) x F_vec (physics.md §2); the base is at the origin.
  Vec3 F, M;
  branchWrench(b, &F, &M);
  c.base_force = F;
  c.base_moment = M + b.tip_pose.position.cross(F);
  return c;
}

RodReport ellipticReport(const EllipticConfiguration& cf, double diameter, const SelfContact& contact) {
  RodReport c = baseReport(Status::GENERAL, cf.length, diameter);
  const EllipticCurve& cv = cf.curve;
  c.message = cv.is_helix ? "the constants are a helix (double root of f)" : "";
  // A general configuration has no single radius or angle; for the helix limit they are exact.
  c.theta = std::acos(std::clamp(cv.g1, -1.0, 1.0));  // at the base (a turning point)
  if (cv.is_helix) {
    c.radius = cv.rho_max;
    c.helix_angle = 0.5 * kPi - c.theta;
  }
  c.twist_rate = cv.twist_rate;
  c.axial_force = cv.force;
  c.axial_moment = cv.axial_moment;
  c.twist_moment = cv.twist_moment;
  c.tension = cv.force * cv.g1 > 0.0 && cv.force * cv.g2 > 0.0;  // n . t > 0 all along the rod
  c.a = cv.constants.a;
  c.l = cv.constants.l;
  c.m = cv.constants.m;
  c.p = cv.constants.p;
  c.roots.assign(cf.roots.begin(), cf.roots.end());
  c.axis_point = cf.axis_point;
  c.axis_direction = Vec3::UnitZ();
  c.tip_pose = Pose{cf.position.back(), cf.orientation.back()};
  c.base_pose = Pose{cf.position.front(), cf.orientation.front()};
  c.residual = cf.residual;
  c.energy = elasticEnergy(cf);
  c.curvature = maxCurvature(cv);  // the largest along the rod
  c.bending_strain = 0.5 * c.curvature * diameter;
  c.self_contact = contact.contact;
  c.contact_distance = contact.distance;
  c.k2 = cv.k2;
  c.period = std::isfinite(cv.period) ? cv.period : 0.0;
  c.rho_min = cv.rho_min;
  c.rho_max = cv.rho_max;
  c.branch_count = 1;
  // n(0) = F e_z; m(0) about the base point, from the closed form at s = 0.
  c.base_force = Vec3(0.0, 0.0, cv.force);
  c.base_moment = evaluateAt(cv, 0.0).moment;
  return c;
}

RodReport clampedReport(const ClampedEquilibrium& e, Boundary boundary, const std::vector<CenterlineSample>& samples,
                        double diameter) {
  const ClampedRod& c = e.rod;
  RodReport r = baseReport(e.status, c.rod.length, diameter);
  r.message = e.message;
  r.boundary = boundary;
  r.base_force = e.base_force;
  r.base_moment = e.base_moment;
  r.tip_pose = e.tip_pose;
  const ClampedSummary s = clampedSummary(e, samples, diameter);
#define HELIX_ROD_COPY(field) r.field = s.field;
  HELIX_ROD_CLAMPED_SUMMARY_FIELDS(HELIX_ROD_COPY)
#undef HELIX_ROD_COPY
  r.a = e.constants.a;
  r.l = e.constants.l;
  r.m = e.constants.m;
  r.p = e.constants.p;
  if (c.form == ClampedForm::ELLIPTIC) r.roots.assign(e.roots.begin(), e.roots.end());
  r.energy = e.energy;
  r.curvature = e.max_curvature;
  r.bending_strain = 0.5 * e.max_curvature * diameter;
  r.residual = e.residual;
  r.iterations = std::max(0, e.iterations);
  if (e.status == Status::GENERAL) {
    r.k2 = e.k2;
    r.period = std::isfinite(c.curve.period) ? c.curve.period : 0.0;
    r.rho_min = c.curve.rho_min;
    r.rho_max = c.curve.rho_max;
  }
  r.self_contact = s.contact.contact;
  r.contact_distance = s.contact.distance;
  return r;
}

RodReport errorReport(Status status, const std::string& message) {
  RodReport r;
  r.status = status;
  r.message = message;
  return r;
}

void clearVerdict(RodReport* r, const std::string& why) {
  r->stability = Stability::UNKNOWN;
  r->conjugate_point = 0.0;
  r->stability_margin = 0.0;
  r->stability_note = why;
  r->snapped = false;
}

void applyVerdict(const StabilityVerdict& v, RodReport* r) {
  r->stability = v.stability;
  r->conjugate_point = v.conjugate_point;
  r->stability_margin = v.stability == Stability::UNKNOWN ? 0.0 : v.margin;
  r->stability_note = v.note;
}

}  // namespace helix_rod::core
