/**
 * @file rod_follower.h
 * @brief What the rod is doing: the ROS-free follower that the node feeds with every input (a wrench, an axial
 *        load, the paper's constants, a held tip pose) and that answers with one outcome to publish.
 *
 * It owns the followed equilibrium — a helix branch with its load, a cantilever's equilibrium, a rod held at both
 * ends — and the rules that carry it to the next load (README "Which branch", "Stability"):
 *  - helix loads (a free rod's ~wrench, ~axial_load): continuation from the followed branch (continuation.h,
 *    `follow_branch`, `branch_jump`); a branch lost at a fold or one that became unstable gives way to the stable
 *    branch the rule prefers (the snap); a load without history takes freshBranch's rule (answers.h);
 *  - clamped loads (a ~wrench with boundary clamped, ~tip_pose): the warm continuation from the followed
 *    equilibrium (clamped.h), settled by settleOrLabel (the snap along the critical mode);
 *  - the constants: answerConstants, nothing followed;
 *  - change_tolerance: a load whose shape moves less than it from the published one publishes nothing.
 * Every outcome carries the report (RodConfiguration's fields with the verdict, lost, snapped), the shape to draw,
 * the tf poses, the ghosts (publish_branches) and the warning to log. A failed input leaves the state as it was.
 *
 * Not thread-safe (a value type: copy it to ask "what if" without changing the followed state); the node holds
 * one under its lock.
 */
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "helix_rod/equilibria/clamped.h"
#include "helix_rod/equilibria/elliptic.h"
#include "helix_rod/equilibria/helix.h"
#include "helix_rod/follow/answers.h"
#include "helix_rod/follow/report.h"
#include "helix_rod/geometry/drawable.h"
#include "helix_rod/stability/stability.h"

namespace helix_rod::core {

/// One input, tagged by its kind. Vectors in the base frame.
struct Load {
  enum class Kind : std::uint8_t { NONE, WRENCH, AXIAL, CONSTANTS, TIP_POSE };
  Kind kind = Kind::NONE;
  /// WRENCH: the load on the tip [N], torque about the tip point [N m]: a free rod's helices, or with
  /// FollowerOptions::clamped_wrench a dead load on a rod clamped at its base.
  Vec3 force = Vec3::Zero(), torque = Vec3::Zero();
  double axial_force = 0.0, axial_moment = 0.0, twist_moment = 0.0;  ///< AXIAL [N, N m, N m] (axis +z)
  core::EllipticConstants constants;  ///< CONSTANTS (axis +z)
  Pose tip;                     ///< TIP_POSE: the held tip, material frame (x = d3)

  static Load wrench(const Vec3& force, const Vec3& torque);  ///< a WRENCH
  static Load axial(double axial_force, double axial_moment, double twist_moment);  ///< an AXIAL load
  static Load elliptic(const core::EllipticConstants& constants);  ///< the paper's CONSTANTS
  static Load tipPose(const Pose& tip);  ///< a held TIP_POSE
};

/// The follower's rules (the node's parameters of the same names).
struct FollowerOptions : RuleOptions {
  bool follow_branch = true;     ///< continuation of a helix branch from the previous load
  double branch_jump = 0.5;      ///< [rad] largest beta change of one continuation sub-step
  double change_tolerance = 0.0; ///< [m] a shape that moves less republishes nothing (0: off)
  bool ghosts = false;           ///< the other equilibria of the load as ghosts (publish_branches)
  bool clamped_wrench = false;   ///< a WRENCH is a dead load on a cantilever (boundary "clamped")
};

/// Another equilibrium of the load, drawn as a ghost: its shape and whether it is stable.
struct Ghost {
  std::shared_ptr<const DrawableShape> shape;
  bool stable = false;
};

/// What one input gives.
struct FollowOutcome {
  bool ok = false;          ///< false: rejected (error says why), the state is as before
  std::string error;
  /// When rejected: INVALID_INPUT (bad input: NaN, a tip pose the rod cannot reach) or NO_EQUILIBRIUM (the path
  /// reaches a fold and nothing stable was found to snap to).
  Status error_status = Status::INVALID_INPUT;
  /// Rejected because the held tip is at least L from the base (farther, or at full reach with a turned frame):
  /// the gripper has pulled the rod taut.
  bool taut = false;
  bool unchanged = false;   ///< ok, but the shape moved less than change_tolerance: publish nothing
  RodReport report;         ///< the configuration: verdict, branch_lost, snapped, the note in message
  bool helix = false;       ///< a helix branch (then `branch`; shape is null and made when drawn: drawable())
  HelixBranch branch;
  std::shared_ptr<const DrawableShape> shape;  ///< what to draw (not a helix)
  /// The clamped equilibrium (a cantilever's or a rod held at both ends, per report.boundary); null otherwise.
  std::shared_ptr<const ClampedEquilibrium> clamped;
  /// Clamped loads: the snap rule's answer (the verdict, snapped, the equilibrium left behind and its verdict).
  SettledRod settled;
  Pose tip;                 ///< the tip frame (tf tip_frame)
  Pose axis;                ///< the axis frame (tf axis_frame, frames.h)
  std::vector<Ghost> ghosts;
  std::string warning;      ///< to log (a snap, a fold), empty if none
  bool warning_throttled = false;  ///< a repeated condition (log it at most once a second)
  /// The shape to draw: `shape`, or for a helix a new HelixShape of `branch`.
  std::shared_ptr<const DrawableShape> drawable() const;
};

/// The followed state and its rules (see the file comment).
class RodFollower {
 public:
  explicit RodFollower(const core::RodParameters& rod = core::RodParameters(),
                       const FollowerOptions& opt = FollowerOptions());

  /// The outcome of @p load, continued from the followed state (which it then becomes, unless rejected or
  /// unchanged).
  FollowOutcome follow(const Load& load);

  /**
   * @brief New rod and rules. When they change what the last load gives (a new rod, the wrench's boundary switched
   * while a wrench is followed, the verdict or ghost switches), the last load is solved again afresh (a clamped
   * load from the unloaded rod, a held tip from the straight rod); @p resolved says so and the outcome is to be
   * published. If it has no equilibrium on the new settings, or @p rod is invalid, nothing changes (ok false, error
   * says why). The followed clamped
   * equilibria of the old rod (the cantilever's also of the old boundary) are dropped unless just re-solved.
   */
  FollowOutcome reconfigure(const core::RodParameters& rod, const FollowerOptions& opt, bool* resolved);

  /**
   * @brief The rod held at both ends in @p e (an equilibrium of this rod, e.g. a plan's start), as if it had just
   * been published with verdict @p s: the next tip pose continues from it. The helix and the cantilever followed
   * stay as they were. Ignored (false) when @p e is not an equilibrium.
   */
  bool holdAt(const ClampedEquilibrium& e, Stability s);

  const Load& lastLoad() const { return last_load_; }  ///< the last accepted load (NONE before the first)
  const Rod& rod() const { return rod_; }
  const core::RodParameters& rodParameters() const { return params_; }
  const FollowerOptions& options() const { return opt_; }
  /// The published equilibrium's stability (UNKNOWN when not computed or none).
  Stability stability() const { return stability_; }
  /// The followed helix branch, or null (the last outcome was not a helix).
  const HelixBranch* helixBranch() const { return have_branch_ ? &branch_ : nullptr; }
  /// The followed cantilever (boundary clamped) and the followed rod held at both ends; null: start afresh.
  const std::shared_ptr<const ClampedEquilibrium>& cantilever() const { return cantilever_; }
  const std::shared_ptr<const ClampedEquilibrium>& heldRod() const { return held_; }

 private:
  struct HelixChoice;
  FollowOutcome solve(const Load& load, bool fresh);   ///< answer(), then the state follows it
  FollowOutcome answer(const Load& load, bool fresh);  ///< the outcome of @p load from the followed state
  FollowOutcome helixOutcome(const Solution& sol, const Load& load, bool fresh);
  bool chooseHelix(const Solution& sol, const Load& load, bool fresh, HelixChoice* c) const;
  void snapHelix(const Solution& sol, HelixChoice* c) const;
  void fillHelix(const Solution& sol, HelixChoice& c, FollowOutcome* out) const;
  FollowOutcome clampedWrenchOutcome(const Load& load, bool fresh);
  FollowOutcome tipPoseOutcome(const Load& load, bool fresh);
  FollowOutcome clampedOutcome(ClampedSolution sol, Boundary boundary, const std::string& what, bool fresh,
                               const Load& load) const;
  FollowOutcome constantsOutcome(const core::EllipticConstants& c) const;
  bool belowTolerance(const HelixBranch& b, bool fresh) const;
  void commit(const FollowOutcome& o, const Load& load);

  core::RodParameters params_;
  Rod rod_;
  FollowerOptions opt_;
  Load last_load_;
  Stability stability_ = Stability::UNKNOWN;
  bool have_branch_ = false;  ///< branch_ is a helix that can be followed
  HelixBranch branch_;
  Vec3 force_ = Vec3::Zero(), torque_ = Vec3::Zero();  ///< the load of branch_
  std::shared_ptr<const ClampedEquilibrium> cantilever_, held_;
  std::shared_ptr<const ClampedEquilibrium> published_clamped_;  ///< the last outcome's, if clamped
};

}  // namespace helix_rod::core
