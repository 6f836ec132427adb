// The node's parameter tables (params/node_parameters.h) without ROS: the built-in defaults are valid, each invalid
// value is refused with a message naming the parameter and its valid range, a change reports the levels it touches
// (the cfg/HelixRod.cfg levels: test/node/test_parameters.cpp checks that they agree), and the core's option
// structs come from the parameters.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <set>
#include <string>

#include "helix_rod/params/node_parameters.h"

using namespace helix_rod::core;

namespace {

/// The validation message of the defaults changed by @p change.
std::string invalid(const std::function<void(NodeParameters&)>& change) {
  NodeParameters p;
  change(p);
  return validateParameters(p);
}

struct Names {
  std::set<std::string> all;
  int live = 0;
  template <class T>
  void operator()(const ParameterSpec& s, const T&) {
    EXPECT_TRUE(all.insert(s.name).second) << "twice: " << s.name;
    live += s.level != 0;
  }
};

}  // namespace

TEST(NodeParameters, DefaultsAreValidAndEveryParameterIsInOneTable) {
  EXPECT_EQ(validateParameters(NodeParameters()), "");
  Names names;
  const NodeParameters defaults;
  forEachParameter(names, defaults);
  EXPECT_EQ(names.all.size(), 36u);
  EXPECT_EQ(names.live, 32);  // all but base_frame, tube_color, initial_force, initial_torque
}

TEST(NodeParameters, InvalidValuesNameTheParameterAndItsRange) {
  EXPECT_EQ(invalid([](NodeParameters& p) { p.samples = 1; }),
            "invalid parameter ~samples = 1: valid range is [2, 100000]");
  EXPECT_EQ(invalid([](NodeParameters& p) { p.tube_sides = 257; }),
            "invalid parameter ~tube_sides = 257: valid range is [3, 256]");
  EXPECT_EQ(invalid([](NodeParameters& p) { p.chord_tolerance = 0.0; }),
            "invalid parameter ~chord_tolerance = 0: valid range is (0, 100] diameters");
  EXPECT_EQ(invalid([](NodeParameters& p) { p.branch_jump = 4.0; }),
            "invalid parameter ~branch_jump = 4: valid range is (0, pi] rad");
  EXPECT_EQ(invalid([](NodeParameters& p) { p.search_budget = 0.0; }),
            "invalid parameter ~search_budget = 0: valid range is [0.25, 16]");
  EXPECT_EQ(invalid([](NodeParameters& p) { p.search_budget = NAN; }),
            "invalid parameter ~search_budget = nan: valid range is [0.25, 16]");
  EXPECT_EQ(invalid([](NodeParameters& p) { p.change_tolerance = INFINITY; }),
            "invalid parameter ~change_tolerance = inf: valid range is [0, inf) m");
  EXPECT_EQ(invalid([](NodeParameters& p) { p.tf_timeout = NAN; }),
            "invalid parameter ~tf_timeout = nan: valid range is [0, 10] s");
  EXPECT_EQ(invalid([](NodeParameters& p) { p.display_rate = -1.0; }),
            "invalid parameter ~display_rate = -1: valid range is [0, 1000] Hz");
  EXPECT_EQ(invalid([](NodeParameters& p) { p.lod_pixels = 1e6; }),
            "invalid parameter ~lod_pixels = 1e+06: valid range is [0, 100000] px");
  EXPECT_EQ(invalid([](NodeParameters& p) { p.max_tube_vertices = 17; }),
            "invalid parameter ~max_tube_vertices = 17: valid range is [18, 10000000]");
  EXPECT_EQ(invalid([](NodeParameters& p) { p.max_samples = 7; }),
            "invalid parameter ~max_samples = 7: valid range is [min_samples, 100000]");
  EXPECT_EQ(invalid([](NodeParameters& p) { p.tip_frame = "/rod_tip"; }),
            "invalid parameter ~tip_frame = '/rod_tip': a non-empty tf2 frame id without leading '/' or spaces");
  EXPECT_EQ(invalid([](NodeParameters& p) { p.axis_frame = p.tip_frame; }),
            "parameters ~base_frame, ~tip_frame and ~axis_frame must be three different frames");
  EXPECT_EQ(invalid([](NodeParameters& p) { p.tube_color = {1, 0, 0}; }),
            "invalid parameter ~tube_color: 4 values [r, g, b, a] in [0, 1]");
  EXPECT_EQ(invalid([](NodeParameters& p) { p.tube_color = {1, 0, 2, 1}; }),
            "invalid parameter ~tube_color = 2: valid range is [0, 1] for each of r, g, b, a");
  EXPECT_EQ(invalid([](NodeParameters& p) { p.initial_force = {1, 2}; }),
            "invalid parameter ~initial_force: empty or 3 finite values [x, y, z]");
  EXPECT_EQ(invalid([](NodeParameters& p) { p.initial_force = {1, 2, 3}; }),
            "parameters ~initial_force and ~initial_torque must be given together");
  EXPECT_EQ(invalid([](NodeParameters& p) {
              p.initial_force = {1, 2, 3};
              p.initial_torque = {0, NAN, 0};
            }),
            "invalid parameter ~initial_torque = nan: valid range is finite values");
  EXPECT_EQ(invalid([](NodeParameters& p) { p.boundary = "held"; }),
            "invalid parameter ~boundary = 'held': \"free\" (a wrench gives the helices of a free rod) or \"clamped\" "
            "(a dead load on a cantilever)");
  const std::string e = invalid([](NodeParameters& p) { p.rod.youngs_modulus = 0.0; });
  EXPECT_EQ(e.rfind("invalid parameter ~youngs_modulus", 0), 0u) << e;
  EXPECT_EQ(invalid([](NodeParameters& p) { p.rod.length = -1.0; }).rfind("invalid parameter ~length", 0), 0u);
}

TEST(NodeParameters, ChangedLevelsAreWhatTheChangeTouches) {
  const NodeParameters p;
  auto levels = [&p](const std::function<void(NodeParameters&)>& change) {
    NodeParameters q = p;
    change(q);
    return changedLevels(p, q);
  };
  EXPECT_EQ(changedLevels(p, p), 0u);
  EXPECT_EQ(levels([](NodeParameters& q) { q.rod.diameter *= 2.0; }), kLevelRod);
  EXPECT_EQ(levels([](NodeParameters& q) { q.boundary = "clamped"; }), kLevelFollower);
  EXPECT_EQ(levels([](NodeParameters& q) { q.publish_branches = true; }), kLevelRedraw | kLevelFollower);
  EXPECT_EQ(levels([](NodeParameters& q) { q.tube_sides = 8; }), kLevelRedraw | kLevelFollower);
  EXPECT_EQ(levels([](NodeParameters& q) { q.publish_labels = false; }), kLevelRedraw);
  EXPECT_EQ(levels([](NodeParameters& q) { q.tip_frame = "tip2"; }), kLevelTf);
  EXPECT_EQ(levels([](NodeParameters& q) { q.publish_tf = false; }), kLevelTf | kLevelTfTimer);
  EXPECT_EQ(levels([](NodeParameters& q) { q.tf_rate = 20.0; }), kLevelTfTimer);
  EXPECT_EQ(levels([](NodeParameters& q) { q.display_rate = 10.0; }), kLevelNextUse);
  EXPECT_EQ(levels([](NodeParameters& q) { q.search_budget = 2.0; }), kLevelFollower);
  EXPECT_EQ(levels([](NodeParameters& q) {
              q.rod.length = 1.0;
              q.tip_frame = "tip2";
            }),
            kLevelRod | kLevelTf);
  EXPECT_EQ(levels([](NodeParameters& q) { q.base_frame = "other"; }), 0u);  // not live
}

TEST(NodeParameters, CoreOptionsComeFromTheParameters) {
  NodeParameters p;
  p.boundary = "clamped";
  p.publish_branches = true;
  p.change_tolerance = 2e-3;
  p.branch_jump = 0.25;
  p.prefer_stable = false;
  p.chord_tolerance = 0.02;
  p.adaptive_sampling = false;
  p.samples = 77;
  p.search_budget = 2.0;
  const FollowerOptions o = followerOptions(p);
  // The search budget: twice the default's atlas samples and Newton runs (held tip and dead load).
  const ClampedSearchOptions d;
  EXPECT_EQ(o.search.neighbours, 2 * d.neighbours);
  EXPECT_EQ(o.search.max_starts, 2 * d.max_starts);
  EXPECT_EQ(o.search.max_starts_wrench, 2 * d.max_starts_wrench);
  EXPECT_EQ(o.search.max_iterations, d.max_iterations);
  EXPECT_EQ(followerOptions(NodeParameters()).search.max_starts, d.max_starts);  // 1: the default
  EXPECT_TRUE(o.clamped_wrench);
  EXPECT_TRUE(o.ghosts);
  EXPECT_DOUBLE_EQ(o.change_tolerance, 2e-3);
  EXPECT_DOUBLE_EQ(o.branch_jump, 0.25);
  EXPECT_TRUE(o.compute_stability);
  EXPECT_FALSE(o.prefers());
  EXPECT_DOUBLE_EQ(o.sampling.chord_tolerance, 0.02 * p.rod.diameter);  // a fraction of the diameter, in metres
  EXPECT_DOUBLE_EQ(o.sampling.radius, 0.5 * p.rod.diameter);
  EXPECT_FALSE(o.sampling.adaptive);
  EXPECT_EQ(o.sampling.fixed_samples, 77u);
  const SceneOptions s = sceneOptions(p, 1e-3);
  EXPECT_DOUBLE_EQ(s.chord_tolerance, 0.02 * 1e-3);
  EXPECT_EQ(s.tube_sides, p.tube_sides);
  EXPECT_DOUBLE_EQ(s.lod_pixels, p.lod_pixels);
}

// Issue 18: the gripper following (grip_frame, follow_rate) and the density of the gravity estimate.
TEST(NodeParameters, GripFrameFollowRateAndDensity) {
  const NodeParameters d;
  EXPECT_EQ(d.grip_frame, "");  // off
  EXPECT_DOUBLE_EQ(d.follow_rate, 50.0);
  EXPECT_DOUBLE_EQ(d.density, 0.0);  // not given
  EXPECT_EQ(invalid([](NodeParameters& p) { p.grip_frame = "gripper"; }), "");
  EXPECT_EQ(invalid([](NodeParameters& p) { p.grip_frame = "/gripper"; }),
            "invalid parameter ~grip_frame = '/gripper': empty (off) or a tf2 frame id without leading '/' or spaces");
  for (const char* own : {"rod_base", "rod_tip", "rod_axis"})
    EXPECT_EQ(invalid([own](NodeParameters& p) { p.grip_frame = own; }).rfind("invalid parameter ~grip_frame", 0), 0u)
        << own;
  EXPECT_EQ(invalid([](NodeParameters& p) { p.follow_rate = 0.0; }),
            "invalid parameter ~follow_rate = 0: valid range is (0, 1000] Hz");
  EXPECT_EQ(invalid([](NodeParameters& p) { p.follow_rate = 1000.0; }), "");
  EXPECT_EQ(invalid([](NodeParameters& p) { p.density = -1.0; }),
            "invalid parameter ~density = -1: valid range is [0, 1e6] kg/m^3");
  EXPECT_EQ(invalid([](NodeParameters& p) { p.density = NAN; }),
            "invalid parameter ~density = nan: valid range is [0, 1e6] kg/m^3");
  NodeParameters q = d;
  q.grip_frame = "gripper";
  EXPECT_EQ(changedLevels(d, q), kLevelGrip);
  q = d;
  q.follow_rate = 10.0;
  EXPECT_EQ(changedLevels(d, q), kLevelGrip);
  q = d;
  q.density = 7850.0;
  EXPECT_EQ(changedLevels(d, q), kLevelNextUse);
}

TEST(NodeParameters, AClampedSceneWantsTheSearchAtStartUp) {
  // The node builds the search's atlas at start-up only for a scene that holds a clamped rod from the start.
  NodeParameters p;
  EXPECT_FALSE(wantsClampedSearch(p));  // the paper's free helices
  p.boundary = "clamped";
  EXPECT_TRUE(wantsClampedSearch(p));
  p.boundary = "free";
  p.grip_frame = "gripper";
  EXPECT_TRUE(wantsClampedSearch(p));
}
