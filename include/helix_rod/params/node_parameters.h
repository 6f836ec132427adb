/**
 * @file node_parameters.h
 * @brief The node's parameters as plain data (ROS-free, so that validation is tested without ROS): the struct with
 *        the built-in defaults, one table per group (name, live level, valid range, field), and what is derived
 *        from the tables: validation, the levels a change touches, the core's option structs.
 *
 * The tables are the single list of the parameters: the node reads ~name through them (ros/parameters.h), maps
 * them to and from dynamic_reconfigure's HelixRodConfig by name, and validates them here. A parameter's level is
 * its cfg/HelixRod.cfg level (test/node/test_parameters.cpp checks that they agree): the OR of the actions a change
 * of it needs (Level). README "Parameters" lists each with type, default, range and unit.
 */
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "helix_rod/follow/rod_follower.h"
#include "helix_rod/geometry/scene.h"
#include "helix_rod/material.h"

namespace helix_rod::core {

/// Node parameters (README lists each with type, default, range, unit; cfg/HelixRod.cfg the live ones).
struct NodeParameters {
  core::RodParameters rod;           ///< youngs_modulus, poisson_ratio, diameter, length
  std::string base_frame = "rod_base";
  std::string tip_frame = "rod_tip";
  std::string axis_frame = "rod_axis";
  int samples = 100;                 ///< centerline samples [2, 100000]
  int tube_sides = 16;               ///< tube sides [3, 256]
  double tf_timeout = 0.05;          ///< [s] wait for a wrench's frame, [0, 10]
  double tf_rate = 10.0;             ///< [Hz] periodic re-broadcast of the rod frames, [0, 1000] (0: on change only)
  double branch_jump = 0.5;          ///< [rad] |beta - beta_prev| above which the followed branch counts as lost
  bool follow_branch = true;         ///< continuation: pick the branch nearest to the previous one
  std::vector<double> tube_color{1.0, 0.45, 0.0, 1.0};
  bool adaptive_sampling = true;     ///< sample count from chord_tolerance (else `samples`)
  double chord_tolerance = 0.01;     ///< largest chord deviation, as a fraction of the diameter, (0, 100]
  int min_samples = 8;               ///< adaptive bounds, [2, max_samples]
  int max_samples = 5000;            ///< [min_samples, 100000]
  int max_tube_vertices = 300000;    ///< tube vertex budget, [18, 10000000]
  bool publish_tube = true;          ///< ~markers tube (or cylinder)
  bool publish_centerline = true;    ///< ~centerline path
  bool publish_tf = true;            ///< tip and axis frames
  bool publish_labels = true;        ///< a text marker with radius, turns, force at the tip
  /// Every branch of the current load as a thin ghost tube (ns "branches"): stable green, unstable red.
  bool publish_branches = false;
  /// The stability verdict of every answer (README "Stability"); false: STABILITY_UNKNOWN and the energy rule, no
  /// snap (saves ~10-40 us per helix load, ~0.1-1 ms per clamped one).
  bool compute_stability = true;
  /// With compute_stability: the branch rule prefers stable equilibria and a followed one that loses stability
  /// snaps. False: the verdicts are labels only; the energy rule and plain continuation decide (e.g. to follow the
  /// paper's helices, which are unstable when read as held at both ends).
  bool prefer_stable = true;
  /// The clamped search's budget (scaledSearch, clamped.h) for the ~solve queries, the snap's fallback and the
  /// planner's goal sets: a multiple of the default (1: 320 Newton runs from 512 atlas samples for a held tip), [0.25, 16].
  double search_budget = 1.0;
  double change_tolerance = 0.0;     ///< [m] republish only if the shape moved more (0: always)
  double display_rate = 30.0;        ///< [Hz] most Path and marker messages a second, [0, 1000] (0: every load)
  double lod_pixels = 1000.0;        ///< on-screen size of the whole rod for the tube's level of detail (0: off)
  /// "free" (a ~wrench gives the helices of a free rod) or "clamped" (a ~wrench is a dead load on the tip of a rod
  /// clamped at the base, continued from the last such equilibrium).
  std::string boundary = "free";
  std::vector<double> initial_force;   ///< optional [N] (3 values): solved at start-up
  std::vector<double> initial_torque;  ///< optional [N m] (3 values)
  /// A gripper in tf: the node looks up base_frame -> grip_frame at follow_rate and holds the tip there (a
  /// CLAMPED_POSE continued from the last held equilibrium; its axes are the material frame, x = d3). Empty: off.
  std::string grip_frame;
  double follow_rate = 50.0;  ///< [Hz] grip_frame lookups a second, (0, 1000]
  /// [kg/m^3] the rod's density, [0, 1e6]: every configuration reports the gravity number and the estimated sag
  /// (manipulation/gravity.h); 0: not given.
  double density = 0.0;
};

/// What a change of a parameter makes the node do: the bits of its cfg/HelixRod.cfg level. 0: not live.
enum ParameterLevel : std::uint32_t {
  kLevelRod = 1,       ///< a new rod: the current load is solved again on it (refused if it has none there)
  kLevelFollower = 2,  ///< the follower's rules: solved again when they change what the current load gives
  kLevelRedraw = 4,    ///< the drawing: Path and markers drawn again
  kLevelTf = 8,        ///< the rod's tf frames: sent again
  kLevelTfTimer = 16,  ///< the period of the tf re-broadcast
  kLevelNextUse = 32,  ///< read where it is used next (display_rate, tf_timeout, density)
  kLevelGrip = 64,     ///< the gripper following: the grip timer takes the new frame and rate
};

/// What a parameter must satisfy besides its range.
enum class ParameterRule : std::uint8_t {
  NONE,      ///< its range only (or none)
  ROD,       ///< part of the rod: material.h's validate() of the whole rod
  FRAME,     ///< a non-empty tf2 frame id without leading '/' or spaces
  BOUNDARY,  ///< "free" or "clamped"
  RGBA,      ///< 4 values in [0, 1]
  VECTOR3,   ///< empty or 3 finite values
  OPTIONAL_FRAME,  ///< empty (off) or a tf2 frame id as FRAME
};

/// One row of a parameter table.
struct ParameterSpec {
  const char* name;        ///< ~name, and the HelixRodConfig field of a live parameter
  std::uint32_t level;     ///< ParameterLevel bits (0: read once at start-up)
  double lo, hi;           ///< valid range of a number (both ends closed unless open says otherwise)
  const char* range;       ///< the range as the error message says it (nullptr: no range)
  bool lo_open = false, hi_open = false;
  ParameterRule rule = ParameterRule::NONE;
  bool contains(double v) const {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
};

namespace parameter_tables {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::uint32_t kSampling = kLevelRedraw | kLevelFollower;  // also the follower's sampling rule
constexpr ParameterSpec kNoRange{"", 0, 0.0, 0.0, nullptr};
inline ParameterSpec spec(const char* name, std::uint32_t level, ParameterRule rule = ParameterRule::NONE) {
  ParameterSpec s = kNoRange;
  s.name = name;
  s.level = level;
  s.rule = rule;
  return s;
}
inline ParameterSpec spec(const char* name, std::uint32_t level, double lo, double hi, const char* range,
                          bool lo_open = false, bool hi_open = false) {
  return ParameterSpec{name, level, lo, hi, range, lo_open, hi_open};
}
}  // namespace parameter_tables

/// The group "rod" (cfg group rod): the material and geometry.
template <class V, class... P>
void rodTable(V&& v, P&... p) {
  using namespace parameter_tables;
  v(spec("youngs_modulus", kLevelRod, ParameterRule::ROD), p.rod.youngs_modulus...);
  v(spec("poisson_ratio", kLevelRod, ParameterRule::ROD), p.rod.poisson_ratio...);
  v(spec("diameter", kLevelRod, ParameterRule::ROD), p.rod.diameter...);
  v(spec("length", kLevelRod, ParameterRule::ROD), p.rod.length...);
  v(spec("density", kLevelNextUse, 0, 1e6, "[0, 1e6] kg/m^3"), p.density...);
}

/// The group "load": what a ~wrench means.
template <class V, class... P>
void loadTable(V&& v, P&... p) {
  v(parameter_tables::spec("boundary", kLevelFollower, ParameterRule::BOUNDARY), p.boundary...);
}

/// The group "sampling": the centerline's samples (the Path, the tube's rings, where sampled checks are made).
template <class V, class... P>
void samplingTable(V&& v, P&... p) {
  using namespace parameter_tables;
  v(spec("adaptive_sampling", kSampling), p.adaptive_sampling...);
  v(spec("samples", kSampling, 2, 100000, "[2, 100000]"), p.samples...);
  v(spec("chord_tolerance", kSampling, 0, 100, "(0, 100] diameters", true), p.chord_tolerance...);
  v(spec("min_samples", kSampling, 2, 100000, "[2, 100000]"), p.min_samples...);
  v(spec("max_samples", kSampling, 2, 100000, "[min_samples, 100000]"), p.max_samples...);
}

/// The group "tube": its cross-section, vertex budget and level of detail (they also bound the Path's samples).
template <class V, class... P>
void tubeTable(V&& v, P&... p) {
  using namespace parameter_tables;
  v(spec("tube_sides", kSampling, 3, 256, "[3, 256]"), p.tube_sides...);
  v(spec("max_tube_vertices", kSampling, 18, 10000000, "[18, 10000000]"), p.max_tube_vertices...);
  v(spec("lod_pixels", kSampling, 0, 100000, "[0, 100000] px"), p.lod_pixels...);
}

/// The group "outputs": what is published, and how often.
template <class V, class... P>
void outputsTable(V&& v, P&... p) {
  using namespace parameter_tables;
  v(spec("publish_tube", kLevelRedraw), p.publish_tube...);
  v(spec("publish_centerline", kLevelRedraw), p.publish_centerline...);
  v(spec("publish_tf", kLevelTf | kLevelTfTimer), p.publish_tf...);
  v(spec("publish_labels", kLevelRedraw), p.publish_labels...);
  v(spec("publish_branches", kLevelRedraw | kLevelFollower), p.publish_branches...);
  v(spec("display_rate", kLevelNextUse, 0, 1000, "[0, 1000] Hz"), p.display_rate...);
  v(spec("tf_rate", kLevelTfTimer, 0, 1000, "[0, 1000] Hz"), p.tf_rate...);
}

/// The group "tolerances": the follower's rules and the tf wait.
template <class V, class... P>
void tolerancesTable(V&& v, P&... p) {
  using namespace parameter_tables;
  v(spec("change_tolerance", kLevelFollower, 0, kInf, "[0, inf) m", false, true), p.change_tolerance...);
  v(spec("compute_stability", kLevelFollower), p.compute_stability...);
  v(spec("prefer_stable", kLevelFollower), p.prefer_stable...);
  v(spec("follow_branch", kLevelFollower), p.follow_branch...);
  v(spec("branch_jump", kLevelFollower, 0, 3.14159265358979323846, "(0, pi] rad", true), p.branch_jump...);
  v(spec("search_budget", kLevelFollower, kMinSearchBudget, kMaxSearchBudget, "[0.25, 16]"), p.search_budget...);
  v(spec("tf_timeout", kLevelNextUse, 0, 10, "[0, 10] s"), p.tf_timeout...);
}

/// The group "frames": the tf child frames the node broadcasts.
template <class V, class... P>
void framesTable(V&& v, P&... p) {
  v(parameter_tables::spec("tip_frame", kLevelTf, ParameterRule::FRAME), p.tip_frame...);
  v(parameter_tables::spec("axis_frame", kLevelTf, ParameterRule::FRAME), p.axis_frame...);
}

/// The group "grip": following a gripper frame in tf.
template <class V, class... P>
void gripTable(V&& v, P&... p) {
  using namespace parameter_tables;
  v(spec("grip_frame", kLevelGrip, ParameterRule::OPTIONAL_FRAME), p.grip_frame...);
  v(spec("follow_rate", kLevelGrip, 0, 1000, "(0, 1000] Hz", true), p.follow_rate...);
}

/// Read once at start-up (not live): the base frame, the tube's colour, the initial load.
template <class V, class... P>
void startupTable(V&& v, P&... p) {
  using namespace parameter_tables;
  v(spec("base_frame", 0, ParameterRule::FRAME), p.base_frame...);
  v(spec("tube_color", 0, ParameterRule::RGBA), p.tube_color...);
  v(spec("initial_force", 0, ParameterRule::VECTOR3), p.initial_force...);
  v(spec("initial_torque", 0, ParameterRule::VECTOR3), p.initial_torque...);
}

/// Every table in turn: v(const ParameterSpec&, field&...) for each parameter, with that field of each of @p p
/// (NodeParameters, const or not: one for reading or validating, two for comparing).
template <class V, class... P>
void forEachParameter(V&& v, P&... p) {
  rodTable(v, p...);
  loadTable(v, p...);
  samplingTable(v, p...);
  tubeTable(v, p...);
  outputsTable(v, p...);
  tolerancesTable(v, p...);
  framesTable(v, p...);
  gripTable(v, p...);
  startupTable(v, p...);
}

/// Empty if every field of @p p is valid, else the first invalid one with its value and valid range.
std::string validateParameters(const NodeParameters& p);

/// The OR of the levels of the parameters whose values differ between @p a and @p b.
std::uint32_t changedLevels(const NodeParameters& a, const NodeParameters& b);

/// The scene options of @p p for a rod of @p diameter [m] (chord tolerance and tube radius in metres).
SceneOptions sceneOptions(const NodeParameters& p, double diameter);

/// The follower's rules of @p p (its rod's diameter for the sampling rule).
FollowerOptions followerOptions(const NodeParameters& p);

/// True when the scene of @p p holds a clamped rod from the start (boundary "clamped", or a grip_frame): the node
/// then builds the search's atlas (clamped_search.h) at start-up, in the background, so that its first clamped
/// answer does not pay for it. A free-boundary scene builds it on its first clamped question (~tip_pose, ~solve).
bool wantsClampedSearch(const NodeParameters& p);

}  // namespace helix_rod::core
