#include "helix_rod/ros/markers.h"

#include <ros/console.h>

#include <algorithm>
#include <sstream>

#include "helix_rod/geometry/scene.h"
#include "helix_rod/ros/conversions.h"

namespace helix_rod {

namespace {

/// One CYLINDER from the shape's base to its tip (CYLINDER scale.x/y are the diameter).
void cylinderMarker(const DrawableShape& shape, const NodeParameters& p, const std_msgs::Header& h,
                    visualization_msgs::Marker* m) {
  const Vec3 base = shape.basePose().position, tip = shape.tipPose().position;
  const double len = (tip - base).norm();
  m->header = h;
  m->ns = "tube";
  m->id = 0;
  m->type = visualization_msgs::Marker::CYLINDER;
  m->action = visualization_msgs::Marker::ADD;
  const Quat q = Quat::FromTwoVectors(Vec3::UnitZ(), len > 0.0 ? Vec3((tip - base) / len) : Vec3::UnitZ());
  m->pose = toPoseMsg(Pose{0.5 * (base + tip), q});
  m->scale.x = m->scale.y = p.rod.diameter;
  m->scale.z = len;
  m->color.r = p.tube_color[0];
  m->color.g = p.tube_color[1];
  m->color.b = p.tube_color[2];
  m->color.a = p.tube_color[3];
}

void tubeMarker(const DrawableShape& shape, const NodeParameters& p, const std_msgs::Header& h,
                const std::string& name, MarkerBuffers* b, visualization_msgs::Marker* m) {
  const double d = p.rod.diameter;
  const ScenePlan plan = planScene(shape, sceneOptions(p, d));
  if (!plan.warning.empty() && plan.warning != b->last_warning)
    ROS_WARN("%s: simplified the drawing: %s", name.c_str(), plan.warning.c_str());
  b->last_warning = plan.warning;
  if (plan.cylinder) {
    cylinderMarker(shape, p, h, m);
    return;
  }
  shape.sample(plan.samples, &b->samples);
  if (plan.lines) {
    toLineMarker(b->samples, h, "tube", 0, d, p.tube_color, m);
  } else {
    buildTube(b->samples, 0.5 * d, plan.sides, &b->vertices, nullptr, plan.caps);
    toTubeMarker(b->vertices, h, "tube", 0, p.tube_color, m);
  }
}

}  // namespace

void addRodMarkers(const DrawableShape& shape, const NodeParameters& p, const std_msgs::Header& h,
                   const std::string& label, const Vec3& label_at, const std::string& name, MarkerBuffers* buffers,
                   visualization_msgs::MarkerArray* arr) {
  const double d = p.rod.diameter;
  visualization_msgs::Marker clear;
  clear.header = h;
  clear.action = 3;  // visualization_msgs::Marker::DELETEALL
  arr->markers.push_back(clear);
  if (p.publish_tube) {
    visualization_msgs::Marker m;
    tubeMarker(shape, p, h, name, buffers, &m);
    arr->markers.push_back(std::move(m));
  }
  if (p.publish_labels) {
    visualization_msgs::Marker t;
    t.header = h;
    t.ns = "label";
    t.id = 0;
    t.type = visualization_msgs::Marker::TEXT_VIEW_FACING;
    t.action = visualization_msgs::Marker::ADD;
    t.pose.position = toPointMsg(label_at + Vec3(0.0, 0.0, 1.5 * d));
    t.pose.orientation.w = 1.0;
    t.scale.z = std::max(0.5 * d, 0.05 * p.rod.length);
    t.color.r = t.color.g = t.color.b = t.color.a = 1.0;
    t.text = label;
    arr->markers.push_back(std::move(t));
  }
}

void addGhostMarkers(const std::vector<Ghost>& ghosts, const NodeParameters& p, const std_msgs::Header& h,
                     visualization_msgs::MarkerArray* arr) {
  // Thin tubes (0.4 of the diameter, 8 sides, translucent): stable green, unstable red (README "Stability").
  static const std::vector<double> kStable{0.2, 0.8, 0.3, 0.45}, kUnstable{0.9, 0.15, 0.15, 0.45};
  const double d = 0.4 * p.rod.diameter;
  const SceneOptions o = sceneOptions(p, p.rod.diameter);
  int id = 0;
  for (const Ghost& g : ghosts) {
    if (!g.shape) continue;
    const std::size_t n = std::min<std::size_t>(pathSamples(*g.shape, o), 400);
    std::vector<CenterlineSample> samples;
    g.shape->sample(std::max<std::size_t>(n, 2), &samples);
    visualization_msgs::Marker m;
    const std::vector<double>& rgba = g.stable ? kStable : kUnstable;
    if (p.lod_pixels > 0.0 && p.lod_pixels * 0.5 * d / p.rod.length < 1.0) {
      toLineMarker(samples, h, "branches", id++, d, rgba, &m);
    } else {
      std::vector<Vec3> vertices;
      buildTube(samples, 0.5 * d, 8, &vertices, nullptr, true);
      toTubeMarker(vertices, h, "branches", id++, rgba, &m);
    }
    arr->markers.push_back(std::move(m));
  }
}

std::string labelText(const RodConfiguration& c) {
  std::ostringstream os;
  os.precision(3);
  if (c.boundary != RodConfiguration::BOUNDARY_FREE) {
    const Vec3 n = fromMsg(c.base_wrench.force), m = fromMsg(c.base_wrench.torque);
    os << (c.boundary == RodConfiguration::BOUNDARY_CLAMPED ? "clamped, dead tip load" : "held at both ends")
       << ": |n| = " << n.norm() << " N, |m(0)| = " << m.norm() << " N m, strain " << 100.0 * c.bending_strain
       << " %" << (c.tension ? ", tension" : "");
  } else if (c.status == RodConfiguration::GENERAL) {
    os << "general: F = " << c.axial_force << " N, k^2 = " << c.k2 << ", rho in [" << c.rho_min << ", " << c.rho_max
       << "] m" << (c.tension ? ", tension" : "");
  } else {
    os << "F = " << c.axial_force << " N, R = " << c.radius << " m, turns = " << c.turns
       << (c.tension ? ", tension" : ", compression");
  }
  return os.str();
}

}  // namespace helix_rod
