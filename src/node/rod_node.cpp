#include "helix_rod/ros/rod_node.h"

#include <geometry_msgs/Vector3Stamped.h>
#include <nav_msgs/Path.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_geometry_msgs/tf2_geometry_msgs.h>
#include <visualization_msgs/MarkerArray.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>

#include "helix_rod/equilibria/clamped.h"
#include "helix_rod/equilibria/continuation.h"
#include "helix_rod/equilibria/general.h"
#include "helix_rod/equilibria/steepest_descent.h"
#include "helix_rod/ros/conversions.h"

namespace helix_rod {

namespace {

constexpr double kPi = 3.14159265358979323846;

template <class T>
bool readParam(const ros::NodeHandle& nh, const std::string& name, T* value) {
  if (!nh.hasParam(name)) return true;  // keep the built-in default
  if (!nh.getParam(name, *value)) {
    ROS_ERROR("helix_rod: parameter ~%s has the wrong type", name.c_str());
    return false;
  }
  return true;
}

/// Doubles also accept a string that is a complete number: YAML 1.1 reads 3.89e9 (without a sign) as a string.
template <>
bool readParam<double>(const ros::NodeHandle& nh, const std::string& name, double* value) {
  if (!nh.hasParam(name)) return true;
  if (nh.getParam(name, *value)) return true;
  std::string text;
  if (nh.getParam(name, text)) {
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (end != text.c_str() && *end == '\0') {
      *value = v;
      return true;
    }
  }
  ROS_ERROR("helix_rod: parameter ~%s has the wrong type (a number is expected)", name.c_str());
  return false;
}

std::string rangeError(const std::string& name, double v, const char* range) {
  std::ostringstream os;
  os << "invalid parameter ~" << name << " = " << v << ": valid range is " << range;
  return os.str();
}

std::string frameError(const std::string& name, const std::string& frame) {
  if (frame.empty() || frame[0] == '/' || frame.find(' ') != std::string::npos)
    return "invalid parameter ~" + name + " = '" + frame +
           "': a non-empty tf2 frame id without leading '/' or spaces";
  return {};
}

bool finite(const geometry_msgs::Vector3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

double seconds(RodNode::Clock::time_point t0) {
  return std::chrono::duration<double>(RodNode::Clock::now() - t0).count();
}

/// How far a unit quaternion may be off unit length before a pose is refused (then it is normalised).
constexpr double kQuaternionTolerance = 1e-3;

std::string num(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

std::string vecText(const Vec3& v) { return "(" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + ")"; }

std::string poseText(const Pose& p) {
  const Quat& q = p.orientation;
  return "position " + vecText(p.position) + " m, orientation (x, y, z, w) = (" + num(q.x()) + ", " + num(q.y()) +
         ", " + num(q.z()) + ", " + num(q.w()) + ")";
}

/// A pose message checked: finite, a unit quaternion (within kQuaternionTolerance; then normalised).
bool checkedPose(const geometry_msgs::Pose& m, Pose* out, std::string* error) {
  const auto& q = m.orientation;
  if (!std::isfinite(m.position.x) || !std::isfinite(m.position.y) || !std::isfinite(m.position.z)) {
    *error = "tip pose position contains NaN or Inf";
    return false;
  }
  if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z) || !std::isfinite(q.w)) {
    *error = "tip pose orientation contains NaN or Inf";
    return false;
  }
  const double norm = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  if (!(std::fabs(norm - 1.0) <= kQuaternionTolerance)) {
    *error = "tip pose orientation is not a unit quaternion (norm " + num(norm) + ", within " +
             num(kQuaternionTolerance) + " of 1 is needed; (0, 0, 0, 0) is not a rotation: identity is w = 1)";
    return false;
  }
  out->position = Vec3(m.position.x, m.position.y, m.position.z);
  out->orientation = Quat(q.w, q.x, q.y, q.z).normalized();
  return true;
}

/// Largest displacement between two clamped equilibria of one rod (at nine points along it, the tip frame's
/// tangent times L): what change_tolerance compares.
double clampedShapeChange(const ClampedEquilibrium& a, const ClampedEquilibrium& b) {
  const double L = a.rod.rod.length;
  double worst = 0.0;
  for (int i = 1; i <= 8; ++i) {
    const double s = L * i / 8.0;
    worst = std::max(worst, (clampedPose(a.rod, s).position - clampedPose(b.rod, s).position).norm());
  }
  const Vec3 ta = a.tip_pose.orientation * Vec3::UnitX(), tb = b.tip_pose.orientation * Vec3::UnitX();
  const Vec3 na = a.tip_pose.orientation * Vec3::UnitY(), nb = b.tip_pose.orientation * Vec3::UnitY();
  return std::max({worst, L * (ta - tb).norm(), L * (na - nb).norm()});
}

/// The equilibrium a base wrench defines (BASE_WRENCH): the chart at its ends. Nothing is solved: residual and
/// iterations are 0 (m(L) = m(0) - r(L) x n holds by construction).
ClampedEquilibrium chartEquilibrium(const ClampedRod& c) {
  ClampedEquilibrium e = clampedEquilibrium(c);
  e.message = "the clamped rod of this base wrench (no boundary-value problem solved)";
  return e;
}

/// The drawable shape of a clamped rod (its own copy of the chart).
std::shared_ptr<const DrawableShape> clampedShape(const ClampedRod& c, double max_curvature) {
  auto rod = std::make_shared<const ClampedRod>(c);
  return std::make_shared<FunctionShape>([rod](double s) { return clampedPose(*rod, s); }, c.rod.length,
                                         max_curvature);
}

}  // namespace

std::string validateParameters(const NodeParameters& p) {
  const std::string rodErr = validate(p.rod);
  if (!rodErr.empty()) return "invalid parameter ~" + rodErr.substr(std::string("invalid ").size());
  for (const auto& [name, frame] : {std::pair<const char*, const std::string&>{"base_frame", p.base_frame},
                                    {"tip_frame", p.tip_frame}, {"axis_frame", p.axis_frame}}) {
    const std::string e = frameError(name, frame);
    if (!e.empty()) return e;
  }
  if (p.tip_frame == p.base_frame || p.axis_frame == p.base_frame || p.axis_frame == p.tip_frame)
    return "parameters ~base_frame, ~tip_frame and ~axis_frame must be three different frames";
  if (p.samples < 2 || p.samples > 100000) return rangeError("samples", p.samples, "[2, 100000]");
  if (p.tube_sides < 3 || p.tube_sides > 256) return rangeError("tube_sides", p.tube_sides, "[3, 256]");
  if (!(p.tf_timeout >= 0.0 && p.tf_timeout <= 10.0)) return rangeError("tf_timeout", p.tf_timeout, "[0, 10] s");
  if (!(p.tf_rate >= 0.0 && p.tf_rate <= 1000.0)) return rangeError("tf_rate", p.tf_rate, "[0, 1000] Hz");
  if (!(p.branch_jump > 0.0 && p.branch_jump <= kPi)) return rangeError("branch_jump", p.branch_jump, "(0, pi] rad");
  if (!(p.chord_tolerance > 0.0 && p.chord_tolerance <= 100.0))
    return rangeError("chord_tolerance", p.chord_tolerance, "(0, 100] diameters");
  if (p.min_samples < 2 || p.min_samples > 100000) return rangeError("min_samples", p.min_samples, "[2, 100000]");
  if (p.max_samples < p.min_samples || p.max_samples > 100000)
    return rangeError("max_samples", p.max_samples, "[min_samples, 100000]");
  if (p.max_tube_vertices < 18 || p.max_tube_vertices > 10000000)
    return rangeError("max_tube_vertices", p.max_tube_vertices, "[18, 10000000]");
  if (!(p.change_tolerance >= 0.0 && std::isfinite(p.change_tolerance)))
    return rangeError("change_tolerance", p.change_tolerance, "[0, inf) m");
  if (!(p.display_rate >= 0.0 && p.display_rate <= 1000.0))
    return rangeError("display_rate", p.display_rate, "[0, 1000] Hz");
  if (!(p.lod_pixels >= 0.0 && p.lod_pixels <= 100000.0))
    return rangeError("lod_pixels", p.lod_pixels, "[0, 100000] px");
  if (p.tube_color.size() != 4) return "invalid parameter ~tube_color: 4 values [r, g, b, a] in [0, 1]";
  for (double c : p.tube_color)
    if (!(c >= 0.0 && c <= 1.0)) return rangeError("tube_color", c, "[0, 1] for each of r, g, b, a");
  for (const auto* v : {&p.initial_force, &p.initial_torque}) {
    const char* name = v == &p.initial_force ? "initial_force" : "initial_torque";
    if (!v->empty() && v->size() != 3)
      return std::string("invalid parameter ~") + name + ": empty or 3 finite values [x, y, z]";
    for (double x : *v)
      if (!std::isfinite(x)) return rangeError(name, x, "finite values");
  }
  if (p.initial_force.empty() != p.initial_torque.empty())
    return "parameters ~initial_force and ~initial_torque must be given together";
  if (p.boundary != "free" && p.boundary != "clamped")
    return "invalid parameter ~boundary = '" + p.boundary +
           "': \"free\" (a wrench gives the helices of a free rod) or \"clamped\" (a dead load on a cantilever)";
  return {};
}

bool readParameters(const ros::NodeHandle& nh, NodeParameters* p) {
  bool ok = true;
  ok &= readParam(nh, "youngs_modulus", &p->rod.youngs_modulus);
  ok &= readParam(nh, "poisson_ratio", &p->rod.poisson_ratio);
  ok &= readParam(nh, "diameter", &p->rod.diameter);
  ok &= readParam(nh, "length", &p->rod.length);
  ok &= readParam(nh, "base_frame", &p->base_frame);
  ok &= readParam(nh, "tip_frame", &p->tip_frame);
  ok &= readParam(nh, "axis_frame", &p->axis_frame);
  ok &= readParam(nh, "samples", &p->samples);
  ok &= readParam(nh, "tube_sides", &p->tube_sides);
  ok &= readParam(nh, "tf_timeout", &p->tf_timeout);
  ok &= readParam(nh, "tf_rate", &p->tf_rate);
  ok &= readParam(nh, "branch_jump", &p->branch_jump);
  ok &= readParam(nh, "follow_branch", &p->follow_branch);
  ok &= readParam(nh, "tube_color", &p->tube_color);
  ok &= readParam(nh, "initial_force", &p->initial_force);
  ok &= readParam(nh, "initial_torque", &p->initial_torque);
  ok &= readParam(nh, "adaptive_sampling", &p->adaptive_sampling);
  ok &= readParam(nh, "chord_tolerance", &p->chord_tolerance);
  ok &= readParam(nh, "min_samples", &p->min_samples);
  ok &= readParam(nh, "max_samples", &p->max_samples);
  ok &= readParam(nh, "max_tube_vertices", &p->max_tube_vertices);
  ok &= readParam(nh, "publish_tube", &p->publish_tube);
  ok &= readParam(nh, "publish_centerline", &p->publish_centerline);
  ok &= readParam(nh, "publish_tf", &p->publish_tf);
  ok &= readParam(nh, "publish_labels", &p->publish_labels);
  ok &= readParam(nh, "publish_branches", &p->publish_branches);
  ok &= readParam(nh, "compute_stability", &p->compute_stability);
  ok &= readParam(nh, "prefer_stable", &p->prefer_stable);
  ok &= readParam(nh, "change_tolerance", &p->change_tolerance);
  ok &= readParam(nh, "display_rate", &p->display_rate);
  ok &= readParam(nh, "lod_pixels", &p->lod_pixels);
  ok &= readParam(nh, "boundary", &p->boundary);
  if (!ok) return false;
  const std::string why = validateParameters(*p);
  if (!why.empty()) {
    ROS_ERROR("helix_rod: %s", why.c_str());
    return false;
  }
  return true;
}

RodNode::RodNode(ros::NodeHandle pnh, const NodeParameters& params)
    : pnh_(pnh), params_(params), rod_(Rod::fromParameters(params.rod)), name_(pnh.getNamespace()) {
  config_pub_ = pnh_.advertise<RodConfiguration>("configuration", 1, true);
  // Latched, built lazily: nothing is built while nobody listens; a subscriber that connects later gets the
  // current shape built for it (onConnect). Both are advertised whatever the publish_* switches say, so that
  // switching one on live needs no new topic.
  const ros::SubscriberStatusCallback cb = [this](const ros::SingleSubscriberPublisher& p) { onConnect(p); };
  path_pub_ = pnh_.advertise<nav_msgs::Path>("centerline", 1, cb, ros::SubscriberStatusCallback(), ros::VoidConstPtr(), true);
  marker_pub_ = pnh_.advertise<visualization_msgs::MarkerArray>("markers", 1, cb, ros::SubscriberStatusCallback(),
                                                                ros::VoidConstPtr(), true);
  diag_pub_ = pnh_.advertise<diagnostic_msgs::DiagnosticArray>("/diagnostics", 10);
  // Latest wins: a queue of one, so a flood of loads never builds a backlog.
  const ros::TransportHints hints = ros::TransportHints().tcpNoDelay();
  wrench_sub_ = pnh_.subscribe("wrench", 1, &RodNode::wrenchCallback, this, hints);
  axial_sub_ = pnh_.subscribe("axial_load", 1, &RodNode::axialCallback, this, hints);
  constants_sub_ = subscribeConstants(pnh_, "constants", 1, hints, [this](const ConstantsInput& c) { constantsCallback(c); });
  tip_pose_sub_ = pnh_.subscribe("tip_pose", 1, &RodNode::tipPoseCallback, this, hints);
  solve_srv_ = pnh_.advertiseService("solve", &RodNode::solveService, this);
  // One-shot, armed by armTfFlush for a held-back tf update.
  tf_flush_timer_ = pnh_.createWallTimer(ros::WallDuration(1.0 / kTfMaxRate), &RodNode::flushTf, this, true, false);
  tf_timer_ = pnh_.createWallTimer(ros::WallDuration(1.0), &RodNode::tfTimer, this, false, false);
  // One-shot, armed by requestDraw for a held-back outcome.
  display_timer_ = pnh_.createWallTimer(ros::WallDuration(1.0), &RodNode::displayTimer, this, true, false);
  updateTimers(params_, true);

  ROS_INFO("%s: E = %g Pa, nu = %g, d = %g m, L = %g m (A = %g N m^2, C = %g N m^2); frames %s -> %s, %s; "
           "boundary %s",
           name_.c_str(), params_.rod.youngs_modulus, params_.rod.poisson_ratio, params_.rod.diameter,
           params_.rod.length, rod_.stiffness.A, rod_.stiffness.C, params_.base_frame.c_str(),
           params_.tip_frame.c_str(), params_.axis_frame.c_str(), params_.boundary.c_str());
  if (!params_.initial_force.empty()) {
    const Vec3 f(params_.initial_force[0], params_.initial_force[1], params_.initial_force[2]);
    const Vec3 m(params_.initial_torque[0], params_.initial_torque[1], params_.initial_torque[2]);
    std::string err;
    if (!applyWrench(f, m, ros::Time::now(), &err)) reportError("initial load: " + err);
  }
  // Live parameters: the server starts from the parameters in force (validated above), then calls
  // reconfigureCallback once with them (a no-op).
  reconfigure_ = std::make_unique<dynamic_reconfigure::Server<HelixRodConfig>>(reconfigure_mutex_, pnh_);
  // Value-initialised ({}: zeroed first). The generated group structs hold copies of their parameters that only
  // __fromMessage__ sets; in a plain `HelixRodConfig c;` they are indeterminate and the server's copy loads an
  // invalid bool (UBSan: "load of value 117, which is not a valid value for type 'bool'").
  HelixRodConfig c{};
  toConfig(params_, &c);
  reconfigure_->updateConfig(c);
  reconfigure_->setCallback([this](HelixRodConfig& config, uint32_t level) { reconfigureCallback(config, level); });
}

RodNode::~RodNode() {
  // Stop the callbacks that use this object before its members go.
  reconfigure_.reset();
  tf_flush_timer_.stop();
  tf_timer_.stop();
  display_timer_.stop();
  wrench_sub_.shutdown();
  axial_sub_.shutdown();
  constants_sub_.shutdown();
  tip_pose_sub_.shutdown();
  solve_srv_.shutdown();
}

NodeParameters RodNode::parameters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return params_;
}

bool RodNode::toBaseFrame(const geometry_msgs::WrenchStamped& w, Vec3* force, Vec3* torque, std::string* error) {
  if (!finite(w.wrench.force) || !finite(w.wrench.torque)) {
    *error = "wrench contains NaN or Inf";
    return false;
  }
  Pose T;
  if (!lookupToBase(w.header.frame_id, w.header.stamp, "the wrench", &T, error)) return false;
  // Only the rotation applies: the torque is always taken about the tip point.
  *force = T.orientation * Vec3(w.wrench.force.x, w.wrench.force.y, w.wrench.force.z);
  *torque = T.orientation * Vec3(w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z);
  return true;
}

bool RodNode::toBaseFrame(const geometry_msgs::PoseStamped& p, Pose* pose, std::string* error) {
  Pose in, T;
  if (!checkedPose(p.pose, &in, error)) return false;
  if (!lookupToBase(p.header.frame_id, p.header.stamp, "the tip pose", &T, error)) return false;
  // The whole pose: p_base = t + R p, q_base = q_T q.
  pose->position = T.position + T.orientation * in.position;
  pose->orientation = (T.orientation * in.orientation).normalized();
  if (!pose->position.allFinite() || !pose->orientation.coeffs().allFinite()) {
    *error = "the transform of frame '" + p.header.frame_id + "' is not finite";
    return false;
  }
  return true;
}

bool RodNode::lookupToBase(const std::string& frame, const ros::Time& stamp, const std::string& what, Pose* T,
                           std::string* error) {
  std::string base;
  double timeout;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    base = params_.base_frame;
    timeout = params_.tf_timeout;
  }
  if (frame.empty() || frame == base) {
    *T = Pose{};
    return true;
  }
  {
    std::lock_guard<std::mutex> l(tf_listener_mutex_);
    if (!tf_listener_) {
      tf_listener_ = std::make_unique<tf2_ros::TransformListener>(tf_buffer_);
      tf_listener_start_ = ros::WallTime::now();
    }
    // While the new listener's buffer fills (latched /tf_static, the next /tf messages), wait a little longer.
    timeout = std::max(timeout, kFirstLookupWait - (ros::WallTime::now() - tf_listener_start_).toSec());
  }
  try {
    const geometry_msgs::TransformStamped t = tf_buffer_.lookupTransform(base, frame, stamp, ros::Duration(timeout));
    Eigen::Quaterniond q;
    tf2::fromMsg(t.transform.rotation, q);
    T->orientation = q.normalized();
    T->position = Vec3(t.transform.translation.x, t.transform.translation.y, t.transform.translation.z);
    return true;
  } catch (const tf2::TransformException& e) {
    *error = "cannot express " + what + " of frame '" + frame + "' in '" + base + "': " + e.what();
    return false;
  }
}

void RodNode::wrenchCallback(const geometry_msgs::WrenchStamped::ConstPtr& msg) {
  const Clock::time_point t0 = Clock::now();
  Vec3 f, m;
  std::string err;
  if (!toBaseFrame(*msg, &f, &m, &err) || !applyWrench(f, m, msg->header.stamp, &err, t0)) reportError(err);
}

bool RodNode::applyWrench(const Vec3& force, const Vec3& torque, const ros::Time& stamp, std::string* error,
                          Clock::time_point t0) {
  Input in;
  in.kind = Input::WRENCH;
  in.force = force;
  in.torque = torque;
  in.stamp = stamp;
  bool ok;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ok = solveInput(in, t0, false, error);
  }
  if (ok) afterOutcome();
  return ok;
}

void RodNode::axialCallback(const AxialLoad::ConstPtr& msg) {
  const Clock::time_point t0 = Clock::now();
  std::string err;
  bool ok = false;
  if (!std::isfinite(msg->axial_force) || !std::isfinite(msg->axial_moment) || !std::isfinite(msg->twist_moment)) {
    err = "axial load contains NaN or Inf";
  } else {
    Input in;
    in.kind = Input::AXIAL;
    in.axial_force = msg->axial_force;
    in.axial_moment = msg->axial_moment;
    in.twist_moment = msg->twist_moment;
    in.stamp = msg->header.stamp;
    std::lock_guard<std::mutex> lock(mutex_);
    if (!msg->header.frame_id.empty() && msg->header.frame_id != params_.base_frame)
      err = "axial load in frame '" + msg->header.frame_id + "': it must be given in the base frame '" +
            params_.base_frame + "' (its axis is +z there)";
    else
      ok = solveInput(in, t0, false, &err);
  }
  if (ok)
    afterOutcome();
  else
    reportError(err);
}

void RodNode::constantsCallback(const ConstantsInput& msg) {
  const Clock::time_point t0 = Clock::now();
  std::string err;
  bool ok = false;
  {
    Input in;
    in.kind = Input::CONSTANTS;
    in.constants = core::EllipticConstants{msg.a, msg.l, msg.m, msg.p};
    in.stamp = msg.header.stamp;
    std::lock_guard<std::mutex> lock(mutex_);
    if (!msg.header.frame_id.empty() && msg.header.frame_id != params_.base_frame)
      err = "constants in frame '" + msg.header.frame_id + "': they must be given in the base frame '" +
            params_.base_frame + "' (their axis is +z there)";
    else
      ok = solveInput(in, t0, false, &err);
  }
  if (ok)
    afterOutcome();
  else
    reportError(err);
}

void RodNode::tipPoseCallback(const geometry_msgs::PoseStamped::ConstPtr& msg) {
  const Clock::time_point t0 = Clock::now();
  Input in;
  in.kind = Input::TIP_POSE;
  in.stamp = msg->header.stamp;
  std::string err;
  bool ok = toBaseFrame(*msg, &in.tip, &err);
  if (ok) {
    std::lock_guard<std::mutex> lock(mutex_);
    ok = solveInput(in, t0, false, &err);
  }
  if (ok)
    afterOutcome();
  else
    reportError(err);
}

bool RodNode::solveInput(const Input& in, Clock::time_point t0, bool fresh, std::string* error) {
  Outcome o;
  bool unchanged = false;
  switch (in.kind) {
    case Input::WRENCH:
      if (params_.boundary == "clamped") {
        // A dead load on the cantilever, continued from the last one (quasi-static loading; the first, and any
        // after a new rod or a boundary switch, from the unloaded rod). No search for other equilibria here.
        ClampedOptions co;
        co.find_others = false;
        const ClampedSolution sol = (!fresh && last_cantilever_)
                                        ? continueClampedWrench(rod_, *last_cantilever_, in.force, in.torque, co)
                                        : solveClampedWrench(rod_, in.force, in.torque, co);
        const std::string what = "clamped load F = " + vecText(in.force) + " N, M = " + vecText(in.torque) + " N m";
        if (!clampedOutcome(sol, RodConfiguration::BOUNDARY_CLAMPED, what, fresh || !last_cantilever_, in, &o,
                            &unchanged, error))
          return false;
      } else if (!helixOutcome(solveWrench(rod_, in.force, in.torque), in, fresh, &o, &unchanged, error)) {
        return false;
      }
      break;
    case Input::TIP_POSE: {
      // Both ends held: continued from the last both-ends equilibrium (the first from the straight rod); from a pose
      // symmetric about x (one of a circle of equilibria) continueClampedPose keeps the equilibrium nearest in base
      // wrench at the new pose (clamped.h).
      ClampedOptions co;
      co.find_others = false;
      const bool cold = fresh || !last_both_ends_;
      ClampedSolution sol = cold ? solveClampedPose(rod_, in.tip, co)
                                 : continueClampedPose(rod_, *last_both_ends_, in.tip, co);
      if (!clampedOutcome(sol, RodConfiguration::BOUNDARY_BOTH_CLAMPED, "tip pose " + poseText(in.tip), cold, in,
                          &o, &unchanged, error))
        return false;
      break;
    }
    case Input::AXIAL:
      if (!helixOutcome(solveAxial(rod_, in.axial_force, in.axial_moment, in.twist_moment), in, fresh, &o,
                        &unchanged, error))
        return false;
      break;
    case Input::CONSTANTS:
      if (!constantsOutcome(in.constants, &o, error)) return false;
      break;
    case Input::NONE:
      *error = "no load";
      return false;
  }
  input_ = in;
  if (unchanged) return true;  // below the change tolerance: republish nothing
  publishOutcome(std::move(o), in.stamp, t0);
  return true;
}

bool RodNode::helixOutcome(const Solution& sol, const Input& in, bool fresh, Outcome* out, bool* unchanged,
                           std::string* error) {
  if (!sol.ok()) {
    *error = std::string(toString(sol.status)) + ": " + sol.message;
    return false;
  }
  const bool wrench = in.kind == Input::WRENCH;
  const bool stab = params_.compute_stability;
  const bool prefer = stab && params_.prefer_stable;
  int idx = -1;
  bool lost = false, snapped = false;
  std::vector<StabilityVerdict> verdicts;  // every branch's, when needed (fresh selection, snap, ghosts)
  auto allVerdicts = [&] {
    if (stab && verdicts.empty()) branchStabilities(rod_, sol, &verdicts);
  };
  // A load whose shape moves less than change_tolerance from the published one republishes nothing (and continues
  // from the published state).
  auto belowTolerance = [&](int i) {
    return !fresh && have_branch_ && params_.change_tolerance > 0.0 &&
           shapeChange(sol.branches[i], last_branch_) <= params_.change_tolerance;
  };
  bool continued = false;
  if (params_.follow_branch && have_branch_ && wrench && !fresh) {
    // Continuation along the straight load path from the last solved load (continuation.h).
    ContinuationOptions co;
    co.max_jump = params_.branch_jump;
    const ContinuationResult c =
        followBranch(rod_, last_branch_, last_force_, last_torque_, in.force, in.torque, sol, co);
    idx = c.index;
    lost = c.lost;
    continued = true;
    if (!lost && belowTolerance(idx)) {
      *unchanged = true;  // checked before the verdict: it would not be published either
      return true;
    }
  } else if (params_.follow_branch && have_branch_ && wrench && fresh) {
    idx = selectBranch(sol, &last_branch_);  // a new rod under the same load: the branch nearest in beta
  } else if (prefer) {
    allVerdicts();
    idx = selectStableBranch(sol, verdicts);  // stable tension branch of lowest energy, then any stable, then energy
  } else {
    idx = selectBranch(sol, nullptr);
  }
  StabilityVerdict verdict;
  std::string snap_note;
  if (stab && !prefer) {
    verdict = helixStability(rod_, sol.branches[idx]);  // a label only: the rule and the continuation decide
  } else if (prefer) {
    if (continued && lost) {
      // The followed branch ended at a fold: the rod snaps to the stable branch the rule prefers.
      allVerdicts();
      idx = selectStableBranch(sol, verdicts);
      snapped = verdicts[idx].stability == Stability::STABLE;
      snap_note = snapped ? "snapped: the followed branch ended at a fold; the rod rests in the stable branch " +
                                std::to_string(idx)
                          : "the followed branch ended at a fold and no branch of this load is stable";
    } else if (continued) {
      verdict = helixStability(rod_, sol.branches[idx]);
      if (verdict.stability == Stability::UNSTABLE) {
        // The followed branch is (or has become) unstable: the rod snaps to a stable branch of this load if any.
        allVerdicts();
        const int s = selectStableBranch(sol, verdicts);
        if (s >= 0 && s != idx && verdicts[s].stability == Stability::STABLE) {
          snap_note = std::string("snapped: the followed branch ") +
                      (last_stability_ == Stability::STABLE ? "lost stability" : "is unstable") +
                      " (conjugate point at s/L = " + num(verdict.conjugate_point) +
                      "); the rod rests in the stable branch " + std::to_string(s);
          idx = s;
          snapped = lost = true;
        } else {
          snap_note = "the followed branch is unstable and no branch of this load is stable";
        }
      }
    }
    if (!verdicts.empty())
      verdict = verdicts[idx];
    else if (!continued)
      verdict = helixStability(rod_, sol.branches[idx]);
  }
  const HelixBranch& b = sol.branches[idx];
  if (!lost && belowTolerance(idx)) {
    *unchanged = true;
    return true;
  }
  if (snapped)
    ROS_WARN("%s: %s (followed beta = %.4f rad; now branch %d of %zu, beta = %.4f rad)", name_.c_str(),
             snap_note.c_str(), last_branch_.beta, idx, sol.branches.size(), b.beta);
  else if (!snap_note.empty())
    ROS_WARN_THROTTLE(1.0, "%s: %s (branch %d of %zu, beta = %.4f rad)", name_.c_str(), snap_note.c_str(), idx,
                      sol.branches.size(), b.beta);
  else if (lost)
    ROS_WARN("%s: the followed branch (beta = %.4f rad) ended at a fold; switched to branch %d of %zu "
             "(beta = %.4f rad) by the default rule",
             name_.c_str(), last_branch_.beta, idx, sol.branches.size(), b.beta);
  out->config = toConfigurationMsg(b, std_msgs::Header(), params_.rod.diameter);
  RodConfiguration& cfg = out->config;
  cfg.branch_index = idx;
  cfg.branch_count = sol.branches.size();
  cfg.solve_time = sol.solve_time;
  cfg.branch_lost = lost;
  cfg.message = !snap_note.empty() ? snap_note
                : lost             ? "followed branch lost at a fold; picked by the default rule"
                                   : sol.message;
  if (stab) {
    applyStability(verdict, &cfg);
    cfg.snapped = snapped;
    out->stability = verdict.stability;
    if (params_.publish_branches) {
      allVerdicts();
      for (std::size_t i = 0; i < sol.branches.size(); ++i)
        if (static_cast<int>(i) != idx)
          out->ghosts.push_back({std::make_shared<HelixShape>(sol.branches[i]),
                                 verdicts[i].stability == Stability::STABLE});
    }
  } else if (params_.publish_branches) {
    for (std::size_t i = 0; i < sol.branches.size(); ++i)
      if (static_cast<int>(i) != idx) out->ghosts.push_back({std::make_shared<HelixShape>(sol.branches[i]), false});
  }
  out->helix = true;
  out->branch = b;
  if (wrench) {
    out->force = in.force;
    out->torque = in.torque;
  } else {
    branchWrench(b, &out->force, &out->torque);
  }
  out->tip = b.tip_pose;
  // The axis frame: z along the helix axis, x towards the tip (e_rho at the tip).
  Eigen::Matrix3d R;
  R.col(2) = b.axis_direction;
  R.col(0) = b.e_rho_tip;
  R.col(1) = R.col(2).cross(R.col(0));
  out->axis = Pose{b.axis_point, Quat(R)};
  return true;
}

namespace {

/// A general configuration from constants has a free base: read, like a helix branch, as held at its base and
/// tip poses (both ends clamped), tested along its closed form (evaluateAt).
StabilityVerdict constantsStability(const Rod& rod, const EllipticCurve& cv) {
  auto state = [cv](double s) {
    const EllipticPoint pt = evaluateAt(cv, s);
    const Eigen::Matrix3d R = pt.orientation.toRotationMatrix();  // x = tangent, y = d1, z = d2
    CosseratState st;
    st.r = pt.position;
    st.D.col(0) = R.col(1);
    st.D.col(1) = R.col(2);
    st.D.col(2) = R.col(0);
    st.n = Vec3(0.0, 0.0, cv.force);
    st.m = pt.moment;
    return st;
  };
  return bothClampedStability(rod, state(0.0), StabilityOptions(), state);
}

/// The general configuration of constants @p c for the CONSTANTS service and the ~constants topic: validated
/// like each other, sampled at @p samples (0: the chord rule of the largest curvature, from @p o), with
/// self-contact on the samples. False with the reason in @p message.
bool constantsConfiguration(const Rod& rod, double diameter, const core::EllipticConstants& c, std::size_t samples,
                            const SceneOptions& o, const std_msgs::Header& header, EllipticConfiguration* cf,
                            RodConfiguration* cfg, std::string* message) {
  const auto t0 = RodNode::Clock::now();
  if (!std::isfinite(c.a) || !std::isfinite(c.l) || !std::isfinite(c.m) || !std::isfinite(c.p)) {
    *message = "constants contain NaN or Inf";
    return false;
  }
  const EllipticCurve curve = prepareElliptic(rod.stiffness, c);
  if (!curve.ok) {
    *message = "invalid constants: " + curve.message;
    return false;
  }
  const double kappa = maxCurvature(curve);
  if (samples == 0)
    samples = o.adaptive ? adaptiveSampleCount(kappa, rod.length, o.chord_tolerance, o.min_samples, o.max_samples)
                         : o.fixed_samples;
  *cf = solveConstants(rod.stiffness, rod.length, c, samples);
  if (!cf->ok) {
    *message = "invalid constants: " + cf->message;
    return false;
  }
  const double solve_time = seconds(t0);
  // Self-contact on the sampled curve; between samples it can be off by at most their spacing.
  const SelfContact contact = sampledSelfContact(cf->s, cf->position, diameter, kappa);
  *cfg = toConfigurationMsg(*cf, header, diameter, contact);
  cfg->solve_time = solve_time;
  *message = curve.is_helix ? "ok: the constants are a helix" : "ok";
  return true;
}

}  // namespace

bool RodNode::clampedOutcome(ClampedSolution sol, std::uint8_t boundary, const std::string& what, bool fresh,
                             const Input& in, Outcome* out, bool* unchanged, std::string* error) {
  const bool both = boundary == RodConfiguration::BOUNDARY_BOTH_CLAMPED;
  if (sol.status == Status::INVALID_INPUT) {
    *error = what + ": INVALID_INPUT: " + sol.message;
    return false;
  }
  SettledRod settled;
  const bool stab = params_.compute_stability;
  if (stab && params_.prefer_stable) {
    settled = settleClamped(rod_, &sol, ClampedTarget{both, in.force, in.torque, in.tip},
                            last_stability_ == Stability::STABLE);
  } else if (stab && sol.ok()) {
    settled.verdict = clampedStability(rod_, sol.selected, clampedBoundary(both));  // a label only
  }
  const StabilityVerdict& verdict = settled.verdict;
  const bool snapped = settled.snapped;
  const std::string& note = settled.note;
  if (!sol.ok()) {
    // The continuation cannot get through (a fold) and no stable equilibrium was found to snap to: the last good
    // state stays.
    *error = what + ": NO_EQUILIBRIUM: " + sol.message + (fresh ? "" : " (continued from the last equilibrium)") +
             "; keeping the last equilibrium" + (note.empty() ? "" : " (" + note + ")");
    return false;
  }
  if (!note.empty()) ROS_WARN("%s: %s: %s", name_.c_str(), what.c_str(), note.c_str());
  const auto e = std::make_shared<const ClampedEquilibrium>(sol.selected);
  const std::shared_ptr<const ClampedEquilibrium>& prev = both ? last_both_ends_ : last_cantilever_;
  if (!fresh && prev && published_clamped_ == prev && params_.change_tolerance > 0.0 &&
      clampedShapeChange(*e, *prev) <= params_.change_tolerance) {
    *unchanged = true;  // and continue from the published state
    return true;
  }
  std::vector<CenterlineSample> samples;
  sampleClamped(e->rod, clampedSamples(e->rod, params_), &samples);
  out->config = toConfigurationMsg(*e, boundary, samples, std_msgs::Header(), params_.rod.diameter);
  out->config.solve_time = sol.solve_time;
  out->config.branch_count = 1;
  if (stab) {
    applyStability(verdict, &out->config);
    out->config.snapped = snapped;
    out->config.branch_lost = snapped;
    out->stability = verdict.stability;
    if (!note.empty()) out->config.message = note + (out->config.message.empty() ? "" : "; " + out->config.message);
  }
  if (params_.publish_branches && snapped) {
    // The equilibrium left behind (unstable, or the fold's) as a ghost.
    const ClampedEquilibrium& left = settled.left;
    out->ghosts.push_back(
        {clampedShape(left.rod, left.max_curvature), settled.left_verdict.stability == Stability::STABLE});
  }
  out->shape = clampedShape(e->rod, e->max_curvature);
  out->helix = false;
  out->clamped = e;
  out->both_ends = both;
  out->tip = e->tip_pose;
  // The axis frame: on the wrench's central axis (at its point nearest the base), z along it, x towards the tip.
  Vec3 rc, k;
  clampedAxis(e->rod, &rc, &k);
  Vec3 x = e->tip_pose.position - rc;
  x -= x.dot(k) * k;
  x = x.norm() > 1e-12 * e->rod.rod.length ? Vec3(x.normalized()) : Vec3(k.unitOrthogonal());
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(2) = k;
  R.col(1) = k.cross(x);
  out->axis = Pose{rc, Quat(R)};
  return true;
}

bool RodNode::constantsOutcome(const core::EllipticConstants& c, Outcome* out, std::string* error) {
  EllipticConfiguration cf;
  const SceneOptions o = sceneOptions(params_, params_.rod.diameter);
  if (!constantsConfiguration(rod_, params_.rod.diameter, c, 0, o, std_msgs::Header(), &cf, &out->config, error))
    return false;
  if (params_.compute_stability) {
    const StabilityVerdict v = constantsStability(rod_, cf.curve);
    applyStability(v, &out->config);
    out->stability = v.stability;
  }
  out->shape = std::make_shared<EllipticShape>(cf.curve, rod_.length);
  out->helix = false;
  out->tip = Pose{cf.position.back(), cf.orientation.back()};
  // The axis frame: on the zeta axis (+z) level with the base, x towards the tip (its part off the axis).
  Vec3 x = cf.position.back() - cf.axis_point;
  x.z() = 0.0;
  x = x.norm() > 0.0 ? Vec3(x.normalized()) : Vec3::UnitX();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(2) = Vec3::UnitZ();
  R.col(1) = R.col(2).cross(R.col(0));
  out->axis = Pose{cf.axis_point, Quat(R)};
  return true;
}

void RodNode::publishOutcome(Outcome&& o, const ros::Time& stamp, Clock::time_point t0) {
  header_.stamp = stamp.isZero() ? ros::Time::now() : stamp;
  header_.frame_id = params_.base_frame;
  have_outcome_ = true;
  have_branch_ = o.helix;
  published_clamped_ = o.clamped;
  if (o.clamped) (o.both_ends ? last_both_ends_ : last_cantilever_) = o.clamped;
  if (o.helix) {
    last_branch_ = std::move(o.branch);
    last_force_ = o.force;
    last_torque_ = o.torque;
    shape_.reset();  // made from last_branch_ when it is drawn
  } else {
    shape_ = std::move(o.shape);
  }
  tip_ = o.tip;
  axis_ = o.axis;
  last_stability_ = o.stability;
  ghosts_ = std::move(o.ghosts);
  path_stale_ = markers_stale_ = true;

  // Published as a shared pointer: an in-process subscriber (nodelet) gets it without a copy, and the node
  // keeps it for the label.
  const RodConfiguration::Ptr cfg = boost::make_shared<RodConfiguration>(std::move(o.config));
  cfg->header = header_;
  cfg->pipeline_time = seconds(t0);
  config_pub_.publish(cfg);
  last_config_ = cfg;

  if (params_.publish_tf) {
    fillTransforms(header_.stamp);
    sendTfIfDue();
  }
  publishDiagnostics(diagnostic_msgs::DiagnosticStatus::OK, "solved");
}

void RodNode::fillTransforms(const ros::Time& stamp) {
  transforms_.resize(2);
  geometry_msgs::TransformStamped& tip = transforms_[0];
  tip.header.stamp = stamp;
  tip.header.frame_id = params_.base_frame;
  tip.child_frame_id = params_.tip_frame;
  const geometry_msgs::Pose tp = toPoseMsg(tip_);
  tip.transform.translation.x = tp.position.x;
  tip.transform.translation.y = tp.position.y;
  tip.transform.translation.z = tp.position.z;
  tip.transform.rotation = tp.orientation;
  geometry_msgs::TransformStamped& axis = transforms_[1];
  axis.header = tip.header;
  axis.child_frame_id = params_.axis_frame;
  const geometry_msgs::Pose ap = toPoseMsg(axis_);
  axis.transform.translation.x = ap.position.x;
  axis.transform.translation.y = ap.position.y;
  axis.transform.translation.z = ap.position.z;
  axis.transform.rotation = ap.orientation;
}

void RodNode::sendTfIfDue() {
  // On change at most kTfMaxRate: a flood of loads must not flood /tf (every tf listener buffers what it
  // receives). A held-back update goes out from flushTf. The send itself happens in sendReadyTf, after mutex_
  // is released: a thread preempted in a system call while holding the lock would stall the next load.
  const ros::WallTime now = ros::WallTime::now();
  if ((now - last_tf_send_).toSec() >= 1.0 / kTfMaxRate) {
    tf_ready_ = transforms_;
    last_tf_send_ = now;
    tf_pending_ = false;
  } else {
    tf_pending_ = true;
  }
}

void RodNode::sendReadyTf() {
  std::vector<geometry_msgs::TransformStamped> out;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    out.swap(tf_ready_);
  }
  if (!out.empty()) tf_broadcaster_.sendTransform(out);
}

void RodNode::afterOutcome() {
  sendReadyTf();
  armTfFlush();
  requestDraw();
}

void RodNode::armTfFlush() {
  double wait = 0.0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!tf_pending_ || tf_flush_armed_) return;
    tf_flush_armed_ = true;
    wait = std::max(1e-4, 1.0 / kTfMaxRate - (ros::WallTime::now() - last_tf_send_).toSec());
  }
  // Re-armed outside mutex_: stop() waits for a running flushTf, which takes mutex_.
  std::lock_guard<std::mutex> tl(timer_mutex_);
  tf_flush_timer_.stop();
  tf_flush_timer_.setPeriod(ros::WallDuration(wait));
  tf_flush_timer_.start();
}

void RodNode::flushTf(const ros::WallTimerEvent&) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    tf_flush_armed_ = false;
    if (!tf_pending_ || transforms_.empty() || !params_.publish_tf) return;
    tf_ready_ = transforms_;
    last_tf_send_ = ros::WallTime::now();
    tf_pending_ = false;
  }
  sendReadyTf();
}

void RodNode::tfTimer(const ros::WallTimerEvent&) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (transforms_.empty() || !params_.publish_tf) return;
    const ros::Time now = ros::Time::now();
    for (auto& t : transforms_) t.header.stamp = now;
    tf_ready_ = transforms_;
    last_tf_send_ = ros::WallTime::now();
    tf_pending_ = false;  // what was held back goes out now
  }
  sendReadyTf();
}

void RodNode::updateTimers(const NodeParameters& old, bool first) {
  NodeParameters p = parameters();
  // setPeriod before start: a timer that is not running takes the period when it starts.
  if (p.publish_tf && p.tf_rate > 0.0) {
    if (p.tf_rate != old.tf_rate || !old.publish_tf || first) tf_timer_.setPeriod(ros::WallDuration(1.0 / p.tf_rate));
    tf_timer_.start();
  } else {
    tf_timer_.stop();
  }
}

SceneOptions RodNode::sceneOptions(const NodeParameters& p, double diameter) const {
  SceneOptions o;
  o.adaptive = p.adaptive_sampling;
  o.fixed_samples = static_cast<std::size_t>(p.samples);
  o.chord_tolerance = p.chord_tolerance * diameter;
  o.min_samples = static_cast<std::size_t>(p.min_samples);
  o.max_samples = static_cast<std::size_t>(p.max_samples);
  o.tube_sides = p.tube_sides;
  o.max_vertices = static_cast<std::size_t>(p.max_tube_vertices);
  o.caps = true;
  o.radius = 0.5 * diameter;
  o.lod_pixels = p.lod_pixels;
  return o;
}

std::size_t RodNode::defaultSamples(const DrawableShape& shape, const NodeParameters& p, double diameter) const {
  // The path follows the chord tolerance but never collapses to the cylinder's 2 samples.
  const SceneOptions o = sceneOptions(p, diameter);
  if (!o.adaptive) return o.fixed_samples;
  const ScenePlan plan = planScene(shape, o);
  return plan.cylinder ? std::max<std::size_t>(o.min_samples, 2) : plan.samples;
}

std::string RodNode::labelText() const {
  if (!last_config_) return {};
  const RodConfiguration& c = *last_config_;
  std::ostringstream os;
  os.precision(3);
  if (c.boundary != RodConfiguration::BOUNDARY_FREE) {
    const Vec3 n(c.base_wrench.force.x, c.base_wrench.force.y, c.base_wrench.force.z);
    const Vec3 m(c.base_wrench.torque.x, c.base_wrench.torque.y, c.base_wrench.torque.z);
    os << (c.boundary == RodConfiguration::BOUNDARY_CLAMPED ? "clamped, dead tip load" : "held at both ends")
       << ": |n| = " << n.norm() << " N, |m(0)| = " << m.norm() << " N m, strain " << 100.0 * c.bending_strain
       << " %" << (c.tension ? ", tension" : "");
  } else if (c.status == RodConfiguration::GENERAL)
    os << "general: F = " << c.axial_force << " N, k^2 = " << c.k2 << ", rho in [" << c.rho_min << ", " << c.rho_max
       << "] m" << (c.tension ? ", tension" : "");
  else
    os << "F = " << c.axial_force << " N, R = " << c.radius << " m, turns = " << c.turns
       << (c.tension ? ", tension" : ", compression");
  return os.str();
}

void RodNode::requestDraw(bool forced) {
  double wait = 0.0;
  {
    std::lock_guard<std::mutex> dl(draw_mutex_);
    NodeParameters p;
    std::shared_ptr<const DrawableShape> shape;
    std_msgs::Header h;
    std::string label;
    Vec3 label_at;
    std::vector<Outcome::Ghost> ghosts;
    bool do_path = false, do_markers = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!have_outcome_) return;
      do_path = path_stale_ && path_pub_.getNumSubscribers() > 0;
      do_markers = markers_stale_ && marker_pub_.getNumSubscribers() > 0;
      if (!do_path && !do_markers) return;  // nobody watches: nothing is built (onConnect draws for a newcomer)
      if (!forced && params_.display_rate > 0.0) {
        // At most display_rate draws a second; a held-back outcome is drawn when the period is over.
        const double period = 1.0 / params_.display_rate;
        const double since = (ros::WallTime::now() - last_draw_).toSec();
        if (since < period - 5e-4) {
          if (!display_armed_) {
            display_armed_ = true;
            wait = period - since;
          }
          do_path = do_markers = false;
        }
      }
      if (do_path || do_markers) {
        if (!shape_) shape_ = std::make_shared<HelixShape>(last_branch_);
        shape = shape_;
        h = header_;
        p = params_;
        label = labelText();
        label_at = tip_.position;
        if (do_markers && params_.publish_branches) ghosts = ghosts_;
        if (do_path) path_stale_ = false;
        if (do_markers) markers_stale_ = false;
        last_draw_ = ros::WallTime::now();
      }
    }
    const double d = p.rod.diameter;
    if (do_path) {
      const nav_msgs::Path::Ptr path = boost::make_shared<nav_msgs::Path>();
      if (p.publish_centerline) {
        shape->sample(defaultSamples(*shape, p, d), &samples_);
        toPathMsg(samples_, h, path.get());
      } else {
        path->header = h;  // switched off live: an empty path, so that a latched old one does not stay
      }
      path_pub_.publish(path);
    }
    if (do_markers) {
      const visualization_msgs::MarkerArray::Ptr arr = boost::make_shared<visualization_msgs::MarkerArray>();
      buildMarkers(*shape, p, h, label, label_at, arr.get());
      addGhostMarkers(ghosts, p, h, arr.get());
      marker_pub_.publish(arr);
    }
  }
  if (wait > 0.0) {
    // A one-shot timer for the held-back outcome (re-armed outside the locks its callback takes).
    std::lock_guard<std::mutex> tl(timer_mutex_);
    display_timer_.stop();
    display_timer_.setPeriod(ros::WallDuration(wait));
    display_timer_.start();
  }
}

void RodNode::displayTimer(const ros::WallTimerEvent&) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    display_armed_ = false;
  }
  requestDraw(false);
}

void RodNode::buildMarkers(const DrawableShape& shape, const NodeParameters& p, const std_msgs::Header& h,
                           const std::string& label, const Vec3& label_at, visualization_msgs::MarkerArray* arr) {
  const double d = p.rod.diameter;
  // DELETEALL first: the set of markers may shrink (tube <-> cylinder, labels off).
  visualization_msgs::Marker clear;
  clear.header = h;
  clear.action = 3;  // visualization_msgs::Marker::DELETEALL
  arr->markers.push_back(clear);
  if (p.publish_tube) {
    const ScenePlan plan = planScene(shape, sceneOptions(p, d));
    if (!plan.warning.empty() && plan.warning != last_warning_)
      ROS_WARN("%s: simplified the drawing: %s", name_.c_str(), plan.warning.c_str());
    last_warning_ = plan.warning;
    visualization_msgs::Marker m;
    if (plan.cylinder) {
      const Vec3 base = shape.basePose().position, tip = shape.tipPose().position;
      const double len = (tip - base).norm();
      m.header = h;
      m.ns = "tube";
      m.id = 0;
      m.type = visualization_msgs::Marker::CYLINDER;
      m.action = visualization_msgs::Marker::ADD;
      const Quat q = Quat::FromTwoVectors(Vec3::UnitZ(), len > 0.0 ? Vec3((tip - base) / len) : Vec3::UnitZ());
      m.pose = toPoseMsg(Pose{0.5 * (base + tip), q});
      m.scale.x = m.scale.y = d;  // CYLINDER scale.x/y are the diameter
      m.scale.z = len;
      m.color.r = p.tube_color[0];
      m.color.g = p.tube_color[1];
      m.color.b = p.tube_color[2];
      m.color.a = p.tube_color[3];
    } else {
      shape.sample(plan.samples, &samples_);
      if (plan.lines) {
        toLineMarker(samples_, h, "tube", 0, d, p.tube_color, &m);
      } else {
        buildTube(samples_, 0.5 * d, plan.sides, &vertices_, nullptr, plan.caps);
        toTubeMarker(vertices_, h, "tube", 0, p.tube_color, &m);
      }
    }
    arr->markers.push_back(std::move(m));
  }
  if (p.publish_labels) {
    visualization_msgs::Marker t;
    t.header = h;
    t.ns = "label";
    t.id = 0;
    t.type = visualization_msgs::Marker::TEXT_VIEW_FACING;
    t.action = visualization_msgs::Marker::ADD;
    t.pose.position.x = label_at.x();
    t.pose.position.y = label_at.y();
    t.pose.position.z = label_at.z() + 1.5 * d;
    t.pose.orientation.w = 1.0;
    t.scale.z = std::max(0.5 * d, 0.05 * p.rod.length);
    t.color.r = t.color.g = t.color.b = t.color.a = 1.0;
    t.text = label;
    arr->markers.push_back(std::move(t));
  }
}

void RodNode::addGhostMarkers(const std::vector<Outcome::Ghost>& ghosts, const NodeParameters& p,
                              const std_msgs::Header& h, visualization_msgs::MarkerArray* arr) {
  // Thin tubes (0.4 of the diameter, 8 sides, translucent): stable green, unstable red (README "Stability").
  static const std::vector<double> kStable{0.2, 0.8, 0.3, 0.45}, kUnstable{0.9, 0.15, 0.15, 0.45};
  const double d = 0.4 * p.rod.diameter;
  int id = 0;
  for (const Outcome::Ghost& g : ghosts) {
    if (!g.shape) continue;
    const std::size_t n = std::min<std::size_t>(defaultSamples(*g.shape, p, p.rod.diameter), 400);
    std::vector<CenterlineSample> samples;
    g.shape->sample(std::max<std::size_t>(n, 2), &samples);
    visualization_msgs::Marker m;
    const std::vector<double>& rgba = g.stable ? kStable : kUnstable;
    if (p.lod_pixels > 0.0 && p.lod_pixels * 0.5 * d / p.rod.length < 1.0) {
      toLineMarker(samples, h, "branches", id++, d, rgba, &m);
    } else {
      std::vector<Vec3> vertices;
      buildTube(samples, 0.5 * d, 8, &vertices, nullptr, true);
      toTubeMarker(vertices, h, "branches", id++, rgba, &m);
    }
    arr->markers.push_back(std::move(m));
  }
}

void RodNode::onConnect(const ros::SingleSubscriberPublisher&) {
  // A newcomer gets the latched message; if the latest outcome was not drawn yet (nobody watched), draw it now.
  requestDraw(true);
}

double RodNode::shapeChange(const HelixBranch& a, const HelixBranch& b) {
  const Vec3 ta = a.tip_pose.orientation * Vec3::UnitX(), tb = b.tip_pose.orientation * Vec3::UnitX();
  return std::max({(a.tip_pose.position - b.tip_pose.position).norm(), std::fabs(a.radius - b.radius),
                   a.length * (ta - tb).norm(), (a.axis_point - b.axis_point).norm()});
}

void RodNode::reportError(const std::string& what) {
  ROS_WARN_THROTTLE(1.0, "%s: rejected input, keeping the last good configuration: %s", name_.c_str(), what.c_str());
  publishDiagnostics(diagnostic_msgs::DiagnosticStatus::WARN, what);
}

void RodNode::publishDiagnostics(uint8_t level, const std::string& message) {
  const ros::WallTime now = ros::WallTime::now();
  if (level == diagnostic_msgs::DiagnosticStatus::OK && (now - last_ok_diag_).toSec() < 1.0) return;
  if (level == diagnostic_msgs::DiagnosticStatus::OK) last_ok_diag_ = now;
  diagnostic_msgs::DiagnosticArray arr;
  arr.header.stamp = ros::Time::now();
  diagnostic_msgs::DiagnosticStatus s;
  s.level = level;
  s.name = name_ + ": input";
  s.hardware_id = "helix_rod";
  s.message = message;
  arr.status.push_back(s);
  diag_pub_.publish(arr);
}

bool RodNode::solveService(SolveRod::Request& req, SolveRod::Response& res) {
  const Clock::time_point t0 = Clock::now();
  const NodeParameters params = parameters();
  std_msgs::Header header;
  header.stamp = ros::Time::now();
  header.frame_id = params.base_frame;
  auto fail = [&](const std::string& why) {
    res.success = false;
    res.message = why;
    res.configuration = errorConfiguration(Status::INVALID_INPUT, why, header);
    ROS_WARN_THROTTLE(1.0, "%s: ~solve rejected: %s", name_.c_str(), why.c_str());
    return true;  // the service call itself succeeds; success=false carries the error
  };

  core::RodParameters rp = params.rod;
  if (req.rod.youngs_modulus != 0.0) rp.youngs_modulus = req.rod.youngs_modulus;
  if (req.rod.poisson_ratio != 0.0) rp.poisson_ratio = req.rod.poisson_ratio;
  if (req.rod.diameter != 0.0) rp.diameter = req.rod.diameter;
  if (req.rod.length != 0.0) rp.length = req.rod.length;
  const std::string rodErr = validate(rp);
  if (!rodErr.empty()) return fail("rod: " + rodErr);
  if (req.samples == 1 || req.samples > 100000)
    return fail("invalid samples = " + std::to_string(req.samples) + ": valid range is 0 (node default) or [2, 100000]");
  const Rod rod = Rod::fromParameters(rp);
  const std::string method = req.method.empty() ? "direct" : req.method;
  if (method != "direct" && method != "steepest_descent")
    return fail("unknown method '" + req.method + "': valid methods are \"\" or \"direct\" (closed form) and "
                "\"steepest_descent\" (the paper's)");
  if (req.mode == SolveRod::Request::CONSTANTS) {
    if (method != "direct") return fail("method '" + method + "' does not apply to CONSTANTS requests: use \"direct\"");
    return solveConstantsRequest(req, rod, rp, header, t0, res) || fail(res.message);
  }
  if (req.mode == SolveRod::Request::CLAMPED_WRENCH || req.mode == SolveRod::Request::CLAMPED_POSE ||
      req.mode == SolveRod::Request::BASE_WRENCH) {
    if (method != "direct")
      return fail("method '" + method + "' does not apply to the clamped modes (3-5): use \"direct\"");
    NodeParameters p = params;
    p.rod = rp;
    return solveClampedRequest(req, rod, p, header, t0, res) || fail(res.message);
  }

  Solution sol;
  int iterations = 0;
  const bool descent = method == "steepest_descent";
  if (req.mode == SolveRod::Request::WRENCH || req.mode == SolveRod::Request::AXIAL) {
    SteepestDescentResult sd;
    if (req.mode == SolveRod::Request::WRENCH) {
      Vec3 f, m;
      std::string err;
      if (!toBaseFrame(req.wrench, &f, &m, &err)) return fail(err);
      if (descent)
        sd = steepestDescentWrench(rod, f, m);
      else
        sol = solveWrench(rod, f, m);
    } else if (descent) {
      sd = steepestDescentAxial(rod, req.axial_force, req.axial_moment, req.twist_moment);
    } else {
      sol = solveAxial(rod, req.axial_force, req.axial_moment, req.twist_moment);
    }
    if (descent) {
      if (!sd.converged)
        return fail("steepest_descent did not converge (" + std::to_string(sd.iterations) + " iterations): " +
                    sd.message);
      sol = sd.solution();
      iterations = sd.iterations;
    }
  } else {
    return fail("unknown mode " + std::to_string(req.mode) +
                ": valid modes are 0 (WRENCH), 1 (AXIAL), 2 (CONSTANTS), 3 (CLAMPED_WRENCH), 4 (CLAMPED_POSE), "
                "5 (BASE_WRENCH)");
  }
  if (!sol.ok()) return fail(std::string(toString(sol.status)) + ": " + sol.message);

  // Without continuation the rule prefers stable equilibria (each branch read as held at its base and tip poses).
  std::vector<StabilityVerdict> verdicts;
  if (params.compute_stability) branchStabilities(rod, sol, &verdicts);
  const int idx = params.compute_stability && params.prefer_stable ? selectStableBranch(sol, verdicts)
                                                                    : selectBranch(sol, nullptr);
  res.branches.reserve(sol.branches.size());
  for (std::size_t i = 0; i < sol.branches.size(); ++i) {
    RodConfiguration c = toConfigurationMsg(sol.branches[i], header, rp.diameter);
    if (params.compute_stability) applyStability(verdicts[i], &c);
    c.branch_index = i;
    c.branch_count = sol.branches.size();
    c.solve_time = sol.solve_time;
    c.message = sol.message;
    c.method = method;
    c.iterations = static_cast<uint32_t>(iterations);
    res.branches.push_back(c);
  }
  const HelixShape shape(sol.branches[idx]);
  const std::size_t samples = req.samples != 0 ? req.samples : defaultSamples(shape, params, rp.diameter);
  std::vector<CenterlineSample> samp;
  shape.sample(samples, &samp);
  toPathMsg(samp, header, &res.centerline);
  res.configuration = res.branches[idx];
  res.configuration.pipeline_time = seconds(t0);
  res.success = true;
  res.message = sol.message.empty() ? "ok" : sol.message;
  return true;
}

std::size_t RodNode::clampedSamples(const ClampedRod& c, const NodeParameters& p) const {
  const FunctionShape shape([&c](double s) { return clampedPose(c, s); }, c.rod.length, clampedMaxCurvature(c));
  return defaultSamples(shape, p, p.rod.diameter);
}

bool RodNode::solveClampedRequest(const SolveRod::Request& req, const Rod& rod, const NodeParameters& params,
                                  const std_msgs::Header& header, Clock::time_point t0, SolveRod::Response& res) {
  // Returns false with the reason in res.message for INVALID_INPUT (the caller fills the error configuration).
  auto invalid = [&](const std::string& why) {
    res.message = why;
    return false;
  };
  ClampedSolution sol;
  std::uint8_t boundary = RodConfiguration::BOUNDARY_CLAMPED;
  std::string stop;  // where the continuation stopped, for NO_EQUILIBRIUM
  Vec3 req_f = Vec3::Zero(), req_m = Vec3::Zero();  // CLAMPED_WRENCH's load, base frame
  Pose req_tip;                                      // CLAMPED_POSE's tip
  switch (req.mode) {
    case SolveRod::Request::CLAMPED_WRENCH: {
      Vec3 f, m;
      std::string err;
      if (!toBaseFrame(req.wrench, &f, &m, &err)) return invalid(err);
      req_f = f;
      req_m = m;
      sol = solveClampedWrench(rod, f, m);
      stop = "the quasi-static loading from the unloaded rod stops at load fraction lambda = " + num(sol.stopped_at) +
             " of the requested load: ";
      break;
    }
    case SolveRod::Request::CLAMPED_POSE: {
      Pose tip;
      std::string err;
      if (!checkedPose(req.tip_pose, &tip, &err)) return invalid(err);
      req_tip = tip;
      sol = solveClampedPose(rod, tip);
      boundary = RodConfiguration::BOUNDARY_BOTH_CLAMPED;
      stop = "the tip cannot be carried from the straight pose to the target: ";
      break;
    }
    default: {  // BASE_WRENCH
      if (req.boundary != SolveRod::Request::BOUNDARY_CLAMPED &&
          req.boundary != SolveRod::Request::BOUNDARY_BOTH_CLAMPED)
        return invalid("invalid boundary = " + std::to_string(req.boundary) + " for BASE_WRENCH: 1 (BOUNDARY_CLAMPED: "
                       "the tip load is dead) or 2 (BOUNDARY_BOTH_CLAMPED: the tip is held)");
      boundary = req.boundary;
      const geometry_msgs::Wrench& w = req.base_wrench;
      if (!finite(w.force) || !finite(w.torque)) return invalid("base wrench contains NaN or Inf");
      const auto ts = Clock::now();
      const ClampedRod c =
          clampedRod(rod, Vec3(w.force.x, w.force.y, w.force.z), Vec3(w.torque.x, w.torque.y, w.torque.z));
      if (!c.ok) return invalid("base wrench: " + c.message);
      sol.selected = chartEquilibrium(c);
      sol.status = sol.selected.status;
      sol.message = sol.selected.message;
      sol.solve_time = seconds(ts);
      break;
    }
  }
  if (sol.status == Status::INVALID_INPUT) return invalid(sol.message);
  const double d = params.rod.diameter;
  const bool stab = params.compute_stability;
  const bool held = boundary == RodConfiguration::BOUNDARY_BOTH_CLAMPED;
  const StabilityBoundary kind = clampedBoundary(held);
  auto convert = [&](const ClampedEquilibrium& e, std::vector<CenterlineSample>* samples,
                     const StabilityVerdict* known = nullptr) {
    sampleClamped(e.rod, clampedSamples(e.rod, params), samples);
    RodConfiguration c = toConfigurationMsg(e, boundary, *samples, header, d);
    c.solve_time = sol.solve_time;
    if (stab) applyStability(known ? *known : clampedStability(rod, e, kind), &c);
    return c;
  };
  // The service's configuration is the stable equilibrium the quasi-static path ends in: when the continued one is
  // unstable (or the path reaches a fold), the snap along the critical mode (then the rest of the path); the
  // equilibrium left behind stays in `branches` with its label. (Only the path's end point is tested.)
  std::string snap_note;
  bool snapped = false;
  StabilityVerdict selected_verdict;
  std::vector<RodConfiguration> left_behind;
  const bool prefer = stab && params.prefer_stable;
  if (prefer && req.mode != SolveRod::Request::BASE_WRENCH) {
    const SettledRod settled = settleClamped(rod, &sol, ClampedTarget{held, req_f, req_m, req_tip});
    selected_verdict = settled.verdict;
    snapped = settled.snapped;
    snap_note = settled.note;
    if (snapped && settled.left_at_target) {
      std::vector<CenterlineSample> tmp;
      left_behind.push_back(convert(settled.left, &tmp, &settled.left_verdict));
    }
  }
  std::vector<CenterlineSample> samples;
  if (sol.ok()) {
    res.branches.push_back(convert(sol.selected, &samples,
                                   prefer && req.mode != SolveRod::Request::BASE_WRENCH ? &selected_verdict : nullptr));
    res.branches.back().snapped = snapped;
    res.branches.back().branch_lost = snapped;
    if (snapped) res.branches.back().message = snap_note;
  }
  for (RodConfiguration& c : left_behind) res.branches.push_back(std::move(c));
  std::vector<CenterlineSample> other;
  // The search's equilibria, without the one a snap landed on (same base wrench to 1e-6 in scaled units).
  const double A = rod.stiffness.A, Lr = rod.length;
  for (const ClampedEquilibrium& e : sol.others) {
    if (snapped && std::max((e.base_force - sol.selected.base_force).norm() * Lr * Lr / A,
                            (e.base_moment - sol.selected.base_moment).norm() * Lr / A) <= 1e-6)
      continue;
    res.branches.push_back(convert(e, &other));
  }
  for (std::size_t i = 0; i < res.branches.size(); ++i) {
    res.branches[i].branch_index = i;
    res.branches[i].branch_count = res.branches.size();
  }
  if (!sol.ok()) {
    // The continuation cannot get through: no selected equilibrium; `branches` lists the other equilibria of the
    // target that the search found (where the rod snaps to is not computed yet).
    res.success = false;
    res.message = std::string("NO_EQUILIBRIUM: ") + stop + sol.message + (snap_note.empty() ? "" : "; " + snap_note) +
                  (res.branches.empty() ? "" : "; branches lists the " + std::to_string(res.branches.size()) +
                                                   " other equilibria the search found at the target");
    res.configuration = errorConfiguration(Status::NO_EQUILIBRIUM, res.message, header);
    res.configuration.boundary = boundary;
    res.configuration.pipeline_time = seconds(t0);
    ROS_WARN_THROTTLE(1.0, "%s: ~solve: %s", name_.c_str(), res.message.c_str());
    return true;
  }
  if (req.samples != 0 && req.samples != samples.size()) sampleClamped(sol.selected.rod, req.samples, &samples);
  toPathMsg(samples, header, &res.centerline);
  res.configuration = res.branches.front();
  res.configuration.pipeline_time = seconds(t0);
  res.success = true;
  res.message = snapped ? snap_note : sol.message.empty() ? "ok" : sol.message;
  if (!snapped && !snap_note.empty()) res.message += "; " + snap_note;
  return true;
}

bool RodNode::solveConstantsRequest(const SolveRod::Request& req, const Rod& rod, const core::RodParameters& rp,
                                    const std_msgs::Header& header, Clock::time_point t0, SolveRod::Response& res) {
  EllipticConfiguration cf;
  const SceneOptions o = sceneOptions(parameters(), rp.diameter);
  if (!constantsConfiguration(rod, rp.diameter, EllipticConstants{req.a, req.l, req.m, req.p}, req.samples, o,
                              header, &cf, &res.configuration, &res.message))
    return false;
  if (parameters().compute_stability) applyStability(constantsStability(rod, cf.curve), &res.configuration);
  res.configuration.pipeline_time = seconds(t0);
  res.branches.assign(1, res.configuration);
  std::vector<CenterlineSample> samp(cf.s.size());
  for (std::size_t i = 0; i < samp.size(); ++i) samp[i] = CenterlineSample{cf.s[i], cf.position[i], cf.orientation[i]};
  toPathMsg(samp, header, &res.centerline);
  res.success = true;
  return true;
}

// --- live parameters (dynamic_reconfigure) ---------------------------------------------------------------

void RodNode::toConfig(const NodeParameters& p, HelixRodConfig* c) {
  c->youngs_modulus = p.rod.youngs_modulus;
  c->poisson_ratio = p.rod.poisson_ratio;
  c->diameter = p.rod.diameter;
  c->length = p.rod.length;
  c->adaptive_sampling = p.adaptive_sampling;
  c->samples = p.samples;
  c->chord_tolerance = p.chord_tolerance;
  c->min_samples = p.min_samples;
  c->max_samples = p.max_samples;
  c->tube_sides = p.tube_sides;
  c->max_tube_vertices = p.max_tube_vertices;
  c->lod_pixels = p.lod_pixels;
  c->publish_tube = p.publish_tube;
  c->publish_centerline = p.publish_centerline;
  c->publish_tf = p.publish_tf;
  c->publish_labels = p.publish_labels;
  c->publish_branches = p.publish_branches;
  c->compute_stability = p.compute_stability;
  c->prefer_stable = p.prefer_stable;
  c->display_rate = p.display_rate;
  c->tf_rate = p.tf_rate;
  c->change_tolerance = p.change_tolerance;
  c->branch_jump = p.branch_jump;
  c->follow_branch = p.follow_branch;
  c->tf_timeout = p.tf_timeout;
  c->tip_frame = p.tip_frame;
  c->axis_frame = p.axis_frame;
  c->boundary = p.boundary;
}

void RodNode::fromConfig(const HelixRodConfig& c, NodeParameters* p) {
  p->rod.youngs_modulus = c.youngs_modulus;
  p->rod.poisson_ratio = c.poisson_ratio;
  p->rod.diameter = c.diameter;
  p->rod.length = c.length;
  p->adaptive_sampling = c.adaptive_sampling;
  p->samples = c.samples;
  p->chord_tolerance = c.chord_tolerance;
  p->min_samples = c.min_samples;
  p->max_samples = c.max_samples;
  p->tube_sides = c.tube_sides;
  p->max_tube_vertices = c.max_tube_vertices;
  p->lod_pixels = c.lod_pixels;
  p->publish_tube = c.publish_tube;
  p->publish_centerline = c.publish_centerline;
  p->publish_tf = c.publish_tf;
  p->publish_labels = c.publish_labels;
  p->publish_branches = c.publish_branches;
  p->compute_stability = c.compute_stability;
  p->prefer_stable = c.prefer_stable;
  p->display_rate = c.display_rate;
  p->tf_rate = c.tf_rate;
  p->change_tolerance = c.change_tolerance;
  p->branch_jump = c.branch_jump;
  p->follow_branch = c.follow_branch;
  p->tf_timeout = c.tf_timeout;
  p->tip_frame = c.tip_frame;
  p->axis_frame = c.axis_frame;
  p->boundary = c.boundary;
}

void RodNode::reconfigureCallback(HelixRodConfig& config, uint32_t) {
  NodeParameters next = parameters();
  fromConfig(config, &next);
  std::string why;
  if (applyParameters(next, &why)) return;
  // Refused: the previous values stay, and go back to the server (and so to every client) in `config`.
  ROS_ERROR("%s: reconfigure refused, keeping the previous parameters: %s", name_.c_str(), why.c_str());
  publishDiagnostics(diagnostic_msgs::DiagnosticStatus::WARN, "reconfigure refused: " + why);
  toConfig(parameters(), &config);
}

bool RodNode::applyParameters(const NodeParameters& next, std::string* why) {
  *why = validateParameters(next);
  if (!why->empty()) return false;
  NodeParameters old;
  bool resolved = false, redraw = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    old = params_;
    const bool rod_changed = next.rod.youngs_modulus != old.rod.youngs_modulus ||
                             next.rod.poisson_ratio != old.rod.poisson_ratio ||
                             next.rod.diameter != old.rod.diameter || next.rod.length != old.rod.length;
    const bool boundary_changed = next.boundary != old.boundary;
    const Rod rod = Rod::fromParameters(next.rod);
    // A new boundary changes what the current wrench means (a free rod's helix or a cantilever's dead load).
    const bool reinterpret = boundary_changed && input_.kind == Input::WRENCH;
    // The ghosts and the verdicts are made when a load is solved: switching them re-solves the current load.
    const bool outputs = (next.publish_branches != old.publish_branches ||
                          next.compute_stability != old.compute_stability ||
                          next.prefer_stable != old.prefer_stable) && input_.kind != Input::NONE;
    if ((rod_changed && input_.kind != Input::NONE) || reinterpret || outputs) {
      // Re-solve the current load on the new rod (or with the new boundary) before anything changes, afresh (a
      // clamped load from the unloaded rod, a held tip from the straight rod): if it has no equilibrium there,
      // the change is refused as a whole.
      const NodeParameters keep = params_;
      const Rod keep_rod = rod_;
      params_ = next;
      rod_ = rod;
      std::string err;
      Input in = input_;
      in.stamp = ros::Time::now();  // a new state: tf listeners drop a transform with a repeated stamp
      if (!solveInput(in, Clock::now(), true, &err)) {
        params_ = keep;
        rod_ = keep_rod;
        *why = std::string("the current load has no configuration ") +
               (rod_changed ? "on the new rod: " : "with ~boundary " + next.boundary + ": ") + err;
        return false;
      }
      resolved = true;
    }
    // The followed clamped equilibria belong to the old rod (and the cantilever's to the old boundary): the next
    // input starts afresh, unless it was just re-solved on the new one.
    const bool current_cantilever = resolved && input_.kind == Input::WRENCH && next.boundary == "clamped";
    const bool current_both = resolved && input_.kind == Input::TIP_POSE;
    if ((rod_changed || boundary_changed) && !current_cantilever) last_cantilever_.reset();
    if (rod_changed && !current_both) last_both_ends_.reset();
    params_ = next;
    rod_ = rod;
    const bool frames = next.tip_frame != old.tip_frame || next.axis_frame != old.axis_frame;
    if (have_outcome_ && next.publish_tf && (frames || !old.publish_tf) && !resolved) {
      fillTransforms(ros::Time::now());
      sendTfIfDue();
    }
    redraw = resolved || next.adaptive_sampling != old.adaptive_sampling || next.samples != old.samples ||
             next.chord_tolerance != old.chord_tolerance || next.min_samples != old.min_samples ||
             next.max_samples != old.max_samples || next.tube_sides != old.tube_sides ||
             next.max_tube_vertices != old.max_tube_vertices || next.lod_pixels != old.lod_pixels ||
             next.publish_tube != old.publish_tube || next.publish_centerline != old.publish_centerline ||
             next.publish_labels != old.publish_labels || next.publish_branches != old.publish_branches;
    if (redraw && have_outcome_) path_stale_ = markers_stale_ = true;
  }
  updateTimers(old);
  sendReadyTf();
  armTfFlush();
  if (redraw) requestDraw(true);
  if (resolved || redraw)
    ROS_INFO("%s: parameters changed%s", name_.c_str(), resolved ? "; the current load re-solved" : "; redrawn");
  return true;
}

}  // namespace helix_rod
