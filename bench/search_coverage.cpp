// The completeness of the search for every equilibrium of a clamped rod (clamped_search.h, issue 15) against an
// independent multi-start of the shooting reference, on hard held-tip poses and dead loads of the steel rod;
// and its cost. Writes a markdown report (docs/clamped.md quotes it):
//   search_coverage [--starts 200] [--quick] [--random 200] [--everywhere 240] [--out docs/data]
//                   [--recall-only] [--neighbours 512] [--max-starts 320] [--no-early-exits] [--one-thread]
// --random N: also N random stable equilibria of each kind (base wrenches drawn in the box, kept when STABLE), their
// own tip pose / tip load solved: is the known equilibrium in the answer? And the cost of every query (median of 3:
// the search alone, the solve with its search, the continuation alone as the same run's baseline).
// --recall-only: only the --random rows (no reference, no cost table), with the search's budget set by --neighbours
// (atlas samples looked at) and --max-starts (Newton runs, held tip): recall against budget; --no-early-exits: the
// Newton runs without their early exits (ClampedSearchOptions::early_exits), the baseline of that change;
// --one-thread: the search on the calling thread alone (ClampedSearchOptions::threads 1: the same equilibria).
// --everywhere N: N random held tips in the ball |r| < 0.97 L (any orientation) and 96 hard dead pulls, each settled
// by the node's rule: is every one answered, and stable?
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "search_reference.h"

#include "helix_rod/stability/clamped_stability.h"
#include "helix_rod/util.h"

using namespace helix_rod::core;
using namespace helix_rod::core::search_reference;

namespace {

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string loadAverage() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return a + " " + b + " " + c;
}

/// Median wall time [s] of @p reps calls of f.
template <class F>
double median(int reps, F f) {
  std::vector<double> t;
  for (int i = 0; i < reps; ++i) {
    const double t0 = now();
    f();
    t.push_back(now() - t0);
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

/// Recall on random stable equilibria: base wrenches drawn in the box (held: n up to 60 per component or a tension
/// up to 200 with a twist up to 25, m up to 12; cantilever: n up to 40, m up to 8, or the same tension), kept when
/// the verdict along the chart is STABLE; their own target solved with the search: is the known one in the answer?
void randomRecall(const Rod& rod, int n, bool held, const ClampedOptions& opt, std::ostringstream* md) {
  const double A = rod.stiffness.A, L = rod.length;
  std::mt19937 g(held ? 11u : 12u);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int tried = 0, hit = 0;
  double t_total = 0.0;
  std::vector<double> times;
  while (tried < n) {
    const double fb = held ? 60.0 : 40.0, mb = held ? 12.0 : 8.0;
    Eigen::Matrix<double, 6, 1> x;
    x << fb * u(g), fb * u(g), fb * u(g), mb * u(g), mb * u(g), mb * u(g);
    if (u(g) > 0.5) {
      x[0] = 100.0 + 100.0 * u(g);
      x[3] = 25.0 * u(g);
    }
    if (x.head<3>().norm() > kSearchForceBox || x.tail<3>().norm() > kSearchMomentBox) continue;
    const ClampedRod c = clampedRod(rod, x.head<3>() * (A / (L * L)), x.tail<3>() * (A / L));
    if (!c.ok) continue;
    const ClampedEquilibrium e = clampedEquilibrium(c);
    if (clampedStability(rod, e, clampedBoundary(held)).stability != Stability::STABLE) continue;
    ++tried;
    const double t0 = now();
    const ClampedSolution sol =
        held ? solveClampedPose(rod, e.tip_pose, opt) : solveClampedWrench(rod, e.base_force, e.tip_moment, opt);
    times.push_back(now() - t0);
    t_total += times.back();
    bool found = false;
    std::vector<const ClampedEquilibrium*> all;
    if (sol.ok()) all.push_back(&sol.selected);
    for (const ClampedEquilibrium& o : sol.others) all.push_back(&o);
    for (const ClampedEquilibrium* f : all) {
      Eigen::Matrix<double, 6, 1> y;
      y << f->base_force * (L * L / A), f->base_moment * (L / A);
      found = found || (y - x).norm() <= 1e-5 * (1.0 + x.norm());
    }
    hit += found;
  }
  std::sort(times.begin(), times.end());
  *md << "| random stable " << (held ? "held-tip" : "dead-load") << " equilibria (search: "
      << (held ? opt.search.neighbours : std::max(1, opt.search.neighbours / 8))
      << " samples, " << (held ? opt.search.max_starts : opt.search.max_starts_wrench) << " starts"
      << (opt.search.early_exits ? "" : ", no early exits") << (opt.search.threads > 1 ? "" : ", one thread") << ") | "
      << tried
      << " | " << hit << " ("
      << 100.0 * hit / std::max(1, tried) << " %) | " << times[times.size() / 2] * 1e3 << " | "
      << times[times.size() * 9 / 10] * 1e3 << " |\n";
  std::printf("random stable %s: %d of %d found (median %.2f ms)\n", held ? "held" : "dead", hit, tried,
              times[times.size() / 2] * 1e3);
}

/// Every pose answered? @p n held tip poses uniform in the ball |r| < 0.97 L with a uniformly random orientation
/// (four seeds), each solved cold with its search and settled by the node's rule; and 24 random pull directions
/// (tip moment 5 A/L, random direction) at pulls of 100-3000 A/L^2. Counted: STABLE, answered but not STABLE,
/// NO_EQUILIBRIUM, and how many answers are segmented charts (clamped.h: beyond ~600 A/L^2 of tension).
void everywhere(const Rod& rod, int n, std::ostringstream* md) {
  const double A = rod.stiffness.A, L = rod.length;
  auto row = [&](const std::string& what, const std::vector<double>& times, int stable, int other, int none, int seg,
                 double t_max) {
    std::vector<double> t = times;
    std::sort(t.begin(), t.end());
    *md << "| " << what << " | " << t.size() << " | " << stable << " | " << other << " | " << none << " | " << seg
        << " | " << (t.empty() ? 0.0 : t[t.size() / 2] * 1e3) << " | " << (t.empty() ? 0.0 : t[t.size() * 9 / 10] * 1e3)
        << " | " << t_max * 1e3 << " |\n";
    std::printf("%s: %zu, stable %d, other %d, none %d, segmented %d\n", what.c_str(), t.size(), stable, other, none,
                seg);
  };
  *md << "\n| every target answered? | count | STABLE | answered, not STABLE | NO_EQUILIBRIUM | of them segmented "
         "| median query [ms] | 90th percentile [ms] | largest [ms] |\n|---|---|---|---|---|---|---|---|---|\n";
  {
    std::vector<double> times;
    int stable = 0, other = 0, none = 0, seg = 0;
    double t_max = 0.0;
    const int per = std::max(1, n / 4);
    for (unsigned seed : {11u, 23u, 31u, 47u}) {
      std::mt19937 g(seed);
      std::uniform_real_distribution<double> u(-1.0, 1.0);
      std::normal_distribution<double> gauss(0.0, 1.0);
      for (int i = 0; i < per; ++i) {
        Vec3 r;
        do r = Vec3(u(g), u(g), u(g));
        while (r.norm() > 1.0);
        const Quat q = Quat(gauss(g), gauss(g), gauss(g), gauss(g)).normalized();
        const Pose tip{0.97 * L * r, q};
        const double t0 = now();
        ClampedSolution sol = solveClampedPose(rod, tip);
        const SettledRod st = settleClamped(rod, &sol, ClampedTarget{true, Vec3::Zero(), Vec3::Zero(), tip});
        times.push_back(now() - t0);
        t_max = std::max(t_max, times.back());
        if (!sol.ok()) {
          ++none;
          std::printf("  no equilibrium at |r| = %.3f L: %s\n", r.norm() * 0.97, sol.message.c_str());
          continue;
        }
        seg += sol.selected.rod.segmented();
        if (st.verdict.stability == Stability::STABLE) ++stable;
        else ++other;
      }
    }
    row("random held tips within 0.97 L of the base, any orientation", times, stable, other, none, seg, t_max);
  }
  for (double pull : {100.0, 300.0, 1000.0, 3000.0}) {
    std::vector<double> times;
    int stable = 0, other = 0, none = 0, seg = 0;
    double t_max = 0.0;
    std::mt19937 g(static_cast<unsigned>(pull));
    std::normal_distribution<double> gauss(0.0, 1.0);
    for (int i = 0; i < 24; ++i) {
      const Vec3 F = Vec3(gauss(g), gauss(g), gauss(g)).normalized() * (pull * A / (L * L));
      const Vec3 M = Vec3(gauss(g), gauss(g), gauss(g)).normalized() * (5.0 * A / L);
      const double t0 = now();
      ClampedSolution sol = solveClampedWrench(rod, F, M);
      const SettledRod st = settleClamped(rod, &sol, ClampedTarget{false, F, M, Pose()});
      times.push_back(now() - t0);
      t_max = std::max(t_max, times.back());
      if (!sol.ok()) {
        ++none;
        continue;
      }
      seg += sol.selected.rod.segmented();
      if (st.verdict.stability == Stability::STABLE) ++stable;
      else ++other;
    }
    row("dead loads pulling " + std::to_string(static_cast<int>(pull)) + " A/L^2, tip moment 5 A/L, random directions",
        times, stable, other, none, seg, t_max);
  }
}

}  // namespace

int main(int argc, char** argv) {
  int starts = 200, random = 0, everywhere_n = 0;
  bool quick = false, recall_only = false;
  ClampedOptions recall_opt;
  std::string out;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--starts") && i + 1 < argc) starts = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--quick")) quick = true;
    else if (!std::strcmp(argv[i], "--out") && i + 1 < argc) out = argv[++i];
    else if (!std::strcmp(argv[i], "--random") && i + 1 < argc) random = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--everywhere") && i + 1 < argc) everywhere_n = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--recall-only")) recall_only = true;
    else if (!std::strcmp(argv[i], "--neighbours") && i + 1 < argc) recall_opt.search.neighbours = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--max-starts") && i + 1 < argc) recall_opt.search.max_starts = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--no-early-exits")) recall_opt.search.early_exits = false;
    else if (!std::strcmp(argv[i], "--one-thread")) recall_opt.search.threads = 1;
    else {
      const bool help = !std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h");
      std::fprintf(help ? stdout : stderr,
                   "%susage: search_coverage [--starts 200] [--quick] [--random N] [--everywhere N] [--out DIR]\n"
                   "                       [--recall-only] [--neighbours 512] [--max-starts 320] [--no-early-exits]\n"
                   "                       [--one-thread]\n"
                   "(each flag with a value needs it; the header of bench/search_coverage.cpp says what they do)\n",
                   help ? "" : ("unknown or incomplete option '" + std::string(argv[i]) + "'\n").c_str());
      return help ? 0 : 2;
    }
  }
  if (recall_only && random <= 0) {
    std::fprintf(stderr, "--recall-only needs --random N (N > 0)\n");
    return 2;
  }
  if (recall_only && everywhere_n > 0) {
    std::fprintf(stderr, "--recall-only runs only the --random rows: drop --everywhere\n");
    return 2;
  }
  if (quick) starts = std::min(starts, 40);
  const Rod rod = steelRod();
  const auto tb = std::chrono::steady_clock::now();
  const ClampedAtlasInfo info = clampedAtlasInfo(rod);
  const double build = secondsSince(tb);
  std::ostringstream md;
  md << "Atlas (nu = 0.3, C/A = " << info.torsion_ratio << "): built in " << build << " s (" << info.evaluations
     << " chart evaluations; " << info.lattice_nodes << " lattice nodes, " << info.held_nodes << " held-stable, "
     << info.dead_nodes << " cantilever-stable), " << info.held_samples << " pose samples, " << info.dead_samples
     << " load samples, " << info.bytes / 1e6 << " MB.\n\n";
  int tb_ = 0, tr = 0, tp = 0;
  if (!recall_only) {
    md << "Reference: " << starts << " random starts per target (reference/multistart.h), polished to 1e-13.\n\n";
    md << "| target | reference distinct | stable: both | reference only | product only | product [ms] | reference [s] |\n";
    md << "|---|---|---|---|---|---|---|\n";
    std::vector<Target> targets = hardPoses();
    for (const Target& t : hardLoads()) targets.push_back(t);
    for (const Target& t : targets) {
      const Coverage c = compare(rod, t, starts, !quick);
      tb_ += c.stable_both;
      tr += c.stable_reference_only;
      tp += c.stable_product_only;
      md << "| " << (t.held ? "pose " : "load ") << t.name << " | " << c.reference << " | " << c.stable_both << " | "
         << c.stable_reference_only << " | " << c.stable_product_only << " | " << c.product_seconds * 1e3 << " | "
         << c.reference_seconds << " |\n";
      std::printf("%-70s ref %3d  stable both %2d ref-only %2d product-only %2d  (%.2f ms)\n", t.name.c_str(), c.reference,
                  c.stable_both, c.stable_reference_only, c.stable_product_only, c.product_seconds * 1e3);
      for (const Found& f : c.all)
        if (f.stability == Stability::STABLE && !f.in_product)
          std::printf("    missed: x = (%.3f %.3f %.3f | %.3f %.3f %.3f) margin %.4f hessian %.3g\n", f.x[0], f.x[1], f.x[2],
                      f.x[3], f.x[4], f.x[5], f.margin, f.hessian);
      std::fflush(stdout);
    }
    md << "| **total** | | **" << tb_ << "** | **" << tr << "** | **" << tp << "** | | |\n";
    // Cost per query, medians of 3 (the atlas is built): the search alone, the solve with its search (find_others, the
    // service's call), the continuation alone (find_others false: the node's warm path, here cold) as the baseline.
    md << "\nCost per query (median of 3; load average " << loadAverage() << " on 2 shared cores):\n\n";
    md << "| target | search alone [ms] | solve with search [ms] | continuation alone [ms] | search / continuation "
          "| search without early exits [ms] | with / without | search on one thread [ms] | two threads / one |\n";
    md << "|---|---|---|---|---|---|---|---|---|\n";
    ClampedOptions none;
    none.find_others = false;
    ClampedSearchOptions no_exits;  // the baseline of the Newton runs' early exits (clamped.h), same run
    no_exits.early_exits = false;
    ClampedSearchOptions one_thread;  // the baseline of the two threads (ClampedSearchOptions::threads), same run
    one_thread.threads = 1;
    for (const Target& t : targets) {
      const double A = rod.stiffness.A, L = rod.length;
      const Vec3 F = t.force * (A / (L * L)), M = t.torque * (A / L);
      const Pose tip{t.tip.position * L, t.tip.orientation};
      const double ts = median(3, [&] { t.held ? searchClampedPose(rod, tip) : searchClampedWrench(rod, F, M); });
      const double tf = median(3, [&] { t.held ? solveClampedPose(rod, tip) : solveClampedWrench(rod, F, M); });
      const double tc =
          median(3, [&] { t.held ? solveClampedPose(rod, tip, none) : solveClampedWrench(rod, F, M, none); });
      const double tn = median(
          3, [&] { t.held ? searchClampedPose(rod, tip, no_exits) : searchClampedWrench(rod, F, M, no_exits); });
      const double t1 = median(
          3, [&] { t.held ? searchClampedPose(rod, tip, one_thread) : searchClampedWrench(rod, F, M, one_thread); });
      md << "| " << (t.held ? "pose " : "load ") << t.name << " | " << ts * 1e3 << " | " << tf * 1e3 << " | "
         << tc * 1e3 << " | " << ts / tc << " | " << tn * 1e3 << " | " << ts / tn << " | " << t1 * 1e3 << " | "
         << ts / t1 << " |\n";
    }
  }
  if (random > 0) {
    md << "\n| known stable equilibria | count | found | median query [ms] | 90th percentile [ms] |\n|---|---|---|---|---|\n";
    randomRecall(rod, random, true, recall_opt, &md);
    randomRecall(rod, random, false, recall_opt, &md);
  }
  if (everywhere_n > 0) everywhere(rod, everywhere_n, &md);
  md << "\nMeasured " << loadAverage() << " (load average at the end).\n";
  if (!recall_only) std::printf("total stable: both %d, reference only %d, product only %d\n", tb_, tr, tp);
  if (!out.empty()) {
    // --recall-only appends its rows (one run per budget) to search_recall.md.
    std::ofstream f(out + (recall_only ? "/search_recall.md" : "/search_coverage.md"),
                    recall_only ? std::ios::app : std::ios::trunc);
    f << md.str();
  }
  return 0;
}
