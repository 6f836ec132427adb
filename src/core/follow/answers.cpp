#include "helix_rod/follow/answers.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "helix_rod/equilibria/general.h"
#include "helix_rod/stability/elliptic_stability.h"
#include "helix_rod/util.h"

namespace helix_rod::core {

int freshBranch(const Rod& rod, const Solution& sol, const RuleOptions& opt, std::vector<StabilityVerdict>* verdicts) {
  if (!opt.prefers()) return selectBranch(sol, nullptr);
  if (verdicts->empty()) branchStabilities(rod, sol, verdicts);
  return selectStableBranch(sol, *verdicts);  // stable tension branch of lowest energy, then any stable, then energy
}

HelixAnswer answerHelix(const Rod& rod, const Solution& sol, double diameter, const std::string& method,
                        int iterations, const RuleOptions& opt) {
  // Without continuation the rule prefers stable equilibria (each branch read as held at its base and tip poses).
  HelixAnswer out;
  std::vector<StabilityVerdict> verdicts;
  out.selected = freshBranch(rod, sol, opt, &verdicts);
  if (opt.compute_stability && verdicts.empty()) branchStabilities(rod, sol, &verdicts);
  out.branches.reserve(sol.branches.size());
  for (std::size_t i = 0; i < sol.branches.size(); ++i) {
    RodReport r = helixReport(sol.branches[i], diameter);
    if (opt.compute_stability) applyVerdict(verdicts[i], &r);
    r.branch_index = static_cast<int>(i);
    r.branch_count = static_cast<int>(sol.branches.size());
    r.solve_time = sol.solve_time;
    r.message = sol.message;
    r.method = method;
    r.iterations = iterations;
    out.branches.push_back(std::move(r));
  }
  return out;
}

ConstantsAnswer answerConstants(const Rod& rod, double diameter, const core::EllipticConstants& c,
                                std::size_t samples, const RuleOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  ConstantsAnswer out;
  if (!std::isfinite(c.a) || !std::isfinite(c.l) || !std::isfinite(c.m) || !std::isfinite(c.p)) {
    out.message = "constants contain NaN or Inf";
    return out;
  }
  const EllipticCurve curve = prepareElliptic(rod.stiffness, c);
  if (!curve.ok) {
    out.message = "invalid constants: " + curve.message;
    return out;
  }
  const double kappa = maxCurvature(curve);
  const SceneOptions& o = opt.sampling;
  if (samples == 0)
    samples = o.adaptive ? adaptiveSampleCount(kappa, rod.length, o.chord_tolerance, o.min_samples, o.max_samples)
                         : o.fixed_samples;
  out.configuration = solveConstants(rod.stiffness, rod.length, c, samples);
  const EllipticConfiguration& cf = out.configuration;
  if (!cf.ok) {
    out.message = "invalid constants: " + cf.message;
    return out;
  }
  const double solve_time = secondsSince(t0);
  // Self-contact on the sampled curve; between samples it can be off by at most their spacing.
  const SelfContact contact = sampledSelfContact(cf.s, cf.position, diameter, kappa);
  out.report = ellipticReport(cf, diameter, contact);
  out.report.solve_time = solve_time;
  if (opt.compute_stability) applyVerdict(ellipticStability(rod, cf.curve), &out.report);
  out.ok = true;
  out.message = curve.is_helix ? "ok: the constants are a helix" : "ok";
  return out;
}

ClampedSolution chartSolution(const Rod& rod, const Vec3& n, const Vec3& m0) {
  ClampedSolution sol;
  if (!n.allFinite() || !m0.allFinite()) {
    sol.message = "base wrench contains NaN or Inf";
    return sol;  // INVALID_INPUT
  }
  const auto t0 = std::chrono::steady_clock::now();
  const ClampedRod c = clampedRod(rod, n, m0);
  if (!c.ok) {
    sol.message = "base wrench: " + c.message;
    return sol;
  }
  // The chart at its ends: m(L) = m(0) - r(L) x n holds by construction.
  sol.selected = clampedEquilibrium(c);
  sol.selected.message = "the clamped rod of this base wrench (no boundary-value problem solved)";
  sol.status = sol.selected.status;
  sol.message = sol.selected.message;
  sol.solve_time = secondsSince(t0);
  return sol;
}

SettledRod settleOrLabel(const Rod& rod, ClampedSolution* sol, const ClampedTarget& target, const RuleOptions& opt,
                         bool was_stable) {
  SettledRod settled;
  if (opt.prefers())
    settled = settleClamped(rod, sol, target, was_stable, opt.search);
  else if (opt.compute_stability && sol->ok())
    settled.verdict = clampedStability(rod, sol->selected, clampedBoundary(target.held_tip));  // a label only
  return settled;
}

std::size_t clampedPathSamples(const ClampedRod& c, const SceneOptions& sampling) {
  const FunctionShape shape([&c](double s) { return clampedPose(c, s); }, c.rod.length, clampedMaxCurvature(c));
  return pathSamples(shape, sampling);
}

RodReport sampledClampedReport(const ClampedEquilibrium& e, Boundary boundary, double diameter,
                               const SceneOptions& sampling, std::vector<CenterlineSample>* samples) {
  sampleClamped(e.rod, clampedPathSamples(e.rod, sampling), samples);
  return clampedReport(e, boundary, *samples, diameter);
}

std::shared_ptr<const DrawableShape> clampedShape(const ClampedRod& c, double max_curvature) {
  auto rod = std::make_shared<const ClampedRod>(c);
  return std::make_shared<FunctionShape>([rod](double s) { return clampedPose(*rod, s); }, c.rod.length,
                                         max_curvature);
}

namespace {

/// Where a failed path stopped, for the NO_EQUILIBRIUM message.
std::string stopText(const ClampedSolution& sol, Boundary boundary) {
  if (boundary == Boundary::BOTH_CLAMPED) return "the tip cannot be carried from the straight pose to the target: ";
  return "the quasi-static loading from the unloaded rod stops at load fraction lambda = " + num(sol.stopped_at) +
         " of the requested load: ";
}

/// Appends every other equilibrium the search found, without the one a snap landed on (the same base wrench to
/// 1e-6 in scaled units).
void addOthers(const Rod& rod, const ClampedSolution& sol, bool snapped, Boundary boundary, double diameter,
               const RuleOptions& opt, std::vector<RodReport>* out) {
  const double A = rod.stiffness.A, L = rod.length;
  const StabilityBoundary kind = clampedBoundary(boundary == Boundary::BOTH_CLAMPED);
  std::vector<CenterlineSample> samples;
  for (const ClampedEquilibrium& e : sol.others) {
    if (snapped && std::max((e.base_force - sol.selected.base_force).norm() * L * L / A,
                            (e.base_moment - sol.selected.base_moment).norm() * L / A) <= 1e-6)
      continue;
    RodReport r = sampledClampedReport(e, boundary, diameter, opt.sampling, &samples);
    r.solve_time = sol.solve_time;
    if (opt.compute_stability) applyVerdict(clampedStability(rod, e, kind), &r);
    out->push_back(std::move(r));
  }
}

}  // namespace

ClampedAnswer answerClamped(const Rod& rod, double diameter, ClampedSolution sol, Boundary boundary,
                            const ClampedTarget* target, const RuleOptions& opt) {
  ClampedAnswer out;
  const bool stab = opt.compute_stability;
  // The service's configuration is the stable equilibrium the quasi-static path ends in: when the continued one is
  // unstable (or the path reaches a fold), the snap along the critical mode (then the rest of the path); the
  // equilibrium left behind stays in `branches` with its label. (Only the path's end point is tested.)
  SettledRod settled;
  if (target)
    settled = settleOrLabel(rod, &sol, *target, opt);
  else if (stab && sol.ok())
    settled.verdict = clampedStability(rod, sol.selected, clampedBoundary(boundary == Boundary::BOTH_CLAMPED));
  const std::string& note = settled.note;
  if (sol.ok()) {
    RodReport r = sampledClampedReport(sol.selected, boundary, diameter, opt.sampling, &out.samples);
    r.solve_time = sol.solve_time;
    if (stab) applyVerdict(settled.verdict, &r);
    r.snapped = r.branch_lost = settled.snapped;
    if (settled.snapped) r.message = note;
    out.branches.push_back(std::move(r));
  }
  if (settled.snapped && settled.left_at_target) {
    std::vector<CenterlineSample> samples;
    RodReport r = sampledClampedReport(settled.left, boundary, diameter, opt.sampling, &samples);
    r.solve_time = sol.solve_time;
    if (stab) applyVerdict(settled.left_verdict, &r);
    out.branches.push_back(std::move(r));
  }
  addOthers(rod, sol, settled.snapped, boundary, diameter, opt, &out.branches);
  for (std::size_t i = 0; i < out.branches.size(); ++i) {
    out.branches[i].branch_index = static_cast<int>(i);
    out.branches[i].branch_count = static_cast<int>(out.branches.size());
  }
  out.ok = sol.ok();
  if (!out.ok) {
    // The continuation cannot get through: no selected equilibrium; `branches` lists the other equilibria of the
    // target that the search found (where the rod snaps to is not computed yet).
    out.message = "NO_EQUILIBRIUM: " + stopText(sol, boundary) + sol.message + (note.empty() ? "" : "; " + note) +
                  (out.branches.empty() ? "" : "; branches lists the " + std::to_string(out.branches.size()) +
                                                   " other equilibria the search found at the target");
    return out;
  }
  out.message = settled.snapped ? note : sol.message.empty() ? "ok" : sol.message;
  if (!settled.snapped && !note.empty()) out.message += "; " + note;
  out.selected = std::move(sol.selected);
  return out;
}

}  // namespace helix_rod::core
