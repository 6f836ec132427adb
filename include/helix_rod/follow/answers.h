/**
 * @file answers.h
 * @brief One-shot answers: an equilibrium question asked without history. The node's ~solve service answers with
 *        these, and the follower (rod_follower.h) asks the same functions for a first load, so that the topic and
 *        the service cannot disagree. ROS-free.
 *
 * The rules (README "Which branch", "Stability"): a helix load takes the stable-first rule (freshBranch) when
 * stable equilibria are preferred, else the energy rule (selectBranch); a clamped load is settled (settleOrLabel:
 * the quasi-static path's end, snapping when the continued equilibrium is unstable or at a fold), or only
 * labelled with its verdict.
 */
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "helix_rod/equilibria/clamped.h"
#include "helix_rod/equilibria/elliptic.h"
#include "helix_rod/equilibria/helix.h"
#include "helix_rod/follow/report.h"
#include "helix_rod/geometry/drawable.h"
#include "helix_rod/geometry/scene.h"
#include "helix_rod/stability/clamped_stability.h"

namespace helix_rod::core {

/// What every answer is asked with: the verdicts and the sampling rule (the node's parameters).
struct RuleOptions {
  /// The stability verdict of every answer; false: STABILITY_UNKNOWN, the energy rule, no snap.
  bool compute_stability = true;
  /// With compute_stability: the stable-first rule and the snap; false: verdicts are labels only.
  bool prefer_stable = true;
  /// The Path's sampling rule (pathSamples), also where a sampled configuration's self-contact and tension are
  /// checked; chord_tolerance and radius in metres (for the rod's diameter).
  SceneOptions sampling;
  /// The budget of the clamped search (the settle's and the snap's fallback, the service's find_others).
  ClampedSearchOptions search;
  bool prefers() const { return compute_stability && prefer_stable; }
};

/**
 * @brief The branch of @p sol a load without history takes: with opt.prefers(), the stable-first rule
 * (selectStableBranch over every branch's verdict, computed into @p verdicts); else the energy rule
 * (selectBranch, @p verdicts untouched). -1 when sol has no branches.
 */
int freshBranch(const Rod& rod, const Solution& sol, const RuleOptions& opt, std::vector<StabilityVerdict>* verdicts);

/// The service's answer to a helix load (WRENCH, AXIAL).
struct HelixAnswer {
  std::vector<RodReport> branches;  ///< every branch, ascending beta, each with its verdict (compute_stability)
  int selected = -1;                ///< freshBranch
};

/// Every branch of @p sol (ok) reported for a rod of diameter @p diameter, with @p method and @p iterations.
HelixAnswer answerHelix(const Rod& rod, const Solution& sol, double diameter, const std::string& method,
                        int iterations, const RuleOptions& opt);

/// The answer to the paper's constants (CONSTANTS, ~constants).
struct ConstantsAnswer {
  bool ok = false;
  std::string message;         ///< "ok", "ok: the constants are a helix", or why not
  EllipticConfiguration configuration;
  RodReport report;            ///< with solve_time and (compute_stability) the verdict (ellipticStability)
};

/**
 * @brief The general configuration of @p c for a rod of diameter @p diameter: checked (finite, a valid curve),
 * sampled at @p samples (0: the chord rule of its largest curvature, opt.sampling), self-contact on the samples.
 */
ConstantsAnswer answerConstants(const Rod& rod, double diameter, const core::EllipticConstants& c,
                                std::size_t samples, const RuleOptions& opt);

/// The chart's answer (BASE_WRENCH): the equilibrium base wrench (@p n, @p m0) defines, nothing solved (residual
/// and iterations 0); INVALID_INPUT with the reason for a non-finite or out-of-range wrench.
ClampedSolution chartSolution(const Rod& rod, const Vec3& n, const Vec3& m0);

/**
 * @brief Where the rod rests after a clamped solve towards @p target: with opt.prefers() settleClamped (the snap);
 * otherwise, with compute_stability and an equilibrium, its verdict as a label only.
 */
SettledRod settleOrLabel(const Rod& rod, ClampedSolution* sol, const ClampedTarget& target, const RuleOptions& opt,
                         bool was_stable = false);

/// The Path's sample count (pathSamples) of a clamped rod.
std::size_t clampedPathSamples(const ClampedRod& c, const SceneOptions& sampling);

/// The report of clamped equilibrium @p e, sampled by the Path's rule into @p samples (tension, self-contact).
RodReport sampledClampedReport(const ClampedEquilibrium& e, Boundary boundary, double diameter,
                               const SceneOptions& sampling, std::vector<CenterlineSample>* samples);

/// A clamped rod as a drawable shape (its own copy of the chart).
std::shared_ptr<const DrawableShape> clampedShape(const ClampedRod& c, double max_curvature);

/// The service's answer to a clamped question (CLAMPED_WRENCH, CLAMPED_POSE, BASE_WRENCH).
struct ClampedAnswer {
  bool ok = false;        ///< an equilibrium (else NO_EQUILIBRIUM: the path cannot get through)
  std::string message;    ///< the response's message
  /// The selected equilibrium first (with its verdict, snapped), then the one a snap left behind at the target,
  /// then every other one the search found (without the one a snap landed on); index and count set.
  std::vector<RodReport> branches;
  ClampedEquilibrium selected;            ///< when ok
  std::vector<CenterlineSample> samples;  ///< of selected, by the Path's rule
};

/**
 * @brief The clamped answer for @p sol (not INVALID_INPUT), a rod of diameter @p diameter held as @p boundary:
 * settled towards @p target (settleOrLabel; null for the chart, which is only labelled), reported with every other
 * equilibrium of the solution. The message of a failed path says where it stopped (CLAMPED: the load fraction;
 * BOTH_CLAMPED: the tip path).
 */
ClampedAnswer answerClamped(const Rod& rod, double diameter, ClampedSolution sol, Boundary boundary,
                            const ClampedTarget* target, const RuleOptions& opt);

}  // namespace helix_rod::core
