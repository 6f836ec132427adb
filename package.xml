<?xml version="1.0"?>
<package format="3">
  <name>helix_rod</name>
  <version>0.1.0</version>
  <description>
    Shape of a slender elastic rod (cable, spring, fibre, DNA strand) under the force and torque at its end:
    closed-form helical equilibria of the Kirchhoff rod, published to rviz as a tube, a path and tf frames,
    with a service for one-shot queries.
  </description>
  <maintainer email="dev@helix-rod.invalid">helix_rod developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <depend>roscpp</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>diagnostic_msgs</depend>
  <depend>std_msgs</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_geometry_msgs</depend>
  <depend>tf2_eigen</depend>
  <depend>eigen</depend>
  <depend>gsl</depend>
  <depend>ompl</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>

  <exec_depend>rviz</exec_depend>
  <exec_depend>rostopic</exec_depend>

  <test_depend>rostest</test_depend>
  <test_depend>gtest</test_depend>
  <test_depend>rospy</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
