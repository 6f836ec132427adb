/**
 * @file tf_output.h
 * @brief The rod's tf frames: base_frame -> tip_frame and base_frame -> axis_frame. A new solution is sent at once
 *        but at most kMaxRate times a second (a held-back one follows within 1/kMaxRate by a one-shot timer), and
 *        the frames are re-broadcast with the current time every 1/tf_rate s so that a late listener gets them.
 */
#pragma once

#include <geometry_msgs/TransformStamped.h>
#include <ros/node_handle.h>
#include <ros/wall_timer.h>
#include <tf2_ros/transform_broadcaster.h>

#include <mutex>
#include <string>
#include <vector>

#include "helix_rod/params/node_parameters.h"

namespace helix_rod {

class TfOutput {
 public:
  TfOutput(ros::NodeHandle& nh, const core::NodeParameters& p);
  ~TfOutput();
  TfOutput(const TfOutput&) = delete;
  TfOutput& operator=(const TfOutput&) = delete;

  /// The frames' names, publish_tf and tf_rate (the re-broadcast timer follows them).
  void configure(const core::NodeParameters& p);
  /// A new solution's frames at @p stamp: kept, and with publish_tf made ready to send now if due, else held back.
  /// Called in the order of the solutions (under the caller's lock); nothing is sent here.
  void update(const core::Pose& tip, const core::Pose& axis, const ros::Time& stamp);
  /// The kept frames again at @p stamp (renamed, or publish_tf switched on), if there are any and publish_tf.
  void refresh(const ros::Time& stamp);
  /// Sends what is ready and arms the one-shot flush for a held-back update (not under the caller's lock).
  void flush();
  /// Stops the timers (before the node's other members go).
  void stop();

  static constexpr double kMaxRate = 100.0;  ///< [Hz] cap on tf updates sent on change

 private:
  void fill(const ros::Time& stamp);  ///< transforms_ from tip_, axis_ (mutex_ held)
  void ready();                       ///< transforms_ due to be sent (mutex_ held)
  void readyIfDue();                  ///< ready() at most kMaxRate a second, else held back (mutex_ held)
  void send();                        ///< sends what is ready (mutex_ not held)
  void flushTimer(const ros::WallTimerEvent&);
  void periodicTimer(const ros::WallTimerEvent&);

  tf2_ros::TransformBroadcaster broadcaster_;
  ros::WallTimer flush_timer_, periodic_timer_;
  std::mutex timer_mutex_;  ///< serialises re-arming the timers (never taken by a timer callback)

  std::mutex mutex_;  ///< guards everything below
  std::string base_frame_, tip_frame_, axis_frame_;
  bool publish_ = true;
  double rate_ = 0.0;        ///< tf_rate in force (the periodic timer's)
  bool timer_set_ = false;   ///< the periodic timer has had its period set
  bool have_ = false;        ///< tip_ and axis_ are a solution's
  core::Pose tip_, axis_;
  std::vector<geometry_msgs::TransformStamped> transforms_;
  std::vector<geometry_msgs::TransformStamped> ready_;  ///< due to be sent once mutex_ is released
  ros::WallTime last_send_;
  bool pending_ = false;       ///< an update was held back by the cap
  bool flush_armed_ = false;
};

}  // namespace helix_rod
