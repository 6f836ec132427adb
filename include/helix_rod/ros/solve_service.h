/**
 * @file solve_service.h
 * @brief ~solve (helix_rod/SolveRod): one-shot equilibrium queries that do not change what the node publishes.
 *        Each mode asks the core's one-shot answers (follow/answers.h), the same functions the follower asks for a
 *        load without history, so the service and the topics cannot disagree.
 */
#pragma once

#include <ros/node_handle.h>
#include <ros/service_server.h>
#include <std_msgs/Header.h>

#include <chrono>
#include <string>

#include "helix_rod/SolveRod.h"
#include "helix_rod/manipulation/gravity.h"
#include "helix_rod/ros/frame_resolver.h"
#include "helix_rod/ros/parameters.h"

namespace helix_rod {

class SolveService {
 public:
  /// Advertises ~solve. @p params and @p frames must outlive the service.
  SolveService(ros::NodeHandle& nh, const std::string& name, const ParameterStore& params, FrameResolver& frames);
  void shutdown() { server_.shutdown(); }

 private:
  using Clock = std::chrono::steady_clock;
  /// What one request is answered with: the node's parameters, the request's rod, the response's header.
  struct Context {
    core::NodeParameters params;
    core::RodParameters rod_parameters;
    core::Rod rod;
    core::RuleOptions rules;
    core::GravityEstimate gravity;  ///< of the request's rod with the node's density
    std_msgs::Header header;
    Clock::time_point t0;
  };

  bool call(SolveRod::Request& req, SolveRod::Response& res);
  /// WRENCH, AXIAL (direct or steepest descent): every branch, the rule's in `configuration`.
  bool helix(const SolveRod::Request& req, const std::string& method, const Context& c, SolveRod::Response& res);
  /// CONSTANTS; false with the reason in res.message.
  bool constants(const SolveRod::Request& req, const Context& c, SolveRod::Response& res);
  /// CLAMPED_WRENCH, CLAMPED_POSE, BASE_WRENCH; false with the reason in res.message for INVALID_INPUT.
  bool clamped(const SolveRod::Request& req, const Context& c, SolveRod::Response& res);
  /// The configuration message of @p r, with the gravity estimate.
  RodConfiguration configuration(core::RodReport r, const Context& c) const;
  /// success false with @p why (the call itself succeeds).
  bool fail(const std::string& why, const std_msgs::Header& header, SolveRod::Response& res) const;

  std::string name_;
  const ParameterStore& params_;
  FrameResolver& frames_;
  ros::ServiceServer server_;
};

}  // namespace helix_rod
