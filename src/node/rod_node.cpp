#include "helix_rod/ros/rod_node.h"

#include <algorithm>

#include "helix_rod/equilibria/clamped_search.h"
#include "helix_rod/ros/conversions.h"
#include "helix_rod/util.h"

namespace helix_rod {

RodNode::RodNode(ros::NodeHandle pnh, const core::NodeParameters& params)
    : pnh_(pnh),
      name_(pnh.getNamespace()),
      params_(params),
      diagnostics_(pnh_, name_),
      frames_(params.base_frame, params.tf_timeout),
      tf_(pnh_, params),
      display_(pnh_, name_, params),
      service_(pnh_, name_, params_, frames_),
      follower_(params.rod, core::followerOptions(params)),
      preview_(pnh_, name_, params_, frames_, [this] { return followerCopy(); }),
      plan_(pnh_, name_, params_, frames_, [this] { return followerCopy(); }),
      grip_(pnh_, frames_, params, [this](const core::Pose& tip, const ros::Time& stamp,
                                          const std::string& frame) { applyGripPose(tip, stamp, frame); },
            [this](const std::string& why) { reject(why); }) {
  config_pub_ = pnh_.advertise<RodConfiguration>("configuration", 1, true);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    updateGravity(params);
  }
  wrench_sub_ = subscribeInput<geometry_msgs::WrenchStamped>("wrench");
  axial_sub_ = subscribeInput<AxialLoad>("axial_load");
  constants_sub_ = subscribeInput<EllipticConstants>("constants");
  tip_pose_sub_ = subscribeInput<geometry_msgs::PoseStamped>("tip_pose");
  const core::Rod& rod = follower_.rod();
  ROS_INFO("%s: E = %g Pa, nu = %g, d = %g m, L = %g m (A = %g N m^2, C = %g N m^2); frames %s -> %s, %s; "
           "boundary %s",
           name_.c_str(), params.rod.youngs_modulus, params.rod.poisson_ratio, params.rod.diameter, params.rod.length,
           rod.stiffness.A, rod.stiffness.C, params.base_frame.c_str(), params.tip_frame.c_str(),
           params.axis_frame.c_str(), params.boundary.c_str());
  if (!params.initial_force.empty()) {
    const core::Vec3 f(params.initial_force[0], params.initial_force[1], params.initial_force[2]);
    const core::Vec3 m(params.initial_torque[0], params.initial_torque[1], params.initial_torque[2]);
    std::string err;
    if (!applyLoad(core::Load::wrench(f, m), ros::Time::now(), &err)) reject("initial load: " + err);
  }
  // Live parameters: the server starts from the parameters in force (validated above), then calls
  // reconfigureCallback once with them (a no-op).
  reconfigure_ = std::make_unique<dynamic_reconfigure::Server<HelixRodConfig>>(reconfigure_mutex_, pnh_);
  // Value-initialised ({}: zeroed first). The generated group structs hold copies of their parameters that only
  // __fromMessage__ sets; in a plain `HelixRodConfig c;` they are indeterminate and the server's copy loads an
  // invalid bool (UBSan: "load of value 117, which is not a valid value for type 'bool'").
  HelixRodConfig c{};
  toConfig(params, &c);
  reconfigure_->updateConfig(c);
  reconfigure_->setCallback([this](HelixRodConfig& config, uint32_t level) { reconfigureCallback(config, level); });
  warmClampedSearch(params);
}

void RodNode::warmClampedSearch(const core::NodeParameters& p) {
  if (!core::wantsClampedSearch(p)) return;
  std::lock_guard<std::mutex> lock(warm_mutex_);
  warmups_.erase(std::remove_if(warmups_.begin(), warmups_.end(),
                                [](const std::future<void>& f) {
                                  return f.wait_for(std::chrono::seconds(0)) == std::future_status::ready;
                                }),
                 warmups_.end());
  const core::Rod rod = core::Rod::fromParameters(p.rod);
  warmups_.push_back(std::async(std::launch::async, [rod] { core::clampedAtlasInfo(rod); }));
}

RodNode::~RodNode() {
  // Stop the callbacks that use this object before its members go.
  grip_.stop();
  reconfigure_.reset();
  tf_.stop();
  display_.stop();
  wrench_sub_.shutdown();
  axial_sub_.shutdown();
  constants_sub_.shutdown();
  tip_pose_sub_.shutdown();
  service_.shutdown();
  preview_.shutdown();
  plan_.shutdown();
}

template <class Message>
ros::Subscriber RodNode::subscribeInput(const std::string& topic) {
  const boost::function<void(const typename Message::ConstPtr&)> cb = [this](const typename Message::ConstPtr& m) {
    onInput(*m);
  };
  return pnh_.subscribe<Message>(topic, 1, cb, ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
}

template <class Message>
void RodNode::onInput(const Message& msg) {
  const Clock::time_point t0 = Clock::now();
  core::Load load;
  std::string err;
  if (!frames_.toLoad(msg, &load, &err) || !applyLoad(load, msg.header.stamp, &err, t0)) reject(err);
}

bool RodNode::applyLoad(const core::Load& load, const ros::Time& stamp, std::string* error, Clock::time_point t0) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    core::FollowOutcome o = follower_.follow(load);
    if (!o.ok) {
      *error = o.error;
      return false;
    }
    logWarning(o);
    if (!o.unchanged) publish(std::move(o), stamp, t0);  // below the change tolerance: republish nothing
  }
  tf_.flush();
  display_.request();
  return true;
}

void RodNode::applyGripPose(const core::Pose& tip, const ros::Time& stamp, const std::string& frame) {
  const Clock::time_point t0 = Clock::now();
  std::string why;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    core::FollowOutcome o = follower_.follow(core::Load::tipPose(tip));
    if (o.ok) {
      logWarning(o);
      if (!o.unchanged) publish(std::move(o), stamp, t0);
    } else {
      const char* what = o.taut ? "the gripper has pulled the rod taut"
                         : o.error_status == core::Status::NO_EQUILIBRIUM
                             ? "the rod cannot follow the gripper (a fold with nothing stable to snap to)"
                             : "the rod cannot follow the gripper";
      why = std::string(what) + ": grip_frame '" + frame + "': " + o.error + "; the rod stays at its last equilibrium";
      publishRefusal(o, why, stamp);
    }
  }
  if (!why.empty()) reject(why);
  tf_.flush();
  display_.request();
}

core::RodFollower RodNode::followerCopy() {
  std::lock_guard<std::mutex> lock(mutex_);
  return follower_;
}

void RodNode::publishRefusal(const core::FollowOutcome& o, const std::string& why, const ros::Time& stamp) {
  if (!last_config_) return;  // nothing shown yet: the warning says it all
  const RodConfiguration::Ptr cfg = boost::make_shared<RodConfiguration>(*last_config_);
  cfg->header.stamp = stamp.isZero() ? ros::Time::now() : stamp;
  cfg->status = static_cast<uint8_t>(o.error_status);
  cfg->message = why;
  cfg->snapped = cfg->branch_lost = false;
  config_pub_.publish(cfg);
  last_config_ = cfg;
  display_.relabel(cfg);
}

void RodNode::updateGravity(const core::NodeParameters& p) {
  const core::GravityEstimate g = core::gravityEstimate(p.rod, p.density);
  if (g.gravity_number != gravity_.gravity_number || g.given != gravity_.given) gravity_warned_ = false;
  gravity_ = g;
  if (g.beyond_bound && !gravity_warned_) {
    ROS_WARN("%s: density %g kg/m^3: %s", name_.c_str(), p.density, g.note.c_str());
    gravity_warned_ = true;
  }
}

void RodNode::publish(core::FollowOutcome&& o, const ros::Time& stamp, Clock::time_point t0) {
  std_msgs::Header header;
  header.stamp = stamp.isZero() ? ros::Time::now() : stamp;
  header.frame_id = frames_.baseFrame();
  have_outcome_ = true;
  core::applyGravity(gravity_, &o.report);
  // Published as a shared pointer: an in-process subscriber (nodelet) gets it without a copy, and the display
  // keeps it for the label.
  const RodConfiguration::Ptr cfg =
      boost::make_shared<RodConfiguration>(toConfigurationMsg(std::move(o.report), header));
  cfg->pipeline_time = core::secondsSince(t0);
  config_pub_.publish(cfg);
  last_config_ = cfg;
  tf_.update(o.tip, o.axis, header.stamp);
  display_.show(std::move(o), cfg, header);
  diagnostics_.ok("solved");
}

void RodNode::logWarning(const core::FollowOutcome& o) const {
  if (o.warning.empty()) return;
  if (o.warning_throttled)
    ROS_WARN_THROTTLE(1.0, "%s: %s", name_.c_str(), o.warning.c_str());
  else
    ROS_WARN("%s: %s", name_.c_str(), o.warning.c_str());
}

void RodNode::reject(const std::string& what) {
  ROS_WARN_THROTTLE(1.0, "%s: rejected input, keeping the last good configuration: %s", name_.c_str(), what.c_str());
  diagnostics_.warn(what);
}

// --- live parameters (dynamic_reconfigure) ---------------------------------------------------------------

void RodNode::reconfigureCallback(HelixRodConfig& config, uint32_t) {
  core::NodeParameters next = parameters();
  fromConfig(config, &next);
  std::string why;
  if (applyParameters(next, &why)) return;
  // Refused: the previous values stay, and go back to the server (and so to every client) in `config`.
  ROS_ERROR("%s: reconfigure refused, keeping the previous parameters: %s", name_.c_str(), why.c_str());
  diagnostics_.warn("reconfigure refused: " + why);
  toConfig(parameters(), &config);
}

bool RodNode::applyParameters(const core::NodeParameters& next, std::string* why) {
  *why = core::validateParameters(next);
  if (!why->empty()) return false;
  bool resolved = false, redraw = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const Clock::time_point t0 = Clock::now();
    const ros::Time stamp = ros::Time::now();  // a re-solved load is a new state: tf drops a repeated stamp
    const std::uint32_t changed = core::changedLevels(params_.get(), next);
    // The follower first: if the current load has no equilibrium on the new settings, nothing changes.
    core::FollowOutcome o;
    if (changed & (core::kLevelRod | core::kLevelFollower)) {
      o = follower_.reconfigure(next.rod, core::followerOptions(next), &resolved);
      if (!o.ok) {
        *why = std::string("the current load has no configuration ") +
               ((changed & core::kLevelRod) ? "on the new rod: " : "with ~boundary " + next.boundary + ": ") + o.error;
        return false;
      }
    }
    params_.set(next);
    updateGravity(next);
    frames_.setTimeout(next.tf_timeout);
    tf_.configure(next);
    redraw = resolved || (changed & core::kLevelRedraw);
    display_.configure(next, redraw);
    if (resolved) {
      logWarning(o);
      publish(std::move(o), stamp, t0);
    } else if (have_outcome_ && (changed & core::kLevelTf)) {
      tf_.refresh(ros::Time::now());  // renamed frames, or publish_tf switched on
    }
  }
  grip_.configure(next);  // after the lock: stopping its timer waits for a tick, which may wait for the lock
  warmClampedSearch(next);
  tf_.flush();
  if (redraw) display_.request(true);
  if (resolved || redraw)
    ROS_INFO("%s: parameters changed%s", name_.c_str(), resolved ? "; the current load re-solved" : "; redrawn");
  return true;
}

}  // namespace helix_rod
