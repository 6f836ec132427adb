// Previewing a gripper path (tip_path.h, docs/manipulation.md §1).
#include "helix_rod/manipulation/tip_path.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "helix_rod/follow/answers.h"
#include "helix_rod/params/node_parameters.h"
#include "helix_rod/util.h"

namespace helix_rod::core {
namespace {

/// Records the first reason the preview is not safe.
void unsafe(PathPreview* p, std::size_t i, const std::string& why) {
  if (p->first_unsafe >= 0) return;
  p->first_unsafe = static_cast<int>(i);
  p->reason = "pose " + std::to_string(i) + ": " + why;
}

/// The snap of the outcome @p o at pose @p i (o.settled.snapped); @p search: the follower's search budget.
SnapEvent snapEvent(const Rod& rod, std::size_t i, const FollowOutcome& o, const ClampedSearchOptions& search) {
  const SettledRod& st = o.settled;
  SnapEvent ev;
  ev.index = i;
  ev.from = st.left;
  ev.from_verdict = st.left_verdict;
  ev.from_at_target = st.left_at_target;
  ev.to = *o.clamped;
  ev.to_verdict = st.verdict;
  ev.note = st.note;
  ev.energy_released = ev.from.energy - ev.to.energy;
  if (ev.from_at_target) return ev;
  // The snap happened at the fold's pose, on the way: the energy released there is the fold equilibrium's minus
  // that of the stable one it snaps to at the same pose (along its critical mode, as settleClamped snaps), else
  // of the new equilibrium carried back to the fold's pose.
  StabilityOptions with_mode;
  with_mode.mode_samples = 33;
  const StabilityVerdict v = clampedStability(rod, ev.from, StabilityBoundary::BOTH_CLAMPED, with_mode);
  SnapOptions so;
  so.search = search;
  const SnapResult sr = v.mode.found ? snapClamped(rod, ev.from, StabilityBoundary::BOTH_CLAMPED, v.mode, so)
                                     : SnapResult();
  if (sr.ok) {
    ev.energy_released = ev.from.energy - sr.equilibrium.energy;
    return ev;
  }
  ClampedOptions co;
  co.find_others = false;
  const ClampedSolution back = continueClampedPose(rod, ev.to, ev.from.tip_pose, co);
  const double scale = std::max(1.0, chartPoint(rod, ev.from).norm());
  ev.same_pose = back.ok() && (chartPoint(rod, back.selected) - chartPoint(rod, ev.from)).norm() > 1e-6 * scale;
  if (ev.same_pose) ev.energy_released = ev.from.energy - back.selected.energy;
  return ev;
}

/// The report of where the rod rests when it stays (a refused or unchanged pose): @p last with this pose's
/// status and message.
RodReport stayingReport(const RodReport& last, Status status, const std::string& message) {
  RodReport r = last;
  r.status = status;
  r.message = message;
  r.snapped = r.branch_lost = false;
  return r;
}

/// The checks of `safe` at pose @p i (the rod's state after it).
void judge(PathPreview* out, std::size_t i, const PreviewedPose& pp, const HeldRodLimits& limits) {
  const StabilityVerdict& verdict = pp.verdict;
  if (verdict.stability != Stability::STABLE)
    unsafe(out, i, std::string("the equilibrium is ") + toString(verdict.stability) + " (" + verdict.note + ")");
  else if (!(verdict.margin >= limits.min_margin))
    unsafe(out, i, "margin " + num(verdict.margin, 4) + " below the limit " + num(limits.min_margin, 4));
  if (pp.contact.contact && !limits.allow_self_contact) unsafe(out, i, "the rod touches itself");
  if (!(pp.strain <= limits.max_strain))
    unsafe(out, i, "bending strain " + num(pp.strain, 4) + " above the limit " + num(limits.max_strain, 4));
}

}  // namespace

Pose startTipPose(const Rod& rod, const HeldStart& start) {
  if (!start.straight) return start.equilibrium.tip_pose;
  Pose p;
  p.position = Vec3(rod.length, 0.0, 0.0);
  return p;
}

RodFollower heldFollower(const core::RodParameters& params, const HeldStart& start) {
  NodeParameters defaults;
  defaults.rod = params;
  RodFollower f(params, followerOptions(defaults));
  if (!start.straight) {
    Stability s = start.stability;
    if (s == Stability::UNKNOWN)
      s = clampedStability(f.rod(), start.equilibrium, StabilityBoundary::BOTH_CLAMPED).stability;
    f.holdAt(start.equilibrium, s);
  }
  return f;
}

namespace {

/// Where the previewed rod rests: its equilibrium, verdict and the report the node last published of it.
struct PreviewState {
  ClampedEquilibrium current;
  StabilityVerdict verdict;
  RodReport report;
};

/// Pose @p tip after the follower's outcome @p o: the state moves on (an equilibrium) or stays (refused, unchanged).
PreviewedPose previewedPose(const Pose& tip, const FollowOutcome& o, PreviewState* st) {
  PreviewedPose pp;
  pp.tip = tip;
  pp.ok = o.ok;
  if (!o.ok) {
    pp.status = o.error_status;
    pp.message = o.error;
    pp.report = stayingReport(st->report, o.error_status, o.error);
  } else if (o.unchanged) {
    pp.unchanged = true;
    pp.status = st->report.status;
    pp.message = "the shape moves less than change_tolerance: the node publishes nothing, the rod stays";
    pp.report = stayingReport(st->report, st->report.status, pp.message);
  } else {
    st->current = *o.clamped;
    st->verdict = o.settled.verdict;
    st->report = o.report;
    pp.status = o.report.status;
    pp.message = o.report.message;
    pp.report = o.report;
    pp.snapped = o.settled.snapped;
  }
  pp.equilibrium = st->current;
  pp.verdict = st->verdict;
  return pp;
}

}  // namespace

PathPreview previewTipPath(RodFollower follower, const std::vector<Pose>& tips, const HeldRodLimits& limits) {
  const auto t0 = std::chrono::steady_clock::now();
  PathPreview out;
  const core::RodParameters& params = follower.rodParameters();
  const std::string bad = validate(params);
  if (!bad.empty()) {
    out.reason = bad;
    return out;
  }
  const Rod& rod = follower.rod();
  // The rod's current state: the held equilibrium, else the straight rod (the chart's origin).
  PreviewState st;
  st.current = follower.heldRod() ? *follower.heldRod() : clampedEquilibrium(clampedRod(rod, Vec3::Zero(), Vec3::Zero()));
  st.verdict = clampedStability(rod, st.current, StabilityBoundary::BOTH_CLAMPED);
  std::vector<CenterlineSample> samples;
  st.report = sampledClampedReport(st.current, Boundary::BOTH_CLAMPED, params.diameter, follower.options().sampling,
                                   &samples);
  applyVerdict(st.verdict, &st.report);
  out.min_margin = tips.empty() ? 0.0 : 1e300;
  for (std::size_t i = 0; i < tips.size(); ++i) {
    const FollowOutcome o = follower.follow(Load::tipPose(tips[i]));
    PreviewedPose pp = previewedPose(tips[i], o, &st);
    pp.strain = 0.5 * st.current.max_curvature * params.diameter;
    pp.contact = heldSelfContact(st.current.rod, params.diameter);
    if (!o.ok) unsafe(&out, i, std::string("no equilibrium (") + toString(o.error_status) + "): " + o.error);
    if (pp.snapped) {
      out.snaps.push_back(snapEvent(rod, i, o, follower.options().search));
      unsafe(&out, i, "the rod snaps (" + o.settled.note + ")");
    }
    judge(&out, i, pp, limits);
    out.max_strain = std::max(out.max_strain, pp.strain);
    out.self_contact = out.self_contact || pp.contact.contact;
    if (o.ok) out.min_margin = std::min(out.min_margin, st.verdict.margin);
    out.poses.push_back(std::move(pp));
  }
  if (out.min_margin > 1e299) out.min_margin = 0.0;
  out.safe = !tips.empty() && out.first_unsafe < 0;
  if (tips.empty()) out.reason = "no tip poses";
  out.time = secondsSince(t0);
  return out;
}

PathPreview previewTipPath(const core::RodParameters& params, const HeldStart& start, const std::vector<Pose>& tips,
                           const HeldRodLimits& limits) {
  const std::string bad = validate(params);
  if (!bad.empty()) {
    PathPreview out;
    out.reason = bad;
    return out;
  }
  return previewTipPath(heldFollower(params, start), tips, limits);
}

}  // namespace helix_rod::core
