#include "helix_rod/ros/tf_output.h"

#include <algorithm>

#include "helix_rod/ros/conversions.h"

namespace helix_rod {

TfOutput::TfOutput(ros::NodeHandle& nh, const core::NodeParameters& p) {
  // One-shot, armed by flush() for a held-back update.
  flush_timer_ = nh.createWallTimer(ros::WallDuration(1.0 / kMaxRate), &TfOutput::flushTimer, this, true, false);
  periodic_timer_ = nh.createWallTimer(ros::WallDuration(1.0), &TfOutput::periodicTimer, this, false, false);
  configure(p);
}

TfOutput::~TfOutput() { stop(); }

void TfOutput::stop() {
  std::lock_guard<std::mutex> tl(timer_mutex_);
  flush_timer_.stop();
  periodic_timer_.stop();
}

void TfOutput::configure(const core::NodeParameters& p) {
  bool run = false, set_period = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    base_frame_ = p.base_frame;
    tip_frame_ = p.tip_frame;
    axis_frame_ = p.axis_frame;
    run = p.publish_tf && p.tf_rate > 0.0;
    // setPeriod before start: a timer that is not running takes the period when it starts.
    set_period = run && (!timer_set_ || p.tf_rate != rate_ || !publish_);
    if (set_period) {
      timer_set_ = true;
      rate_ = p.tf_rate;
    }
    publish_ = p.publish_tf;
  }
  // Outside mutex_: stop() waits for a running timer callback, which takes mutex_.
  std::lock_guard<std::mutex> tl(timer_mutex_);
  if (!run) {
    periodic_timer_.stop();
    return;
  }
  if (set_period) periodic_timer_.setPeriod(ros::WallDuration(1.0 / p.tf_rate));
  periodic_timer_.start();
}

void TfOutput::update(const core::Pose& tip, const core::Pose& axis, const ros::Time& stamp) {
  std::lock_guard<std::mutex> lock(mutex_);
  tip_ = tip;
  axis_ = axis;
  have_ = true;
  if (!publish_) return;
  fill(stamp);
  readyIfDue();
}

void TfOutput::refresh(const ros::Time& stamp) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!have_ || !publish_) return;
  fill(stamp);
  readyIfDue();
}

void TfOutput::fill(const ros::Time& stamp) {
  transforms_.resize(2);
  geometry_msgs::TransformStamped& tip = transforms_[0];
  tip.header.stamp = stamp;
  tip.header.frame_id = base_frame_;
  tip.child_frame_id = tip_frame_;
  tip.transform = toTransformMsg(tip_);
  geometry_msgs::TransformStamped& axis = transforms_[1];
  axis.header = tip.header;
  axis.child_frame_id = axis_frame_;
  axis.transform = toTransformMsg(axis_);
}

void TfOutput::ready() {
  ready_ = transforms_;
  last_send_ = ros::WallTime::now();
  pending_ = false;
}

void TfOutput::readyIfDue() {
  // On change at most kMaxRate: a flood of loads must not flood /tf (every tf listener buffers what it receives).
  // A held-back update goes out from flushTimer. The send itself happens in send(), after the caller's lock is
  // released: a thread preempted in a system call while holding the lock would stall the next load.
  if ((ros::WallTime::now() - last_send_).toSec() >= 1.0 / kMaxRate)
    ready();
  else
    pending_ = true;
}

void TfOutput::send() {
  std::vector<geometry_msgs::TransformStamped> out;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    out.swap(ready_);
  }
  if (!out.empty()) broadcaster_.sendTransform(out);
}

void TfOutput::flush() {
  send();
  double wait = 0.0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!pending_ || flush_armed_) return;
    flush_armed_ = true;
    wait = std::max(1e-4, 1.0 / kMaxRate - (ros::WallTime::now() - last_send_).toSec());
  }
  // Re-armed outside mutex_: stop() waits for a running flushTimer, which takes mutex_.
  std::lock_guard<std::mutex> tl(timer_mutex_);
  flush_timer_.stop();
  flush_timer_.setPeriod(ros::WallDuration(wait));
  flush_timer_.start();
}

void TfOutput::flushTimer(const ros::WallTimerEvent&) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    flush_armed_ = false;
    if (!pending_ || transforms_.empty() || !publish_) return;
    ready();
  }
  send();
}

void TfOutput::periodicTimer(const ros::WallTimerEvent&) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (transforms_.empty() || !publish_) return;
    const ros::Time now = ros::Time::now();
    for (auto& t : transforms_) t.header.stamp = now;
    ready();  // what was held back goes out now
  }
  send();
}

}  // namespace helix_rod
