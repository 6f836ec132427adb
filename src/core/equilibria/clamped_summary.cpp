#include "helix_rod/equilibria/clamped_summary.h"

#include <cmath>

#include "helix_rod/util.h"

namespace helix_rod::core {

void clampedAxis(const ClampedRod& c, Vec3* point, Vec3* direction) {
  const Vec3& n = c.base_force;
  const Vec3& m0 = c.base_moment;
  const double n2 = n.squaredNorm();
  if (c.form == ClampedForm::ELLIPTIC || (c.form == ClampedForm::STRAIGHT && n2 > 0.0)) {
    *direction = n / std::sqrt(n2);
    *point = n.cross(m0) / n2;
    return;
  }
  // COUPLE (or a straight rod without force): the Darboux vector w = m(0)/A is constant; the centre of the helix it
  // winds is r + (w x t)/|w|^2, at the base (w x x)/|w|^2. Without moment (or with m(0) along x) the axis is x.
  const Vec3 w = m0 / c.rod.stiffness.A;
  const double w2 = w.squaredNorm();
  *direction = c.axis;
  *point = (c.form == ClampedForm::COUPLE && w2 > 0.0) ? Vec3(w.cross(Vec3::UnitX()) / w2) : Vec3::Zero();
}

namespace {

/// The helix fields of @p e, an exact helix whose axis (@p rc, @p k) is @p R from the base.
void helixFields(const ClampedEquilibrium& e, const Vec3& rc, const Vec3& k, double R, ClampedSummary* out) {
  const double L = e.rod.rod.length;
  const double cth = k.x(), sth = std::hypot(k.y(), k.z());
  const Vec3 e_psi = k.cross(-rc / R);
  const int chi = e_psi.x() >= 0.0 ? 1 : -1;
  out->helix = true;
  out->theta = std::atan2(sth, cth);
  out->helix_angle = 0.5 * kPi - out->theta;
  out->radius = R;
  out->chi = chi;
  out->pitch = sth > 0.0 ? 2.0 * kPi * R * cth / sth : 0.0;
  out->turns = L * sth / (2.0 * kPi * R);
  out->torsion = chi * sth * cth / R;
  out->handedness = chi * cth > 0.0 ? 1 : (chi * cth < 0.0 ? -1 : 0);
}

}  // namespace

ClampedSummary clampedSummary(const ClampedEquilibrium& e, const std::vector<CenterlineSample>& samples,
                              double diameter) {
  ClampedSummary out;
  const Vec3& n = e.base_force;
  const Vec3& m0 = e.base_moment;
  Vec3 rc, k;
  clampedAxis(e.rod, &rc, &k);
  out.axis_point = rc;
  out.axis_direction = k;
  // Constant along the rod: n . k, m . k (m(s) = m(0) - r x n) and m . d3 (isotropic rod), d3(0) = x.
  out.axial_force = n.dot(k);
  out.axial_moment = m0.dot(k);
  out.twist_moment = m0.x();
  out.twist_rate = m0.x() / e.rod.rod.stiffness.C;
  const double R = rc.norm();
  if (e.status == Status::OK && R > 0.0) helixFields(e, rc, k, R, &out);
  // Tension on the samples; self-contact between any two parts more than pi d/2 apart along the rod, between the
  // samples on the chart itself (curveSelfContact: segment distances, refined on the curve).
  std::vector<double> s(samples.size());
  std::vector<Vec3> r(samples.size());
  bool tension = !samples.empty();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    s[i] = samples[i].s;
    r[i] = samples[i].position;
    tension = tension && n.dot(samples[i].orientation * Vec3::UnitX()) > 0.0;
  }
  out.tension = tension;
  const ClampedRod& chart = e.rod;
  out.contact = curveSelfContact(s, r, diameter, e.max_curvature,
                                 [&chart](double at) { return clampedPose(chart, at).position; });
  return out;
}

}  // namespace helix_rod::core
