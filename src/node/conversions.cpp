#include "helix_rod/ros/conversions.h"

#include <algorithm>
#include <cmath>

namespace helix_rod {

geometry_msgs::Pose toPoseMsg(const Pose& p) {
  geometry_msgs::Pose m;
  m.position.x = p.position.x();
  m.position.y = p.position.y();
  m.position.z = p.position.z();
  m.orientation.x = p.orientation.x();
  m.orientation.y = p.orientation.y();
  m.orientation.z = p.orientation.z();
  m.orientation.w = p.orientation.w();
  return m;
}

geometry_msgs::Wrench toWrenchMsg(const Vec3& force, const Vec3& torque) {
  geometry_msgs::Wrench w;
  w.force.x = force.x();
  w.force.y = force.y();
  w.force.z = force.z();
  w.torque.x = torque.x();
  w.torque.y = torque.y();
  w.torque.z = torque.z();
  return w;
}

RodConfiguration toConfigurationMsg(const HelixBranch& b, const std_msgs::Header& header, double diameter) {
  RodConfiguration c;
  c.header = header;
  c.status = static_cast<uint8_t>(b.status);
  c.radius = b.radius;
  c.theta = b.theta;
  c.helix_angle = b.helix_angle;
  c.pitch = b.pitch;
  c.turns = b.turns;
  c.curvature = b.curvature;
  c.torsion = b.torsion;
  c.twist_rate = b.twist_rate;
  c.axial_force = b.axial_force;
  c.axial_moment = b.axial_moment;
  c.twist_moment = b.twist_moment;
  c.chi = static_cast<int8_t>(b.chi);
  c.handedness = static_cast<int8_t>(b.handedness);
  c.tension = b.tension;
  c.a = b.a;
  c.l = b.l;
  c.m = b.m;
  c.p = b.p;
  c.roots.assign(b.roots.begin(), b.roots.end());
  c.axis_point.x = b.axis_point.x();
  c.axis_point.y = b.axis_point.y();
  c.axis_point.z = b.axis_point.z();
  c.axis_direction.x = b.axis_direction.x();
  c.axis_direction.y = b.axis_direction.y();
  c.axis_direction.z = b.axis_direction.z();
  c.tip_pose = toPoseMsg(b.tip_pose);
  c.base_pose = toPoseMsg(b.base_pose);
  c.residual = b.residual;
  c.beta = b.beta;
  c.energy = b.energy;
  c.fold = b.root_type == RootType::FOLD;
  c.fold_measure = b.fold_measure;
  c.length = b.length;
  c.diameter = diameter;
  c.bending_strain = 0.5 * b.curvature * diameter;
  const SelfContact sc = helixSelfContact(b, diameter);
  c.self_contact = sc.contact;
  c.contact_distance = sc.distance;
  c.method = "direct";
  // The base wrench n(0) = F_vec, m(0) = M_vec + (r(L) - r(0)) x F_vec (physics.md §2); the base is at the origin.
  Vec3 F, M;
  branchWrench(b, &F, &M);
  const Vec3 m0 = M + b.tip_pose.position.cross(F);
  c.boundary = RodConfiguration::BOUNDARY_FREE;
  c.base_wrench = toWrenchMsg(F, m0);
  annotateStability(&c);
  return c;
}

void annotateStability(RodConfiguration* c, const std::string& why) {
  c->stability = RodConfiguration::STABILITY_UNKNOWN;
  c->conjugate_point = 0.0;
  c->stability_margin = 0.0;
  c->stability_note = why;
  c->snapped = false;
}

void applyStability(const StabilityVerdict& v, RodConfiguration* c) {
  c->stability = static_cast<uint8_t>(v.stability);
  c->conjugate_point = v.conjugate_point;
  c->stability_margin = v.stability == Stability::UNKNOWN ? 0.0 : v.margin;
  c->stability_note = v.note;
}

RodConfiguration toConfigurationMsg(const EllipticConfiguration& cf, const std_msgs::Header& header,
                                    double diameter, const SelfContact& contact) {
  RodConfiguration c;
  c.header = header;
  c.status = static_cast<uint8_t>(Status::GENERAL);
  const EllipticCurve& cv = cf.curve;
  c.message = cv.is_helix ? "the constants are a helix (double root of f)" : "";
  // A general configuration has no single radius or angle; for the helix limit they are exact.
  c.theta = std::acos(std::clamp(cv.g1, -1.0, 1.0));  // at the base (a turning point)
  if (cv.is_helix) {
    c.radius = cv.rho_max;
    c.helix_angle = 0.5 * 3.14159265358979323846 - c.theta;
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
  c.axis_point.x = cf.axis_point.x();
  c.axis_point.y = cf.axis_point.y();
  c.axis_point.z = cf.axis_point.z();
  c.axis_direction.z = 1.0;
  c.tip_pose = toPoseMsg(Pose{cf.position.back(), cf.orientation.back()});
  c.base_pose = toPoseMsg(Pose{cf.position.front(), cf.orientation.front()});
  c.residual = cf.residual;
  c.energy = elasticEnergy(cf);
  c.length = cf.length;
  c.diameter = diameter;
  c.curvature = maxCurvature(cv);  // the largest along the rod
  c.bending_strain = 0.5 * c.curvature * diameter;
  c.self_contact = contact.contact;
  c.contact_distance = contact.distance;
  c.k2 = cv.k2;
  c.period = std::isfinite(cv.period) ? cv.period : 0.0;
  c.rho_min = cv.rho_min;
  c.rho_max = cv.rho_max;
  c.branch_count = 1;
  c.method = "direct";
  // n(0) = F e_z; m(0) about the base point, from the closed form at s = 0.
  const Vec3 m0 = evaluateAt(cv, 0.0).moment;
  c.boundary = RodConfiguration::BOUNDARY_FREE;
  c.base_wrench.force.z = cv.force;
  c.base_wrench.torque.x = m0.x();
  c.base_wrench.torque.y = m0.y();
  c.base_wrench.torque.z = m0.z();
  annotateStability(&c);
  return c;
}

void clampedAxis(const ClampedRod& c, Vec3* point, Vec3* direction) {
  const Vec3& n = c.base_force;
  const Vec3& m0 = c.base_moment;
  const double n2 = n.squaredNorm();
  if (c.form == ClampedForm::ELLIPTIC || (c.form == ClampedForm::STRAIGHT && n2 > 0.0)) {
    *direction = n / std::sqrt(n2);
    *point = n.cross(m0) / n2;
    return;
  }
  // COUPLE (or a straight rod without force): the Darboux vector w = m(0)/A is constant; the centre of the helix it winds is
  // r + (w x t)/|w|^2, at the base (w x x)/|w|^2. Without moment (or with m(0) along x) the axis is x.
  const Vec3 w = m0 / c.rod.stiffness.A;
  const double w2 = w.squaredNorm();
  *direction = c.axis;
  *point = (c.form == ClampedForm::COUPLE && w2 > 0.0) ? Vec3(w.cross(Vec3::UnitX()) / w2) : Vec3::Zero();
}

RodConfiguration toConfigurationMsg(const ClampedEquilibrium& e, std::uint8_t boundary,
                                    const std::vector<CenterlineSample>& samples, const std_msgs::Header& header,
                                    double diameter) {
  constexpr double kPi = 3.14159265358979323846;
  const ClampedRod& c = e.rod;
  const double C = c.rod.stiffness.C, L = c.rod.length;
  RodConfiguration cfg;
  cfg.header = header;
  cfg.status = static_cast<uint8_t>(e.status);
  cfg.message = e.message;
  cfg.boundary = boundary;
  const Vec3& n = e.base_force;
  const Vec3& m0 = e.base_moment;
  cfg.base_wrench = toWrenchMsg(n, m0);
  cfg.tip_pose = toPoseMsg(e.tip_pose);
  cfg.base_pose = toPoseMsg(Pose{});
  Vec3 k, rc;
  clampedAxis(c, &rc, &k);
  cfg.axis_point.x = rc.x();
  cfg.axis_point.y = rc.y();
  cfg.axis_point.z = rc.z();
  cfg.axis_direction.x = k.x();
  cfg.axis_direction.y = k.y();
  cfg.axis_direction.z = k.z();
  // Constant along the rod: n . k, m . k (m(s) = m(0) - r x n) and m . d3 (isotropic rod), d3(0) = x.
  cfg.axial_force = n.dot(k);
  cfg.axial_moment = m0.dot(k);
  cfg.twist_moment = m0.x();
  cfg.twist_rate = m0.x() / C;
  cfg.a = e.constants.a;
  cfg.l = e.constants.l;
  cfg.m = e.constants.m;
  cfg.p = e.constants.p;
  if (c.form == ClampedForm::ELLIPTIC) cfg.roots.assign(e.roots.begin(), e.roots.end());
  cfg.energy = e.energy;
  cfg.curvature = e.max_curvature;
  cfg.bending_strain = 0.5 * e.max_curvature * diameter;
  cfg.residual = e.residual;
  cfg.iterations = static_cast<uint32_t>(std::max(0, e.iterations));
  cfg.length = L;
  cfg.diameter = diameter;
  cfg.method = "direct";
  if (e.status == Status::GENERAL) {
    const EllipticCurve& cv = c.curve;
    cfg.k2 = e.k2;
    cfg.period = std::isfinite(cv.period) ? cv.period : 0.0;
    cfg.rho_min = cv.rho_min;
    cfg.rho_max = cv.rho_max;
  }
  // An exact helix (its theta is constant): the helix fields from the base, where the tangent is x. R is the
  // distance of the base from the axis; chi the sense of the tangent about k (e_psi = k x e_rho, e_rho from the
  // axis to the base).
  const double R = rc.norm();
  if (e.status == Status::OK && R > 0.0) {
    const double cth = k.x(), sth = std::hypot(k.y(), k.z());
    const Vec3 e_psi = k.cross(-rc / R);
    const int chi = e_psi.x() >= 0.0 ? 1 : -1;
    cfg.theta = std::atan2(sth, cth);
    cfg.helix_angle = 0.5 * kPi - cfg.theta;
    cfg.radius = R;
    cfg.chi = static_cast<int8_t>(chi);
    cfg.pitch = sth > 0.0 ? 2.0 * kPi * R * cth / sth : 0.0;
    cfg.turns = L * sth / (2.0 * kPi * R);
    cfg.torsion = chi * sth * cth / R;
    cfg.handedness = static_cast<int8_t>(chi * cth > 0.0 ? 1 : (chi * cth < 0.0 ? -1 : 0));
  }
  // Tension on the samples; self-contact between any two parts more than pi d/2 apart along the rod.
  std::vector<double> s(samples.size());
  std::vector<Vec3> r(samples.size());
  bool tension = !samples.empty();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    s[i] = samples[i].s;
    r[i] = samples[i].position;
    tension = tension && n.dot(samples[i].orientation * Vec3::UnitX()) > 0.0;
  }
  cfg.tension = tension;
  // Between the samples, on the chart itself (curveSelfContact: segment distances, refined on the curve).
  const ClampedRod& chart = e.rod;
  const SelfContact sc = curveSelfContact(s, r, diameter, e.max_curvature,
                                          [&chart](double at) { return clampedPose(chart, at).position; });
  cfg.self_contact = sc.contact;
  cfg.contact_distance = sc.distance;
  annotateStability(&cfg);
  return cfg;
}

RodConfiguration errorConfiguration(Status status, const std::string& message, const std_msgs::Header& header) {
  RodConfiguration c;
  c.header = header;
  c.status = static_cast<uint8_t>(status);
  c.message = message;
  c.base_pose.orientation.w = 1.0;
  c.tip_pose.orientation.w = 1.0;
  return c;
}

void toPathMsg(const std::vector<CenterlineSample>& samples, const std_msgs::Header& header, nav_msgs::Path* path) {
  path->header = header;
  path->poses.resize(samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    geometry_msgs::PoseStamped& ps = path->poses[i];
    ps.header = header;
    ps.pose = toPoseMsg(Pose{samples[i].position, samples[i].orientation});
  }
}

namespace {
void markerBase(const std_msgs::Header& header, const std::string& ns, int id, uint8_t type,
                const std::vector<double>& rgba, visualization_msgs::Marker* m) {
  m->header = header;
  m->ns = ns;
  m->id = id;
  m->type = type;
  m->action = visualization_msgs::Marker::ADD;
  m->pose.orientation.w = 1.0;
  m->scale.x = m->scale.y = m->scale.z = 1.0;
  m->color.r = rgba[0];
  m->color.g = rgba[1];
  m->color.b = rgba[2];
  m->color.a = rgba[3];
  m->frame_locked = false;
  m->colors.clear();
}
}  // namespace

void toLineMarker(const std::vector<CenterlineSample>& samples, const std_msgs::Header& header, const std::string& ns,
                  int id, double width, const std::vector<double>& rgba, visualization_msgs::Marker* m) {
  markerBase(header, ns, id, visualization_msgs::Marker::LINE_STRIP, rgba, m);
  m->scale.x = width;  // LINE_STRIP: scale.x is the line width [m]
  m->scale.y = m->scale.z = 0.0;
  m->points.resize(samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    m->points[i].x = samples[i].position.x();
    m->points[i].y = samples[i].position.y();
    m->points[i].z = samples[i].position.z();
  }
}

void toTubeMarker(const std::vector<Vec3>& vertices, const std_msgs::Header& header, const std::string& ns, int id,
                  const std::vector<double>& rgba, visualization_msgs::Marker* m) {
  markerBase(header, ns, id, visualization_msgs::Marker::TRIANGLE_LIST, rgba, m);
  m->points.resize(vertices.size());
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    m->points[i].x = vertices[i].x();
    m->points[i].y = vertices[i].y();
    m->points[i].z = vertices[i].z();
  }
}

}  // namespace helix_rod
