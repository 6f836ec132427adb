// helix_rod_node: the ROS node (default name helix_rod). All topics, services and parameters are private.
// The same RodNode is the body of the nodelet helix_rod/RodNodelet (rod_nodelet.cpp).
#include <ros/ros.h>

#include "helix_rod/ros/rod_node.h"

int main(int argc, char** argv) {
  ros::init(argc, argv, "helix_rod");
  ros::NodeHandle pnh("~");
  helix_rod::core::NodeParameters params;
  if (!helix_rod::readParameters(pnh, &params)) {
    ROS_FATAL("helix_rod: invalid parameters, shutting down");
    return 2;
  }
  helix_rod::RodNode node(pnh, params);
  // Two threads: the service stays responsive while a load is being solved.
  ros::AsyncSpinner spinner(2);
  spinner.start();
  ros::waitForShutdown();
  return 0;
}
