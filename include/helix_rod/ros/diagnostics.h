/**
 * @file diagnostics.h
 * @brief The node's status on /diagnostics: WARN with the reason for every rejected input, OK at most once a second.
 */
#pragma once

#include <diagnostic_msgs/DiagnosticStatus.h>
#include <ros/node_handle.h>
#include <ros/publisher.h>

#include <cstdint>
#include <mutex>
#include <string>

namespace helix_rod {

class Diagnostics {
 public:
  /// @p name: the node's private namespace (the status is named "<name>: input").
  Diagnostics(ros::NodeHandle& nh, const std::string& name);
  void ok(const std::string& message);    ///< at most once a second
  void warn(const std::string& message);  ///< every time

 private:
  void publish(std::uint8_t level, const std::string& message);

  ros::Publisher pub_;
  std::string name_;
  std::mutex mutex_;  ///< guards last_ok_
  ros::WallTime last_ok_;
};

}  // namespace helix_rod
