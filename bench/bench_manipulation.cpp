// Planning a gripper path that never snaps (issue 18, docs/manipulation.md §6): planning time and success rate over
// sets of start/goal pairs (median and 90th percentile), the cost of one validity check and of its parts, what
// limits the speed, and the segment check against a fine scan of verdicts over many random segments.
//
//   bench_manipulation [--pairs N] [--segments N] [--timeout S] [--seed K] [--out FILE]
//
// Every pair is seeded (the same numbers for the same arguments up to timing). The machine load is printed at the
// start and the end: the times are wall times on shared cores.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "helix_rod/manipulation/chart_validity.h"
#include "helix_rod/manipulation/goal_set.h"
#include "helix_rod/manipulation/planner.h"
#include "helix_rod/stability/clamped_stability.h"
#include "helix_rod/util.h"

namespace {

using namespace helix_rod::core;
namespace core = helix_rod::core;  // core::RodParameters, as the node writes it
using Clock = std::chrono::steady_clock;

std::string loadAverage() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return a + " " + b + " " + c + " (1, 5, 15 min) on " + std::to_string(std::thread::hardware_concurrency()) +
         " cores";
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  const double f = pos - i;
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

/// The rod: steel, E = 200 GPa, nu = 0.3, d = 2 mm, L = 0.5 m.
core::RodParameters steelRod() { return core::RodParameters{200e9, 0.3, 2e-3, 0.5}; }

struct Pair {
  std::string set;
  HeldStart start;
  Pose goal;
  PlanOptions options;
};

struct Outcome {
  Pair pair;
  PlanResult result;
};

/// A random valid chart point (box |n L^2/A| <= 45, |m(0) L/A| <= 8) whose tip satisfies @p tip_ok.
ChartCheck randomValid(const HeldRodChecker& c, std::mt19937* g, const std::function<bool(const Pose&)>& tip_ok) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (;;) {
    ChartPoint x;
    for (int k = 0; k < 6; ++k) x[k] = (k < 3 ? 45.0 : 8.0) * u(*g);
    ChartCheck cc = c.check(x);
    if (cc.valid && tip_ok(cc.equilibrium.tip_pose)) return cc;
  }
}

std::vector<Pair> makePairs(int n, std::uint32_t seed, double timeout) {
  const core::RodParameters p = steelRod();
  const double L = p.length;
  std::vector<Pair> out;
  PlanOptions base;
  base.timeout = timeout;
  {
    Pair q;
    q.set = "issue";
    q.goal.position = Vec3(0.8, 0.1, 0.0) * L;
    q.options = base;
    out.push_back(q);
  }
  const HeldRodChecker checker(p, base.limits);
  std::mt19937 g(seed);
  auto any = [](const Pose&) { return true; };
  const double slab = 0.05 * L;
  auto in_slab = [&](const Pose& t) { return std::fabs(t.position.z()) <= slab; };
  for (int i = 0; i < n; ++i) {
    // random: a random stable start, the goal pose of another random stable chart point.
    Pair q;
    q.set = "random";
    q.start = HeldStart::held(randomValid(checker, &g, any).equilibrium);
    q.goal = randomValid(checker, &g, any).equilibrium.tip_pose;
    q.options = base;
    out.push_back(q);
    // search: the same kind of pair, the straight chart segment not tried (OMPL every time).
    q.set = "search";
    q.start = HeldStart::held(randomValid(checker, &g, any).equilibrium);
    q.goal = randomValid(checker, &g, any).equilibrium.tip_pose;
    q.options.try_direct = false;
    out.push_back(q);
    // detour: a pair whose straight chart segment is not valid (an independent fine scan is not needed: the segment
    // check's rejection is what makes the pair need a search, whatever the goal set then offers).
    q.set = "detour";
    q.options = base;
    for (;;) {
      const ChartCheck a = randomValid(checker, &g, any), b = randomValid(checker, &g, any);
      SegmentRequest quick;
      quick.need_last_valid = false;
      quick.end_known_valid = true;
      if (checker.checkSegment(a.x, b.x, quick).valid) continue;
      q.start = HeldStart::held(a.equilibrium);
      q.goal = b.equilibrium.tip_pose;
      break;
    }
    out.push_back(q);
    // slab: start and goal tips within 0.05 L of the base's x-y plane, and the whole plan kept there.
    q.set = "slab";
    q.options = base;
    q.options.limits.use_box = true;
    q.options.limits.box_min = Vec3(-2 * L, -2 * L, -slab);
    q.options.limits.box_max = Vec3(2 * L, 2 * L, slab);
    const HeldRodChecker slab_checker(p, q.options.limits);
    q.start = i == 0 ? HeldStart::straightRod() : HeldStart::held(randomValid(slab_checker, &g, any).equilibrium);
    q.goal = randomValid(slab_checker, &g, in_slab).equilibrium.tip_pose;
    out.push_back(q);
  }
  return out;
}

struct Costs {
  double state = 0, verdict = 0, jacobian = 0, contact = 0, chart = 0;
};

/// The parts of one validity check, timed on random valid points (median of each over the points).
Costs checkCosts(int n, std::uint32_t seed) {
  const core::RodParameters p = steelRod();
  const Rod rod = Rod::fromParameters(p);
  const HeldRodChecker checker(p, HeldRodLimits());
  std::mt19937 g(seed);
  std::vector<double> state, verdict, jac, contact, chart;
  for (int i = 0; i < n; ++i) {
    const ChartCheck c = randomValid(checker, &g, [](const Pose&) { return true; });
    Clock::time_point t0 = Clock::now();
    const ChartCheck again = checker.check(c.x);
    state.push_back(secondsSince(t0));
    t0 = Clock::now();
    const ClampedRod cr = chartRod(rod, c.x);
    const ClampedEquilibrium e = clampedEquilibrium(cr);
    chart.push_back(secondsSince(t0));
    t0 = Clock::now();
    (void)heldSelfContact(cr, p.diameter);
    contact.push_back(secondsSince(t0));
    t0 = Clock::now();
    (void)bothEndsVerdict(rod, e);
    verdict.push_back(secondsSince(t0));
    ChartJacobian J;
    t0 = Clock::now();
    (void)tipJacobian(rod, c.x, &J);
    jac.push_back(secondsSince(t0));
    (void)again;
  }
  Costs out;
  out.state = percentile(state, 0.5);
  out.verdict = percentile(verdict, 0.5);
  out.jacobian = percentile(jac, 0.5);
  out.contact = percentile(contact, 0.5);
  out.chart = percentile(chart, 0.5);
  return out;
}

/// Segment check against a fine scan of 200 verdicts: @p n random segments between valid points near the stability
/// boundary, and @p n from such a point to its mirror image through the base's x-y plane (z -> -z; the
/// chord passes the planar shapes, often unstable: a crossing-rich set).
std::string segmentSoundness(int n, std::uint32_t seed) {
  const core::RodParameters p = steelRod();
  const Rod rod = Rod::fromParameters(p);
  const HeldRodChecker checker(p, HeldRodLimits());
  std::mt19937 g(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> nd(0.0, 1.0);
  std::string report;
  for (const bool mirror : {false, true}) {
    int segments = 0, crossing = 0, accepted = 0, accepted_crossing = 0, rejected_stable = 0, det_caught = 0;
    double seconds = 0.0;
    while (segments < n) {
      ChartCheck a;
      do a = randomValid(checker, &g, [](const Pose&) { return true; });
      while (a.verdict.margin > 0.1);
      ChartPoint b;
      if (mirror) {
        b = a.x;
        b[2] = -a.x[2];
        b[3] = -a.x[3];
        b[4] = -a.x[4];
      } else {
        ChartPoint e;
        for (int k = 0; k < 6; ++k) e[k] = nd(g);
        b = a.x + (1.0 + 4.0 * (u(g) + 1.0) / 2.0) * e.normalized();
      }
      if (!checker.check(b).valid) continue;
      ++segments;
      bool unstable = false;
      for (int i = 1; i < 200; ++i) {
        const ChartPoint x = a.x + (b - a.x) * (i / 200.0);
        unstable = unstable || clampedStability(rod, clampedEquilibrium(chartRod(rod, x)),
                                                StabilityBoundary::BOTH_CLAMPED).stability != Stability::STABLE;
      }
      const Clock::time_point t0 = Clock::now();
      const SegmentCheck s = checker.checkSegment(a.x, b);
      seconds += secondsSince(t0);
      crossing += unstable;
      if (s.valid) {
        ++accepted;
        accepted_crossing += unstable;
      } else {
        rejected_stable += !unstable;
        det_caught += unstable && s.failure == ChartFailure::CONJUGATE_POINT;
      }
    }
    char b[640];
    std::snprintf(b, sizeof(b),
                  "- %d %s: %d cross a conjugate point in a 200-point fine scan of verdicts; checkSegment accepted "
                  "%d, of which %d cross (missed); it rejected %d crossing ones (%d by the det dT/dx tracking, the "
                  "others at a checkpoint) and %d fine-stable ones (conservative, or a limit between the scan's "
                  "points); %.2f ms per segment.\n",
                  segments,
                  mirror ? "segments from a random valid point with margin < 0.1 to its mirror image (z -> -z)"
                         : "random segments (chart length 1-5) from valid points with margin < 0.1 to valid points",
                  crossing, accepted, accepted_crossing, crossing - accepted_crossing, det_caught, rejected_stable,
                  1e3 * seconds / std::max(1, segments));
    report += b;
  }
  return report;
}

}  // namespace

int main(int argc, char** argv) {
  int n_pairs = 10, n_segments = 0;
  double timeout = 5.0;
  std::uint32_t seed = 18;
  std::string out_path;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() { return i + 1 < argc ? std::string(argv[++i]) : std::string(); };
    if (a == "--pairs") n_pairs = std::atoi(next().c_str());
    else if (a == "--segments") n_segments = std::atoi(next().c_str());
    else if (a == "--timeout") timeout = std::atof(next().c_str());
    else if (a == "--seed") seed = static_cast<std::uint32_t>(std::atoi(next().c_str()));
    else if (a == "--out") out_path = next();
    else {
      std::fprintf(stderr, "usage: %s [--pairs N] [--segments N] [--timeout S] [--seed K] [--out FILE]\n", argv[0]);
      return 2;
    }
  }
  std::ostringstream md;
  const std::string load0 = loadAverage();
  md << "# bench_manipulation\n\n`bench_manipulation --pairs " << n_pairs << " --segments " << n_segments
     << " --timeout " << timeout << " --seed " << seed << "`; steel rod E = 200 GPa, nu = 0.3, d = 2 mm, L = 0.5 m; "
     << "load average at the start " << load0 << ".\n\n";

  const std::vector<Pair> pairs = makePairs(n_pairs, seed, timeout);
  std::vector<Outcome> outcomes;
  for (const Pair& q : pairs) {
    outcomes.push_back({q, planTipPath(steelRod(), q.start, q.goal, q.options)});
    const PlanResult& r = outcomes.back().result;
    std::fprintf(stderr, "[%s] %s %s %.3f s (search %.3f s, %ld verdicts) %s\n", q.set.c_str(), r.ok ? "ok" : "FAIL",
                 r.direct ? "direct" : "search", r.total_time, r.search_time, r.counters.verdicts,
                 r.ok ? "" : r.reason.substr(0, 160).c_str());
  }
  md << "| set | pairs | no goal found | planned | success | direct | median total [s] | p90 total [s] | "
        "median search [s] | p90 search [s] | verdicts (median) | time in verdicts | in tip Jacobians | in the preview |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const std::string set : {"issue", "random", "search", "detour", "slab", "all"}) {
    std::vector<double> total, search, verdicts;
    int count = 0, no_goal = 0, ok = 0, direct = 0;
    double t_all = 0, t_verdict = 0, t_jac = 0, t_preview = 0;
    for (const Outcome& o : outcomes) {
      if (set != std::string("all") && o.pair.set != set) continue;
      ++count;
      const PlanResult& r = o.result;
      if (r.failure == PlanFailure::NO_GOAL || r.failure == PlanFailure::NO_VALID_GOAL) {
        ++no_goal;  // the goal set's limit (issue 15), not the planner's
        continue;
      }
      ok += r.ok;
      direct += r.ok && r.direct;
      // A failure counts with the time it took (at least the timeout: a censored time).
      total.push_back(r.total_time);
      search.push_back(r.search_time);
      verdicts.push_back(static_cast<double>(r.counters.verdicts));
      t_all += r.total_time;
      t_verdict += r.counters.verdict_seconds;
      t_jac += r.counters.jacobian_seconds;
      t_preview += r.preview.time;
    }
    if (!count) continue;
    const int planned = count - no_goal;
    char row[512];
    std::snprintf(row, sizeof(row),
                  "| %s | %d | %d | %d | %d/%d | %d | %.3f | %.3f | %.3f | %.3f | %.0f | %.0f %% | %.0f %% | %.0f %% |\n",
                  set.c_str(), count, no_goal, planned, ok, planned, direct, percentile(total, 0.5),
                  percentile(total, 0.9), percentile(search, 0.5), percentile(search, 0.9),
                  percentile(verdicts, 0.5), 100.0 * t_verdict / std::max(t_all, 1e-12),
                  100.0 * t_jac / std::max(t_all, 1e-12), 100.0 * t_preview / std::max(t_all, 1e-12));
    md << row;
  }
  md << "\nSets: `issue` the issue's example (straight rod to (0.8, 0.1, 0) L); `random` a random stable start "
        "(chart box |n L^2/A| <= 45, |m(0) L/A| <= 8) to the tip pose of another random stable chart point; "
        "`search` the same with the straight chart segment not tried (OMPL RRTConnect every time); `detour` random "
        "pairs whose straight chart segment is not valid (it crosses a conjugate point or a limit); `slab` start "
        "and goal tips, and the whole plan, within 0.05 L of the base's x-y plane (the first from the straight rod). "
        "`no goal found`: the goal set (solveClampedPose with its multi-start search) has no equilibrium within the "
        "limits at the goal pose although one exists (the pose was made from one): the search's incompleteness "
        "(issue 15), left out of the planner's figures. Times are per pair, everything included (goal set, "
        "search, simplification, densification, preview); failures count with the time they took. `verdicts`: those of "
        "the validity checks (the preview's own, one per gripper pose, are in its share).\n\n";

  {
    int refinements = 0, with_refinement = 0;
    double worst_step = 0.0;
    std::size_t poses = 0;
    for (const Outcome& o : outcomes) {
      if (!o.result.ok) continue;
      refinements += o.result.refinements;
      with_refinement += o.result.refinements > 0;
      worst_step = std::max(worst_step, o.result.max_pose_step);
      poses += o.result.tip_path.size();
    }
    char line[400];
    std::snprintf(line, sizeof(line),
                  "Gripper paths: %zu poses over the successful plans, largest step %.3f pose steps (0.05 L, 0.1 rad); "
                  "the preview followed every plan with %d chart midpoints inserted in %d plans.\n\n",
                  poses, worst_step, refinements, with_refinement);
    md << line;
  }
  const Costs c = checkCosts(200, seed + 1);
  char costs[900];
  std::snprintf(costs, sizeof(costs),
                "Cost of one validity check (median over 200 random valid chart points): check() %.0f us = chart "
                "and ends %.1f us + self-contact %.1f us + both-ends verdict %.0f us (+ box, strain); one tip "
                "Jacobian (central differences, 12 chart evaluations) %.1f us. A segment check runs check() at its "
                "checkpoints (one pose step apart) and two tip Jacobians per sub-step of the det dT/dx tracking.\n\n",
                1e6 * c.state, 1e6 * c.chart, 1e6 * c.contact, 1e6 * c.verdict, 1e6 * c.jacobian);
  md << costs;
  if (n_segments > 0) md << "Segment check:\n\n" << segmentSoundness(n_segments, seed + 2) << "\n";
  md << "Load average at the end " << loadAverage() << ".\n";
  std::fputs(md.str().c_str(), stdout);
  if (!out_path.empty()) std::ofstream(out_path) << md.str();
  return 0;
}
