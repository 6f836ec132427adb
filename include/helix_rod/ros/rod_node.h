/**
 * @file rod_node.h
 * @brief The node's wiring: every input (~wrench, ~axial_load, ~constants, ~tip_pose) goes through the frame
 *        resolution into the core's follower, and its outcome to the configuration, tf and the display. RodNode is
 *        the body of both the plain node (helix_rod_node) and the nodelet (helix_rod/RodNodelet).
 *
 * The rooms (docs/architecture.md): parameters (ros/parameters.h over params/node_parameters.h), FrameResolver
 * (inputs into the base frame), GripFollower (a gripper frame in tf as the held tip), RodFollower (core: what the
 * rod is doing), TfOutput, Display (Path and markers at display_rate, only when watched), Diagnostics,
 * SolveService (~solve), PreviewService (~preview_tip_path, on a copy of the follower), PlanService
 * (~plan_tip_path). Each owns its lock; RodNode's own lock keeps the follower and the order of publication
 * together, so that the latched configuration, tf and the drawing always show the follower's latest state.
 */
#pragma once

#include <dynamic_reconfigure/server.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/WrenchStamped.h>
#include <ros/ros.h>

#include <chrono>
#include <future>
#include <memory>
#include <mutex>
#include <string>

#include "helix_rod/AxialLoad.h"
#include "helix_rod/EllipticConstants.h"
#include "helix_rod/HelixRodConfig.h"
#include "helix_rod/SolveRod.h"
#include "helix_rod/follow/rod_follower.h"
#include "helix_rod/manipulation/gravity.h"
#include "helix_rod/ros/diagnostics.h"
#include "helix_rod/ros/display.h"
#include "helix_rod/ros/frame_resolver.h"
#include "helix_rod/ros/grip_follower.h"
#include "helix_rod/ros/parameters.h"
#include "helix_rod/ros/plan_service.h"
#include "helix_rod/ros/preview_service.h"
#include "helix_rod/ros/solve_service.h"
#include "helix_rod/ros/tf_output.h"

namespace helix_rod {

class RodNode {
 public:
  using Clock = std::chrono::steady_clock;

  /// @p pnh: the private handle (the node's "~", or the nodelet's multi-threaded private handle); @p params valid
  /// (readParameters).
  RodNode(ros::NodeHandle pnh, const core::NodeParameters& params);
  ~RodNode();
  RodNode(const RodNode&) = delete;
  RodNode& operator=(const RodNode&) = delete;

  /**
   * @brief Feeds one load, already in the base frame, to the follower and publishes its outcome: what every input
   * callback does (and the initial load; a timer that reads a load from tf would too). @p t0 is when the input
   * arrived (pipeline_time is measured from it). False with the reason in @p error: nothing changes.
   */
  bool applyLoad(const core::Load& load, const ros::Time& stamp, std::string* error,
                 Clock::time_point t0 = Clock::now());

  /**
   * @brief A gripper's pose from tf (GripFollower) as the held tip: applyLoad of a TIP_POSE. A refused pose keeps
   * the rod at its last equilibrium and says why there too: the last configuration is published again with the
   * refusal's status (INVALID_INPUT, or NO_EQUILIBRIUM at a fold with nothing stable) and the reason ("the gripper
   * has pulled the rod taut" for a tip farther than L), its label shows it; then the throttled warning and
   * /diagnostics.
   */
  void applyGripPose(const core::Pose& tip, const ros::Time& stamp, const std::string& frame);

  /// A copy of the follower as it is now (under the node's lock): what the services ask "what if" of.
  core::RodFollower followerCopy();

  /// Validates @p next and applies it atomically (a changed rod re-solves the current load, a changed drawing
  /// redraws). False, with the reason in @p why and nothing changed, when a value is invalid or the current load has
  /// no equilibrium on the new settings.
  bool applyParameters(const core::NodeParameters& next, std::string* why);

  /// The parameters in force.
  core::NodeParameters parameters() const { return params_.get(); }

 private:
  /// An input message: into the base frame, then applyLoad; a rejected one is reported.
  template <class Message>
  void onInput(const Message& msg);
  /// Subscribes onInput to ~@p topic (queue 1: latest wins; ConstPtr, so in-process publishers pass pointers).
  template <class Message>
  ros::Subscriber subscribeInput(const std::string& topic);
  /// The outcome's configuration, tf and drawing (mutex_ held).
  void publish(core::FollowOutcome&& o, const ros::Time& stamp, Clock::time_point t0);
  void logWarning(const core::FollowOutcome& o) const;
  void reject(const std::string& what);
  void reconfigureCallback(HelixRodConfig& config, uint32_t level);
  /// The last configuration again, with a refused gripper pose's status and reason (mutex_ held).
  void publishRefusal(const core::FollowOutcome& o, const std::string& why, const ros::Time& stamp);
  /// The gravity estimate of @p p, warned about once when beyond its bound (mutex_ held).
  void updateGravity(const core::NodeParameters& p);
  /// When @p p wants the clamped search (core::wantsClampedSearch): its atlas for @p p's rod built in the background
  /// (a no-op when built). A query meanwhile waits for the build instead of starting its own.
  void warmClampedSearch(const core::NodeParameters& p);

  ros::NodeHandle pnh_;
  const std::string name_;  ///< for logs and diagnostics: the private namespace
  ParameterStore params_;
  Diagnostics diagnostics_;
  FrameResolver frames_;
  TfOutput tf_;
  Display display_;
  SolveService service_;

  std::mutex mutex_;  ///< the follower and the order of publication; gravity_, last_config_
  core::RodFollower follower_;
  bool have_outcome_ = false;
  core::GravityEstimate gravity_;  ///< of the rod and density in force (copied into every configuration)
  bool gravity_warned_ = false;    ///< for the rod and density in force
  RodConfiguration::ConstPtr last_config_;  ///< the last configuration published
  ros::Publisher config_pub_;
  PreviewService preview_;
  PlanService plan_;
  GripFollower grip_;  ///< last: its timer may call applyGripPose as soon as it exists

  ros::Subscriber wrench_sub_, axial_sub_, constants_sub_, tip_pose_sub_;
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<dynamic_reconfigure::Server<HelixRodConfig>> reconfigure_;
  /// The atlas builds under way (each holds a copy of its rod, nothing of this object; a destroyed future waits for
  /// its build, at most the build time, ~1.5 s on 2 cores).
  std::mutex warm_mutex_;  ///< warmups_ (the constructor and reconfigure add to it)
  std::vector<std::future<void>> warmups_;
};

}  // namespace helix_rod
