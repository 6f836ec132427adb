/**
 * @file parameters.h
 * @brief The node's parameters on the ROS side: read from ~name, mapped to and from dynamic_reconfigure's
 *        HelixRodConfig, held for the node's classes. Every one of them goes through the tables of
 *        params/node_parameters.h, which also validate them and say what a change touches.
 */
#pragma once

#include <ros/node_handle.h>

#include <mutex>
#include <string>

#include "helix_rod/HelixRodConfig.h"
#include "helix_rod/params/node_parameters.h"

namespace helix_rod {

/// Reads and validates ~parameters. On failure logs ROS_ERROR naming the parameter and its range; returns false.
bool readParameters(const ros::NodeHandle& pnh, core::NodeParameters* p);

/// The live parameters (the table rows with a level) of @p p into the HelixRodConfig fields of the same names.
void toConfig(const core::NodeParameters& p, HelixRodConfig* c);

/// The HelixRodConfig fields into the live parameters of the same names of @p p.
void fromConfig(const HelixRodConfig& c, core::NodeParameters* p);

/// Empty when the tables and cfg/HelixRod.cfg list the same live parameters with the same types and levels, else
/// what differs.
std::string compareWithConfig();

/// The parameters in force: what the service and the node's other readers take a copy of.
class ParameterStore {
 public:
  explicit ParameterStore(const core::NodeParameters& p) : p_(p) {}
  core::NodeParameters get() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return p_;
  }
  void set(const core::NodeParameters& p) {
    std::lock_guard<std::mutex> lock(mutex_);
    p_ = p;
  }

 private:
  mutable std::mutex mutex_;
  core::NodeParameters p_;
};

}  // namespace helix_rod
