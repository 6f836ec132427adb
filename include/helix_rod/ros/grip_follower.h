/**
 * @file grip_follower.h
 * @brief A gripper in tf as the held tip (issue 18, ~grip_frame): at follow_rate a wall timer looks up
 *        base_frame -> grip_frame (FrameResolver::latestToBase: tf's latest common time of the chain, so both ends
 *        may move in tf) and hands the pose to the node as a held tip pose, the path of ~tip_pose (RodNode). A pose
 *        that moved no more than change_tolerance (and at least kStillMove L, rounding) from the last one handed over
 *        (max(|dr|, L dtheta): a tip frame turned by dtheta moves the rod by about L dtheta) is skipped, so a still
 *        gripper costs one lookup a tick.
 *        A lookup that fails keeps the rod as it is and is reported (a warning and /diagnostics) at most once a
 *        second and whenever the reason changes; while the tf listener is new (its buffer filling) not at all.
 *
 * Its own lock guards the frame, the rate and the last pose; the timer callback hands the pose over without it
 * (the node takes its own lock then), so the node's lock and this one are never held together.
 */
#pragma once

#include <ros/node_handle.h>
#include <ros/wall_timer.h>

#include <functional>
#include <mutex>
#include <string>

#include "helix_rod/params/node_parameters.h"
#include "helix_rod/ros/frame_resolver.h"

namespace helix_rod {

class GripFollower {
 public:
  /// Takes a gripper pose (base frame, material frame) looked up at @p stamp from @p frame.
  using Apply = std::function<void(const core::Pose& tip, const ros::Time& stamp, const std::string& frame)>;
  /// Reports a failed lookup (already throttled here).
  using Report = std::function<void(const std::string& why)>;

  /// The timer runs while p.grip_frame is set. @p frames must outlive this object.
  GripFollower(ros::NodeHandle& nh, FrameResolver& frames, const core::NodeParameters& p, Apply apply, Report report);
  ~GripFollower();
  GripFollower(const GripFollower&) = delete;
  GripFollower& operator=(const GripFollower&) = delete;

  /// grip_frame (a new frame: its first pose is always handed over), follow_rate, change_tolerance, the rod's
  /// length. Not under the node's lock (stopping the timer waits for a running tick, which may wait for it).
  void configure(const core::NodeParameters& p);
  /// Stops the timer (before the node's other members go).
  void stop();
  /// The largest displacement a move from @p a to @p b gives the rod: max(|dr|, L dtheta) [m].
  static double poseMove(const core::Pose& a, const core::Pose& b, double length);
  /// A move of at most this many L is no move (rounding: e.g. a still gripper and base on one moving robot).
  static constexpr double kStillMove = 1e-10;

 private:
  void tick(const ros::WallTimerEvent&);
  void reportFailure(const std::string& why);

  FrameResolver& frames_;
  Apply apply_;
  Report report_;
  ros::WallTimer timer_;
  std::mutex timer_mutex_;  ///< serialises starting and stopping timer_ (never taken by the tick)

  std::mutex mutex_;  ///< guards everything below
  std::string frame_;
  double rate_ = 0.0;       ///< the timer's rate in force
  double tolerance_ = 0.0;  ///< change_tolerance [m]
  double length_ = 1.0;     ///< L [m]
  bool have_last_ = false;  ///< last_ is the pose handed over last (for frame_)
  core::Pose last_;
  std::string last_error_;  ///< the last failure reported
  ros::WallTime last_report_;
};

}  // namespace helix_rod
