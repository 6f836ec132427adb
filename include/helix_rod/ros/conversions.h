/**
 * @file conversions.h
 * @brief Core types <-> ROS messages: the only place where the two meet, and they only copy (the values are made in
 *        the core: follow/report.h, geometry/).
 */
#pragma once

#include <geometry_msgs/Point.h>
#include <geometry_msgs/Pose.h>
#include <geometry_msgs/Transform.h>
#include <geometry_msgs/Vector3.h>
#include <geometry_msgs/Wrench.h>
#include <nav_msgs/Path.h>
#include <std_msgs/Header.h>
#include <visualization_msgs/Marker.h>

#include <string>
#include <vector>

#include "helix_rod/RodConfiguration.h"
#include "helix_rod/follow/report.h"
#include "helix_rod/geometry/centerline.h"

namespace helix_rod {

geometry_msgs::Pose toPoseMsg(const core::Pose& p);
geometry_msgs::Transform toTransformMsg(const core::Pose& p);
geometry_msgs::Point toPointMsg(const core::Vec3& v);
geometry_msgs::Vector3 toVector3Msg(const core::Vec3& v);
core::Vec3 fromMsg(const geometry_msgs::Vector3& v);
/// A wrench message of @p force [N] and @p torque [N m].
geometry_msgs::Wrench toWrenchMsg(const core::Vec3& force, const core::Vec3& torque);

/// The configuration message of @p r (follow/report.h; its strings and roots are moved), stamped with @p header;
/// pipeline_time is the caller's.
RodConfiguration toConfigurationMsg(core::RodReport r, const std_msgs::Header& header);

/// An error configuration: status and message set, every number 0 (errorReport).
RodConfiguration errorConfiguration(core::Status status, const std::string& message, const std_msgs::Header& header);

/// The centerline as a Path (one PoseStamped per sample, x axis along the tangent).
void toPathMsg(const std::vector<core::CenterlineSample>& samples, const std_msgs::Header& header,
               nav_msgs::Path* path);

/// The tube as one TRIANGLE_LIST marker (points in the header frame, scale 1).
void toTubeMarker(const std::vector<core::Vec3>& vertices, const std_msgs::Header& header, const std::string& ns,
                  int id, const std::vector<double>& rgba, visualization_msgs::Marker* marker);

/// The level-of-detail tube: one LINE_STRIP through the samples, @p width [m] wide (rviz: a camera-facing band).
void toLineMarker(const std::vector<core::CenterlineSample>& samples, const std_msgs::Header& header,
                  const std::string& ns, int id, double width, const std::vector<double>& rgba,
                  visualization_msgs::Marker* marker);

}  // namespace helix_rod
