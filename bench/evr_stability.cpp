// Stability of equilibria in error_vs_runtime: cost per test (every path) and the stability map of the helical
// branches over the load plane. See evr_stability.h and docs/stability_of_equilibria.md.
#include "evr_stability.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "bench_common.h"
#include "helix_rod/reference/cosserat.h"
#include "helix_rod/reference/discrete_rod.h"
#include "helix_rod/stability/clamped_stability.h"
#include "helix_rod/stability/stability.h"

namespace helix_rod::core {
namespace bench {

namespace {

struct CostRow {
  std::string load, test, path;
  std::string verdict;
  double lstar = 0.0;  // critical_length
  int steps = 0;
  double time = 0.0;   // median [s]
  double ratio = 0.0;  // time / closed-form solve of the same load
};

std::string us(double t) {
  char b[32];
  std::snprintf(b, sizeof b, t < 1e-3 ? "%.3g us" : "%.3g ms", t < 1e-3 ? t * 1e6 : t * 1e3);
  return b;
}

/// A general (non-helical) equilibrium: the rod defined by a base wrench (dimensionless magnitudes).
CosseratState generalBase(const Rod& rod, const Vec3& n_scaled, const Vec3& m_scaled) {
  const double A = rod.stiffness.A, L = rod.length;
  CosseratState st;
  st.D.col(0) = Vec3::UnitY();
  st.D.col(1) = Vec3::UnitZ();
  st.D.col(2) = Vec3::UnitX();
  st.n = n_scaled * (A / (L * L));
  st.m = m_scaled * (A / L);
  return st;
}

/// The discretised rod's check of the same equilibrium (the reference method), N segments.
double discreteCheck(const Rod& rod, const CosseratState& base, std::size_t N, bool cantilever) {
  const CosseratResult r = integrateCosserat(rod.stiffness, base, 0.0, rod.length, N + 1);
  if (!cantilever) {
    HeldDiscreteRod dr = heldDiscreteRodFrom(rod.stiffness, rod.length, r.states);
    dr.solve();
    return dr.hessian().min_eigenvalue;
  }
  DiscreteRod dr(rod.stiffness, rod.length, N);
  dr.setClamp(base.r, base.D);
  dr.setLoad(r.states.back().n, r.states.back().m);
  std::vector<Vec3> x;
  for (const CosseratState& s : r.states) x.push_back(s.r);
  dr.setFromNodes(x);
  dr.solve();
  return dr.cantileverHessian().min_eigenvalue;
}

std::vector<CostRow> measureCosts(bool quick, double budget) {
  std::vector<CostRow> rows;
  auto add = [&](const std::string& load, const std::string& test, const std::string& path,
                 const StabilityVerdict& v, double t, double t_solve) {
    CostRow r;
    r.load = load;
    r.test = test;
    r.path = path;
    r.verdict = toString(v.stability);
    r.lstar = v.critical_length;
    r.steps = v.steps;
    r.time = t;
    r.ratio = t_solve > 0.0 ? t / t_solve : 0.0;
    rows.push_back(r);
    std::printf("  %-12s %-13s %-34s %-9s l*/L %-9.6f steps %4d  %10s  x%.3g\n", load.c_str(), test.c_str(),
                path.c_str(), r.verdict.c_str(), r.lstar, r.steps, us(t).c_str(), r.ratio);
  };
  std::printf("\nStability of equilibria: cost per test (ratio: time / closed-form solve of the same load: "
              "solveWrench; clamped rows: the clamped solver)\n");
  // Helices: the compared branch of each standard load.
  for (const LoadCase& lc : standardCases()) {
    const Rod rod = Rod::fromParameters(lc.params);
    const Solution sol = solveWrench(rod, lc.force, lc.torque);
    if (!sol.ok()) continue;
    const HelixBranch& b = sol.branches[nearestBranch(sol, lc.target_beta)];
    const double t_solve = medianTime(
                               [&] {
                                 const Solution s = solveWrench(rod, lc.force, lc.torque);
                                 return s.branches.empty() ? 0.0 : s.branches.back().beta;
                               },
                               budget)
                               .median;
    StabilityOptions cf, cf1, integ;
    cf1.horizon = 1.0;
    integ.closed_form = false;
    const StateEvaluator exact = helixEvaluator(b);
    const CosseratState base = helixBaseState(b);
    struct Setting {
      const char* test;
      const char* path;
      StabilityBoundary bd;
      const StabilityOptions* opt;
      bool evaluator;
    };
    std::vector<Setting> settings = {
        {"both ends", "helix: matrix exponential", StabilityBoundary::BOTH_CLAMPED, &cf, false},
        {"both ends", "helix: exponential, horizon 1", StabilityBoundary::BOTH_CLAMPED, &cf1, false},
        {"cantilever", "helix: matrix exponential", StabilityBoundary::CANTILEVER, &cf, false},
    };
    if (!quick || lc.id == "paper") {
      settings.push_back({"both ends", "integrated (rk8pd)", StabilityBoundary::BOTH_CLAMPED, &integ, false});
      settings.push_back({"both ends", "integrated along exact state", StabilityBoundary::BOTH_CLAMPED, &integ, true});
      settings.push_back({"cantilever", "integrated (rk8pd)", StabilityBoundary::CANTILEVER, &integ, false});
    }
    for (const Setting& s : settings) {
      StabilityVerdict v;
      const double t = medianTime(
                           [&] {
                             v = s.evaluator ? equilibriumStability(rod, base, s.bd, *s.opt, exact)
                                             : equilibriumStability(rod, base, s.bd, *s.opt);
                             return v.margin;
                           },
                           budget)
                           .median;
      add(lc.id, s.test, s.path, v, t, t_solve);
    }
    if (lc.id == "paper") {
      for (std::size_t N : quick ? std::vector<std::size_t>{32} : std::vector<std::size_t>{32, 64}) {
        for (int cant = 0; cant < 2; ++cant) {
          StabilityVerdict v = helixStability(rod, b, cf, cant ? StabilityBoundary::CANTILEVER
                                                               : StabilityBoundary::BOTH_CLAMPED);
          const double t =
              medianTime([&] { return discreteCheck(rod, base, N, cant != 0); }, budget, 3, 21).median;
          add(lc.id, cant ? "cantilever" : "both ends", "discrete Hessian N = " + std::to_string(N), v, t, t_solve);
        }
      }
    }
  }
  // General clamped equilibria (integrated path): rods defined by random base wrenches.
  std::mt19937 g(2024);
  std::normal_distribution<double> nd(0.0, 1.0);
  const Rod rod = Rod::fromParameters(paperRod());
  const int n_general = quick ? 2 : 4;
  for (int i = 0; i < n_general; ++i) {
    const Vec3 n_s = (2.0 + 8.0 * i) * Vec3(nd(g), nd(g), nd(g)).normalized();
    const Vec3 m_s = (1.5 + 2.0 * i) * Vec3(nd(g), nd(g), nd(g)).normalized();
    const CosseratState base = generalBase(rod, n_s, m_s);
    const std::string id = "general_" + std::to_string(i);
    // The same equilibrium as a clamped chart (its base state is the clamp's): on the chart's own derivative.
    const ClampedEquilibrium as_chart = clampedEquilibrium(clampedRod(rod, base.n, base.m));
    for (int cant = 0; cant < 2; ++cant) {
      StabilityVerdict v;
      const StabilityBoundary bd = cant ? StabilityBoundary::CANTILEVER : StabilityBoundary::BOTH_CLAMPED;
      const double t = medianTime(
                           [&] {
                             v = equilibriumStability(rod, base, bd);
                             return v.margin;
                           },
                           budget)
                           .median;
      add(id, cant ? "cantilever" : "both ends", "general: integrated (rk8pd)", v, t, 0.0);
      StabilityOptions on_chart;
      on_chart.chart_derivative_cantilever = true;
      const double tc = medianTime(
                            [&] {
                              v = clampedStability(rod, as_chart, bd, on_chart);
                              return v.margin;
                            },
                            budget)
                            .median;
      add(id, cant ? "cantilever" : "both ends", v.chart ? "general: on the chart's derivative" : "general: chart (fallback)",
          v, tc, 0.0);
    }
  }
  // Clamped equilibria as the node gets them (clamped.h solvers), tested by clampedStability along their chart
  // (the closed form as StateEvaluator); ratio: time / the clamped solve itself (find_others = false).
  {
    const double A = rod.stiffness.A, L = rod.length;
    ClampedOptions co;
    co.find_others = false;
    const Vec3 wrench[][2] = {{Vec3(-3.0, 2.0, 0.5), Vec3(0.3, -0.8, 0.4)}, {Vec3(1.0, -4.0, 2.0), Vec3(-0.5, 1.5, -2.0)}};
    const Pose poses[] = {
        Pose{Vec3(0.6 * L, 0.2 * L, 0.1 * L), Quat(Eigen::AngleAxisd(0.8, Vec3(0.2, 0.3, 1.0).normalized()))},
        Pose{Vec3(0.7 * L, -0.1 * L, 0.3 * L), Quat(Eigen::AngleAxisd(2.0, Vec3(1.0, 0.1, 0.0).normalized()))}};
    for (int i = 0; i < 4; ++i) {
      const bool held = i >= 2;
      const Vec3 F = wrench[i % 2][0] * (A / (L * L)), M = wrench[i % 2][1] * (A / L);
      const Pose& P = poses[i % 2];
      auto solve = [&] { return held ? solveClampedPose(rod, P, co) : solveClampedWrench(rod, F, M, co); };
      const ClampedSolution sol = solve();
      if (!sol.ok()) continue;
      const double t_solve = medianTime([&] { return solve().selected.energy; }, budget).median;
      const StabilityBoundary bd = clampedBoundary(held);
      // Before (issue 10): the Jacobi equations integrated along the chart; after (issue 17): the chart's derivative.
      for (bool chart : {false, true}) {
        StabilityOptions so;
        so.chart_derivative = so.chart_derivative_cantilever = chart;
        StabilityVerdict v;
        const double t = medianTime(
                             [&] {
                               v = clampedStability(rod, sol.selected, bd, so);
                               return v.margin;
                             },
                             budget)
                             .median;
        add(std::string(held ? "clamped_pose_" : "clamped_wrench_") + std::to_string(i % 2),
            held ? "both ends" : "cantilever",
            chart ? (v.chart ? "clamped: on the chart's derivative" : "clamped: chart (fallback: integrated)")
                  : "clamped: integrated along the chart (before)",
            v, t, t_solve);
      }
    }
  }
  return rows;
}

void writeCosts(const std::string& dir, const std::vector<CostRow>& rows, const std::string& machine) {
  std::ofstream csv(dir + "/stability_cost.csv");
  csv << "load,test,path,verdict,critical_length,steps,time_s,ratio_to_solve\n";
  for (const CostRow& r : rows)
    csv << r.load << ',' << r.test << ',' << r.path << ',' << r.verdict << ',' << r.lstar << ',' << r.steps << ','
        << r.time << ',' << r.ratio << '\n';
  std::ofstream md(dir + "/stability_cost.md");
  md << "<!-- Generated by error_vs_runtime (evr_stability.cpp); machine: " << machine << " -->\n\n";
  md << "| load | test | path | verdict | l*_1/L | steps | time | / solve of the same load (solveWrench; clamped rows: the clamped solver) |\n|---|---|---|---|---|---|---|---|\n";
  for (const CostRow& r : rows) {
    char b[64];
    std::snprintf(b, sizeof b, "%.6f", r.lstar);
    md << "| " << r.load << " | " << r.test << " | " << r.path << " | " << r.verdict << " | "
       << (r.lstar > 0.0 ? b : "none") << " | " << r.steps << " | " << us(r.time) << " | ";
    if (r.ratio > 0.0) {
      std::snprintf(b, sizeof b, "%.3g", r.ratio);
      md << b;
    } else {
      md << "-";
    }
    md << " |\n";
  }
}

// --------------------------------------------------------------------------------------------------------------
// The stability map: every helical branch of the tip wrench (F along z, moment mu A/L at 60 degrees to it in the
// x-z plane), F L^2/A log-spaced in [0.1, 100], |M| L/A in [0, 20]; each branch labelled held at both ends and as
// a cantilever (semi-tangential tip moment).

struct MapPoint {
  double f = 0.0, mu = 0.0;
  int branches = 0, stable_both = 0, stable_cant = 0;
  int rule_both = -1, rule_cant = -1;  // stability of selectBranch's choice: 1 stable, 0 unstable, -1 none
  double rule_margin = 0.0;
};

std::vector<MapPoint> stabilityMap(int nf, int nm) {
  const Rod rod = Rod::fromParameters(paperRod());
  const double A = rod.stiffness.A, L = rod.length;
  const double alpha = 60.0 * 3.14159265358979323846 / 180.0;
  std::vector<MapPoint> pts;
  for (int i = 0; i < nf; ++i) {
    for (int j = 0; j < nm; ++j) {
      MapPoint p;
      p.f = std::pow(10.0, -1.0 + 3.0 * (i + 0.5) / nf);
      p.mu = 20.0 * (j + 0.5) / nm;
      const Vec3 F = p.f * A / (L * L) * Vec3::UnitZ();
      const Vec3 M = p.mu * A / L * Vec3(std::sin(alpha), 0.0, std::cos(alpha));
      const Solution s = solveWrench(rod, F, M);
      const int rule = selectBranch(s);
      for (std::size_t k = 0; k < s.branches.size(); ++k) {
        const HelixBranch& b = s.branches[k];
        const StabilityVerdict vb = helixStability(rod, b);
        const StabilityVerdict vc = helixStability(rod, b, StabilityOptions(), StabilityBoundary::CANTILEVER);
        ++p.branches;
        if (vb.stability == Stability::STABLE) ++p.stable_both;
        if (vc.stability == Stability::STABLE) ++p.stable_cant;
        if (static_cast<int>(k) == rule) {
          p.rule_both = vb.stability == Stability::STABLE ? 1 : 0;
          p.rule_cant = vc.stability == Stability::STABLE ? 1 : 0;
          p.rule_margin = vb.margin;
        }
      }
      pts.push_back(p);
    }
  }
  return pts;
}

/// The gnuplot script of the map; the cell size (in log10 F and in M) is substituted.
std::string mapScript(double dlogf, double dmu) {
  std::ostringstream os;
  os << "set terminal pngcairo size 1400,600 font 'sans,11'\n"
        "set output 'stability_map.png'\n"
        "set datafile separator ','\n"
        "set multiplot layout 1,2 title 'Stable helical branches of a tip wrench: force along the axis, moment at 60 "
        "deg to it (dimensionless: any rod size)'\n"
        "set xlabel 'F L^2 / A'\n"
        "set ylabel '|M| L / A'\n"
        "set xrange [-1:2]\n"
        "set yrange [0:20]\n"
        "set xtics ('0.1' -1, '0.3' log10(0.3), '1' 0, '3' log10(3), '10' 1, '30' log10(30), '100' 2)\n"
        "set cbrange [-0.5:3.5]\n"
        "set cbtics 0,1,3\n"
        "set palette defined (0 '#d7301f', 1 '#fdcc8a', 2 '#74c476', 3 '#006d2c')\n"
        "set cblabel 'stable branches'\n"
        "set style fill solid 1.0 noborder\n"
        "set key top right\n"
     << "dx = " << 0.5 * dlogf << "\ndy = " << 0.5 * dmu << "\n"
     << "set title 'held at both ends (base and tip pose where the branch puts them)'\n"
        "plot 'stability_map.csv' every ::1 using (log10($1)):2:(dx):(dy):4 with boxxyerror lc palette notitle, \\\n"
        "     '' every ::1 using (log10($1)):($6 == 0 && $4 > 0 ? $2 : 1/0) with points pt 1 ps 0.6 lc rgb 'black' "
        "title 'energy rule picks an unstable branch, a stable one exists'\n"
        "set title 'cantilever (clamped base, dead force, semi-tangential tip moment)'\n"
        "plot 'stability_map.csv' every ::1 using (log10($1)):2:(dx):(dy):5 with boxxyerror lc palette notitle, \\\n"
        "     '' every ::1 using (log10($1)):($7 == 0 && $5 > 0 ? $2 : 1/0) with points pt 1 ps 0.6 lc rgb 'black' "
        "title 'energy rule picks an unstable branch, a stable one exists'\n"
        "unset multiplot\n";
  return os.str();
}

void writeMap(const std::string& dir, const std::vector<MapPoint>& pts, int nf, int nm, bool plot) {
  std::ofstream csv(dir + "/stability_map.csv");
  csv << "F_L2_over_A,M_L_over_A,branches,stable_both_ends,stable_cantilever,rule_stable_both_ends,"
         "rule_stable_cantilever,rule_margin_both_ends\n";
  for (const MapPoint& p : pts)
    csv << p.f << ',' << p.mu << ',' << p.branches << ',' << p.stable_both << ',' << p.stable_cant << ','
        << p.rule_both << ',' << p.rule_cant << ',' << p.rule_margin << '\n';
  csv.close();
  {
    std::ofstream gp(dir + "/stability_map.gp");
    gp << mapScript(3.0 / nf, 20.0 / nm);
  }
  if (!plot) return;
  if (std::system("gnuplot --version > /dev/null 2>&1") != 0) {
    std::fprintf(stderr, "gnuplot not found: stability_map.gp written, PNG not drawn\n");
    return;
  }
  const std::string cmd = "cd '" + dir + "' && gnuplot stability_map.gp";
  if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "gnuplot failed on stability_map.gp\n");
}

}  // namespace

int runStabilityReport(const std::string& dir, bool quick, double budget, bool plot, const std::string& machine) {
  const std::vector<CostRow> rows = measureCosts(quick, budget);
  writeCosts(dir, rows, machine);
  const int nf = quick ? 24 : 90, nm = quick ? 20 : 75;
  const std::vector<MapPoint> pts = stabilityMap(nf, nm);
  int n = 0, stable_both = 0, stable_cant = 0, rule_unstable = 0, rule_missed = 0, none_both = 0;
  for (const MapPoint& p : pts) {
    n += p.branches;
    stable_both += p.stable_both;
    stable_cant += p.stable_cant;
    if (p.rule_both == 0) ++rule_unstable;
    if (p.rule_both == 0 && p.stable_both > 0) ++rule_missed;
    if (p.stable_both == 0) ++none_both;
  }
  std::printf("\nstability map: %zu loads, %d branches: %d stable held at both ends, %d stable as cantilevers; "
              "%d loads without a stable branch (both ends); the energy rule picks an unstable branch at %d loads, "
              "%d of them with a stable one available\n",
              pts.size(), n, stable_both, stable_cant, none_both, rule_unstable, rule_missed);
  writeMap(dir, pts, nf, nm, plot);
  std::printf("wrote %s/{stability_cost.csv,stability_cost.md,stability_map.csv,stability_map.gp}%s\n", dir.c_str(),
              plot ? " and stability_map.png" : "");
  return 0;
}

}  // namespace bench
}  // namespace helix_rod::core
