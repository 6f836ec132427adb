#include "helix_rod/ros/preview_service.h"

#include <ros/console.h>
#include <visualization_msgs/MarkerArray.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <utility>

#include "helix_rod/follow/answers.h"
#include "helix_rod/ros/conversions.h"
#include "helix_rod/ros/markers.h"
#include "helix_rod/util.h"

namespace helix_rod {

namespace {

/// The colour of a previewed pose (markers.h Tint).
Tint poseTint(const core::PreviewedPose& pp, const core::HeldRodLimits& limits) {
  if (!pp.ok || pp.snapped || pp.verdict.stability != core::Stability::STABLE) return Tint::UNSTABLE;
  if (!(pp.verdict.margin >= limits.min_margin) || !(pp.strain <= limits.max_strain) ||
      (pp.contact.contact && !limits.allow_self_contact))
    return Tint::LIMIT;
  return Tint::STABLE;
}

}  // namespace

bool pathToBase(const nav_msgs::Path& path, FrameResolver& frames, std::vector<core::Pose>* tips, std::string* error) {
  tips->clear();
  for (std::size_t i = 0; i < path.poses.size(); ++i) {
    geometry_msgs::PoseStamped ps = path.poses[i];
    if (ps.header.frame_id.empty()) ps.header.frame_id = path.header.frame_id;
    if (ps.header.stamp.isZero()) ps.header.stamp = path.header.stamp;
    core::Load load;
    std::string why;
    if (!frames.toLoad(ps, &load, &why)) {
      *error = "pose " + std::to_string(i) + " of the path: " + why;
      return false;
    }
    tips->push_back(load.tip);
  }
  return true;
}

bool limitsFromRequest(double min_margin, double max_strain, bool allow_self_contact, core::HeldRodLimits* limits,
                       std::string* error) {
  if (!std::isfinite(min_margin)) {
    *error = "min_margin must be finite (a stability margin: > 0 stable)";
    return false;
  }
  if (!(max_strain >= 0.0) || std::isinf(max_strain)) {
    *error = "max_strain must be finite and >= 0 (0: no limit)";
    return false;
  }
  limits->min_margin = min_margin;
  limits->max_strain = max_strain > 0.0 ? max_strain : std::numeric_limits<double>::infinity();
  limits->allow_self_contact = allow_self_contact;
  return true;
}

core::RodReport heldReport(const core::ClampedEquilibrium& e, const core::StabilityVerdict& v, double diameter,
                           const core::SceneOptions& sampling, const core::GravityEstimate& gravity) {
  std::vector<core::CenterlineSample> samples;
  core::RodReport r = core::sampledClampedReport(e, core::Boundary::BOTH_CLAMPED, diameter, sampling, &samples);
  core::applyVerdict(v, &r);
  core::applyGravity(gravity, &r);
  return r;
}

PreviewService::PreviewService(ros::NodeHandle& nh, const std::string& name, const ParameterStore& params,
                               FrameResolver& frames, FollowerCopy follower)
    : name_(name), params_(params), frames_(frames), follower_(std::move(follower)) {
  preview_pub_ = nh.advertise<visualization_msgs::MarkerArray>("preview", 1, true);
  server_ = nh.advertiseService("preview_tip_path", &PreviewService::call, this);
}

bool PreviewService::fail(const std::string& why, PreviewTipPath::Response& res) const {
  res.success = false;
  res.safe = false;
  res.first_unsafe = -1;
  res.message = why;
  ROS_WARN_THROTTLE(1.0, "%s: ~preview_tip_path rejected: %s", name_.c_str(), why.c_str());
  return true;  // the call itself succeeds; success=false carries the error
}

bool PreviewService::call(PreviewTipPath::Request& req, PreviewTipPath::Response& res) {
  const auto t0 = std::chrono::steady_clock::now();
  const core::NodeParameters p = params_.get();
  if (req.path.poses.empty()) return fail("the path has no poses", res);
  core::HeldRodLimits limits;
  std::string why;
  if (!limitsFromRequest(req.min_margin, req.max_strain, req.allow_self_contact, &limits, &why))
    return fail(why, res);
  std::vector<core::Pose> tips;
  if (!pathToBase(req.path, frames_, &tips, &why)) return fail(why, res);
  // The node's follower as it is now (its rules and its held equilibrium), or the same rules from the straight rod.
  core::RodFollower follower = follower_();
  const bool held = !req.from_straight && follower.heldRod();
  if (!held) follower = core::RodFollower(follower.rodParameters(), follower.options());
  const core::PathPreview pv = core::previewTipPath(std::move(follower), tips, limits);
  std_msgs::Header h;
  h.stamp = ros::Time::now();
  h.frame_id = p.base_frame;
  fill(pv, p, core::gravityEstimate(p.rod, p.density), h, res);
  res.success = true;
  res.message = std::string("previewed ") + std::to_string(tips.size()) + " poses from " +
                (held ? "the node's held equilibrium" : req.from_straight ? "the straight rod"
                                                                          : "the straight rod (the node holds none)") +
                ": " + std::to_string(pv.snaps.size()) + " snaps, " + (pv.safe ? "safe" : "not safe: " + pv.reason) +
                " (" + core::num(core::secondsSince(t0)) + " s)";
  if (req.publish) draw(pv, limits, p, h);
  return true;
}

void PreviewService::fill(const core::PathPreview& pv, const core::NodeParameters& p, const core::GravityEstimate& g,
                          const std_msgs::Header& h, PreviewTipPath::Response& res) const {
  const double d = p.rod.diameter;
  const core::SceneOptions sampling = core::sceneOptions(p, d);
  for (const core::PreviewedPose& pp : pv.poses) {
    core::RodReport r = pp.report;
    core::applyGravity(g, &r);
    res.configurations.push_back(toConfigurationMsg(std::move(r), h));
  }
  for (const core::SnapEvent& ev : pv.snaps) {
    res.snap_indices.push_back(static_cast<uint32_t>(ev.index));
    res.snap_from.push_back(toConfigurationMsg(heldReport(ev.from, ev.from_verdict, d, sampling, g), h));
    res.snap_to.push_back(toConfigurationMsg(heldReport(ev.to, ev.to_verdict, d, sampling, g), h));
    res.energy_released.push_back(ev.energy_released);
    res.snap_same_pose.push_back(ev.same_pose);
  }
  res.max_strain = pv.max_strain;
  res.self_contact = pv.self_contact;
  res.safe = pv.safe;
  res.first_unsafe = pv.first_unsafe;
  res.reason = pv.reason;
}

void PreviewService::draw(const core::PathPreview& pv, const core::HeldRodLimits& limits, const core::NodeParameters& p,
                          const std_msgs::Header& h) const {
  const std::size_t n = pv.poses.size();
  std::vector<bool> drawn(n, false), snapped(n, false);
  for (std::size_t k = 0; k < kMaxGhosts && k < n; ++k)
    drawn[n <= kMaxGhosts ? k : (k * (n - 1)) / (kMaxGhosts - 1)] = true;
  for (const core::SnapEvent& ev : pv.snaps) drawn[ev.index] = snapped[ev.index] = true;
  if (pv.first_unsafe >= 0) drawn[static_cast<std::size_t>(pv.first_unsafe)] = true;
  std::vector<TintedShape> rods;
  std::vector<core::Vec3> points;
  std::vector<Tint> tints;
  for (std::size_t i = 0; i < n; ++i) {
    const core::PreviewedPose& pp = pv.poses[i];
    const Tint t = poseTint(pp, limits);
    points.push_back(pp.tip.position);
    tints.push_back(t);
    if (drawn[i]) rods.push_back({core::clampedShape(pp.equilibrium.rod, pp.equilibrium.max_curvature), t});
  }
  visualization_msgs::MarkerArray arr;
  visualization_msgs::Marker clear;
  clear.header = h;
  clear.action = 3;  // visualization_msgs::Marker::DELETEALL: the previous preview goes
  arr.markers.push_back(clear);
  addTintedTubes(rods, p, h, "preview_rods", &arr, previewGhostWidth(p));
  addTipPathMarkers(points, tints, snapped, std::max(0.5 * p.rod.diameter, 0.004 * p.rod.length), h,
                    "preview_path", &arr);
  preview_pub_.publish(arr);
}

}  // namespace helix_rod
