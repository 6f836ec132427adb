/**
 * @file preview_service.h
 * @brief ~preview_tip_path (helix_rod/PreviewTipPath): what the rod would do if its held tip were carried through a
 *        gripper path, without changing what the node shows. The path's poses (any tf frame) are brought into the
 *        base frame and fed to a copy of the node's own follower (manipulation/tip_path.h previewTipPath: the
 *        node's rules as they are, so the answer is the node's), from its held equilibrium or, when asked, from
 *        the straight rod. With `publish`, ~preview (visualization_msgs/MarkerArray, latched) shows the previewed
 *        rods as ghost tubes coloured by verdict (green safe, orange outside a limit, red unstable or snapping) and
 *        the tip path in the same colours with a red mark at every snap.
 *
 * No lock of its own: a request reads a parameter copy and a follower copy (taken under the node's lock by the
 * function it is given) and publishes on its own topic.
 */
#pragma once

#include <nav_msgs/Path.h>
#include <ros/node_handle.h>
#include <ros/publisher.h>
#include <ros/service_server.h>
#include <std_msgs/Header.h>

#include <functional>
#include <string>
#include <vector>

#include "helix_rod/PreviewTipPath.h"
#include "helix_rod/follow/rod_follower.h"
#include "helix_rod/manipulation/gravity.h"
#include "helix_rod/manipulation/tip_path.h"
#include "helix_rod/ros/frame_resolver.h"
#include "helix_rod/ros/parameters.h"

namespace helix_rod {

/// A copy of the node's follower, taken under the node's lock.
using FollowerCopy = std::function<core::RodFollower()>;

/// The poses of a Path in the base frame: each pose's frame (or the Path's when empty) through tf, checked.
bool pathToBase(const nav_msgs::Path& path, FrameResolver& frames, std::vector<core::Pose>* tips, std::string* error);

/// The request's limits: min_margin finite, max_strain >= 0 (0: none). False: @p error says why.
bool limitsFromRequest(double min_margin, double max_strain, bool allow_self_contact, core::HeldRodLimits* limits,
                       std::string* error);

/// The report of a held equilibrium @p e with verdict @p v (sampled by @p sampling), with the gravity estimate.
core::RodReport heldReport(const core::ClampedEquilibrium& e, const core::StabilityVerdict& v, double diameter,
                           const core::SceneOptions& sampling, const core::GravityEstimate& gravity);

class PreviewService {
 public:
  /// Advertises ~preview_tip_path and ~preview. @p params and @p frames must outlive the service.
  PreviewService(ros::NodeHandle& nh, const std::string& name, const ParameterStore& params, FrameResolver& frames,
                 FollowerCopy follower);
  void shutdown() { server_.shutdown(); }

  /// At most this many previewed rods are drawn (evenly spaced), besides every snap's and the first unsafe one.
  static constexpr std::size_t kMaxGhosts = 24;

 private:
  bool call(PreviewTipPath::Request& req, PreviewTipPath::Response& res);
  /// The response's fields of @p pv.
  void fill(const core::PathPreview& pv, const core::NodeParameters& p, const core::GravityEstimate& g,
            const std_msgs::Header& h, PreviewTipPath::Response& res) const;
  /// ~preview: the rods and the tip path.
  void draw(const core::PathPreview& pv, const core::HeldRodLimits& limits, const core::NodeParameters& p,
            const std_msgs::Header& h) const;
  bool fail(const std::string& why, PreviewTipPath::Response& res) const;

  std::string name_;
  const ParameterStore& params_;
  FrameResolver& frames_;
  FollowerCopy follower_;
  ros::ServiceServer server_;
  ros::Publisher preview_pub_;
};

}  // namespace helix_rod
