#include "helix_rod/params/node_parameters.h"

#include <cmath>
#include <sstream>

namespace helix_rod::core {

namespace {

std::string rangeError(const std::string& name, double v, const char* range) {
  std::ostringstream os;
  os << "invalid parameter ~" << name << " = " << v << ": valid range is " << range;
  return os.str();
}

/// The first invalid field of a table row (the rule and range of its spec); cross-field rules are checked after.
struct FieldCheck {
  std::string error;

  void operator()(const ParameterSpec& s, double v) {
    if (error.empty() && s.range && !s.contains(v)) error = rangeError(s.name, v, s.range);
  }
  void operator()(const ParameterSpec& s, int v) { (*this)(s, static_cast<double>(v)); }
  void operator()(const ParameterSpec&, bool) {}
  void operator()(const ParameterSpec& s, const std::string& v) {
    if (!error.empty()) return;
    const bool bad_id = v.empty() || v[0] == '/' || v.find(' ') != std::string::npos;
    if (s.rule == ParameterRule::FRAME && bad_id)
      error = "invalid parameter ~" + std::string(s.name) + " = '" + v +
              "': a non-empty tf2 frame id without leading '/' or spaces";
    if (s.rule == ParameterRule::OPTIONAL_FRAME && !v.empty() && bad_id)
      error = "invalid parameter ~" + std::string(s.name) + " = '" + v +
              "': empty (off) or a tf2 frame id without leading '/' or spaces";
    if (s.rule == ParameterRule::BOUNDARY && v != "free" && v != "clamped")
      error = "invalid parameter ~boundary = '" + v +
              "': \"free\" (a wrench gives the helices of a free rod) or \"clamped\" (a dead load on a cantilever)";
  }
  void operator()(const ParameterSpec& s, const std::vector<double>& v) {
    if (!error.empty()) return;
    const std::string name = s.name;
    if (s.rule == ParameterRule::RGBA) {
      if (v.size() != 4) error = "invalid parameter ~" + name + ": 4 values [r, g, b, a] in [0, 1]";
      for (double c : v)
        if (error.empty() && !(c >= 0.0 && c <= 1.0)) error = rangeError(name, c, "[0, 1] for each of r, g, b, a");
    } else if (s.rule == ParameterRule::VECTOR3) {
      if (!v.empty() && v.size() != 3) error = "invalid parameter ~" + name + ": empty or 3 finite values [x, y, z]";
      for (double x : v)
        if (error.empty() && !std::isfinite(x)) error = rangeError(name, x, "finite values");
    }
  }
};

/// The OR of the levels of the rows whose two fields differ.
struct LevelDiff {
  std::uint32_t levels = 0;
  template <class T>
  void operator()(const ParameterSpec& s, const T& a, const T& b) {
    if (a != b) levels |= s.level;
  }
};

}  // namespace

std::string validateParameters(const NodeParameters& p) {
  const std::string rod = validate(p.rod);
  if (!rod.empty()) return "invalid parameter ~" + rod.substr(std::string("invalid ").size());
  FieldCheck check;
  forEachParameter(check, p);
  if (!check.error.empty()) return check.error;
  if (p.tip_frame == p.base_frame || p.axis_frame == p.base_frame || p.axis_frame == p.tip_frame)
    return "parameters ~base_frame, ~tip_frame and ~axis_frame must be three different frames";
  if (!p.grip_frame.empty() &&
      (p.grip_frame == p.base_frame || p.grip_frame == p.tip_frame || p.grip_frame == p.axis_frame))
    return "invalid parameter ~grip_frame = '" + p.grip_frame +
           "': the gripper's frame must differ from ~base_frame, ~tip_frame and ~axis_frame (the node broadcasts "
           "the last two)";
  if (p.max_samples < p.min_samples) return rangeError("max_samples", p.max_samples, "[min_samples, 100000]");
  if (p.initial_force.empty() != p.initial_torque.empty())
    return "parameters ~initial_force and ~initial_torque must be given together";
  return {};
}

std::uint32_t changedLevels(const NodeParameters& a, const NodeParameters& b) {
  LevelDiff diff;
  forEachParameter(diff, a, b);
  return diff.levels;
}

SceneOptions sceneOptions(const NodeParameters& p, double diameter) {
  SceneOptions o;
  o.adaptive = p.adaptive_sampling;
  o.fixed_samples = static_cast<std::size_t>(p.samples);
  o.chord_tolerance = p.chord_tolerance * diameter;
  o.min_samples = static_cast<std::size_t>(p.min_samples);
  o.max_samples = static_cast<std::size_t>(p.max_samples);
  o.tube_sides = p.tube_sides;
  o.max_vertices = static_cast<std::size_t>(p.max_tube_vertices);
  o.caps = true;
  o.radius = 0.5 * diameter;
  o.lod_pixels = p.lod_pixels;
  return o;
}

FollowerOptions followerOptions(const NodeParameters& p) {
  FollowerOptions o;
  o.compute_stability = p.compute_stability;
  o.prefer_stable = p.prefer_stable;
  o.search = scaledSearch(p.search_budget);
  o.sampling = sceneOptions(p, p.rod.diameter);
  o.follow_branch = p.follow_branch;
  o.branch_jump = p.branch_jump;
  o.change_tolerance = p.change_tolerance;
  o.ghosts = p.publish_branches;
  o.clamped_wrench = p.boundary == "clamped";
  return o;
}

bool wantsClampedSearch(const NodeParameters& p) { return p.boundary == "clamped" || !p.grip_frame.empty(); }

}  // namespace helix_rod::core
