// Previewing a gripper path (tip_path.h, docs/manipulation.md §1).
#include "helix_rod/manipulation/tip_path.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace helix_rod {
namespace {

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.4g", v);
  return b;
}

/// Records the first reason the preview is not safe.
void unsafe(PathPreview* p, std::size_t i, const std::string& why) {
  if (p->first_unsafe >= 0) return;
  p->first_unsafe = static_cast<int>(i);
  p->reason = "pose " + std::to_string(i) + ": " + why;
}

/// The snap of step @p st at pose @p i (st.settled.snapped).
SnapEvent snapEvent(const Rod& rod, std::size_t i, const TipFollowStep& st) {
  SnapEvent ev;
  ev.index = i;
  ev.from = st.settled.left;
  ev.from_verdict = st.settled.left_verdict;
  ev.from_at_target = st.settled.left_at_target;
  ev.to = st.equilibrium;
  ev.to_verdict = st.settled.verdict;
  ev.note = st.settled.note;
  ev.energy_released = ev.from.energy - ev.to.energy;
  if (ev.from_at_target) return ev;
  // The snap happened at the fold's pose, on the way: the energy released there is the fold equilibrium's minus
  // that of the stable one it snaps to at the same pose (along its critical mode, as settleClamped snaps), else
  // of the new equilibrium carried back to the fold's pose.
  StabilityOptions with_mode;
  with_mode.mode_samples = 33;
  const StabilityVerdict v = clampedStability(rod, ev.from, StabilityBoundary::BOTH_CLAMPED, with_mode);
  const SnapResult sr = v.mode.found ? snapClamped(rod, ev.from, StabilityBoundary::BOTH_CLAMPED, v.mode)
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

}  // namespace

bool symmetricAboutBaseAxis(const Pose& p, double length) {
  const double tol = 1e-9;
  return std::hypot(p.position.y(), p.position.z()) <= tol * length &&
         std::hypot(p.orientation.y(), p.orientation.z()) <= tol;
}

Pose startTipPose(const Rod& rod, const HeldStart& start) {
  if (!start.straight) return start.equilibrium.tip_pose;
  Pose p;
  p.position = Vec3(rod.length, 0.0, 0.0);
  return p;
}

TipFollowStep followTipPose(const Rod& rod, const ClampedEquilibrium* previous, bool previous_stable,
                            const Pose& tip) {
  TipFollowStep out;
  ClampedOptions co;
  co.find_others = false;
  out.cold = previous == nullptr || symmetricAboutBaseAxis(previous->tip_pose, rod.length);
  ClampedSolution sol = out.cold ? solveClampedPose(rod, tip, co) : continueClampedPose(rod, *previous, tip, co);
  out.status = sol.status;
  out.message = sol.message;
  if (sol.status == Status::INVALID_INPUT) return out;
  out.settled = settleClamped(rod, &sol, ClampedTarget{true, Vec3::Zero(), Vec3::Zero(), tip}, previous_stable);
  out.status = sol.status;
  if (!out.settled.note.empty()) out.message = out.settled.note + (out.message.empty() ? "" : "; " + out.message);
  out.ok = sol.ok();
  if (out.ok) out.equilibrium = sol.selected;
  return out;
}

PathPreview previewTipPath(const core::RodParameters& params, const HeldStart& start, const std::vector<Pose>& tips,
                           const HeldRodLimits& limits) {
  const auto t0 = std::chrono::steady_clock::now();
  PathPreview out;
  const std::string bad = validate(params);
  if (!bad.empty()) {
    out.reason = bad;
    return out;
  }
  const Rod rod = Rod::fromParameters(params);
  // The rod's current state: the start (the straight rod is the chart's origin).
  ClampedEquilibrium current = start.straight ? clampedEquilibrium(clampedRod(rod, Vec3::Zero(), Vec3::Zero()))
                                              : start.equilibrium;
  StabilityVerdict verdict = clampedStability(rod, current, StabilityBoundary::BOTH_CLAMPED);
  bool have_previous = !start.straight;
  bool previous_stable = start.straight ? false
                                        : (start.stability == Stability::UNKNOWN ? verdict.stability
                                                                                 : start.stability) == Stability::STABLE;
  out.min_margin = tips.empty() ? 0.0 : 1e300;
  for (std::size_t i = 0; i < tips.size(); ++i) {
    const TipFollowStep st = followTipPose(rod, have_previous ? &current : nullptr, previous_stable, tips[i]);
    PreviewedPose pp;
    pp.tip = tips[i];
    pp.ok = st.ok;
    pp.status = st.status;
    pp.message = st.message;
    if (st.ok) {
      current = st.equilibrium;
      verdict = st.settled.verdict;
      have_previous = true;
      previous_stable = verdict.stability == Stability::STABLE;
    } else {
      unsafe(&out, i, std::string("no equilibrium (") + toString(st.status) + "): " + st.message);
    }
    pp.equilibrium = current;
    pp.verdict = verdict;
    pp.strain = 0.5 * current.max_curvature * params.diameter;
    pp.contact = heldSelfContact(current.rod, params.diameter);
    pp.snapped = st.ok && st.settled.snapped;
    if (pp.snapped) {
      out.snaps.push_back(snapEvent(rod, i, st));
      unsafe(&out, i, "the rod snaps (" + st.settled.note + ")");
    }
    if (verdict.stability != Stability::STABLE)
      unsafe(&out, i, std::string("the equilibrium is ") + toString(verdict.stability) + " (" + verdict.note + ")");
    else if (!(verdict.margin >= limits.min_margin))
      unsafe(&out, i, "margin " + num(verdict.margin) + " below the limit " + num(limits.min_margin));
    if (pp.contact.contact && !limits.allow_self_contact) unsafe(&out, i, "the rod touches itself");
    if (!(pp.strain <= limits.max_strain))
      unsafe(&out, i, "bending strain " + num(pp.strain) + " above the limit " + num(limits.max_strain));
    out.max_strain = std::max(out.max_strain, pp.strain);
    out.self_contact = out.self_contact || pp.contact.contact;
    if (st.ok) out.min_margin = std::min(out.min_margin, verdict.margin);
    out.poses.push_back(std::move(pp));
  }
  if (out.min_margin > 1e299) out.min_margin = 0.0;
  out.safe = !tips.empty() && out.first_unsafe < 0;
  if (tips.empty()) out.reason = "no tip poses";
  out.time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace helix_rod
