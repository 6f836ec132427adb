#include "helix_rod/geometry/shape_change.h"

#include <algorithm>
#include <cmath>

namespace helix_rod::core {

double shapeChange(const HelixBranch& a, const HelixBranch& b) {
  const Vec3 ta = a.tip_pose.orientation * Vec3::UnitX(), tb = b.tip_pose.orientation * Vec3::UnitX();
  return std::max({(a.tip_pose.position - b.tip_pose.position).norm(), std::fabs(a.radius - b.radius),
                   a.length * (ta - tb).norm(), (a.axis_point - b.axis_point).norm()});
}

double shapeChange(const ClampedEquilibrium& a, const ClampedEquilibrium& b) {
  const double L = a.rod.rod.length;
  double worst = 0.0;
  for (int i = 1; i <= 8; ++i) {
    const double s = L * i / 8.0;
    worst = std::max(worst, (clampedPose(a.rod, s).position - clampedPose(b.rod, s).position).norm());
  }
  const Vec3 ta = a.tip_pose.orientation * Vec3::UnitX(), tb = b.tip_pose.orientation * Vec3::UnitX();
  const Vec3 na = a.tip_pose.orientation * Vec3::UnitY(), nb = b.tip_pose.orientation * Vec3::UnitY();
  return std::max({worst, L * (ta - tb).norm(), L * (na - nb).norm()});
}

}  // namespace helix_rod::core
