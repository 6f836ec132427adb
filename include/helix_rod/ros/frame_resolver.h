/**
 * @file frame_resolver.h
 * @brief Inputs into the base frame: checks each input message (finite, a unit quaternion) and expresses it in
 *        base_frame through tf, as the follower's Load. The only class that listens to tf; its listener starts with
 *        the first input (or request) in a frame other than base_frame.
 *
 * A wrench is only rotated (what tf2's doTransform for WrenchStamped does): the torque is about the tip point,
 * which moves with the solution, so no r x F term is added (README "Conventions"). A tip pose takes the whole
 * transform. An axial load and the constants must be given in the base frame (their axis is +z there).
 */
#pragma once

#include <geometry_msgs/Pose.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/WrenchStamped.h>
#include <ros/time.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <memory>
#include <mutex>
#include <string>

#include "helix_rod/AxialLoad.h"
#include "helix_rod/EllipticConstants.h"
#include "helix_rod/follow/rod_follower.h"

namespace helix_rod {

class FrameResolver {
 public:
  /// @p base_frame is fixed while the node runs; @p timeout [s] is how long a lookup waits (tf_timeout).
  FrameResolver(const std::string& base_frame, double timeout);
  FrameResolver(const FrameResolver&) = delete;
  FrameResolver& operator=(const FrameResolver&) = delete;

  void setTimeout(double timeout);
  const std::string& baseFrame() const { return base_; }

  /// A wrench (WRENCH): finite, rotated into the base frame. False: @p error says why.
  bool toLoad(const geometry_msgs::WrenchStamped& w, core::Load* load, std::string* error);
  /// A held tip (TIP_POSE): a checked pose (checkedPose) carried into the base frame by the whole transform.
  bool toLoad(const geometry_msgs::PoseStamped& p, core::Load* load, std::string* error);
  /// An axial load (AXIAL): finite, in the base frame.
  bool toLoad(const AxialLoad& a, core::Load* load, std::string* error);
  /// The paper's constants (CONSTANTS): in the base frame (finiteness is the core's check).
  bool toLoad(const EllipticConstants& c, core::Load* load, std::string* error);

  /// The rigid transform base_frame <- @p frame at @p stamp as a pose (identity for an empty frame or the base
  /// frame; starts the tf listener on first use). False: @p error, naming @p what cannot be expressed.
  bool lookupToBase(const std::string& frame, const ros::Time& stamp, const std::string& what, core::Pose* T,
                    std::string* error);

  /**
   * @brief The latest rigid transform base_frame <- @p frame (tf's latest common time of the whole chain, so that
   * both ends may move), without waiting: for a timer that asks again at its next tick. @p stamp is the
   * transform's time. False: @p error says why; @p warming_up true while the listener is younger than
   * kFirstLookupWait (its buffer still filling: not worth a warning).
   */
  bool latestToBase(const std::string& frame, core::Pose* T, ros::Time* stamp, std::string* error, bool* warming_up);

  /// A pose message checked: finite, a unit quaternion (within kQuaternionTolerance; then normalised).
  static bool checkedPose(const geometry_msgs::Pose& m, core::Pose* out, std::string* error);
  /// How far a unit quaternion may be off unit length before a pose is refused.
  static constexpr double kQuaternionTolerance = 1e-3;

 private:
  bool inBaseFrame(const std::string& frame) const { return frame.empty() || frame == base_; }
  /// Starts the listener if needed; the seconds since it started (mutex_ taken here) and the timeout in force.
  double listenerAge(double* timeout);
  /// buffer_'s transform into a pose (and its stamp).
  bool lookup(const std::string& frame, const ros::Time& time, double timeout, const std::string& what, core::Pose* T,
              ros::Time* stamp, std::string* error);

  const std::string base_;
  tf2_ros::Buffer buffer_;
  std::mutex mutex_;  ///< guards timeout_, listener_, listener_start_
  double timeout_;
  /// Made with the first input (or request) in a frame other than base_frame: until then the node's own
  /// transforms would be all it hears on /tf, and receiving them costs CPU on every send.
  std::unique_ptr<tf2_ros::TransformListener> listener_;
  ros::WallTime listener_start_;
  static constexpr double kFirstLookupWait = 1.0;  ///< [s] lookups wait at least this long while the buffer fills
};

}  // namespace helix_rod
