#include "helix_rod/ros/diagnostics.h"

#include <diagnostic_msgs/DiagnosticArray.h>

namespace helix_rod {

Diagnostics::Diagnostics(ros::NodeHandle& nh, const std::string& name)
    : pub_(nh.advertise<diagnostic_msgs::DiagnosticArray>("/diagnostics", 10)), name_(name) {}

void Diagnostics::ok(const std::string& message) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const ros::WallTime now = ros::WallTime::now();
    if ((now - last_ok_).toSec() < 1.0) return;
    last_ok_ = now;
  }
  publish(diagnostic_msgs::DiagnosticStatus::OK, message);
}

void Diagnostics::warn(const std::string& message) { publish(diagnostic_msgs::DiagnosticStatus::WARN, message); }

void Diagnostics::publish(std::uint8_t level, const std::string& message) {
  diagnostic_msgs::DiagnosticArray arr;
  arr.header.stamp = ros::Time::now();
  diagnostic_msgs::DiagnosticStatus s;
  s.level = level;
  s.name = name_ + ": input";
  s.hardware_id = "helix_rod";
  s.message = message;
  arr.status.push_back(s);
  pub_.publish(arr);
}

}  // namespace helix_rod
