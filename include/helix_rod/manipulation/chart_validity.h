/**
 * @file chart_validity.h
 * @brief The held rod's equilibria as points of the base-wrench chart, and what makes one usable for a gripper
 * motion: the validity of a chart point (stable with a margin, strain, self-contact, tip box) and of a straight
 * chart segment (no conjugate-point crossing between its checks). ROS-free and OMPL-free (Eigen + GSL); the
 * planner (planner.h) wraps it for OMPL. Method and argument: docs/manipulation.md.
 *
 * ## The chart
 * Bretl & McCarthy (IJRR 2014): the equilibria of a rod held at both ends are one smooth 6-manifold charted by the
 * base wrench a = (n, m(0)); clamped.h evaluates the rod of a base wrench in closed form (clampedRod). Here a chart
 * point is the scaled base wrench x = (n L^2/A, m(0) L/A) (dimensionless; the same x means the same shape, in units
 * of L, for a micro wire and a steel bar of the same Poisson ratio). The tip pose T(x) is the gripper pose.
 *
 * ## Stability along a segment
 * An equilibrium is stable iff J(s) = d(pose at s)/d(base wrench) is nonsingular on (0, L] (no conjugate point;
 * stability.h). Along a continuous path of equilibria the number of conjugate points in (0, L) changes only when
 * one passes through s = L (they move continuously and none is born inside: the Morse index theorem), i.e. where
 * the chart's tip Jacobian J(L) = dT/dx is singular. So from a stable point, a straight chart segment stays stable
 * as long as det dT/dx does not vanish on it. checkSegment tracks det dT/dx along the segment in sub-steps whose
 * quadratic model (the two ends and the midpoint) keeps its sign and stays away from zero (docs/manipulation.md §3),
 * and runs the full verdict (margin >= min_margin, self-contact) at checkpoints no more than one pose step apart;
 * these checkpoints are the waypoints of the gripper path.
 */
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <limits>
#include <string>
#include <vector>

#include "helix_rod/equilibria/clamped.h"
#include "helix_rod/equilibria/general.h"
#include "helix_rod/material.h"
#include "helix_rod/stability/stability.h"

namespace helix_rod::core {

/// A point of the base-wrench chart: (n L^2/A, m(0) L/A), base-frame components (dimensionless).
using ChartPoint = Eigen::Matrix<double, 6, 1>;
/// The chart's tip Jacobian dT/dx: rows (dr(L)/L, spatial rotation vector of the tip frame [rad]), columns x.
using ChartJacobian = Eigen::Matrix<double, 6, 6>;

/// The chart point of base wrench (@p base_force [N], @p base_moment [N m]) on @p rod.
ChartPoint chartPoint(const Rod& rod, const Vec3& base_force, const Vec3& base_moment);
/// The chart point of a clamped equilibrium (its base wrench).
ChartPoint chartPoint(const Rod& rod, const ClampedEquilibrium& e);
/// The clamped rod of chart point @p x (clampedRod of the unscaled base wrench).
ClampedRod chartRod(const Rod& rod, const ChartPoint& x);

/// The largest step between successive gripper poses: position [fraction of L] and rotation [rad].
struct PoseStep {
  double position = 0.05;  ///< |r_i+1 - r_i| <= position * L
  double rotation = 0.1;   ///< rotation angle between the tip frames [rad]
};

/// max(|r_b - r_a| / (step.position L), angle(q_a, q_b) / step.rotation): <= 1 means within one pose step.
double poseStepRatio(const Pose& a, const Pose& b, double length, const PoseStep& step);

/// Rotation angle between two frames [rad], stable for tiny angles.
double poseRotationAngle(const Quat& a, const Quat& b);

/// What a held equilibrium must satisfy to be part of a safe gripper motion.
struct HeldRodLimits {
  double min_margin = 1e-3;  ///< stability margin >= this (> 0: strictly stable with room; stability.h margin)
  double max_strain = std::numeric_limits<double>::infinity();  ///< bending strain kappa_max d / 2 <= this
  bool allow_self_contact = false;  ///< false: a self-contact (heldSelfContact) makes the equilibrium unusable
  bool use_box = false;             ///< the tip must lie in [box_min, box_max] (base frame) [m]
  Vec3 box_min = Vec3::Zero();
  Vec3 box_max = Vec3::Zero();
};

/**
 * @brief Self-contact of a clamped rod of diameter @p diameter, conservative: parts at least pi d/2 apart along the
 * rod count as touching when their centre lines come closer than d + h, h = L / ceil(2 L/d) <= d/2 the fine sample
 * spacing (at most 4000 samples): every point is within h/2 of a fine sample, so a true gap below d is never
 * missed; a gap between d and d + h may be reported. Not every pair is sampled: the rod is cut into 32 chunks of
 * arc length H, each within H/2 of its centre; a pair of chunks is skipped when their centres are farther apart
 * than d + h + H, or when Schur's comparison (chord >= (2/kappa) sin(kappa D/2) for an arc D <= pi/kappa, kappa the
 * largest curvature) keeps them apart; the others are compared sample by sample. A rod whose tangent turns by at
 * most 0.6 rad in all (kappa L <= 0.6) is not sampled. contact also when kappa d > 2 (folded). distance: the
 * smallest distance among the compared samples and chunk centres (an estimate, 0 when none was compared).
 */
SelfContact heldSelfContact(const ClampedRod& c, double diameter);

/// The both-ends stability verdict of an equilibrium (what validity uses).
using VerdictFunction = std::function<StabilityVerdict(const Rod&, const ClampedEquilibrium&)>;
/// Today's verdict: clampedStability(rod, e, BOTH_CLAMPED) with the default options (horizon 2 L). Issue 17's
/// faster verdict drops in through HeldRodChecker's constructor.
StabilityVerdict bothEndsVerdict(const Rod& rod, const ClampedEquilibrium& e);

/// The chart's tip Jacobian at a chart point; false if the chart is not valid there.
using TipJacobianFunction = std::function<bool(const Rod&, const ChartPoint&, ChartJacobian*)>;
/// Today's Jacobian: central differences of the closed-form tip pose (step 1e-5 max(1, |x|); 12 chart
/// evaluations, error ~1e-10). Issue 17's exact chart derivative drops in through HeldRodChecker's constructor.
bool tipJacobian(const Rod& rod, const ChartPoint& x, ChartJacobian* J);

/// Why a chart point or segment is not usable.
enum class ChartFailure : std::uint8_t {
  NONE = 0,
  INVALID_CHART,    ///< the chart cannot evaluate it (out of range, non-finite)
  OUTSIDE_BOX,      ///< the tip is outside the box
  STRAIN,           ///< bending strain above max_strain
  SELF_CONTACT,     ///< the rod touches itself
  UNSTABLE,         ///< the verdict is UNSTABLE (a conjugate point in (0, L])
  LOW_MARGIN,       ///< stable, but margin below min_margin
  NO_VERDICT,       ///< the verdict is UNKNOWN
  CONJUGATE_POINT,  ///< on a segment: det dT/dx reaches 0 (a conjugate point reaches the tip) or cannot be tracked
};
const char* toString(ChartFailure f);

/// The validity of one chart point: the checks run in order (box, strain, self-contact, verdict) up to the first
/// that fails; the later fields keep their defaults.
struct ChartCheck {
  bool valid = false;
  ChartFailure failure = ChartFailure::INVALID_CHART;
  ChartPoint x = ChartPoint::Zero();
  ClampedEquilibrium equilibrium;  ///< the rod of x at its ends (clampedEquilibrium)
  StabilityVerdict verdict;        ///< computed only when box, strain and self-contact pass
  double strain = 0.0;             ///< bending strain kappa_max d / 2
  SelfContact contact;             ///< computed only when box and strain pass
  /// One line: what failed and by how much (or "valid, margin ...").
  std::string describe(const HeldRodLimits& limits) const;
};

/// Settings of the segment check (docs/manipulation.md §3).
struct SegmentOptions {
  PoseStep pose_step;          ///< checkpoints (full checks, gripper waypoints) at most one pose step apart
  double theta = 0.25;         ///< sub-step: |midpoint - chord midpoint| of det dT/dx <= theta min |det| at the ends
  double max_chart_step = 1.0; ///< longest sub-step in chart units
  double min_chart_step = 1e-9;  ///< below this the sub-step gives up: CONJUGATE_POINT
  /// Chart points with |x| <= safe_radius are all stable with margin 1 (the capped maximum; tested in
  /// test_manipulation_chart.cpp); inside it det dT/dx is not tracked (it vanishes at x = 0, the straight rod at
  /// distance L, whose axial force is indeterminate).
  double safe_radius = 1.0;
};

/// What a caller of checkSegment needs.
struct SegmentRequest {
  bool keep_checkpoints = false;  ///< return every checkpoint's ChartCheck (the gripper path's equilibria)
  bool end_known_valid = false;   ///< b was checked valid already (a tree node): its full check is skipped
  bool need_last_valid = true;    ///< false: an invalid b ends the check at once (fraction then 0)
};

/// The answer of checkSegment.
struct SegmentCheck {
  bool valid = false;
  ChartFailure failure = ChartFailure::NONE;
  double fraction = 0.0;  ///< the last valid checkpoint along a -> b (0: a; 1: b when valid)
  std::string message;    ///< why not (empty when valid)
  std::vector<ChartCheck> checkpoints;  ///< (keep_checkpoints) every checkpoint after a, b last when valid
  int substeps = 0;       ///< accepted sub-steps
  int rejected = 0;       ///< halved sub-steps
};

/// What the checks cost (counted by HeldRodChecker; seconds of wall time).
struct CheckCounters {
  long states = 0;      ///< check() calls (also the checkpoints of segments)
  long verdicts = 0;    ///< stability verdicts run
  long jacobians = 0;   ///< tip Jacobians (two per sub-step attempt)
  long segments = 0;    ///< checkSegment() calls
  long cache_hits = 0;  ///< check() calls answered from the cache (not in states)
  double verdict_seconds = 0.0;
  double jacobian_seconds = 0.0;
  double state_seconds = 0.0;    ///< all of check(), verdicts included
  double segment_seconds = 0.0;  ///< all of checkSegment(), its checkpoints included
};

/**
 * @brief The validity of held equilibria for a gripper motion: points and straight segments of the chart.
 * Not thread-safe (it counts its work).
 */
class HeldRodChecker {
 public:
  /// @p verdict, @p jacobian: empty = bothEndsVerdict, tipJacobian.
  HeldRodChecker(const core::RodParameters& rod, const HeldRodLimits& limits, VerdictFunction verdict = {},
                 TipJacobianFunction jacobian = {}, const SegmentOptions& segment = SegmentOptions());

  const core::RodParameters& parameters() const { return params_; }
  const Rod& rod() const { return rod_; }
  const HeldRodLimits& limits() const { return limits_; }
  const SegmentOptions& segmentOptions() const { return seg_; }

  /// Box, strain, self-contact, verdict (margin >= min_margin), in that order, up to the first failure.
  ChartCheck check(const ChartPoint& x) const;

  /**
   * @brief The straight chart segment from @p a (assumed valid: a tree node, the start) to @p b, in three passes:
   * (1) the gripper's samples, the tip moving at most half a pose step between them, box and strain at each;
   * (2) det dT/dx tracked in sub-steps (outside the safe ball) up to the first failure of (1); (3) check() at
   * checkpoints at most one pose step apart (and at b) up to the first failure. b is checked first (unless known
   * valid): most random extensions fail there. Invalid: the earliest failure and the last valid checkpoint.
   */
  SegmentCheck checkSegment(const ChartPoint& a, const ChartPoint& b,
                            const SegmentRequest& request = SegmentRequest()) const;

  const CheckCounters& counters() const { return counters_; }
  void resetCounters() { counters_ = CheckCounters(); }

  /// Remember every check() by its exact chart point (a plan re-walks the segments it found: their checkpoints
  /// are the same points). Off by default; clearCache() frees it.
  void setCaching(bool on) { caching_ = on; }
  void clearCache() { cache_.clear(); }

 private:
  bool cheapChecks(const ClampedRod& c, Pose* tip, double* strain, ChartFailure* failure) const;
  bool detAt(const ChartPoint& x, double* det) const;
  /// Pass (2) of checkSegment from t = 0 to @p t_end: returns the fraction where det dT/dx could not be followed
  /// (failure and message in @p out), or 2 when it was followed to t_end.
  double detWalk(const ChartPoint& a, const ChartPoint& b, double D, double t_end, SegmentCheck* out) const;

  core::RodParameters params_;
  Rod rod_;
  HeldRodLimits limits_;
  VerdictFunction verdict_;
  TipJacobianFunction jacobian_;
  SegmentOptions seg_;
  mutable CheckCounters counters_;
  bool caching_ = false;
  mutable std::map<std::array<double, 6>, ChartCheck> cache_;
};

}  // namespace helix_rod::core
