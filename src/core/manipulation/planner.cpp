// Planning a gripper path that never snaps (planner.h, docs/manipulation.md §4). The only file that includes OMPL.
#include "helix_rod/manipulation/planner.h"

#include <ompl/base/MotionValidator.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/prm/PRM.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <utility>

#include "helix_rod/manipulation/goal_set.h"
#include "helix_rod/util.h"

namespace helix_rod::core {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;
using Clock = std::chrono::steady_clock;

ChartPoint fromState(const ob::State* s) {
  const double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
  ChartPoint x;
  for (int i = 0; i < 6; ++i) x[i] = v[i];
  return x;
}

void toState(const ChartPoint& x, ob::State* s) {
  double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
  for (int i = 0; i < 6; ++i) v[i] = x[i];
}

/// The chart as an OMPL state space. RRTConnect and PRM use no projection, so none is registered: the default one
/// of RealVectorStateSpace orthonormalises a random matrix with Eigen inside libompl, whose Eigen template
/// instances the dynamic linker may resolve to this program's own; under AddressSanitizer Eigen allocates those
/// with its hand-made aligned malloc (EIGEN_MALLOC_ALREADY_ALIGNED is 0 there) while libompl's inlined code frees
/// with std::free: a bad free (seen in the ASan build). Without the projection, no Eigen code of libompl runs.
class ChartSpace : public ob::RealVectorStateSpace {
 public:
  ChartSpace() : ob::RealVectorStateSpace(6) {}
  void registerProjections() override {}
};

/// What OMPL's checks found, shared by the validity checker and the motion validator.
struct SearchLog {
  const HeldRodChecker* checker = nullptr;
  std::map<std::array<double, 6>, bool> valid;  // state checks by exact coordinates (tree nodes are re-checked)
  std::map<ChartFailure, long> state_failures, motion_failures;
  long states = 0, motions = 0, valid_motions = 0;

  static std::array<double, 6> key(const ChartPoint& x) { return {x[0], x[1], x[2], x[3], x[4], x[5]}; }
  bool isValid(const ChartPoint& x) {
    const auto k = key(x);
    const auto it = valid.find(k);
    if (it != valid.end()) return it->second;
    ++states;
    const ChartCheck c = checker->check(x);
    if (!c.valid) ++state_failures[c.failure];
    valid.emplace(k, c.valid);
    return c.valid;
  }
  std::string summary() const {
    std::string s = std::to_string(states) + " states checked";
    for (const auto& [f, n] : state_failures) s += std::string(", ") + std::to_string(n) + " " + toString(f);
    s += "; " + std::to_string(motions) + " motions checked, " + std::to_string(valid_motions) + " valid";
    for (const auto& [f, n] : motion_failures) s += std::string(", ") + std::to_string(n) + " " + toString(f);
    return s;
  }
};

class Validity : public ob::StateValidityChecker {
 public:
  Validity(const ob::SpaceInformationPtr& si, SearchLog* log) : ob::StateValidityChecker(si), log_(log) {}
  bool isValid(const ob::State* s) const override { return log_->isValid(fromState(s)); }

 private:
  SearchLog* log_;
};

/// Straight chart segments by HeldRodChecker::checkSegment (s1 is valid by OMPL's convention).
class SegmentValidator : public ob::MotionValidator {
 public:
  SegmentValidator(const ob::SpaceInformationPtr& si, SearchLog* log) : ob::MotionValidator(si), log_(log) {}
  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    std::pair<ob::State*, double> unused(nullptr, 0.0);
    return checkMotion(s1, s2, unused);
  }
  bool checkMotion(const ob::State* s1, const ob::State* s2, std::pair<ob::State*, double>& last) const override {
    const ChartPoint a = fromState(s1), b = fromState(s2);
    const auto known = log_->valid.find(SearchLog::key(b));
    const bool end_known = known != log_->valid.end() && known->second;
    ++log_->motions;
    SegmentRequest req;
    req.end_known_valid = end_known;
    req.need_last_valid = last.first != nullptr;
    const SegmentCheck seg = log_->checker->checkSegment(a, b, req);
    if (seg.valid) {
      ++valid_;
      ++log_->valid_motions;
      log_->valid.emplace(SearchLog::key(b), true);
      return true;
    }
    ++invalid_;
    ++log_->motion_failures[seg.failure];
    last.second = seg.fraction;
    if (last.first) si_->getStateSpace()->interpolate(s1, s2, seg.fraction, last.first);
    return false;
  }

 private:
  SearchLog* log_;
};

/// The OMPL search from @p start to any of @p goals; the chart path, or empty with the reason.
std::vector<ChartPoint> omplSearch(const HeldRodChecker& checker, const ChartPoint& start,
                                   const std::vector<ChartPoint>& goals, const PlanOptions& opt, double time_left,
                                   std::string* reason, long* states, double* simplify_time) {
  double fb = opt.force_bound > 0.0 ? opt.force_bound : 60.0;
  double mb = opt.moment_bound > 0.0 ? opt.moment_bound : 12.0;
  std::vector<ChartPoint> ends = goals;
  ends.push_back(start);
  for (const ChartPoint& x : ends) {
    if (!(opt.force_bound > 0.0)) fb = std::max(fb, 1.25 * x.head<3>().cwiseAbs().maxCoeff());
    if (!(opt.moment_bound > 0.0)) mb = std::max(mb, 1.25 * x.tail<3>().cwiseAbs().maxCoeff());
  }
  // Deterministic plans: OMPL seeds every random generator from one global seed generator, re-seeded here before
  // the sampler, planner and simplifier exist (OMPL says so on its console, which is silenced meanwhile).
  const ompl::msg::LogLevel level = ompl::msg::getLogLevel();
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  ompl::RNG::setSeed(std::max<std::uint32_t>(1, opt.seed));

  auto space = std::make_shared<ChartSpace>();
  ob::RealVectorBounds bounds(6);
  for (int i = 0; i < 6; ++i) {
    bounds.setLow(i, -(i < 3 ? fb : mb));
    bounds.setHigh(i, i < 3 ? fb : mb);
  }
  space->setBounds(bounds);
  auto si = std::make_shared<ob::SpaceInformation>(space);
  SearchLog log;
  log.checker = &checker;
  si->setStateValidityChecker(std::make_shared<Validity>(si, &log));
  si->setMotionValidator(std::make_shared<SegmentValidator>(si, &log));
  si->setup();
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  ob::ScopedState<> s(space);
  toState(start, s.get());
  pdef->addStartState(s);
  auto goal = std::make_shared<ob::GoalStates>(si);
  for (const ChartPoint& g : goals) {
    ob::ScopedState<> gs(space);
    toState(g, gs.get());
    goal->addState(gs);
  }
  pdef->setGoal(goal);
  ob::PlannerPtr planner;
  if (opt.planner == ChartPlanner::PRM) {
    planner = std::make_shared<og::PRM>(si);
  } else {
    auto rrt = std::make_shared<og::RRTConnect>(si);
    rrt->setRange(opt.range > 0.0 ? opt.range : 8.0);
    planner = rrt;
  }
  planner->setProblemDefinition(pdef);
  planner->setup();
  const ob::PlannerStatus status = planner->solve(ob::timedPlannerTerminationCondition(std::max(0.0, time_left)));
  std::vector<ChartPoint> out;
  const char* name = opt.planner == ChartPlanner::PRM ? "PRM" : "RRTConnect";
  if (status != ob::PlannerStatus::EXACT_SOLUTION || !pdef->hasExactSolution()) {
    *reason = std::string(name) + " found no path within " + num(time_left, 4) + " s (" + log.summary() + ")";
  } else {
    og::PathGeometric path = *pdef->getSolutionPath()->as<og::PathGeometric>();
    const Clock::time_point ts = Clock::now();
    if (opt.simplify_time > 0.0) {
      og::PathSimplifier simplifier(si);
      simplifier.reduceVertices(path);
      if (secondsSince(ts) < opt.simplify_time) simplifier.shortcutPath(path);
      if (secondsSince(ts) < opt.simplify_time) simplifier.reduceVertices(path);
    }
    *simplify_time = secondsSince(ts);
    for (std::size_t i = 0; i < path.getStateCount(); ++i) out.push_back(fromState(path.getState(i)));
    *reason = std::string(name) + ": " + std::to_string(out.size()) + " chart vertices after simplification (" +
              log.summary() + ")";
  }
  *states = log.states;
  ompl::msg::setLogLevel(level);
  return out;
}

std::string poseError(const Rod& rod, const Pose& p) {
  if (!p.position.allFinite() || !p.orientation.coeffs().allFinite()) return "the goal pose is not finite";
  if (std::fabs(p.orientation.norm() - 1.0) > 1e-3) return "the goal orientation is not a unit quaternion";
  if (p.position.norm() > rod.length * (1.0 + 1e-12))
    return "the goal tip is farther from the base than the rod's length";
  return {};
}

/// The same equilibrium at one tip pose (a planned chart point and the one the preview solved for there): within
/// 1e-4 (scaled, relative). Near the straight pose the tension is as ill-conditioned as the end's shortening is small,
/// and two solves of one equilibrium differed by 1.6e-6 there (at 1e-6 the preview "did not follow" pose 1 of a plan
/// from the straight rod, and its refinements ran the chart midpoints onto the straight pose); distinct equilibria at
/// one pose lie far farther apart except at a fold.
bool samePoint(const ChartPoint& a, const ChartPoint& b) {
  return (a - b).norm() <= 1e-4 * std::max(1.0, std::max(a.norm(), b.norm()));
}

}  // namespace

const char* toString(PlanFailure f) {
  switch (f) {
    case PlanFailure::NONE: return "NONE";
    case PlanFailure::INVALID_INPUT: return "INVALID_INPUT";
    case PlanFailure::START_INVALID: return "START_INVALID";
    case PlanFailure::NO_GOAL: return "NO_GOAL";
    case PlanFailure::NO_VALID_GOAL: return "NO_VALID_GOAL";
    case PlanFailure::TIMEOUT: return "TIMEOUT";
    case PlanFailure::NOT_FOLLOWED: return "NOT_FOLLOWED";
  }
  return "?";
}

PlanResult planTipPath(const core::RodParameters& params, const HeldStart& start, const Pose& goal_pose,
                       const PlanOptions& opt) {
  const Clock::time_point t0 = Clock::now();
  PlanResult out;
  auto fail = [&](PlanFailure f, const std::string& why) {
    out.ok = false;
    out.failure = f;
    out.reason = why;
    out.total_time = secondsSince(t0);
    return out;
  };
  std::string bad = validate(params);
  if (!bad.empty()) return fail(PlanFailure::INVALID_INPUT, bad);
  const Rod rod = Rod::fromParameters(params);
  bad = poseError(rod, goal_pose);
  if (!bad.empty()) return fail(PlanFailure::INVALID_INPUT, bad);
  if (!start.straight && !start.equilibrium.ok())
    return fail(PlanFailure::INVALID_INPUT, "the start is not an equilibrium");
  HeldRodChecker checker(params, opt.limits, opt.verdict, opt.jacobian, opt.segment);
  checker.setCaching(true);
  auto finish = [&](PlanFailure f, const std::string& why) {
    out.counters = checker.counters();
    return fail(f, why);
  };

  // A segmented equilibrium (a tension one base-wrench chart cannot represent, clamped.h) is no chart point: its
  // base wrench's chart is the single chart's rounding amplified past a shape.
  if (!start.straight && start.equilibrium.rod.segmented())
    return finish(PlanFailure::START_INVALID,
                  "the start is a segmented chart (tension |n| L^2/A = " +
                      num(start.equilibrium.base_force.norm() * rod.length * rod.length / rod.stiffness.A, 4) +
                      ", beyond what one base-wrench chart represents); the planner's points are single charts: "
                      "bring the gripper towards the base first");
  const ChartPoint x0 = start.straight ? ChartPoint::Zero() : chartPoint(rod, start.equilibrium);
  const ChartCheck start_check = checker.check(x0);
  if (!start_check.valid)
    return finish(PlanFailure::START_INVALID, "the start is not within the limits: " +
                                                  start_check.describe(opt.limits));

  // 1. The goal set.
  int segmented_goals = 0;
  for (const ClampedEquilibrium& e : heldEquilibriaAt(rod, goal_pose, opt.search)) {
    if (e.rod.segmented()) {  // not a chart point (as a segmented start)
      ++segmented_goals;
      continue;
    }
    GoalCandidate g;
    g.check = checker.check(chartPoint(rod, e));
    g.check.equilibrium = e;  // the solved one (its message, residual)
    g.distance = (g.check.x - x0).norm();
    out.goals.push_back(std::move(g));
  }
  if (out.goals.empty())
    return finish(PlanFailure::NO_GOAL,
                  segmented_goals > 0
                      ? "the goal's equilibria are segmented charts (a tension beyond what one base-wrench chart "
                        "represents); the planner's points are single charts"
                      : "the search found no equilibrium at the goal pose");
  std::vector<int> valid_goals;
  for (std::size_t i = 0; i < out.goals.size(); ++i)
    if (out.goals[i].check.valid) valid_goals.push_back(static_cast<int>(i));
  if (valid_goals.empty()) {
    std::string why = std::to_string(out.goals.size()) + " equilibria at the goal pose, none within the limits:";
    for (std::size_t i = 0; i < out.goals.size(); ++i)
      why += " [" + std::to_string(i) + "] " + out.goals[i].check.describe(opt.limits) + ";";
    return finish(PlanFailure::NO_VALID_GOAL, why);
  }
  std::sort(valid_goals.begin(), valid_goals.end(),
            [&](int a, int b) { return out.goals[a].distance < out.goals[b].distance; });

  // 4. The gripper path of a chart path: the checkpoints of every segment; 5. the preview from the start, refined
  // where it does not follow. Fills out's path fields; NONE when the quasi-static rod follows it safely.
  auto previewFrom = [&](const std::vector<Pose>& tips) {
    return opt.preview ? opt.preview(start, tips) : previewTipPath(params, start, tips, opt.limits);
  };
  auto followPlan = [&](int max_refinements, std::string* why) {
    const Clock::time_point tp = Clock::now();
    out.tip_path.clear();
    out.equilibria.clear();
    out.verdicts.clear();
    out.max_pose_step = 0.0;
    std::vector<ChartCheck> points{start_check};
    for (std::size_t i = 0; i + 1 < out.chart_path.size(); ++i) {
      SegmentRequest req;
      req.keep_checkpoints = true;
      SegmentCheck seg = checker.checkSegment(out.chart_path[i], out.chart_path[i + 1], req);
      if (!seg.valid) {
        out.path_time += secondsSince(tp);
        *why = "segment " + std::to_string(i) + " of the plan fails its re-check: " + seg.message;
        return PlanFailure::NOT_FOLLOWED;
      }
      for (ChartCheck& c : seg.checkpoints) points.push_back(std::move(c));
    }
    const Pose start_tip = startTipPose(rod, start);
    int refinements = 0;
    for (;;) {
      std::vector<Pose> tips;
      for (const ChartCheck& c : points) tips.push_back(c.equilibrium.tip_pose);
      tips.front() = start_tip;
      tips.back() = goal_pose;
      out.preview = previewFrom(tips);
      std::size_t bad_index = 0;
      for (std::size_t i = 1; i < points.size() && !bad_index; ++i)
        if (!out.preview.poses[i].ok || !samePoint(chartPoint(rod, out.preview.poses[i].equilibrium), points[i].x))
          bad_index = i;
      if (!bad_index) {
        out.tip_path = std::move(tips);
        break;
      }
      const ChartCheck mid = checker.check(0.5 * (points[bad_index - 1].x + points[bad_index].x));
      if (refinements >= max_refinements || !mid.valid) {
        out.path_time += secondsSince(tp);
        *why = "the quasi-static rod does not follow the plan at gripper pose " + std::to_string(bad_index) + " of " +
               std::to_string(points.size()) + " (" + out.preview.poses[bad_index].message + ")" +
               (mid.valid ? "" : "; the chart midpoint before it: " + mid.describe(opt.limits));
        return PlanFailure::NOT_FOLLOWED;
      }
      points.insert(points.begin() + static_cast<std::ptrdiff_t>(bad_index), mid);
      ++refinements;
      ++out.refinements;
    }
    for (const ChartCheck& c : points) {
      out.equilibria.push_back(c.equilibrium);
      out.verdicts.push_back(c.verdict);
    }
    for (std::size_t i = 1; i < out.tip_path.size(); ++i)
      out.max_pose_step = std::max(out.max_pose_step, poseStepRatio(out.tip_path[i - 1], out.tip_path[i], rod.length,
                                                                    opt.segment.pose_step));
    out.path_time += secondsSince(tp);
    if (!out.preview.safe) {
      *why = "the planned path is not safe: " + out.preview.reason;
      return PlanFailure::NOT_FOLLOWED;
    }
    return PlanFailure::NONE;
  };
  auto goalOf = [&](const ChartPoint& x) {
    for (std::size_t i = 0; i < out.goals.size(); ++i)
      if (out.goals[i].check.valid && samePoint(out.goals[i].check.x, x)) return static_cast<int>(i);
    return -1;
  };
  auto succeed = [&]() {
    out.ok = true;
    out.failure = PlanFailure::NONE;
    out.counters = checker.counters();
    out.total_time = secondsSince(t0);
    return out;
  };

  // 2. The straight chart segment to each valid goal (nearest first) whose gripper path the rod follows; 3.
  // otherwise the OMPL search.
  const Clock::time_point ts = Clock::now();
  std::string not_followed;
  if (opt.try_direct) {
    for (int gi : valid_goals) {
      if (secondsSince(ts) >= opt.timeout) break;
      SegmentRequest req;
      req.end_known_valid = true;
      req.need_last_valid = false;
      if (!checker.checkSegment(x0, out.goals[gi].check.x, req).valid) continue;
      out.chart_path = {x0, out.goals[gi].check.x};
      out.goal_index = gi;
      std::string why;
      // A direct path gets few refinements: one the rod does not follow gives way to the next goal quickly.
      if (followPlan(std::min(2, opt.max_refinements), &why) == PlanFailure::NONE) {
        out.direct = true;
        out.reason = "direct: the straight chart segment to the goal is valid and followed";
        out.search_time = secondsSince(ts) - out.path_time;
        return succeed();
      }
      not_followed = "direct to goal " + std::to_string(gi) + ": " + why;
    }
  }
  // OMPL towards every valid goal; a path the rod does not follow drops its goal and the search runs again.
  std::vector<int> goals_left = valid_goals;
  std::string why;
  while (!goals_left.empty()) {
    out.goal_index = -1;
    std::vector<ChartPoint> gx;
    for (int gi : goals_left) gx.push_back(out.goals[gi].check.x);
    const double left = std::max(0.0, opt.timeout - secondsSince(ts));
    double simplify = 0.0;
    out.chart_path = omplSearch(checker, x0, gx, opt, left, &why, &out.ompl_states, &simplify);
    out.simplify_time += simplify;
    out.reason = why;
    out.search_time = secondsSince(ts) - out.simplify_time - out.path_time;
    if (out.chart_path.empty()) break;
    out.goal_index = goalOf(out.chart_path.back());
    if (out.goal_index < 0)
      return finish(PlanFailure::NOT_FOLLOWED,
                    "the search's path does not end on a goal equilibrium (" + out.reason + ")");
    out.chart_path.back() = out.goals[out.goal_index].check.x;
    std::string follow_why;
    if (followPlan(opt.max_refinements, &follow_why) == PlanFailure::NONE) return succeed();
    not_followed = "to goal " + std::to_string(out.goal_index) + ": " + follow_why;
    goals_left.erase(std::find(goals_left.begin(), goals_left.end(), out.goal_index));
  }
  if (!not_followed.empty() && (goals_left.empty() || secondsSince(ts) < opt.timeout))
    return finish(PlanFailure::NOT_FOLLOWED, not_followed);
  return finish(PlanFailure::TIMEOUT, why + (not_followed.empty() ? "" : "; " + not_followed));
}

}  // namespace helix_rod::core
