#include "helix_rod/ros/plan_service.h"

#include <nav_msgs/Path.h>
#include <ros/console.h>
#include <visualization_msgs/MarkerArray.h>

#include <cmath>
#include <mutex>
#include <utility>

#include "helix_rod/follow/answers.h"
#include "helix_rod/ros/conversions.h"
#include "helix_rod/ros/markers.h"
#include "helix_rod/util.h"

namespace helix_rod {

namespace {

/// OMPL's seed generator is process-wide: one plan at a time in the whole process (planner.h).
std::mutex& planMutex() {
  static std::mutex m;
  return m;
}

core::Vec3 fromPointMsg(const geometry_msgs::Point& p) { return core::Vec3(p.x, p.y, p.z); }

}  // namespace

PlanService::PlanService(ros::NodeHandle& nh, const std::string& name, const ParameterStore& params,
                         FrameResolver& frames, FollowerCopy follower)
    : name_(name), params_(params), frames_(frames), follower_(std::move(follower)) {
  path_pub_ = nh.advertise<nav_msgs::Path>("planned_path", 1, true);
  rods_pub_ = nh.advertise<visualization_msgs::MarkerArray>("planned_rods", 1, true);
  server_ = nh.advertiseService("plan_tip_path", &PlanService::call, this);
}

bool PlanService::fail(const std::string& failure, const std::string& why, PlanTipPath::Response& res) const {
  res.success = false;
  res.failure = failure;
  res.message = why;
  res.goal_index = -1;
  ROS_WARN_THROTTLE(1.0, "%s: ~plan_tip_path: %s: %s", name_.c_str(), failure.c_str(), why.c_str());
  return true;  // the call itself succeeds; success=false carries the failure
}

bool PlanService::start(const PlanTipPath::Request& req, Start* s, std::string* error) const {
  core::RodFollower node = follower_();
  core::RodFollower fresh(node.rodParameters(), node.options());
  if (req.from_straight && req.has_start_wrench) {
    *error = "from_straight and has_start_wrench both set: one start at most";
    return false;
  }
  if (req.has_start_wrench) {
    const core::ClampedSolution c =
        core::chartSolution(fresh.rod(), fromMsg(req.start_base_wrench.force), fromMsg(req.start_base_wrench.torque));
    if (!c.ok()) {
      *error = "start_base_wrench: " + c.message;
      return false;
    }
    const core::Stability st =
        core::clampedStability(fresh.rod(), c.selected, core::StabilityBoundary::BOTH_CLAMPED).stability;
    s->held = core::HeldStart::held(c.selected, st);
    fresh.holdAt(c.selected, st);
    s->follower = std::move(fresh);
    s->what = "the equilibrium of the given base wrench";
  } else if (!req.from_straight && node.heldRod()) {
    s->held = core::HeldStart::held(*node.heldRod(), node.stability());
    s->follower = std::move(node);
    s->what = "the node's held equilibrium";
  } else {
    // No held equilibrium: the node's next tip pose would be solved from the straight rod, so that is the start.
    s->held = core::HeldStart::straightRod();
    s->follower = std::move(fresh);
    s->what = req.from_straight ? "the straight rod" : "the straight rod (the node holds none)";
  }
  return true;
}

bool PlanService::options(const PlanTipPath::Request& req, core::PlanOptions* o, std::string* error) const {
  // min_margin 0: the planner's default (a plan's equilibria must be stable with room: > 0).
  if (!limitsFromRequest(req.min_margin != 0.0 ? req.min_margin : core::HeldRodLimits().min_margin, req.max_strain,
                         req.allow_self_contact, &o->limits, error))
    return false;
  if (!(o->limits.min_margin > 0.0)) {
    *error = "min_margin must be > 0 (0: the default " + core::num(core::HeldRodLimits().min_margin) + ")";
    return false;
  }
  if (req.use_box) {
    o->limits.use_box = true;
    o->limits.box_min = fromPointMsg(req.box_min);
    o->limits.box_max = fromPointMsg(req.box_max);
    if (!o->limits.box_min.allFinite() || !o->limits.box_max.allFinite() ||
        !((o->limits.box_max - o->limits.box_min).minCoeff() >= 0.0)) {
      *error = "the box needs finite corners with box_min <= box_max";
      return false;
    }
  }
  if (!std::isfinite(req.timeout) || req.timeout < 0.0) {
    *error = "timeout must be finite and >= 0 (0: " + core::num(kDefaultTimeout) + " s)";
    return false;
  }
  o->timeout = req.timeout > 0.0 ? req.timeout : kDefaultTimeout;
  o->seed = req.seed != 0 ? req.seed : 1;
  return true;
}

bool PlanService::call(PlanTipPath::Request& req, PlanTipPath::Response& res) {
  const core::NodeParameters p = params_.get();
  core::Load goal;
  std::string why;
  if (!frames_.toLoad(req.goal, &goal, &why)) return fail("INVALID_INPUT", "goal: " + why, res);
  core::PlanOptions opt;
  if (!options(req, &opt, &why)) return fail("INVALID_INPUT", why, res);
  opt.search = core::scaledSearch(p.search_budget);
  Start s;
  if (!start(req, &s, &why)) return fail("INVALID_INPUT", why, res);
  // The plan is checked against what this node does: its follower's preview from the start.
  const core::RodFollower at_start = s.follower;
  const core::HeldRodLimits limits = opt.limits;
  opt.preview = [&at_start, &limits](const core::HeldStart& from, const std::vector<core::Pose>& tips) {
    core::RodFollower f = at_start;
    if (!from.straight) f.holdAt(from.equilibrium, from.stability);
    return core::previewTipPath(f, tips, limits);
  };
  core::PlanResult r;
  {
    std::lock_guard<std::mutex> lock(planMutex());
    r = core::planTipPath(at_start.rodParameters(), s.held, goal.tip, opt);
  }
  std_msgs::Header h;
  h.stamp = ros::Time::now();
  h.frame_id = p.base_frame;
  fill(r, p, h, res);
  if (!r.ok) return fail(core::toString(r.failure), r.reason + " (from " + s.what + ")", res);
  res.success = true;
  res.failure = core::toString(core::PlanFailure::NONE);
  res.message = r.reason + "; from " + s.what + ": " + std::to_string(r.tip_path.size()) + " gripper poses, goal " +
                std::to_string(r.goal_index) + " of " + std::to_string(r.goals.size()) + ", previewed safe, " +
                core::num(r.total_time) + " s";
  publishPlan(r, p, res);
  return true;
}

void PlanService::fill(const core::PlanResult& r, const core::NodeParameters& p, const std_msgs::Header& h,
                       PlanTipPath::Response& res) const {
  const double d = p.rod.diameter;
  const core::SceneOptions sampling = core::sceneOptions(p, d);
  const core::GravityEstimate g = core::gravityEstimate(p.rod, p.density);
  res.path.header = h;
  for (std::size_t i = 0; i < r.tip_path.size(); ++i) {
    geometry_msgs::PoseStamped ps;
    ps.header = h;
    ps.pose = toPoseMsg(r.tip_path[i]);
    res.path.poses.push_back(ps);
    res.configurations.push_back(toConfigurationMsg(heldReport(r.equilibria[i], r.verdicts[i], d, sampling, g), h));
  }
  for (const core::GoalCandidate& gc : r.goals)
    res.goal_configurations.push_back(
        toConfigurationMsg(heldReport(gc.check.equilibrium, gc.check.verdict, d, sampling, g), h));
  res.goal_index = r.goal_index;
  res.direct = r.direct;
  res.planning_time = r.search_time + r.simplify_time;
  res.total_time = r.total_time;
}

void PlanService::publishPlan(const core::PlanResult& r, const core::NodeParameters& p,
                              const PlanTipPath::Response& res) const {
  path_pub_.publish(res.path);
  const std::size_t n = r.equilibria.size();
  std::vector<TintedShape> rods;
  for (std::size_t k = 0; k < kGhosts && k < n; ++k) {
    const std::size_t i = n <= kGhosts ? k : (k * (n - 1)) / (kGhosts - 1);
    rods.push_back({core::clampedShape(r.equilibria[i].rod, r.equilibria[i].max_curvature), Tint::STABLE});
  }
  visualization_msgs::MarkerArray arr;
  visualization_msgs::Marker clear;
  clear.header = res.path.header;
  clear.action = 3;  // visualization_msgs::Marker::DELETEALL: the previous plan goes
  arr.markers.push_back(clear);
  addTintedTubes(rods, p, res.path.header, "planned_rods", &arr, previewGhostWidth(p));
  std::vector<core::Vec3> points;
  for (const core::Pose& t : r.tip_path) points.push_back(t.position);
  addTipPathMarkers(points, std::vector<Tint>(points.size(), Tint::STABLE), {},
                    std::max(0.5 * p.rod.diameter, 0.004 * p.rod.length), res.path.header, "planned_path", &arr);
  rods_pub_.publish(arr);
}

}  // namespace helix_rod
