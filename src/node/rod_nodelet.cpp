// helix_rod/RodNodelet: RodNode loaded into a nodelet manager, so that many rods share one process and an
// in-process load source passes messages as pointers (every callback takes a ConstPtr). Topics, service and
// parameters are the nodelet's private ones, as for helix_rod_node.
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>

#include <memory>
#include <stdexcept>

#include "helix_rod/ros/rod_node.h"

namespace helix_rod {

/// The nodelet: reads and validates the parameters, then owns one RodNode on the multi-threaded private handle.
class RodNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    core::NodeParameters params;
    if (!readParameters(getPrivateNodeHandle(), &params)) {
      NODELET_FATAL("invalid parameters: the nodelet is not started");
      throw std::runtime_error("helix_rod/RodNodelet " + getName() + ": invalid parameters");
    }
    // The multi-threaded handle: the service is answered while a load is being solved.
    node_ = std::make_unique<RodNode>(getMTPrivateNodeHandle(), params);
  }

  std::unique_ptr<RodNode> node_;
};

}  // namespace helix_rod

PLUGINLIB_EXPORT_CLASS(helix_rod::RodNodelet, nodelet::Nodelet)
