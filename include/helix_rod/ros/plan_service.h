/**
 * @file plan_service.h
 * @brief ~plan_tip_path (helix_rod/PlanTipPath): a gripper path that carries the held rod to an equilibrium at a
 *        goal tip pose without a snap (manipulation/planner.h planTipPath: OMPL in the base-wrench chart), from the
 *        node's held equilibrium, the straight rod or a given base wrench. The plan is checked by the preview of a
 *        copy of the node's own follower held at the start (PlanOptions::preview), so it is safe for what this
 *        node does. A plan found is published on ~planned_path (nav_msgs/Path, latched) and as ghost rods at a few
 *        of its waypoints on ~planned_rods (visualization_msgs/MarkerArray, latched; green, the goal's last).
 *
 * OMPL seeds its generators from one process-wide seed (planner.h): plans are serialised process-wide (several
 * nodelets in one manager share it), by a static mutex taken for the whole plan. No other lock.
 */
#pragma once

#include <ros/node_handle.h>
#include <ros/publisher.h>
#include <ros/service_server.h>
#include <std_msgs/Header.h>

#include <string>

#include "helix_rod/PlanTipPath.h"
#include "helix_rod/manipulation/planner.h"
#include "helix_rod/ros/frame_resolver.h"
#include "helix_rod/ros/parameters.h"
#include "helix_rod/ros/preview_service.h"

namespace helix_rod {

class PlanService {
 public:
  /// Advertises ~plan_tip_path, ~planned_path and ~planned_rods. @p params, @p frames must outlive the service.
  PlanService(ros::NodeHandle& nh, const std::string& name, const ParameterStore& params, FrameResolver& frames,
              FollowerCopy follower);
  void shutdown() { server_.shutdown(); }

  static constexpr std::size_t kGhosts = 6;  ///< waypoints drawn on ~planned_rods (evenly spaced, the goal's last)
  static constexpr double kDefaultTimeout = 5.0;  ///< [s] when the request's timeout is 0

 private:
  /// Where the plan starts, and the follower (the node's rules) held there.
  struct Start {
    core::HeldStart held;
    core::RodFollower follower;
    std::string what;  ///< for the message
  };
  bool call(PlanTipPath::Request& req, PlanTipPath::Response& res);
  bool start(const PlanTipPath::Request& req, Start* s, std::string* error) const;
  bool options(const PlanTipPath::Request& req, core::PlanOptions* o, std::string* error) const;
  void fill(const core::PlanResult& r, const core::NodeParameters& p, const std_msgs::Header& h,
            PlanTipPath::Response& res) const;
  void publishPlan(const core::PlanResult& r, const core::NodeParameters& p, const PlanTipPath::Response& res) const;
  bool fail(const std::string& failure, const std::string& why, PlanTipPath::Response& res) const;

  std::string name_;
  const ParameterStore& params_;
  FrameResolver& frames_;
  FollowerCopy follower_;
  ros::ServiceServer server_;
  ros::Publisher path_pub_, rods_pub_;
};

}  // namespace helix_rod
