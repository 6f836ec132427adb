#include "helix_rod/follow/rod_follower.h"

#include <cmath>
#include <cstdio>

#include "helix_rod/equilibria/continuation.h"
#include "helix_rod/geometry/frames.h"
#include "helix_rod/geometry/shape_change.h"
#include "helix_rod/stability/clamped_stability.h"
#include "helix_rod/util.h"

namespace helix_rod::core {

namespace {

/// printf into a std::string.
template <class... Args>
std::string format(const char* fmt, Args... args) {
  char buffer[512];
  std::snprintf(buffer, sizeof buffer, fmt, args...);
  return buffer;
}

}  // namespace

Load Load::wrench(const Vec3& force, const Vec3& torque) {
  Load l;
  l.kind = Kind::WRENCH;
  l.force = force;
  l.torque = torque;
  return l;
}

Load Load::axial(double axial_force, double axial_moment, double twist_moment) {
  Load l;
  l.kind = Kind::AXIAL;
  l.axial_force = axial_force;
  l.axial_moment = axial_moment;
  l.twist_moment = twist_moment;
  return l;
}

Load Load::elliptic(const core::EllipticConstants& constants) {
  Load l;
  l.kind = Kind::CONSTANTS;
  l.constants = constants;
  return l;
}

Load Load::tipPose(const Pose& tip) {
  Load l;
  l.kind = Kind::TIP_POSE;
  l.tip = tip;
  return l;
}

std::shared_ptr<const DrawableShape> FollowOutcome::drawable() const {
  return helix ? std::make_shared<HelixShape>(branch) : shape;
}

/// The branch a helix load takes and what happened to the followed one.
struct RodFollower::HelixChoice {
  int idx = -1;
  bool continued = false;  ///< carried from the followed branch along the load path
  bool lost = false;       ///< the followed branch ended (a fold, or it snapped)
  bool snapped = false;
  StabilityVerdict verdict;
  std::string note;
  std::vector<StabilityVerdict> verdicts;  ///< every branch's, when needed (fresh selection, snap, ghosts)
};

RodFollower::RodFollower(const core::RodParameters& rod, const FollowerOptions& opt)
    : params_(rod), rod_(Rod::fromParameters(rod)), opt_(opt) {}

FollowOutcome RodFollower::follow(const Load& load) { return solve(load, false); }

FollowOutcome RodFollower::solve(const Load& load, bool fresh) {
  FollowOutcome o = answer(load, fresh);
  if (!o.ok) return o;
  last_load_ = load;
  if (!o.unchanged) commit(o, load);  // below the change tolerance: continue from the published state
  return o;
}

FollowOutcome RodFollower::answer(const Load& load, bool fresh) {
  switch (load.kind) {
    case Load::Kind::WRENCH:
      if (opt_.clamped_wrench) return clampedWrenchOutcome(load, fresh);
      return helixOutcome(solveWrench(rod_, load.force, load.torque), load, fresh);
    case Load::Kind::TIP_POSE:
      return tipPoseOutcome(load, fresh);
    case Load::Kind::AXIAL:
      return helixOutcome(solveAxial(rod_, load.axial_force, load.axial_moment, load.twist_moment), load, fresh);
    case Load::Kind::CONSTANTS:
      return constantsOutcome(load.constants);
    case Load::Kind::NONE:
      break;
  }
  FollowOutcome none;
  none.error = "no load";
  return none;
}

void RodFollower::commit(const FollowOutcome& o, const Load& load) {
  have_branch_ = o.helix;
  published_clamped_ = o.clamped;
  if (o.clamped) (o.report.boundary == Boundary::BOTH_CLAMPED ? held_ : cantilever_) = o.clamped;
  if (o.helix) {
    branch_ = o.branch;
    if (load.kind == Load::Kind::WRENCH) {
      force_ = load.force;
      torque_ = load.torque;
    } else {
      branchWrench(o.branch, &force_, &torque_);
    }
  }
  stability_ = o.report.stability;
}

bool RodFollower::holdAt(const ClampedEquilibrium& e, Stability s) {
  if (!e.ok() || !e.rod.ok) return false;
  held_ = std::make_shared<const ClampedEquilibrium>(e);
  published_clamped_ = held_;
  have_branch_ = false;
  stability_ = s;
  last_load_ = Load::tipPose(e.tip_pose);
  return true;
}

FollowOutcome RodFollower::reconfigure(const core::RodParameters& rod, const FollowerOptions& opt, bool* resolved) {
  *resolved = false;
  FollowOutcome out;
  out.error = validate(rod);
  if (!out.error.empty()) return out;  // the state stays
  const bool rod_changed = rod.youngs_modulus != params_.youngs_modulus ||
                           rod.poisson_ratio != params_.poisson_ratio || rod.diameter != params_.diameter ||
                           rod.length != params_.length;
  const bool boundary_changed = opt.clamped_wrench != opt_.clamped_wrench;
  const Load::Kind kind = last_load_.kind;
  // A new boundary changes what the current wrench means (a free rod's helix or a cantilever's dead load); the
  // ghosts and the verdicts are made when a load is solved.
  const bool reinterpret = boundary_changed && kind == Load::Kind::WRENCH;
  const bool outputs = (opt.ghosts != opt_.ghosts || opt.compute_stability != opt_.compute_stability ||
                        opt.prefer_stable != opt_.prefer_stable) && kind != Load::Kind::NONE;
  out.ok = true;
  if ((rod_changed && kind != Load::Kind::NONE) || reinterpret || outputs) {
    // Re-solve the current load on the new settings before anything changes, afresh: if it has no equilibrium
    // there, the change is refused as a whole.
    const RodFollower keep = *this;
    params_ = rod;
    rod_ = Rod::fromParameters(rod);
    opt_ = opt;
    out = solve(last_load_, true);
    if (!out.ok) {
      *this = keep;
      return out;
    }
    *resolved = true;
  }
  // The followed clamped equilibria belong to the old rod (and the cantilever's to the old boundary): the next
  // input starts afresh, unless it was just re-solved on the new one.
  const bool current_cantilever = *resolved && kind == Load::Kind::WRENCH && opt.clamped_wrench;
  const bool current_held = *resolved && kind == Load::Kind::TIP_POSE;
  if ((rod_changed || boundary_changed) && !current_cantilever) cantilever_.reset();
  if (rod_changed && !current_held) held_.reset();
  params_ = rod;
  rod_ = Rod::fromParameters(rod);
  opt_ = opt;
  return out;
}

// --- helix loads ----------------------------------------------------------------------------------------------

bool RodFollower::belowTolerance(const HelixBranch& b, bool fresh) const {
  return !fresh && have_branch_ && opt_.change_tolerance > 0.0 && shapeChange(b, branch_) <= opt_.change_tolerance;
}

FollowOutcome RodFollower::helixOutcome(const Solution& sol, const Load& load, bool fresh) {
  FollowOutcome out;
  if (!sol.ok()) {
    out.error = std::string(toString(sol.status)) + ": " + sol.message;
    out.error_status = sol.status;
    return out;
  }
  HelixChoice c;
  out.ok = true;
  // A load whose shape moves less than change_tolerance from the published one republishes nothing (and continues
  // from the published state).
  if (!chooseHelix(sol, load, fresh, &c)) {
    out.unchanged = true;
    return out;
  }
  snapHelix(sol, &c);
  if (!c.lost && belowTolerance(sol.branches[c.idx], fresh)) {
    out.unchanged = true;
    return out;
  }
  fillHelix(sol, c, &out);
  return out;
}

bool RodFollower::chooseHelix(const Solution& sol, const Load& load, bool fresh, HelixChoice* c) const {
  const bool follows = opt_.follow_branch && have_branch_ && load.kind == Load::Kind::WRENCH;
  if (follows && !fresh) {
    // Continuation along the straight load path from the last solved load (continuation.h).
    ContinuationOptions co;
    co.max_jump = opt_.branch_jump;
    const ContinuationResult r = followBranch(rod_, branch_, force_, torque_, load.force, load.torque, sol, co);
    c->idx = r.index;
    c->lost = r.lost;
    c->continued = true;
    return c->lost || !belowTolerance(sol.branches[c->idx], fresh);  // checked before the verdict
  }
  if (follows)
    c->idx = selectBranch(sol, &branch_);  // a new rod under the same load: the branch nearest in beta
  else
    c->idx = freshBranch(rod_, sol, opt_, &c->verdicts);
  return true;
}

void RodFollower::snapHelix(const Solution& sol, HelixChoice* c) const {
  if (!opt_.compute_stability) return;
  if (!opt_.prefers()) {
    c->verdict = helixStability(rod_, sol.branches[c->idx]);  // a label only: the rule and the continuation decide
    return;
  }
  std::vector<StabilityVerdict>& verdicts = c->verdicts;
  if (c->continued && c->lost) {
    // The followed branch ended at a fold: the rod snaps to the stable branch the rule prefers.
    if (verdicts.empty()) branchStabilities(rod_, sol, &verdicts);
    c->idx = selectStableBranch(sol, verdicts);
    c->snapped = verdicts[c->idx].stability == Stability::STABLE;
    c->note = c->snapped ? "snapped: the followed branch ended at a fold; the rod rests in the stable branch " +
                               std::to_string(c->idx)
                         : "the followed branch ended at a fold and no branch of this load is stable";
  } else if (c->continued) {
    c->verdict = helixStability(rod_, sol.branches[c->idx]);
    if (c->verdict.stability == Stability::UNSTABLE) {
      // The followed branch is (or has become) unstable: the rod snaps to a stable branch of this load if any.
      if (verdicts.empty()) branchStabilities(rod_, sol, &verdicts);
      const int s = selectStableBranch(sol, verdicts);
      if (s >= 0 && s != c->idx && verdicts[s].stability == Stability::STABLE) {
        c->note = std::string("snapped: the followed branch ") +
                  (stability_ == Stability::STABLE ? "lost stability" : "is unstable") +
                  " (conjugate point at s/L = " + num(c->verdict.conjugate_point) +
                  "); the rod rests in the stable branch " + std::to_string(s);
        c->idx = s;
        c->snapped = c->lost = true;
      } else {
        c->note = "the followed branch is unstable and no branch of this load is stable";
      }
    }
  }
  if (!verdicts.empty())
    c->verdict = verdicts[c->idx];
  else if (!c->continued)
    c->verdict = helixStability(rod_, sol.branches[c->idx]);
}

void RodFollower::fillHelix(const Solution& sol, HelixChoice& c, FollowOutcome* out) const {
  const HelixBranch& b = sol.branches[c.idx];
  const std::size_t n = sol.branches.size();
  if (c.snapped)
    out->warning = c.note + format(" (followed beta = %.4f rad; now branch %d of %zu, beta = %.4f rad)", branch_.beta,
                                   c.idx, n, b.beta);
  else if (!c.note.empty())
    out->warning = c.note + format(" (branch %d of %zu, beta = %.4f rad)", c.idx, n, b.beta);
  else if (c.lost)
    out->warning = format("the followed branch (beta = %.4f rad) ended at a fold; switched to branch %d of %zu "
                          "(beta = %.4f rad) by the default rule",
                          branch_.beta, c.idx, n, b.beta);
  out->warning_throttled = !c.snapped && !c.note.empty();
  RodReport& r = out->report;
  r = helixReport(b, params_.diameter);
  r.branch_index = c.idx;
  r.branch_count = static_cast<int>(n);
  r.solve_time = sol.solve_time;
  r.branch_lost = c.lost;
  r.message = !c.note.empty() ? c.note : c.lost ? "followed branch lost at a fold; picked by the default rule"
                                                : sol.message;
  const bool stab = opt_.compute_stability;
  if (stab) {
    applyVerdict(c.verdict, &r);
    r.snapped = c.snapped;
  }
  if (opt_.ghosts) {
    if (stab && c.verdicts.empty()) branchStabilities(rod_, sol, &c.verdicts);
    for (std::size_t i = 0; i < n; ++i)
      if (static_cast<int>(i) != c.idx)
        out->ghosts.push_back({std::make_shared<HelixShape>(sol.branches[i]),
                               stab && c.verdicts[i].stability == Stability::STABLE});
  }
  out->helix = true;
  out->branch = b;
  out->tip = b.tip_pose;
  out->axis = helixAxisFrame(b);
}

// --- clamped loads and the constants ---------------------------------------------------------------------------

FollowOutcome RodFollower::clampedWrenchOutcome(const Load& load, bool fresh) {
  // A dead load on the cantilever, continued from the last one (quasi-static loading; the first, and any after a
  // new rod or a boundary switch, from the unloaded rod). No search for other equilibria here.
  ClampedOptions co;
  co.find_others = false;
  const ClampedSolution sol = (!fresh && cantilever_)
                                  ? continueClampedWrench(rod_, *cantilever_, load.force, load.torque, co)
                                  : solveClampedWrench(rod_, load.force, load.torque, co);
  const std::string what = "clamped load F = " + vecText(load.force) + " N, M = " + vecText(load.torque) + " N m";
  return clampedOutcome(sol, Boundary::CLAMPED, what, fresh || !cantilever_, load);
}

FollowOutcome RodFollower::tipPoseOutcome(const Load& load, bool fresh) {
  // Both ends held: continued from the last both-ends equilibrium (the first from the straight rod); from a pose
  // symmetric about x (one of a circle of equilibria) continueClampedPose keeps the equilibrium nearest in base
  // wrench at the new pose (clamped.h).
  ClampedOptions co;
  co.find_others = false;
  const bool cold = fresh || !held_;
  ClampedSolution sol = cold ? solveClampedPose(rod_, load.tip, co) : continueClampedPose(rod_, *held_, load.tip, co);
  FollowOutcome out =
      clampedOutcome(std::move(sol), Boundary::BOTH_CLAMPED, "tip pose " + poseText(load.tip), cold, load);
  // At or beyond full reach only the straight rod along x fits (and only with a twist about x): anything else is
  // a tip pulled farther than the rod reaches.
  out.taut = !out.ok && out.error_status == Status::INVALID_INPUT && load.tip.position.allFinite() &&
             load.tip.position.norm() >= rod_.length * (1.0 - 1e-12);
  return out;
}

FollowOutcome RodFollower::clampedOutcome(ClampedSolution sol, Boundary boundary, const std::string& what,
                                          bool fresh, const Load& load) const {
  FollowOutcome out;
  const bool both = boundary == Boundary::BOTH_CLAMPED;
  if (sol.status == Status::INVALID_INPUT) {
    out.error = what + ": INVALID_INPUT: " + sol.message;
    return out;
  }
  out.settled = settleOrLabel(rod_, &sol, ClampedTarget{both, load.force, load.torque, load.tip}, opt_,
                              stability_ == Stability::STABLE);
  const SettledRod& settled = out.settled;
  const std::string& note = settled.note;
  if (!sol.ok()) {
    // The continuation cannot get through (a fold) and no stable equilibrium was found to snap to: the last good
    // state stays.
    out.error_status = Status::NO_EQUILIBRIUM;
    out.error = what + ": NO_EQUILIBRIUM: " + sol.message + (fresh ? "" : " (continued from the last equilibrium)") +
                "; keeping the last equilibrium" + (note.empty() ? "" : " (" + note + ")");
    return out;
  }
  out.ok = true;
  if (!note.empty()) out.warning = what + ": " + note;
  const auto e = std::make_shared<const ClampedEquilibrium>(sol.selected);
  const std::shared_ptr<const ClampedEquilibrium>& prev = both ? held_ : cantilever_;
  if (!fresh && prev && published_clamped_ == prev && opt_.change_tolerance > 0.0 &&
      shapeChange(*e, *prev) <= opt_.change_tolerance) {
    out.unchanged = true;  // and continue from the published state
    return out;
  }
  std::vector<CenterlineSample> samples;
  RodReport& r = out.report;
  r = sampledClampedReport(*e, boundary, params_.diameter, opt_.sampling, &samples);
  r.solve_time = sol.solve_time;
  r.branch_count = 1;
  if (opt_.compute_stability) {
    applyVerdict(settled.verdict, &r);
    r.snapped = r.branch_lost = settled.snapped;
    if (!note.empty()) r.message = note + (r.message.empty() ? "" : "; " + r.message);
  }
  if (opt_.ghosts && settled.snapped)  // the equilibrium left behind (unstable, or the fold's) as a ghost
    out.ghosts.push_back({clampedShape(settled.left.rod, settled.left.max_curvature),
                          settled.left_verdict.stability == Stability::STABLE});
  out.shape = clampedShape(e->rod, e->max_curvature);
  out.clamped = e;
  out.tip = e->tip_pose;
  out.axis = clampedAxisFrame(*e);
  return out;
}

FollowOutcome RodFollower::constantsOutcome(const core::EllipticConstants& c) const {
  FollowOutcome out;
  ConstantsAnswer a = answerConstants(rod_, params_.diameter, c, 0, opt_);
  if (!a.ok) {
    out.error = a.message;
    return out;
  }
  const EllipticConfiguration& cf = a.configuration;
  out.ok = true;
  out.report = std::move(a.report);
  out.shape = std::make_shared<EllipticShape>(cf.curve, rod_.length);
  out.tip = Pose{cf.position.back(), cf.orientation.back()};
  out.axis = ellipticAxisFrame(cf);
  return out;
}

}  // namespace helix_rod::core
