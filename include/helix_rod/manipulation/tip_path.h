/**
 * @file tip_path.h
 * @brief Previewing a gripper path: the equilibria a quasi-static rod held at both ends passes through when its
 * tip is carried through a list of poses, each one handled by a copy of the node's own follower (RodFollower, as
 * for a ~tip_pose message or a grip_frame pose: continuation from the last held equilibrium, then the snap rule),
 * so that the preview and the node cannot disagree; with every snap, the largest bending strain, self-contact and
 * a `safe` verdict. ROS-free and OMPL-free. docs/manipulation.md §1.
 */
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "helix_rod/equilibria/clamped.h"
#include "helix_rod/equilibria/general.h"
#include "helix_rod/follow/rod_follower.h"
#include "helix_rod/manipulation/chart_validity.h"
#include "helix_rod/material.h"
#include "helix_rod/stability/clamped_stability.h"

namespace helix_rod::core {

/// Where a held rod starts: the straight rod (tip at (L, 0, 0), identity) or a held equilibrium.
struct HeldStart {
  bool straight = true;
  ClampedEquilibrium equilibrium;  ///< used when !straight: an equilibrium held at both ends
  /// The start's stability as the node last published it (the snap rule's wording only); UNKNOWN: computed here.
  Stability stability = Stability::UNKNOWN;

  static HeldStart straightRod() { return HeldStart(); }
  static HeldStart held(const ClampedEquilibrium& e, Stability s = Stability::UNKNOWN) {
    HeldStart h;
    h.straight = false;
    h.equilibrium = e;
    h.stability = s;
    return h;
  }
};

/// The tip pose of a start (the straight rod: (L, 0, 0), identity).
Pose startTipPose(const Rod& rod, const HeldStart& start);

/**
 * @brief The follower a node with the default parameters (params/node_parameters.h) and rod @p rod holds after
 * @p start: fresh for the straight rod (its first tip pose is solved from the straight rod), else holding
 * start.equilibrium (RodFollower::holdAt; an UNKNOWN start.stability is computed, BOTH_CLAMPED).
 */
RodFollower heldFollower(const core::RodParameters& rod, const HeldStart& start);

/// One pose of a previewed path.
struct PreviewedPose {
  Pose tip;                        ///< the requested tip pose (base frame, material frame x = d3)
  bool ok = false;                 ///< an equilibrium at this pose (false: the rod stays where it was)
  Status status = Status::INVALID_INPUT;
  std::string message;
  ClampedEquilibrium equilibrium;  ///< where the rod rests after this pose (the previous one when !ok)
  StabilityVerdict verdict;        ///< its both-ends verdict
  double strain = 0.0;             ///< its bending strain kappa_max d / 2
  SelfContact contact;             ///< heldSelfContact
  bool snapped = false;            ///< the rod snapped on the way to this pose
  /// The shape moved less than the follower's change_tolerance: the node publishes nothing, the rod stays.
  bool unchanged = false;
  /// What the node publishes for this pose (the follower's report: RodConfiguration's fields, with the verdict);
  /// when the rod stays (!ok, unchanged), the report of where it stays, with this pose's status and message.
  RodReport report;
};

/// A snap on the previewed path.
struct SnapEvent {
  std::size_t index = 0;            ///< the pose whose move made the rod snap
  ClampedEquilibrium from;          ///< the equilibrium left behind (unstable, or the last one before a fold)
  StabilityVerdict from_verdict;
  bool from_at_target = false;      ///< from is an equilibrium at pose `index` (false: at the fold, on the way)
  ClampedEquilibrium to;            ///< where the rod rests at pose `index`
  StabilityVerdict to_verdict;
  /// Elastic energy released [J]: E(from) - E(the stable equilibrium it snaps to, at from's pose). When from is at
  /// the target that is E(from) - E(to). When the snap happened at a fold on the way (!from_at_target), the stable
  /// equilibrium at the fold's pose is found as settleClamped finds it (snapClamped along the critical mode), else
  /// `to` is continued back to the fold's pose; when both fail, E(from) - E(to) at their own poses and same_pose is
  /// false.
  double energy_released = 0.0;
  bool same_pose = true;
  std::string note;                 ///< settleClamped's note
};

/// The preview of a path of tip poses.
struct PathPreview {
  std::vector<PreviewedPose> poses;  ///< one per requested pose, in order
  std::vector<SnapEvent> snaps;
  double max_strain = 0.0;           ///< over the poses
  bool self_contact = false;         ///< at some pose
  double min_margin = 0.0;           ///< over the poses with an equilibrium
  /// No snap, an equilibrium at every pose, every one STABLE with margin >= limits.min_margin, no self-contact
  /// (unless allowed), strain <= limits.max_strain. The limits' box is the planner's and not part of it.
  bool safe = false;
  int first_unsafe = -1;             ///< the first pose that breaks it (-1: safe)
  std::string reason;                ///< why not safe (empty when safe)
  double time = 0.0;                 ///< wall time [s]
};

/**
 * @brief What a node holding @p follower does when its held tip is carried through @p tips (base frame): each pose
 * fed to this copy of the follower in turn (RodFollower::follow of a TIP_POSE load, its rules and options as they
 * are: the continuation from the held equilibrium, the snap rule, change_tolerance), so the answer is the node's
 * by construction. The rod starts where the follower holds it (heldRod(); none: the straight rod, and the first
 * pose is solved from it, as a node's first ~tip_pose). Every snap is reported (index, from, to, energy released).
 * A pose the follower refuses (INVALID_INPUT, e.g. farther than L, or a fold with nothing stable to snap to)
 * leaves the rod where it was; a pose whose shape moves less than change_tolerance too (the node publishes
 * nothing). The verdicts are the follower's (UNKNOWN with compute_stability false: then nothing is safe).
 */
PathPreview previewTipPath(RodFollower follower, const std::vector<Pose>& tips,
                           const HeldRodLimits& limits = HeldRodLimits());

/**
 * @brief The same for a node with the default parameters and rod @p rod, from @p start (heldFollower). @p rod is
 * validated (an invalid one gives an empty, unsafe preview with the reason).
 */
PathPreview previewTipPath(const core::RodParameters& rod, const HeldStart& start, const std::vector<Pose>& tips,
                           const HeldRodLimits& limits = HeldRodLimits());

}  // namespace helix_rod::core
