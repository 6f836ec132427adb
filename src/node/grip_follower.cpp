#include "helix_rod/ros/grip_follower.h"

#include <algorithm>
#include <utility>

namespace helix_rod {

GripFollower::GripFollower(ros::NodeHandle& nh, FrameResolver& frames, const core::NodeParameters& p, Apply apply,
                           Report report)
    : frames_(frames), apply_(std::move(apply)), report_(std::move(report)) {
  timer_ = nh.createWallTimer(ros::WallDuration(1.0 / p.follow_rate), &GripFollower::tick, this, false, false);
  configure(p);
}

GripFollower::~GripFollower() { stop(); }

void GripFollower::stop() {
  std::lock_guard<std::mutex> tl(timer_mutex_);
  timer_.stop();
}

double GripFollower::poseMove(const core::Pose& a, const core::Pose& b, double length) {
  return std::max((b.position - a.position).norm(), length * a.orientation.angularDistance(b.orientation));
}

void GripFollower::configure(const core::NodeParameters& p) {
  bool run = false, set_period = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (p.grip_frame != frame_) {
      have_last_ = false;  // a new gripper: its first pose is handed over whatever it is
      last_error_.clear();
    }
    frame_ = p.grip_frame;
    tolerance_ = p.change_tolerance;
    length_ = p.rod.length;
    run = !frame_.empty();
    set_period = run && p.follow_rate != rate_;
    if (set_period) rate_ = p.follow_rate;
  }
  // Outside mutex_: stop() waits for a running tick, which takes mutex_.
  std::lock_guard<std::mutex> tl(timer_mutex_);
  if (!run) {
    timer_.stop();
    return;
  }
  if (set_period) {
    timer_.stop();
    timer_.setPeriod(ros::WallDuration(1.0 / p.follow_rate));
  }
  timer_.start();
}

void GripFollower::tick(const ros::WallTimerEvent&) {
  std::string frame;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    frame = frame_;
  }
  if (frame.empty()) return;
  core::Pose tip;
  ros::Time stamp;
  std::string error;
  bool warming_up = false;
  if (!frames_.latestToBase(frame, &tip, &stamp, &error, &warming_up)) {
    if (!warming_up) reportFailure("grip_frame: " + error + "; the rod keeps its last state");
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (frame != frame_) return;  // reconfigured meanwhile
    last_error_.clear();
    // The gripper did not move (enough): nothing new to solve. Below kStillMove L a move is rounding (two moving
    // frames of one robot composed), far below what the solver resolves.
    if (have_last_ && poseMove(last_, tip, length_) <= std::max(tolerance_, kStillMove * length_)) return;
    last_ = tip;
    have_last_ = true;
  }
  apply_(tip, stamp, frame);  // without mutex_: the node takes its own lock
}

void GripFollower::reportFailure(const std::string& why) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const ros::WallTime now = ros::WallTime::now();
    if (why == last_error_ && (now - last_report_).toSec() < 1.0) return;
    last_error_ = why;
    last_report_ = now;
  }
  report_(why);
}

}  // namespace helix_rod
