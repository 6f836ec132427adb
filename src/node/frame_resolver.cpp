#include "helix_rod/ros/frame_resolver.h"

#include <tf2_eigen/tf2_eigen.h>

#include <algorithm>
#include <cmath>

#include "helix_rod/ros/conversions.h"
#include "helix_rod/util.h"

namespace helix_rod {

namespace {
bool finite(const geometry_msgs::Vector3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
}  // namespace

FrameResolver::FrameResolver(const std::string& base_frame, double timeout) : base_(base_frame), timeout_(timeout) {}

void FrameResolver::setTimeout(double timeout) {
  std::lock_guard<std::mutex> lock(mutex_);
  timeout_ = timeout;
}

bool FrameResolver::toLoad(const geometry_msgs::WrenchStamped& w, core::Load* load, std::string* error) {
  if (!finite(w.wrench.force) || !finite(w.wrench.torque)) {
    *error = "wrench contains NaN or Inf";
    return false;
  }
  core::Pose T;
  if (!lookupToBase(w.header.frame_id, w.header.stamp, "the wrench", &T, error)) return false;
  // Only the rotation applies: the torque is always taken about the tip point.
  *load = core::Load::wrench(T.orientation * fromMsg(w.wrench.force), T.orientation * fromMsg(w.wrench.torque));
  return true;
}

bool FrameResolver::toLoad(const geometry_msgs::PoseStamped& p, core::Load* load, std::string* error) {
  core::Pose in, T;
  if (!checkedPose(p.pose, &in, error)) return false;
  if (!lookupToBase(p.header.frame_id, p.header.stamp, "the tip pose", &T, error)) return false;
  // The whole pose: p_base = t + R p, q_base = q_T q.
  core::Pose tip{T.position + T.orientation * in.position, (T.orientation * in.orientation).normalized()};
  if (!tip.position.allFinite() || !tip.orientation.coeffs().allFinite()) {
    *error = "the transform of frame '" + p.header.frame_id + "' is not finite";
    return false;
  }
  *load = core::Load::tipPose(tip);
  return true;
}

bool FrameResolver::toLoad(const AxialLoad& a, core::Load* load, std::string* error) {
  if (!std::isfinite(a.axial_force) || !std::isfinite(a.axial_moment) || !std::isfinite(a.twist_moment)) {
    *error = "axial load contains NaN or Inf";
    return false;
  }
  if (!inBaseFrame(a.header.frame_id)) {
    *error = "axial load in frame '" + a.header.frame_id + "': it must be given in the base frame '" + base_ +
             "' (its axis is +z there)";
    return false;
  }
  *load = core::Load::axial(a.axial_force, a.axial_moment, a.twist_moment);
  return true;
}

bool FrameResolver::toLoad(const EllipticConstants& c, core::Load* load, std::string* error) {
  if (!inBaseFrame(c.header.frame_id)) {
    *error = "constants in frame '" + c.header.frame_id + "': they must be given in the base frame '" + base_ +
             "' (their axis is +z there)";
    return false;
  }
  *load = core::Load::elliptic(core::EllipticConstants{c.a, c.l, c.m, c.p});
  return true;
}

double FrameResolver::listenerAge(double* timeout) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!listener_) {
    listener_ = std::make_unique<tf2_ros::TransformListener>(buffer_);
    listener_start_ = ros::WallTime::now();
  }
  *timeout = timeout_;
  return (ros::WallTime::now() - listener_start_).toSec();
}

bool FrameResolver::lookup(const std::string& frame, const ros::Time& time, double timeout, const std::string& what,
                           core::Pose* T, ros::Time* stamp, std::string* error) {
  try {
    const geometry_msgs::TransformStamped t = buffer_.lookupTransform(base_, frame, time, ros::Duration(timeout));
    Eigen::Quaterniond q;
    tf2::fromMsg(t.transform.rotation, q);
    T->orientation = q.normalized();
    T->position = fromMsg(t.transform.translation);
    if (stamp) *stamp = t.header.stamp;
    return true;
  } catch (const tf2::TransformException& e) {
    *error = "cannot express " + what + " of frame '" + frame + "' in '" + base_ + "': " + e.what();
    return false;
  }
}

bool FrameResolver::lookupToBase(const std::string& frame, const ros::Time& stamp, const std::string& what,
                                 core::Pose* T, std::string* error) {
  if (inBaseFrame(frame)) {
    *T = core::Pose{};
    return true;
  }
  double timeout = 0.0;
  // While the new listener's buffer fills (latched /tf_static, the next /tf messages), wait a little longer.
  const double age = listenerAge(&timeout);
  timeout = std::max(timeout, kFirstLookupWait - age);
  return lookup(frame, stamp, timeout, what, T, nullptr, error);
}

bool FrameResolver::latestToBase(const std::string& frame, core::Pose* T, ros::Time* stamp, std::string* error,
                                 bool* warming_up) {
  *warming_up = false;
  if (inBaseFrame(frame)) {
    *T = core::Pose{};
    *stamp = ros::Time();
    return true;
  }
  double timeout = 0.0;
  const double age = listenerAge(&timeout);
  if (lookup(frame, ros::Time(0), 0.0, "the pose", T, stamp, error)) return true;
  *warming_up = age < kFirstLookupWait;
  return false;
}

bool FrameResolver::checkedPose(const geometry_msgs::Pose& m, core::Pose* out, std::string* error) {
  const auto& q = m.orientation;
  if (!std::isfinite(m.position.x) || !std::isfinite(m.position.y) || !std::isfinite(m.position.z)) {
    *error = "tip pose position contains NaN or Inf";
    return false;
  }
  if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z) || !std::isfinite(q.w)) {
    *error = "tip pose orientation contains NaN or Inf";
    return false;
  }
  const double norm = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  if (!(std::fabs(norm - 1.0) <= kQuaternionTolerance)) {
    *error = "tip pose orientation is not a unit quaternion (norm " + core::num(norm) + ", within " +
             core::num(kQuaternionTolerance) + " of 1 is needed; (0, 0, 0, 0) is not a rotation: identity is w = 1)";
    return false;
  }
  out->position = core::Vec3(m.position.x, m.position.y, m.position.z);
  out->orientation = core::Quat(q.w, q.x, q.y, q.z).normalized();
  return true;
}

}  // namespace helix_rod
