#include "helix_rod/ros/markers.h"

#include <ros/console.h>

#include <algorithm>
#include <sstream>

#include "helix_rod/geometry/scene.h"
#include "helix_rod/ros/conversions.h"

namespace helix_rod {

namespace {

/// One CYLINDER from the shape's base to its tip (CYLINDER scale.x/y are the diameter).
void cylinderMarker(const core::DrawableShape& shape, const core::NodeParameters& p, const std_msgs::Header& h,
                    visualization_msgs::Marker* m) {
  const core::Vec3 base = shape.basePose().position, tip = shape.tipPose().position;
  const double len = (tip - base).norm();
  m->header = h;
  m->ns = "tube";
  m->id = 0;
  m->type = visualization_msgs::Marker::CYLINDER;
  m->action = visualization_msgs::Marker::ADD;
  const core::Quat q =
      core::Quat::FromTwoVectors(core::Vec3::UnitZ(), len > 0.0 ? core::Vec3((tip - base) / len) : core::Vec3::UnitZ());
  m->pose = toPoseMsg(core::Pose{0.5 * (base + tip), q});
  m->scale.x = m->scale.y = p.rod.diameter;
  m->scale.z = len;
  m->color.r = p.tube_color[0];
  m->color.g = p.tube_color[1];
  m->color.b = p.tube_color[2];
  m->color.a = p.tube_color[3];
}

void tubeMarker(const core::DrawableShape& shape, const core::NodeParameters& p, const std_msgs::Header& h,
                const std::string& name, MarkerBuffers* b, visualization_msgs::Marker* m) {
  const double d = p.rod.diameter;
  const core::ScenePlan plan = core::planScene(shape, core::sceneOptions(p, d));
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
    core::buildTube(b->samples, 0.5 * d, plan.sides, &b->vertices, nullptr, plan.caps);
    toTubeMarker(b->vertices, h, "tube", 0, p.tube_color, m);
  }
}

}  // namespace

void addRodMarkers(const core::DrawableShape& shape, const core::NodeParameters& p, const std_msgs::Header& h,
                   const std::string& label, const core::Vec3& label_at, const std::string& name,
                   MarkerBuffers* buffers, visualization_msgs::MarkerArray* arr) {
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
    t.pose.position = toPointMsg(label_at + core::Vec3(0.0, 0.0, 1.5 * d));
    t.pose.orientation.w = 1.0;
    t.scale.z = std::max(0.5 * d, 0.05 * p.rod.length);
    t.color.r = t.color.g = t.color.b = t.color.a = 1.0;
    t.text = label;
    arr->markers.push_back(std::move(t));
  }
}

const std::vector<double>& tintColour(Tint t) {
  static const std::vector<double> kStable{0.2, 0.8, 0.3, 0.45}, kLimit{1.0, 0.6, 0.1, 0.45},
      kUnstable{0.9, 0.15, 0.15, 0.45};
  return t == Tint::STABLE ? kStable : t == Tint::LIMIT ? kLimit : kUnstable;
}

double previewGhostWidth(const core::NodeParameters& p) { return std::max(0.4 * p.rod.diameter, 0.003 * p.rod.length); }

void addTintedTubes(const std::vector<TintedShape>& shapes, const core::NodeParameters& p, const std_msgs::Header& h,
                    const std::string& ns, visualization_msgs::MarkerArray* arr, double width) {
  // Thin tubes (0.4 of the diameter, 8 sides, translucent), or a line when thinner than a pixel.
  const double d = width > 0.0 ? width : 0.4 * p.rod.diameter;
  const core::SceneOptions o = core::sceneOptions(p, p.rod.diameter);
  int id = 0;
  for (const TintedShape& g : shapes) {
    if (!g.shape) continue;
    const std::size_t n = std::min<std::size_t>(core::pathSamples(*g.shape, o), 400);
    std::vector<core::CenterlineSample> samples;
    g.shape->sample(std::max<std::size_t>(n, 2), &samples);
    visualization_msgs::Marker m;
    const std::vector<double>& rgba = tintColour(g.tint);
    if (p.lod_pixels > 0.0 && p.lod_pixels * 0.5 * d / p.rod.length < 1.0) {
      toLineMarker(samples, h, ns, id++, d, rgba, &m);
    } else {
      std::vector<core::Vec3> vertices;
      core::buildTube(samples, 0.5 * d, 8, &vertices, nullptr, true);
      toTubeMarker(vertices, h, ns, id++, rgba, &m);
    }
    arr->markers.push_back(std::move(m));
  }
}

void addGhostMarkers(const std::vector<core::Ghost>& ghosts, const core::NodeParameters& p, const std_msgs::Header& h,
                     visualization_msgs::MarkerArray* arr) {
  // Stable green, unstable red (README "Stability").
  std::vector<TintedShape> shapes;
  shapes.reserve(ghosts.size());
  for (const core::Ghost& g : ghosts) shapes.push_back({g.shape, g.stable ? Tint::STABLE : Tint::UNSTABLE});
  addTintedTubes(shapes, p, h, "branches", arr);
}

void addTipPathMarkers(const std::vector<core::Vec3>& points, const std::vector<Tint>& tints,
                       const std::vector<bool>& marked, double width, const std_msgs::Header& h, const std::string& ns,
                       visualization_msgs::MarkerArray* arr) {
  if (points.empty()) return;
  std::vector<core::CenterlineSample> samples(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) samples[i].position = points[i];
  visualization_msgs::Marker line;
  toLineMarker(samples, h, ns, 0, width, {1.0, 1.0, 1.0, 1.0}, &line);
  for (const Tint t : tints) {
    const std::vector<double>& c = tintColour(t);
    std_msgs::ColorRGBA rgba;
    rgba.r = c[0];
    rgba.g = c[1];
    rgba.b = c[2];
    rgba.a = 1.0;
    line.colors.push_back(rgba);
  }
  if (line.colors.size() != line.points.size()) line.colors.clear();
  arr->markers.push_back(std::move(line));
  visualization_msgs::Marker marks;
  std::vector<core::CenterlineSample> at;
  for (std::size_t i = 0; i < points.size() && i < marked.size(); ++i)
    if (marked[i]) at.push_back(samples[i]);
  if (at.empty()) return;
  toLineMarker(at, h, ns + "_marks", 0, width, tintColour(Tint::UNSTABLE), &marks);
  marks.type = visualization_msgs::Marker::SPHERE_LIST;
  marks.scale.x = marks.scale.y = marks.scale.z = 4.0 * width;
  marks.color.a = 1.0;
  arr->markers.push_back(std::move(marks));
}

std::string labelText(const RodConfiguration& c) {
  std::ostringstream os;
  os.precision(3);
  if (c.status == RodConfiguration::INVALID_INPUT || c.status == RodConfiguration::NO_EQUILIBRIUM) {
    // A refused gripper pose: the rod shown is the last equilibrium; the reason's first clause says why.
    const std::string why = c.message.substr(0, c.message.find(':'));
    os << "not followed (" << why << "); ";
  }
  if (c.boundary != RodConfiguration::BOUNDARY_FREE) {
    const core::Vec3 n = fromMsg(c.base_wrench.force), m = fromMsg(c.base_wrench.torque);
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
