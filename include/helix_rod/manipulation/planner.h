/**
 * @file planner.h
 * @brief Planning a gripper path that never snaps: sampling-based planning (OMPL) in the base-wrench chart of the rod
 * held at both ends (Bretl & McCarthy, IJRR 2014), validity = the both-ends stability test with limits, straight
 * chart segments checked so that no conjugate-point crossing is stepped over (chart_validity.h), the goal set =
 * every equilibrium at the goal pose that the limits accept (goal_set.h), the chart path mapped to a dense gripper
 * path by the closed form and verified by the quasi-static preview (tip_path.h). ROS-free; OMPL stays inside the
 * .cpp (this header does not include it). docs/manipulation.md §4.
 */
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "helix_rod/equilibria/clamped.h"
#include "helix_rod/manipulation/chart_validity.h"
#include "helix_rod/manipulation/tip_path.h"
#include "helix_rod/material.h"
#include "helix_rod/stability/stability.h"

namespace helix_rod::core {

/// The OMPL planner that searches the chart.
enum class ChartPlanner : std::uint8_t { RRT_CONNECT = 0, PRM = 1 };

/// Settings of planTipPath.
struct PlanOptions {
  HeldRodLimits limits;         ///< validity of every equilibrium on the plan (and of the goal)
  double timeout = 5.0;         ///< wall time for the search [s] (direct attempt + OMPL solve)
  ChartPlanner planner = ChartPlanner::RRT_CONNECT;
  std::uint32_t seed = 1;       ///< OMPL's random seed (deterministic plans; see docs/manipulation.md §4)
  /// The chart box searched: |n L^2/A| <= force_bound, |m(0) L/A| <= moment_bound per component; 0 = automatic
  /// (60 and 12, widened to 1.25 times the start's and the goals' components).
  double force_bound = 0.0;
  double moment_bound = 0.0;
  double range = 0.0;           ///< RRTConnect's longest extension in chart units (0: 8)
  double simplify_time = 0.5;   ///< simplification budget [s] (0: none)
  SegmentOptions segment;       ///< the segment check (pose step of the gripper path, sub-steps)
  bool try_direct = true;       ///< first try the straight chart segment from the start to each goal
  int max_refinements = 12;     ///< preview mismatches resolved by inserting chart midpoints, at most this often
                                ///< per OMPL path (a direct segment: at most 2, then the next goal)
  ClampedSearchOptions search;  ///< the goal set's search budget (scaledSearch, clamped.h)
  VerdictFunction verdict;      ///< empty: bothEndsVerdict (a faster verdict drops in here)
  TipJacobianFunction jacobian; ///< empty: tipJacobian (an exact chart derivative drops in here)
  /// The quasi-static check of the gripper path (step 5 of planTipPath) from @p start: empty = previewTipPath(rod,
  /// start, tips, limits), a node with the default rules; a node passes the preview of a copy of its own follower
  /// held at the start (RodFollower::holdAt), so that the plan is checked against what that node will do.
  std::function<PathPreview(const HeldStart& start, const std::vector<Pose>& tips)> preview;
};

/// Why a plan failed.
enum class PlanFailure : std::uint8_t {
  NONE = 0,
  INVALID_INPUT,      ///< invalid rod, goal pose not finite / not a unit quaternion / farther than L
  START_INVALID,      ///< the start violates the limits (its check says how)
  NO_GOAL,            ///< the search found no equilibrium at the goal pose
  NO_VALID_GOAL,      ///< equilibria at the goal, none within the limits (the goals list says why each)
  TIMEOUT,            ///< no path found within the timeout
  NOT_FOLLOWED,       ///< a path was found but the quasi-static preview does not follow it (or it is not safe)
};
const char* toString(PlanFailure f);

/// One equilibrium of the goal set.
struct GoalCandidate {
  ChartCheck check;      ///< its validity under the limits (check.equilibrium, check.verdict)
  double distance = 0.0; ///< chart distance from the start
};

/// The answer of planTipPath.
struct PlanResult {
  bool ok = false;
  PlanFailure failure = PlanFailure::NONE;
  std::string reason;                    ///< why not (or how: "direct", "RRTConnect ...")
  std::vector<GoalCandidate> goals;      ///< every equilibrium found at the goal pose
  int goal_index = -1;                   ///< the one the plan reaches (index into goals)
  bool direct = false;                   ///< the straight chart segment start -> goal was valid (no search)
  std::vector<ChartPoint> chart_path;    ///< the chart vertices after simplification, start first, goal last
  /// The gripper path: successive tip poses within one pose step (options.segment.pose_step), the start pose
  /// first, the goal pose (exactly as requested) last.
  std::vector<Pose> tip_path;
  std::vector<ClampedEquilibrium> equilibria;  ///< the planned equilibrium at each tip pose
  std::vector<StabilityVerdict> verdicts;      ///< and its verdict (every one STABLE with margin >= min_margin)
  PathPreview preview;                   ///< previewTipPath of tip_path from the start: safe when ok
  double max_pose_step = 0.0;            ///< largest poseStepRatio between successive tip poses (<= 1)
  int refinements = 0;                   ///< chart midpoints inserted for the preview to follow
  double search_time = 0.0;              ///< direct attempt + OMPL solve [s]
  double simplify_time = 0.0;            ///< [s]
  double path_time = 0.0;                ///< densification + preview + refinements [s]
  double total_time = 0.0;               ///< everything, the goal set included [s]
  long ompl_states = 0;                  ///< states OMPL asked to check
  CheckCounters counters;                ///< the checks of the whole call
};

/**
 * @brief A gripper path that carries the rod held at both ends from @p start to an equilibrium at tip pose @p goal
 * (base frame, material frame x = d3) without a snap, every equilibrium on it stable with the limits.
 *
 * 1. The goal set: heldEquilibriaAt(goal), each checked; the valid ones are OMPL goal states.
 * 2. With try_direct, the straight chart segment from the start to each valid goal (nearest first), steps 4-5 on
 *    it.
 * 3. Otherwise OMPL (RRTConnect or PRM) in a RealVectorStateSpace of the chart point, validity
 *    HeldRodChecker::check, motions HeldRodChecker::checkSegment, until the timeout; then PathSimplifier
 *    (reduceVertices, shortcutPath) under the same checks.
 * 4. The path's segments again with their checkpoints: the tip poses T(x) of the checkpoints are the gripper path.
 * 5. previewTipPath over it from the start; where the previewed equilibrium is not the planned one, the chart
 *    midpoint is inserted (at most max_refinements times). ok when the preview is safe and follows the plan.
 *    A direct segment whose gripper path is not followed (e.g. from the straight rod, whose first move may take
 *    another buckled shape than the plan's) gives way to the next goal's, then to OMPL.
 */
PlanResult planTipPath(const core::RodParameters& rod, const HeldStart& start, const Pose& goal,
                       const PlanOptions& options = PlanOptions());

}  // namespace helix_rod::core
