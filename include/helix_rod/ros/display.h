/**
 * @file display.h
 * @brief ~centerline (nav_msgs/Path) and ~markers (visualization_msgs/MarkerArray): the latest outcome drawn at most
 *        display_rate times a second, only for topics somebody watches (connectCb-style: a subscriber that
 *        connects later gets the current shape drawn for it), always the latest (a held-back one is drawn by a
 *        one-shot timer within 1/display_rate).
 */
#pragma once

#include <ros/node_handle.h>
#include <ros/publisher.h>
#include <ros/wall_timer.h>
#include <std_msgs/Header.h>

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "helix_rod/RodConfiguration.h"
#include "helix_rod/follow/rod_follower.h"
#include "helix_rod/params/node_parameters.h"
#include "helix_rod/ros/markers.h"

namespace helix_rod {

class Display {
 public:
  /// Advertises ~centerline and ~markers (latched, whatever the publish_* switches say, so that switching one on
  /// live needs no new topic). @p name: for logs.
  Display(ros::NodeHandle& nh, const std::string& name, const core::NodeParameters& p);
  ~Display();
  Display(const Display&) = delete;
  Display& operator=(const Display&) = delete;

  /// The drawing's parameters; with @p redraw the latest outcome is stale again (request(true) draws it).
  void configure(const core::NodeParameters& p, bool redraw);
  /// The latest outcome, its published configuration (for the label) and header: stale on both topics. Nothing
  /// is drawn here (called under the caller's lock, in the order of the outcomes).
  void show(core::FollowOutcome&& o, const RodConfiguration::ConstPtr& config, const std_msgs::Header& header);
  /// The shape shown stays, its label becomes @p config's (a refused gripper pose: the reason): the markers are
  /// stale again. Under the caller's lock, like show().
  void relabel(const RodConfiguration::ConstPtr& config);
  /// Draws the stale, watched topics now if due (or @p forced), else arms the one-shot display timer. Not under the
  /// caller's lock.
  void request(bool forced = false);
  /// Stops the timer (before the node's other members go).
  void stop();

 private:
  /// What one drawing needs, copied out of the state.
  struct Frame {
    bool path = false, markers = false;
    core::NodeParameters p;
    std::shared_ptr<const core::DrawableShape> shape;
    std_msgs::Header header;
    std::string label;
    core::Vec3 label_at = core::Vec3::Zero();
    std::vector<core::Ghost> ghosts;
  };
  bool take(bool forced, Frame* f, double* wait);  ///< the due drawing (mutex_ taken here)
  void draw(const Frame& f);                       ///< draw_mutex_ held
  void timer(const ros::WallTimerEvent&);

  std::string name_;
  ros::Publisher path_pub_, marker_pub_;
  ros::WallTimer timer_;
  std::mutex timer_mutex_;  ///< serialises re-arming timer_ (never taken by the timer callback)
  std::mutex draw_mutex_;   ///< serialises drawing; guards buffers_
  MarkerBuffers buffers_;

  std::mutex mutex_;  ///< guards the state below
  core::NodeParameters p_;
  bool have_ = false;
  core::HelixBranch branch_;                    ///< the latest helix (shape_ is made from it when first drawn)
  std::shared_ptr<const core::DrawableShape> shape_;
  RodConfiguration::ConstPtr config_;
  std_msgs::Header header_;
  core::Vec3 label_at_ = core::Vec3::Zero();
  std::vector<core::Ghost> ghosts_;
  bool path_stale_ = false, markers_stale_ = false;  ///< the latest outcome not yet drawn on that topic
  ros::WallTime last_draw_;
  bool armed_ = false;  ///< the one-shot timer will draw a held-back outcome
};

}  // namespace helix_rod
