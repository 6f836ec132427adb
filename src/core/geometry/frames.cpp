#include "helix_rod/geometry/frames.h"

#include "helix_rod/equilibria/clamped_summary.h"

namespace helix_rod::core {

Pose axisFrame(const Vec3& origin, const Vec3& z, const Vec3& x) {
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(2) = z;
  R.col(1) = z.cross(x);
  return Pose{origin, Quat(R)};
}

Vec3 offAxisDirection(const Vec3& point, const Vec3& k, const Vec3& target, double min_offset,
                      const Vec3& fallback) {
  Vec3 x = target - point;
  x -= x.dot(k) * k;
  return x.norm() > min_offset ? Vec3(x.normalized()) : fallback;
}

Pose helixAxisFrame(const HelixBranch& b) { return axisFrame(b.axis_point, b.axis_direction, b.e_rho_tip); }

Pose ellipticAxisFrame(const EllipticConfiguration& cf) {
  const Vec3 x = offAxisDirection(cf.axis_point, Vec3::UnitZ(), cf.position.back(), 0.0, Vec3::UnitX());
  return axisFrame(cf.axis_point, Vec3::UnitZ(), x);
}

Pose clampedAxisFrame(const ClampedEquilibrium& e) {
  Vec3 rc, k;
  clampedAxis(e.rod, &rc, &k);
  const Vec3 x = offAxisDirection(rc, k, e.tip_pose.position, 1e-12 * e.rod.rod.length, k.unitOrthogonal());
  return axisFrame(rc, k, x);
}

}  // namespace helix_rod::core
