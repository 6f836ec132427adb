// The clamped rod's error-against-run-time report (evr_clamped.h).
//
//   evr_clamped [--out DIR] [--images DIR] [--quick] [--no-plot] [--budget SECONDS]
//   (also run at the end of error_vs_runtime, everything in its --out). docs/clamped.md:
//   evr_clamped --out docs/data --images docs/images
//
// Methods, on the same problem and from the same start:
//   cf          closed form (clamped.h): solveClampedWrench / solveClampedPose, no search for other equilibria
//   shoot_*     shooting over the Cosserat ODE (shooting.h), Levenberg-Marquardt, GSL rk8pd or rkf45 at tolerance
//               tol (abs = rel), the solve stopped at a scaled residual of 10 tol (>= 1e-12)
//   shoot_rk4   the same with a fixed-step RK4 of `tol` steps over the rod (as continuum-robot users run it, Till et al.
//               2019's examples), the solve stopped at a scaled residual of 1e-12
// Starts: cold = the unloaded rod (closed form: continuation from it; shooting: its base wrench, zero, the naive
// start); warm = the previous solution of a sweep (the same problem at 95 % of the load, or 95 % of the way along
// the pose path from the straight rod).
// Error: dead load, |r(L) - r_ref(L)| / L of the method's own tip; held tip (whose tip every converged method puts on
// the target), |r(L/2) - r_ref(L/2)| / L of the method's base wrench integrated at tolerance 1e-13 (the equilibrium's
// own error). r_ref = the closed form, itself checked against a Cosserat integration of its base wrench at tolerance
// 1e-14 (that difference is the closed form's own error in the table). Time: median of repeated runs
// (bench_common.h).
#include "evr_clamped.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <climits>
#include <cstdlib>
#include <sys/stat.h>

#include "bench_common.h"
#include "helix_rod/equilibria/clamped.h"
#include "helix_rod/reference/shooting.h"

namespace helix_rod::core {
namespace bench {

namespace {

struct Row {
  std::string kind, id, method, start;
  double tol = 0.0, time = 0.0, error = 0.0;
  bool converged = false;
  long work = 0;  // closed-form evaluations or ODE right-hand sides
};

Rod rodOf(double E, double nu, double d, double L) {
  RodParameters p;
  p.youngs_modulus = E;
  p.poisson_ratio = nu;
  p.diameter = d;
  p.length = L;
  return Rod::fromParameters(p);
}

struct Case {
  std::string kind, id, desc;
  Rod rod;
  Vec3 a, b;  // wrench: (F L^2/A, M L/A); pose: (r/L, rotation vector)
};

std::vector<Case> cases() {
  const Rod paper = rodOf(3.89e9, 0.25, 5e-3, 0.040), wire = rodOf(75e9, 0.33, 20e-6, 2e-3),
            steel = rodOf(200e9, 0.3, 0.05, 20.0);
  return {
      {"wrench", "w_planar", "paper rod, lateral dead force F L^2/A = 3 (tip moves 0.42 L)", paper, Vec3(0, -3, 0),
       Vec3::Zero()},
      {"wrench", "w_3d", "paper rod, 3-D load F^ (1, 2, -1.5), M^ (0.5, 0.3, 1)", paper, Vec3(1, 2, -1.5),
       Vec3(0.5, 0.3, 1)},
      {"wrench", "w_large", "micro wire (20 um x 2 mm), F^ (0, 0, 8), M^ (0.4, -0.8, 0.2) (tip moves 1.03 L)", wire,
       Vec3(0, 0, 8), Vec3(0.4, -0.8, 0.2)},
      {"wrench", "w_compress", "steel bar (50 mm x 20 m), compression F^ (-1.5, 0.5, 0.5), twist M^ (0.2, 0, 0)",
       steel, Vec3(-1.5, 0.5, 0.5), Vec3(0.2, 0, 0)},
      {"wrench", "w_twist", "paper rod, F^ (2, 0, 0), M^ (3, 1, 0)", paper, Vec3(2, 0, 0), Vec3(3, 1, 0)},
      {"wrench", "w_coil", "paper rod coiled by M^ (60, 80, 0) under F^ (10, 0, 0) (about 13 turns)", paper,
       Vec3(10, 0, 0), Vec3(60, 80, 0)},
      {"wrench", "w_coil24", "steel bar coiled by M^ (100, 150, 0) under F^ (30, 0, 0) (about 24 turns)", steel,
       Vec3(30, 0, 0), Vec3(100, 150, 0)},
      {"pose", "p_3d", "paper rod, tip at (0.6, 0.3, 0.3) L, rotation (0.5, 0.3, -0.4) rad", paper,
       Vec3(0.6, 0.3, 0.3), Vec3(0.5, 0.3, -0.4)},
      {"pose", "p_quarter", "steel bar, tip at (0.5, 0.5, 0) L turned 90 deg about z", steel, Vec3(0.5, 0.5, 0),
       Vec3(0, 0, 1.5707963267948966)},
      {"pose", "p_mild", "micro wire, tip at (0.8, 0.1, -0.2) L, rotation (-1, 0.2, 0.3) rad", wire,
       Vec3(0.8, 0.1, -0.2), Vec3(-1.0, 0.2, 0.3)},
  };
}

Pose poseOf(const Rod& rod, const Vec3& r, const Vec3& rv) {
  const double a = rv.norm();
  return {r * rod.length, a > 0.0 ? Quat(Eigen::AngleAxisd(a, rv / a)) : Quat::Identity()};
}

Pose along(const Rod& rod, const Pose& target, double t) {
  return {(1.0 - t) * Vec3(rod.length, 0, 0) + t * target.position, Quat::Identity().slerp(t, target.orientation)};
}

/// |r(L) of a tight Cosserat integration of the base wrench - r_tip| / L.
double odeCheck(const Rod& rod, const Vec3& n, const Vec3& m0, const Vec3& r_tip) {
  CosseratOptions o;
  o.abs_tol = o.rel_tol = 1e-14;
  const CosseratResult co = integrateCosserat(rod.stiffness, clampBaseState(n, m0), 0.0, rod.length, 2, o);
  return co.ok ? (co.states.back().r - r_tip).norm() / rod.length : 1.0;
}

ShootingOptions shootingAt(Stepper st, double tol) {
  ShootingOptions so;
  so.ode.stepper = st;
  so.ode.abs_tol = so.ode.rel_tol = tol;
  so.tolerance = std::max(10.0 * tol, 1e-12);
  return so;
}

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string us(double s) { return s > 0.0 ? fmt("%.3g", s * 1e6) : "-"; }

/// The cheapest converged shooting row with error <= target for (id, start): adaptive steppers (rk8pd, rkf45), or with
/// @p rk4 the fixed-step RK4 ones.
const Row* cheapest(const std::vector<Row>& rows, const std::string& id, const std::string& start, double target,
                    bool rk4 = false) {
  const Row* best = nullptr;
  for (const Row& r : rows)
    if (r.id == id && r.start == start && r.method.rfind("shoot", 0) == 0 && (r.method == "shoot_rk4") == rk4 &&
        r.converged && r.error <= target && (!best || r.time < best->time))
      best = &r;
  return best;
}

const Row* find(const std::vector<Row>& rows, const std::string& id, const std::string& method, const std::string& start) {
  for (const Row& r : rows)
    if (r.id == id && r.method == method && r.start == start) return &r;
  return nullptr;
}

void runCase(const Case& c, bool quick, double budget, std::vector<Row>* rows, std::vector<std::string>* notes) {
  const Rod& rod = c.rod;
  const double A = rod.stiffness.A, L = rod.length;
  ClampedOptions ns;
  ns.find_others = false;
  const bool wrench = c.kind == "wrench";
  const Vec3 F = c.a * A / (L * L), M = c.b * A / L;
  const Pose target = wrench ? Pose{} : poseOf(rod, c.a, c.b);
  // Reference and the previous solution of the sweep.
  const ClampedSolution ref = wrench ? solveClampedWrench(rod, F, M, ns) : solveClampedPose(rod, target, ns);
  const ClampedSolution prev = wrench ? solveClampedWrench(rod, 0.95 * F, 0.95 * M, ns)
                                      : solveClampedPose(rod, along(rod, target, 0.95), ns);
  if (!ref.ok() || !prev.ok()) {
    notes->push_back(c.id + ": closed form failed: " + ref.message + " / " + prev.message);
    return;
  }
  const Vec3 r_ref = ref.selected.tip_pose.position;
  const double cf_err = odeCheck(rod, ref.selected.base_force, ref.selected.base_moment, r_ref);
  // A held tip: the shape's error at mid-rod from the method's base wrench (its tip is on the target whatever it is).
  const Vec3 r_mid = clampedPose(ref.selected.rod, 0.5 * L).position;
  auto midError = [&](const Vec3& n, const Vec3& m0) {
    CosseratOptions o;
    o.abs_tol = o.rel_tol = 1e-13;
    const CosseratResult co = integrateCosserat(rod.stiffness, clampBaseState(n, m0), 0.0, 0.5 * L, 2, o);
    return co.ok ? (co.states.back().r - r_mid).norm() / L : 1.0;
  };
  auto shootError = [&](const ShootingResult& sr) {
    if (!sr.converged) return 1.0;
    return std::max(wrench ? (sr.tip.r - r_ref).norm() / L : midError(sr.base_force, sr.base_moment), 1e-17);
  };
  // Closed form, cold and warm.
  {
    Row r{c.kind, c.id, "cf", "cold"};
    r.time = medianTime([&] {
               const ClampedSolution s = wrench ? solveClampedWrench(rod, F, M, ns) : solveClampedPose(rod, target, ns);
               return s.selected.tip_pose.position.x();
             }, budget).median;
    r.error = std::max({cf_err, wrench ? 0.0 : midError(ref.selected.base_force, ref.selected.base_moment), 1e-17});
    r.converged = true;
    r.work = ref.evaluations;
    rows->push_back(r);
    ClampedSolution w = wrench ? continueClampedWrench(rod, prev.selected, F, M, ns)
                               : continueClampedPose(rod, prev.selected, target, ns);
    Row q{c.kind, c.id, "cf", "warm"};
    q.time = medianTime([&] {
               const ClampedSolution s = wrench ? continueClampedWrench(rod, prev.selected, F, M, ns)
                                                : continueClampedPose(rod, prev.selected, target, ns);
               return s.selected.tip_pose.position.x();
             }, budget).median;
    q.error = std::max({(w.selected.tip_pose.position - r_ref).norm() / L, cf_err,
                        wrench ? 0.0 : midError(w.selected.base_force, w.selected.base_moment), 1e-17});
    q.converged = w.ok();
    q.work = w.evaluations;
    rows->push_back(q);
  }
  // The closed form before issue 17 (forward-difference and Broyden Jacobians: ClampedOptions::exact_jacobian false).
  {
    ClampedOptions fd = ns;
    fd.exact_jacobian = false;
    for (const char* start : {"cold", "warm"}) {
      const bool warm = std::strcmp(start, "warm") == 0;
      auto run = [&] {
        return warm ? (wrench ? continueClampedWrench(rod, prev.selected, F, M, fd)
                              : continueClampedPose(rod, prev.selected, target, fd))
                    : (wrench ? solveClampedWrench(rod, F, M, fd) : solveClampedPose(rod, target, fd));
      };
      const ClampedSolution s0 = run();
      Row r{c.kind, c.id, "cf_fd", start};
      r.converged = s0.ok();
      r.error = std::max({(s0.selected.tip_pose.position - r_ref).norm() / L,
                          wrench ? 0.0 : midError(s0.selected.base_force, s0.selected.base_moment), 1e-17});
      r.work = s0.evaluations;
      r.time = medianTime([&] { return run().selected.tip_pose.position.x(); }, budget).median;
      rows->push_back(r);
    }
  }
  // Fixed-step RK4 shooting over a range of step counts, cold and warm.
  const std::vector<int> rk4_steps = quick ? std::vector<int>{32, 128, 512} : std::vector<int>{8, 16, 32, 64, 128, 256,
                                                                                             512, 1024, 2048, 4096};
  for (int steps : rk4_steps) {
    ShootingOptions so;
    so.ode.stepper = Stepper::RK4;
    so.ode.fixed_steps = static_cast<std::size_t>(steps);
    so.tolerance = 1e-12;
    for (const char* start : {"cold", "warm"}) {
      const bool warm = std::strcmp(start, "warm") == 0;
      const Vec3 n0 = warm ? prev.selected.base_force : Vec3::Zero();
      const Vec3 m00 = warm ? prev.selected.base_moment : Vec3::Zero();
      auto run = [&] { return wrench ? shootClampedWrench(rod, F, M, m00, so) : shootClampedPose(rod, target, n0, m00, so); };
      const ShootingResult sr = run();
      Row r{c.kind, c.id, "shoot_rk4", start};
      r.tol = steps;
      r.converged = sr.converged;
      r.error = shootError(sr);
      r.work = sr.evaluations;
      r.time = medianTime([&] { return run().residual; }, budget, 3, 51).median;
      rows->push_back(r);
    }
  }
  // Shooting over a range of tolerances, both steppers, cold (naive zero start) and warm (previous solution).
  std::vector<double> tols = quick ? std::vector<double>{1e-6, 1e-9, 1e-12}
                                   : std::vector<double>{1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13};
  for (Stepper st : {Stepper::RK8PD, Stepper::RKF45}) {
    const std::string name = st == Stepper::RK8PD ? "shoot_rk8pd" : "shoot_rkf45";
    for (double tol : tols) {
      if (st == Stepper::RKF45 && tol < 1e-11) continue;  // rkf45 needs ~1e5 steps there
      const ShootingOptions so = shootingAt(st, tol);
      for (const char* start : {"cold", "warm"}) {
        const bool warm = std::strcmp(start, "warm") == 0;
        const Vec3 n0 = warm ? prev.selected.base_force : Vec3::Zero();
        const Vec3 m00 = warm ? prev.selected.base_moment : Vec3::Zero();
        auto run = [&] {
          return wrench ? shootClampedWrench(rod, F, M, m00, so) : shootClampedPose(rod, target, n0, m00, so);
        };
        const ShootingResult sr = run();
        Row r{c.kind, c.id, name, start};
        r.tol = tol;
        r.converged = sr.converged;
        r.error = shootError(sr);
        r.work = sr.evaluations;
        r.time = medianTime([&] { return run().residual; }, budget, 3, 51).median;
        rows->push_back(r);
      }
    }
  }
}

/// How often the shooting converges from the naive start (zero base wrench), and to what.
struct NaiveStats {
  int total = 0, converged = 0, same = 0, other_listed = 0, other_unlisted = 0;
};

NaiveStats naiveShooting(bool pose, int n, std::ofstream* csv) {
  NaiveStats st;
  std::mt19937_64 g(pose ? 11 : 7);
  std::normal_distribution<double> N(0.0, 1.0);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const Rod rod = rodOf(3.89e9, 0.25, 5e-3, 0.040);
  const double A = rod.stiffness.A, L = rod.length;
  const ShootingOptions so = shootingAt(Stepper::RK8PD, 1e-11);
  for (int i = 0; i < n; ++i) {
    Vec3 u(N(g), N(g), N(g)), v(N(g), N(g), N(g));
    u.normalize();
    v.normalize();
    ClampedSolution cf;
    ShootingResult sr;
    double size = 0.0;
    if (!pose) {
      const double fh = std::exp(std::log(0.1) + U(g) * std::log(300.0)), mh = std::exp(std::log(0.1) + U(g) * std::log(100.0));
      size = fh;
      const Vec3 F = fh * u * A / (L * L), M = mh * v * A / L;
      cf = solveClampedWrench(rod, F, M);
      sr = shootClampedWrench(rod, F, M, Vec3::Zero(), so);
    } else {
      // A tip pose reachable by construction: the tip of a random base wrench's chart.
      const double nh = std::exp(std::log(0.1) + U(g) * std::log(300.0)), mh = std::exp(std::log(0.1) + U(g) * std::log(100.0));
      size = nh;
      const ClampedRod ch = clampedRod(rod, nh * u * A / (L * L), mh * v * A / L);
      const Pose tip = clampedPose(ch, L);
      if (tip.position.norm() >= L * (1 - 1e-9)) continue;
      cf = solveClampedPose(rod, tip);
      sr = shootClampedPose(rod, tip, Vec3::Zero(), Vec3::Zero(), so);
    }
    ++st.total;
    std::string what = "no convergence";
    if (sr.converged) {
      ++st.converged;
      auto same = [&](const ClampedEquilibrium& e) {
        return e.ok() && (e.base_moment - sr.base_moment).norm() * L / A < 1e-6 &&
               (e.base_force - sr.base_force).norm() * L * L / A < 1e-5;
      };
      if (same(cf.selected)) {
        ++st.same;
        what = "the continued equilibrium";
      } else {
        bool listed = false;
        for (const auto& o : cf.others) listed = listed || same(o);
        (listed ? st.other_listed : st.other_unlisted)++;
        what = listed ? "another equilibrium (in the search's list)" : "another equilibrium (not in the list)";
      }
    }
    *csv << (pose ? "pose" : "wrench") << "," << i << "," << size << "," << sr.converged << "," << sr.iterations << ","
         << what << "\n";
  }
  return st;
}

void writePlots(const std::string& dir, const std::string& images, const std::vector<Case>& cs) {
  // 1. Error against run time, one panel per case.
  std::ostringstream gp;
  gp << "# Generated by evr_clamped\nset terminal pngcairo size 1500,1400 font 'Sans,9'\n"
     << "set output '" << images << "/clamped_error_vs_runtime.png'\nset datafile separator ','\nset logscale xy\n"
     << "set format x '10^{%L}'\nset format y '10^{%L}'\nset xlabel 'median run time [s]'\n"
     << "set ylabel 'error / L (|r(L) - r_{ref}(L)|; held tip: |r(L/2) - r_{ref}(L/2)|)'\nset grid\nset yrange [1e-17:1]\nset key top right font ',8'\n"
     << "set multiplot layout 4,3 title 'clamped rod: closed form (clamped.h) against shooting over the Cosserat "
        "ODE, cold (unloaded start) and warm (previous solution of a sweep)'\n";
  for (const Case& c : cs) {
    gp << "set title '" << c.id << "' noenhanced\n"
       << "plot 1e-9 w l dt 2 lc rgb '#888888' t '1e-9 L'";
    const char* series[][4] = {{"shoot_rk4", "cold", "#66a61e", "RK4 cold"},
                               {"shoot_rk4", "warm", "#a6d854", "RK4 warm"},
                               {"shoot_rk8pd", "cold", "#d95f02", "rk8pd cold"},
                               {"shoot_rk8pd", "warm", "#e6ab02", "rk8pd warm"},
                               {"shoot_rkf45", "cold", "#7570b3", "rkf45 cold"},
                               {"shoot_rkf45", "warm", "#a6761d", "rkf45 warm"},
                               {"cf", "cold", "#000000", "closed form cold"},
                               {"cf", "warm", "#1b9e77", "closed form warm"}};
    for (int k = 0; k < 8; ++k) {
      const bool cf = k >= 6;
      gp << ", \\\n  'clamped_error_vs_runtime.csv' using (strcol(2) eq '" << c.id << "' && strcol(3) eq '"
         << series[k][0] << "' && strcol(4) eq '" << series[k][1] << "' && $8 == 1 ? $6 : 1/0):7 w "
         << (cf ? "p pt 7 ps 1.6" : "lp pt 6 ps 0.7") << " lc rgb '" << series[k][2] << "' t '" << series[k][3] << "'";
    }
    gp << "\n";
  }
  gp << "unset multiplot\n";
  // 2. A clamped rod: two held-tip equilibria and a cantilever, with their material frames at the ends.
  std::ofstream dat(dir + "/clamped_rod.dat"), frames(dir + "/clamped_rod_frames.dat");
  std::vector<std::string> titles;
  for (const Case& c : cs) {
    if (c.id != "p_3d" && c.id != "p_quarter" && c.id != "w_3d") continue;
    ClampedOptions ns;
    ns.find_others = false;
    const double A = c.rod.stiffness.A, L = c.rod.length;
    const ClampedSolution s = c.kind == "pose" ? solveClampedPose(c.rod, poseOf(c.rod, c.a, c.b), ns)
                                               : solveClampedWrench(c.rod, c.a * A / (L * L), c.b * A / L, ns);
    if (!s.ok()) continue;
    std::vector<CenterlineSample> smp;
    sampleClamped(s.selected.rod, 121, &smp);
    dat << "# " << c.id << "\n";
    for (const auto& x : smp) dat << x.position.x() / L << " " << x.position.y() / L << " " << x.position.z() / L << "\n";
    dat << "\n\n";
    for (const auto* x : {&smp.front(), &smp.back()}) {
      const Eigen::Matrix3d Q = x->orientation.toRotationMatrix();
      for (int k = 0; k < 3; ++k)
        frames << x->position.x() / L << " " << x->position.y() / L << " " << x->position.z() / L << " "
               << 0.1 * Q(0, k) << " " << 0.1 * Q(1, k) << " " << 0.1 * Q(2, k) << " " << k << "\n";
    }
    titles.push_back(c.id + ": " + c.desc);
  }
  dat.close();
  frames.close();
  std::ofstream g2(dir + "/clamped_rod.gp");
  g2 << "# Generated by evr_clamped: clamped rods (positions in units of L) with their material frames at both ends\n"
     << "set terminal pngcairo size 1100,850 font 'Sans,10'\nset output '" << images << "/clamped_rod.png'\n"
     << "set view 55, 35\nset view equal xyz\nset xlabel 'x/L'\nset ylabel 'y/L'\nset zlabel 'z/L'\nset ticslevel 0\n"
     << "set title 'clamped rods (base at the origin, d3 = x there) with their material frames at both ends: d3 red "
        "(tangent), d1 green, d2 blue' noenhanced\nset key top left noenhanced font ',9'\n"
     << "set xrange [-0.1:1]\nset yrange [-0.1:0.8]\nset zrange [-0.4:0.5]\n";
  const char* colors[] = {"#6a3d9a", "#1f78b4", "#33a02c"};
  g2 << "splot ";
  for (std::size_t i = 0; i < titles.size(); ++i)
    g2 << (i ? ", \\\n  " : "") << "'clamped_rod.dat' index " << i << " w l lw 5 lc rgb '" << colors[i % 3] << "' t '"
       << titles[i] << "'";
  const char* fc[] = {"#e31a1c", "#33a02c", "#1f78b4"};
  for (int k = 0; k < 3; ++k)
    g2 << ", \\\n  'clamped_rod_frames.dat' using 1:2:3:($7 == " << k << " ? $4 : 1/0):5:6 w vectors head filled "
       << "lw 2 lc rgb '" << fc[k] << "' notitle";
  g2 << "\n";
  g2.close();
  std::ofstream(dir + "/clamped_error_vs_runtime.gp") << gp.str();
  if (std::system("gnuplot --version > /dev/null 2>&1") != 0) {
    std::fprintf(stderr, "evr_clamped: gnuplot not found, PNGs not drawn (scripts written to %s)\n", dir.c_str());
    return;
  }
  for (const char* s : {"clamped_error_vs_runtime.gp", "clamped_rod.gp"}) {
    const std::string cmd = "cd '" + dir + "' && gnuplot '" + s + "'";
    if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "evr_clamped: gnuplot failed on %s\n", s);
  }
}

}  // namespace

int runClampedEvr(const std::string& dir, bool quick, bool plot, double budget, const std::string& images_dir) {
  mkdir(dir.c_str(), 0755);
  // The PNGs' path as seen from dir (gnuplot runs there).
  std::string images = ".";
  if (!images_dir.empty()) {
    mkdir(images_dir.c_str(), 0755);
    char buf[4096];
    images = realpath(images_dir.c_str(), buf) ? std::string(buf) : images_dir;
  }
  const std::vector<Case> cs = cases();
  std::vector<Row> rows;
  std::vector<std::string> notes;
  std::printf("\nclamped rod (issue 9): closed form against shooting, %s\n", quick ? "quick" : "full");
  for (const Case& c : cs) {
    runCase(c, quick, budget, &rows, &notes);
    std::printf("  %s done\n", c.id.c_str());
    std::fflush(stdout);
  }
  {
    std::ofstream csv(dir + "/clamped_error_vs_runtime.csv");
    csv << "kind,id,method,start,tol,time,error,converged,work\n";
    for (const Row& r : rows)
      csv << r.kind << "," << r.id << "," << r.method << "," << r.start << "," << r.tol << "," << r.time << ","
          << r.error << "," << (r.converged ? 1 : 0) << "," << r.work << "\n";
  }
  std::ofstream ncsv(dir + "/clamped_naive_shooting.csv");
  ncsv << "kind,index,size,converged,iterations,to\n";
  const NaiveStats nw = naiveShooting(false, quick ? 8 : 40, &ncsv);
  const NaiveStats np = naiveShooting(true, quick ? 4 : 20, &ncsv);
  // Table.
  std::ostringstream md;
  md << "| case | closed form cold [us] (before: differences) | closed form warm [us] (before) | closed-form error | "
        "shooting cold at 1e-9 L "
        "[us] (setting) | shooting warm at 1e-9 L [us] (setting) | cold ratio | warm ratio | RK4 shooting cold at 1e-9 L "
        "[us] (steps) | RK4 shooting warm at 1e-9 L [us] (steps) | RK4 cold ratio | RK4 warm ratio | best shooting "
        "error (time [us]) |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  auto before = [&](const std::string& id, const char* start) {
    const Row* r = find(rows, id, "cf_fd", start);
    return r ? " (" + us(r->time) + ")" : std::string();
  };
  double worst_warm_w = 0.0, worst_warm_p = 0.0, worst_cold = 0.0, min_ratio_cold = 1e300, min_ratio_warm = 1e300;
  std::vector<double> rk4_cold, rk4_warm;
  for (const Case& c : cs) {
    const Row* cc = find(rows, c.id, "cf", "cold");
    const Row* cw = find(rows, c.id, "cf", "warm");
    if (!cc || !cw) continue;
    const Row* sc = cheapest(rows, c.id, "cold", 1e-9);
    const Row* sw = cheapest(rows, c.id, "warm", 1e-9);
    const Row* kc = cheapest(rows, c.id, "cold", 1e-9, true);
    const Row* kw = cheapest(rows, c.id, "warm", 1e-9, true);
    const Row* best = nullptr;
    for (const Row& r : rows)
      if (r.id == c.id && r.method.rfind("shoot", 0) == 0 && r.converged && (!best || r.error < best->error)) best = &r;
    auto setting = [](const Row* r) {
      return r ? us(r->time) + " (" + r->method.substr(6) + " " + fmt("%.0e", r->tol) + ")" : std::string("no convergence");
    };
    auto steps = [](const Row* r) {
      return r ? us(r->time) + " (" + fmt("%.0f", r->tol) + ")" : std::string("no convergence");
    };
    worst_cold = std::max(worst_cold, cc->time);
    (c.kind == "wrench" ? worst_warm_w : worst_warm_p) = std::max(c.kind == "wrench" ? worst_warm_w : worst_warm_p, cw->time);
    if (sc) min_ratio_cold = std::min(min_ratio_cold, sc->time / cc->time);
    if (sw) min_ratio_warm = std::min(min_ratio_warm, sw->time / cw->time);
    if (kc) rk4_cold.push_back(kc->time / cc->time);
    if (kw) rk4_warm.push_back(kw->time / cw->time);
    md << "| `" << c.id << "` " << c.desc << " | " << us(cc->time) << before(c.id, "cold") << " | " << us(cw->time)
       << before(c.id, "warm") << " | "
       << fmt("%.1e", cc->error) << " | " << setting(sc) << " | " << setting(sw) << " | "
       << (sc ? fmt("%.1f", sc->time / cc->time) : "-") << " | " << (sw ? fmt("%.1f", sw->time / cw->time) : "-")
       << " | " << steps(kc) << " | " << steps(kw) << " | " << (kc ? fmt("%.1f", kc->time / cc->time) : "-") << " | "
       << (kw ? fmt("%.1f", kw->time / cw->time) : "-") << " | "
       << (best ? fmt("%.1e", best->error) + " (" + us(best->time) + ")" : "-") << " |\n";
  }
  auto median = [](std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  };
  md << "\nTargets (issue 17): warm <= 10 us (dead load): worst " << us(worst_warm_w) << " us; warm <= 15 us (held tip): worst "
     << us(worst_warm_p) << " us; cold <= 200 us: worst " << us(worst_cold)
     << " us; against rk8pd shooting at 1e-9 L, >= 100 warm and >= 20 cold on every case: smallest ratio "
     << fmt("%.1f", min_ratio_warm) << " (warm), " << fmt("%.1f", min_ratio_cold)
     << " (cold); against fixed-step RK4 shooting at 1e-9 L, medians >= 100 warm and >= 20 cold: "
     << fmt("%.1f", median(rk4_warm)) << " (warm), " << fmt("%.1f", median(rk4_cold)) << " (cold).\n\n";
  md << "Shooting from the naive start (zero base wrench, rk8pd 1e-11, Levenberg-Marquardt):\n\n"
     << "| problem | cases | converged | to the continued equilibrium | to another listed one | to one not listed |\n"
     << "|---|---|---|---|---|---|\n"
     << "| dead tip load, random 3-D, F L^2/A in [0.1, 30], M L/A in [0.1, 10] | " << nw.total << " | "
     << nw.converged << " | " << nw.same << " | " << nw.other_listed << " | " << nw.other_unlisted << " |\n"
     << "| held tip, random reachable poses (tips of random base wrenches) | " << np.total << " | " << np.converged
     << " | " << np.same << " | " << np.other_listed << " | " << np.other_unlisted << " |\n";
  for (const std::string& n : notes) md << "\nNote: " << n << "\n";
  std::ofstream(dir + "/clamped_evr.md") << md.str();
  std::printf("\n%s", md.str().c_str());
  if (plot) writePlots(dir, images, cs);
  return 0;
}

}  // namespace bench
}  // namespace helix_rod::core

#ifdef HELIX_ROD_EVR_CLAMPED_MAIN
int main(int argc, char** argv) {
  std::string out = ".", images;
  bool quick = false, plot = true;
  double budget = -1.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) out = argv[++i];
    else if (a == "--quick") quick = true;
    else if (a == "--no-plot") plot = false;
    else if (a == "--budget" && i + 1 < argc) budget = std::atof(argv[++i]);
    else if (a == "--images" && i + 1 < argc) images = argv[++i];
    else {
      std::printf("usage: evr_clamped [--out DIR] [--images DIR] [--quick] [--no-plot] [--budget SECONDS]\n");
      return a == "--help" || a == "-h" ? 0 : 2;
    }
  }
  if (budget < 0.0) budget = quick ? 0.003 : 0.1;
  return helix_rod::core::bench::runClampedEvr(out, quick, plot, budget, images);
}
#endif
