// Google Benchmark micro-benchmarks of the core entry points. After the usual output, a table of ratios to the
// baseline solveWrench/paper measured in the same run (and to a fixed machine reference, 64 std::sin calls).
//
//   bench_core [--benchmark_filter=REGEX] [--benchmark_repetitions=N] [--benchmark_min_time=SECONDS] ...
//
// Instruction counts (repeatable on a shared machine, unlike times): --profile_iterations=N runs every selected
// benchmark exactly N iterations, once, and (under valgrind) collects only the timed loops, so that
//   valgrind --tool=callgrind --collect-atstart=no bench_core --benchmark_filter='^solveWrench/paper$'
//     --profile_iterations=2000   (one command line)
// reports "Collected : I" with I / N the instructions of one call (scripts/make_performance_report.sh does this).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include <unistd.h>

#include "bench_common.h"
#include "helix_rod/geometry/centerline.h"
#include "helix_rod/reference/cosserat.h"
#include "helix_rod/reference/discrete_rod.h"
#include "helix_rod/equilibria/clamped.h"
#include "helix_rod/equilibria/helix.h"
#include "helix_rod/stability/clamped_stability.h"
#include "helix_rod/stability/stability.h"

#if defined(__has_include)
#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#define HELIX_ROD_HAVE_CALLGRIND 1
#endif
#endif
#ifndef HELIX_ROD_HAVE_CALLGRIND
#define CALLGRIND_TOGGLE_COLLECT
#endif

using namespace helix_rod::core;
using namespace helix_rod::core::bench;

namespace {

const char* kBaseline = "solveWrench/paper";
const char* kMachine = "reference/64_sin";

struct Prepared {
  LoadCase lc;
  Rod rod;
  HelixBranch branch;
};

const Prepared& prepared(const std::string& id) {
  static std::map<std::string, Prepared> cache;
  auto it = cache.find(id);
  if (it != cache.end()) return it->second;
  for (const LoadCase& lc : standardCases())
    if (lc.id == id) {
      Prepared p;
      p.lc = lc;
      p.rod = Rod::fromParameters(lc.params);
      const Solution s = solveWrench(p.rod, lc.force, lc.torque);
      p.branch = s.branches.at(nearestBranch(s, lc.target_beta));
      return cache.emplace(id, p).first->second;
    }
  std::fprintf(stderr, "unknown load %s\n", id.c_str());
  std::abort();
}

/// Callgrind collects inside the timed loop only (a no-op outside valgrind, or built without valgrind's header):
/// construct it just before `for (auto _ : st)`.
struct CollectScope {
  CollectScope() { CALLGRIND_TOGGLE_COLLECT; }
  ~CollectScope() { CALLGRIND_TOGGLE_COLLECT; }
  CollectScope(const CollectScope&) = delete;
  CollectScope& operator=(const CollectScope&) = delete;
};

void referenceSin(benchmark::State& st) {
  double x = 0.1;
  CollectScope collect;
  for (auto _ : st) {
    double acc = 0.0;
    for (int i = 0; i < 64; ++i) acc += std::sin(x + 0.01 * i);
    benchmark::DoNotOptimize(acc);
    x += 1e-9;
  }
}

/// One read of the clock every solve reads twice for its solve_time (a fixed cost of every solve).
void clockBM(benchmark::State& st) {
  CollectScope collect;
  for (auto _ : st) {
    const auto t = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(t);
  }
}

void solveWrenchBM(benchmark::State& st, std::string id) {
  const Prepared& p = prepared(id);
  CollectScope collect;
  for (auto _ : st) {
    Solution s = solveWrench(p.rod, p.lc.force, p.lc.torque);
    benchmark::DoNotOptimize(s.branches.data());
  }
}

/// The node's path: only the branch the rule selects (solveWrenchSelected), without a previous branch (default rule)
/// or with one (nearest to the branch of a load 1 % away, as when following a changing load).
void solveSelectedBM(benchmark::State& st, std::string id, bool with_previous) {
  const Prepared& p = prepared(id);
  HelixBranch previous;
  if (with_previous) {
    const Solution s = solveWrench(p.rod, 1.01 * p.lc.force, 1.01 * p.lc.torque);
    previous = s.branches.at(nearestBranch(s, p.lc.target_beta));
  }
  const HelixBranch* prev = with_previous ? &previous : nullptr;
  CollectScope collect;
  for (auto _ : st) {
    SelectedBranch s = solveWrenchSelected(p.rod, p.lc.force, p.lc.torque, prev);
    benchmark::DoNotOptimize(s.branch.beta);
  }
}

void solveAxialBM(benchmark::State& st) {
  const Prepared& p = prepared("paper");
  const HelixBranch& b = p.branch;
  CollectScope collect;
  for (auto _ : st) {
    Solution s = solveAxial(p.rod, b.axial_force, b.axial_moment, b.twist_moment);
    benchmark::DoNotOptimize(s.branches.data());
  }
}

void sampleCenterlineBM(benchmark::State& st) {
  const Prepared& p = prepared("paper");
  std::vector<CenterlineSample> out;
  CollectScope collect;
  for (auto _ : st) {
    sampleCenterline(p.branch, static_cast<std::size_t>(st.range(0)), &out);
    benchmark::DoNotOptimize(out.data());
  }
}

void buildTubeBM(benchmark::State& st) {
  const Prepared& p = prepared("paper");
  std::vector<CenterlineSample> samples;
  sampleCenterline(p.branch, static_cast<std::size_t>(st.range(0)), &samples);
  std::vector<Vec3> v, n;
  CollectScope collect;
  for (auto _ : st) {
    buildTube(samples, 0.5 * p.lc.params.diameter, static_cast<int>(st.range(1)), &v, &n);
    benchmark::DoNotOptimize(v.data());
  }
}

void solveCenterlineTubeBM(benchmark::State& st) {
  const Prepared& p = prepared("paper");
  std::vector<CenterlineSample> samples;
  std::vector<Vec3> v, n;
  CollectScope collect;
  for (auto _ : st) {
    const Solution s = solveWrench(p.rod, p.lc.force, p.lc.torque);
    sampleCenterline(s.branches[nearestBranch(s, p.lc.target_beta)], static_cast<std::size_t>(st.range(0)), &samples);
    buildTube(samples, 0.5 * p.lc.params.diameter, static_cast<int>(st.range(1)), &v, &n);
    benchmark::DoNotOptimize(v.data());
  }
}

/// The stability verdict the node attaches to every answer: the selected branch held at both ends (default
/// options: margin to 2 L, no mode samples).
void helixStabilityBM(benchmark::State& st, std::string id) {
  const Prepared& p = prepared(id);
  CollectScope collect;
  for (auto _ : st) {
    const StabilityVerdict v = helixStability(p.rod, p.branch);
    benchmark::DoNotOptimize(v.margin);
  }
}

// ---------------------------------------------------------------------------------------------------------------
// The clamped rod (clamped.h): the chart, the two boundary-value problems cold and warm, and their verdicts.

/// A base wrench on the paper rod, dimensionless (n L^2/A, m(0) L/A).
struct ChartCase {
  const char* id;
  Vec3 n, m0;
};

const std::vector<ChartCase>& chartCases() {
  static const std::vector<ChartCase> c = {
      {"generic", Vec3(0.56, -3.7, 0.74), Vec3(0.08, 1.6, -2.4)},  // 3-D, tension along -y
      {"compressed", Vec3(-12.0, 1.5, -0.7), Vec3(0.4, 2.0, -1.1)},
      {"planar", Vec3(-2.0, 5.0, 0.0), Vec3(0.0, 0.0, 1.5)},
      {"coil", Vec3(10.0, 0.0, 0.0), Vec3(60.0, 80.0, 0.0)},  // about 13 turns
  };
  return c;
}

Rod paperClampedRod() { return Rod::fromParameters(paperRod()); }

ClampedRod chartOf(const ChartCase& c) {
  const Rod rod = paperClampedRod();
  const double A = rod.stiffness.A, L = rod.length;
  return clampedRod(rod, c.n * (A / (L * L)), c.m0 * (A / L));
}

void clampedRodBM(benchmark::State& st, ChartCase c) {
  const Rod rod = paperClampedRod();
  const double A = rod.stiffness.A, L = rod.length;
  const Vec3 n = c.n * (A / (L * L)), m0 = c.m0 * (A / L);
  CollectScope collect;
  for (auto _ : st) {
    ClampedRod r = clampedRod(rod, n, m0);
    benchmark::DoNotOptimize(r.u0);
  }
}

void clampedPoseBM(benchmark::State& st, ChartCase c) {
  const ClampedRod r = chartOf(c);
  double s = r.rod.length;
  CollectScope collect;
  for (auto _ : st) {
    const Pose P = clampedPose(r, s);
    benchmark::DoNotOptimize(P.position.data());
    s = s == r.rod.length ? 0.99 * s : r.rod.length;  // two arc lengths (no caching)
  }
}

/// The chart's derivative: built and evaluated at the tip (the Newton matrix of CLAMPED_POSE), or evaluated only
/// (one more arc length of a built ClampedJacobian: the cost per sample of a verdict), or d m(L)/d m(0) at fixed n
/// (CLAMPED_WRENCH's Newton matrix).
void clampedJacobianBM(benchmark::State& st, ChartCase c, int what) {
  const ClampedRod r = chartOf(c);
  const ClampedJacobian built(r);
  double s = r.rod.length;
  CollectScope collect;
  for (auto _ : st) {
    if (what == 0) {
      const ClampedJacobian J(r);
      benchmark::DoNotOptimize(J.at(s)(0, 0));
    } else if (what == 1) {
      benchmark::DoNotOptimize(built.at(s)(0, 0));
      s = s == r.rod.length ? 0.99 * s : r.rod.length;
    } else {
      benchmark::DoNotOptimize(clampedTipMomentJacobian(r)(0, 0));
    }
  }
}

/// The clamped benchmark problems (evr_clamped's w_3d, p_3d): the load, or the pose, and 95 % of it (warm start).
struct ClampedProblem {
  Rod rod;
  bool pose = false;
  Vec3 F, M;
  Pose tip;
  ClampedEquilibrium previous;
};

const ClampedProblem& clampedProblem(bool pose) {
  static ClampedProblem cache[2];
  static bool ready[2] = {false, false};
  ClampedProblem& p = cache[pose ? 1 : 0];
  if (ready[pose ? 1 : 0]) return p;
  p.rod = paperClampedRod();
  p.pose = pose;
  const double A = p.rod.stiffness.A, L = p.rod.length;
  ClampedOptions o;
  o.find_others = false;
  if (!pose) {
    p.F = Vec3(1.0, 2.0, -1.5) * (A / (L * L));
    p.M = Vec3(0.5, 0.3, 1.0) * (A / L);
    p.previous = solveClampedWrench(p.rod, 0.95 * p.F, 0.95 * p.M, o).selected;
  } else {
    const Vec3 rv(0.5, 0.3, -0.4);
    p.tip = Pose{Vec3(0.6, 0.3, 0.3) * L, Quat(Eigen::AngleAxisd(rv.norm(), rv.normalized()))};
    const Pose at{0.05 * Vec3(L, 0, 0) + 0.95 * p.tip.position, Quat::Identity().slerp(0.95, p.tip.orientation)};
    p.previous = solveClampedPose(p.rod, at, o).selected;
  }
  ready[pose ? 1 : 0] = true;
  return p;
}

void clampedSolveBM(benchmark::State& st, bool pose, bool warm) {
  const ClampedProblem& p = clampedProblem(pose);
  ClampedOptions o;
  o.find_others = false;
  CollectScope collect;
  for (auto _ : st) {
    const ClampedSolution s = pose ? (warm ? continueClampedPose(p.rod, p.previous, p.tip, o)
                                           : solveClampedPose(p.rod, p.tip, o))
                                   : (warm ? continueClampedWrench(p.rod, p.previous, p.F, p.M, o)
                                           : solveClampedWrench(p.rod, p.F, p.M, o));
    benchmark::DoNotOptimize(s.selected.residual);
  }
}

/// The verdict of a clamped equilibrium: the chart of a ChartCase read as held at both ends or as a cantilever.
void clampedStabilityBM(benchmark::State& st, ChartCase c, bool held) {
  const ClampedEquilibrium e = clampedEquilibrium(chartOf(c));
  const Rod rod = paperClampedRod();
  CollectScope collect;
  for (auto _ : st) {
    const StabilityVerdict v = clampedStability(rod, e, clampedBoundary(held));
    benchmark::DoNotOptimize(v.margin);
  }
}

void cosseratBM(benchmark::State& st, Stepper stepper, double tol, std::size_t steps) {
  const Prepared& p = prepared("paper");
  const CosseratState tip = tipState(p.branch);
  CosseratOptions o;
  o.stepper = stepper;
  o.abs_tol = o.rel_tol = tol;
  o.fixed_steps = steps;
  std::size_t evals = 0;
  CollectScope collect;
  for (auto _ : st) {
    const CosseratResult r = integrateCosserat(p.rod.stiffness, tip, p.rod.length, 0.0, 11, o);
    evals = r.evaluations;
    benchmark::DoNotOptimize(r.states.data());
  }
  st.counters["rhs_evals"] = static_cast<double>(evals);
}

void discreteRodBM(benchmark::State& st) {
  const Prepared& p = prepared("paper");
  DiscreteRod dr = discreteRodFor(p.rod, p.branch, static_cast<std::size_t>(st.range(0)));
  dr.perturb(0.01, 1);
  const std::vector<Vec3> start = dr.tangents();
  int iters = 0;
  CollectScope collect;
  for (auto _ : st) {
    dr.setTangents(start);  // O(N), part of the timed work
    const DiscreteRodResult r = dr.solve();
    iters = r.iterations;
    benchmark::DoNotOptimize(r.residual);
  }
  st.counters["newton_iterations"] = iters;
}

/// Console output as usual, and the per-iteration real time of every run kept for the ratio table.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  /// Colours only on a terminal (a file or pipe, e.g. docs/performance.md's, gets plain text).
  RatioReporter() : ConsoleReporter(isatty(fileno(stdout)) ? OO_Defaults : OO_Tabular) {}
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      if (r.error_occurred) continue;
      // Individual repetitions, or (--benchmark_report_aggregates_only) the median aggregate.
      const bool median_aggregate = r.run_type == Run::RT_Aggregate && r.aggregate_name == "median";
      if (r.run_type != Run::RT_Iteration && !median_aggregate) continue;
      const double unit = benchmark::GetTimeUnitMultiplier(r.time_unit);
      const Times t{r.GetAdjustedRealTime() / unit, r.GetAdjustedCPUTime() / unit};
      const std::string name = r.run_name.str();
      if (!times_.count(name) && !aggregate_.count(name)) order_.push_back(name);
      if (median_aggregate)
        aggregate_[name] = t;
      else
        times_[name].push_back(t);
    }
  }
  /// The table: real (wall) and CPU time, each as a ratio to the baseline solveWrench/paper and to the machine
  /// yardstick (64 sin calls) of the same run. On a shared machine the wall time also counts the time other jobs
  /// hold the core; the CPU time does not.
  void printRatios() const {
    auto median = [](std::vector<double> v) {
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      return v[v.size() / 2];
    };
    std::map<std::string, Times> med;
    for (const auto& kv : aggregate_) med[kv.first] = kv.second;
    for (const auto& kv : times_) {
      std::vector<double> re, cp;
      for (const Times& t : kv.second) re.push_back(t.real), cp.push_back(t.cpu);
      med[kv.first] = Times{median(re), median(cp)};
    }
    const Times base = med.count(kBaseline) ? med.at(kBaseline) : Times{};
    const Times mach = med.count(kMachine) ? med.at(kMachine) : Times{};
    auto ratio = [](double x, double y) { return y > 0 ? x / y : 0.0; };
    std::printf("\nRatios to the baseline %s measured in this run (median over repetitions)\n", kBaseline);
    std::printf("%-44s %14s %14s %14s %14s %14s\n", "benchmark", "real time", "x solveWrench", "x 64 sin calls",
                "CPU time", "CPU x 64 sin");
    for (const std::string& n : order_) {
      const Times t = med.at(n);
      std::printf("%-44s %11.4g ns %14.4g %14.4g %11.4g ns %14.4g\n", n.c_str(), t.real * 1e9,
                  ratio(t.real, base.real), ratio(t.real, mach.real), t.cpu * 1e9, ratio(t.cpu, mach.cpu));
    }
  }

 private:
  struct Times {
    double real = 0.0, cpu = 0.0;  // [s]
  };
  std::map<std::string, std::vector<Times>> times_;
  std::map<std::string, Times> aggregate_;
  std::vector<std::string> order_;
};

/// Removes --profile_iterations=N from argv (Google Benchmark would reject it); 0 when absent.
long takeProfileIterations(int* argc, char** argv) {
  const std::string flag = "--profile_iterations=";
  long n = 0;
  int w = 1;
  for (int r = 1; r < *argc; ++r) {
    const std::string a = argv[r];
    if (a.compare(0, flag.size(), flag) == 0) {
      n = std::strtol(a.c_str() + flag.size(), nullptr, 10);
      if (n <= 0) {
        std::fprintf(stderr, "bench_core: %s needs a positive count\n", a.c_str());
        std::exit(2);
      }
    } else {
      argv[w++] = argv[r];
    }
  }
  *argc = w;
  return n;
}

}  // namespace

int main(int argc, char** argv) {
  const long profile_iterations = takeProfileIterations(&argc, argv);
  std::vector<benchmark::internal::Benchmark*> all;
  all.push_back(benchmark::RegisterBenchmark(kMachine, referenceSin));
  all.push_back(benchmark::RegisterBenchmark("reference/steady_clock_now", clockBM));
  for (const char* id : {"paper", "many_turns", "microwire", "compressed", "table1"})
    all.push_back(
        benchmark::RegisterBenchmark((std::string("solveWrench/") + id).c_str(), solveWrenchBM, std::string(id)));
  for (const char* id : {"paper", "many_turns", "microwire", "compressed", "table1"}) {
    all.push_back(benchmark::RegisterBenchmark((std::string("solveWrenchSelected/") + id).c_str(), solveSelectedBM,
                                               std::string(id), false));
    all.push_back(benchmark::RegisterBenchmark((std::string("solveWrenchSelected/") + id + "/previous").c_str(),
                                               solveSelectedBM, std::string(id), true));
  }
  all.push_back(benchmark::RegisterBenchmark("solveAxial/paper", solveAxialBM));
  for (const char* id : {"paper", "many_turns", "microwire", "compressed", "table1"})
    all.push_back(benchmark::RegisterBenchmark((std::string("helixStability/") + id).c_str(), helixStabilityBM,
                                               std::string(id)));
  for (const ChartCase& c : chartCases()) {
    all.push_back(benchmark::RegisterBenchmark((std::string("clampedRod/") + c.id).c_str(), clampedRodBM, c));
    all.push_back(benchmark::RegisterBenchmark((std::string("clampedPose/") + c.id).c_str(), clampedPoseBM, c));
    all.push_back(
        benchmark::RegisterBenchmark((std::string("clampedJacobian/") + c.id).c_str(), clampedJacobianBM, c, 0));
    all.push_back(
        benchmark::RegisterBenchmark((std::string("clampedJacobian.at/") + c.id).c_str(), clampedJacobianBM, c, 1));
    all.push_back(benchmark::RegisterBenchmark((std::string("clampedTipMomentJacobian/") + c.id).c_str(),
                                               clampedJacobianBM, c, 2));
  }
  for (bool pose : {false, true})
    for (bool warm : {false, true})
      all.push_back(benchmark::RegisterBenchmark(
          (std::string(pose ? "clampedSolvePose/" : "clampedSolveWrench/") + (warm ? "warm" : "cold")).c_str(),
          clampedSolveBM, pose, warm));
  for (const ChartCase& c : chartCases())
    for (bool held : {true, false})
      all.push_back(benchmark::RegisterBenchmark(
          (std::string("clampedStability/") + (held ? "both_ends/" : "cantilever/") + c.id).c_str(),
          clampedStabilityBM, c, held));
  all.push_back(benchmark::RegisterBenchmark("sampleCenterline", sampleCenterlineBM)->Arg(200));
  all.push_back(benchmark::RegisterBenchmark("buildTube", buildTubeBM)->Args({200, 16}));
  all.push_back(benchmark::RegisterBenchmark("solve+centerline+tube", solveCenterlineTubeBM)->Args({200, 16}));
  all.push_back(benchmark::RegisterBenchmark("integrateCosserat/rk8pd_tol1e-6", cosseratBM, Stepper::RK8PD, 1e-6, 0));
  all.push_back(
      benchmark::RegisterBenchmark("integrateCosserat/rk8pd_tol1e-10", cosseratBM, Stepper::RK8PD, 1e-10, 0));
  all.push_back(benchmark::RegisterBenchmark("integrateCosserat/rkf45_tol1e-6", cosseratBM, Stepper::RKF45, 1e-6, 0));
  all.push_back(
      benchmark::RegisterBenchmark("integrateCosserat/rkf45_tol1e-10", cosseratBM, Stepper::RKF45, 1e-10, 0));
  all.push_back(benchmark::RegisterBenchmark("integrateCosserat/rk4_100", cosseratBM, Stepper::RK4, 0.0, 100));
  all.push_back(benchmark::RegisterBenchmark("integrateCosserat/rk4_1000", cosseratBM, Stepper::RK4, 0.0, 1000));
  all.push_back(benchmark::RegisterBenchmark("DiscreteRod::solve", discreteRodBM)
                    ->Arg(64)
                    ->Arg(256)
                    ->Arg(1024)
                    ->Unit(benchmark::kMicrosecond));
  if (profile_iterations > 0) {
    for (benchmark::internal::Benchmark* b : all) b->Iterations(profile_iterations)->Repetitions(1);
    for (const LoadCase& lc : standardCases()) prepared(lc.id);  // fill the cache outside the collected loops
    clampedProblem(false);
    clampedProblem(true);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter rep;
  benchmark::RunSpecifiedBenchmarks(&rep);
  rep.printRatios();
  benchmark::Shutdown();
  return 0;
}
