#include "helix_rod/ros/conversions.h"

#include <utility>

namespace helix_rod {

namespace {
/// A message with fields x, y, z (Point, Vector3) from @p v.
template <class Message>
Message xyzMsg(const core::Vec3& v) {
  Message m;
  m.x = v.x();
  m.y = v.y();
  m.z = v.z();
  return m;
}
}  // namespace

geometry_msgs::Point toPointMsg(const core::Vec3& v) { return xyzMsg<geometry_msgs::Point>(v); }

geometry_msgs::Vector3 toVector3Msg(const core::Vec3& v) { return xyzMsg<geometry_msgs::Vector3>(v); }

core::Vec3 fromMsg(const geometry_msgs::Vector3& v) { return core::Vec3(v.x, v.y, v.z); }

geometry_msgs::Pose toPoseMsg(const core::Pose& p) {
  geometry_msgs::Pose m;
  m.position = toPointMsg(p.position);
  m.orientation.x = p.orientation.x();
  m.orientation.y = p.orientation.y();
  m.orientation.z = p.orientation.z();
  m.orientation.w = p.orientation.w();
  return m;
}

geometry_msgs::Transform toTransformMsg(const core::Pose& p) {
  const geometry_msgs::Pose m = toPoseMsg(p);
  geometry_msgs::Transform t;
  t.translation.x = m.position.x;
  t.translation.y = m.position.y;
  t.translation.z = m.position.z;
  t.rotation = m.orientation;
  return t;
}

geometry_msgs::Wrench toWrenchMsg(const core::Vec3& force, const core::Vec3& torque) {
  geometry_msgs::Wrench w;
  w.force = toVector3Msg(force);
  w.torque = toVector3Msg(torque);
  return w;
}

RodConfiguration toConfigurationMsg(core::RodReport r, const std_msgs::Header& header) {
  RodConfiguration c;
  c.header = header;
#define HELIX_ROD_COPY(field) c.field = std::move(r.field);
  HELIX_ROD_REPORT_MESSAGE_FIELDS(HELIX_ROD_COPY)
#undef HELIX_ROD_COPY
  c.status = static_cast<uint8_t>(r.status);
  c.chi = static_cast<int8_t>(r.chi);
  c.handedness = static_cast<int8_t>(r.handedness);
  c.branch_index = static_cast<uint32_t>(r.branch_index);
  c.branch_count = static_cast<uint32_t>(r.branch_count);
  c.iterations = static_cast<uint32_t>(r.iterations);
  c.boundary = static_cast<uint8_t>(r.boundary);
  c.stability = static_cast<uint8_t>(r.stability);
  c.axis_point = toPointMsg(r.axis_point);
  c.axis_direction = toVector3Msg(r.axis_direction);
  c.tip_pose = toPoseMsg(r.tip_pose);
  c.base_pose = toPoseMsg(r.base_pose);
  c.base_wrench = toWrenchMsg(r.base_force, r.base_moment);
  return c;
}

RodConfiguration errorConfiguration(core::Status status, const std::string& message, const std_msgs::Header& header) {
  return toConfigurationMsg(core::errorReport(status, message), header);
}

void toPathMsg(const std::vector<core::CenterlineSample>& samples, const std_msgs::Header& header,
               nav_msgs::Path* path) {
  path->header = header;
  path->poses.resize(samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    geometry_msgs::PoseStamped& ps = path->poses[i];
    ps.header = header;
    ps.pose = toPoseMsg(core::Pose{samples[i].position, samples[i].orientation});
  }
}

namespace {
void markerBase(const std_msgs::Header& header, const std::string& ns, int id, uint8_t type,
                const std::vector<double>& rgba, visualization_msgs::Marker* m) {
  m->header = header;
  m->ns = ns;
  m->id = id;
  m->type = type;
  m->action = visualization_msgs::Marker::ADD;
  m->pose.orientation.w = 1.0;
  m->scale.x = m->scale.y = m->scale.z = 1.0;
  m->color.r = rgba[0];
  m->color.g = rgba[1];
  m->color.b = rgba[2];
  m->color.a = rgba[3];
  m->frame_locked = false;
  m->colors.clear();
}
}  // namespace

void toLineMarker(const std::vector<core::CenterlineSample>& samples, const std_msgs::Header& header,
                  const std::string& ns, int id, double width, const std::vector<double>& rgba,
                  visualization_msgs::Marker* m) {
  markerBase(header, ns, id, visualization_msgs::Marker::LINE_STRIP, rgba, m);
  m->scale.x = width;  // LINE_STRIP: scale.x is the line width [m]
  m->scale.y = m->scale.z = 0.0;
  m->points.resize(samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) m->points[i] = toPointMsg(samples[i].position);
}

void toTubeMarker(const std::vector<core::Vec3>& vertices, const std_msgs::Header& header, const std::string& ns,
                  int id, const std::vector<double>& rgba, visualization_msgs::Marker* m) {
  markerBase(header, ns, id, visualization_msgs::Marker::TRIANGLE_LIST, rgba, m);
  m->points.resize(vertices.size());
  for (std::size_t i = 0; i < vertices.size(); ++i) m->points[i] = toPointMsg(vertices[i]);
}

}  // namespace helix_rod
