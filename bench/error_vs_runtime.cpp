// error_vs_runtime: every method of issue 4 on the same loads: error against a long-double reference and the
// median run time, the cost growth with the number of turns and with N; table, CSV, markdown and gnuplot PNGs.
//
//   error_vs_runtime [--out DIR] [--quick] [--no-plot] [--budget SECONDS]
//
// Methods (ids as in the CSV):
//   cf_solve          closed form: solveWrench, every branch
//   cf_centerline     closed form + sampleCenterline(N) of the compared branch
//   cf_tube           closed form + sampleCenterline(N) + buildTube(N x 16)
//   steepest_descent  the paper's steepest descent (steepest_descent.h), error against the iteration cap
//   ode_rk8pd         integrateCosserat from tipState(branch), GSL rk8pd, abs = rel tolerance
//   ode_rkf45         the same with rkf45
//   ode_rk4           fixed-step RK4 with N steps
//   der_newton        discretised rod (discrete_rod.h), N segments, Newton from the sampled closed form perturbed
//   der_continuation  the same from the straight rod by load continuation (10 steps)
//   shoot_near        a boundary-value solve by shooting (shooting.h, rk8pd + Levenberg-Marquardt): the cantilever
//                     clamped at the branch's base pose under the same tip wrench, from the exact base moment moved
//                     by 0.01 A/L per component
//   shoot_naive       the same from the naive start, the unloaded rod (m(0) = 0)
// Error: max over the method's output points of |r - r_ref| / L, r_ref the closed-form centerline evaluated in
// long double (bench_common.h). Time: median of repeated runs of the timed call (see medianTime).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <sys/stat.h>

#include "bench_common.h"
#include "evr_clamped.h"
#include "evr_stability.h"
#include "helix_rod/geometry/centerline.h"
#include "helix_rod/reference/cosserat.h"
#include "helix_rod/reference/discrete_rod.h"
#include "helix_rod/reference/shooting.h"
#include "helix_rod/equilibria/helix.h"

#include "helix_rod/equilibria/steepest_descent.h"

using namespace helix_rod::core;
using namespace helix_rod::core::bench;

namespace {

struct Config {
  std::string out = ".";
  bool quick = false;
  bool plot = true;
  double budget = 0.15;  // seconds of timing per setting
};

struct Row {
  std::string load, method, setting;
  double param = 0.0;      // tolerance, N or turns
  double error = 0.0;      // max deviation / L
  double residual = 0.0;   // method-specific equilibrium residual
  double time = 0.0;       // median [s]
  double ratio = 0.0;      // time / closed-form solve time of the same load
  int samples = 0;
  long work = 0;           // rhs evaluations, Newton iterations, branches, ...
  std::string status = "ok";
};

const char* methodLabel(const std::string& m) {
  static const std::map<std::string, const char*> labels = {
      {"cf_solve", "closed form (solveWrench, all branches)"},
      {"cf_centerline", "closed form + centerline N"},
      {"cf_tube", "closed form + centerline + tube N x 16"},
      {"steepest_descent", "paper's steepest descent"},
      {"ode_rk8pd", "ODE rk8pd (GSL, adaptive)"},
      {"ode_rkf45", "ODE rkf45 (GSL, adaptive)"},
      {"ode_rk4", "ODE RK4, N fixed steps"},
      {"der_newton", "discretised rod, Newton (start: closed form perturbed)"},
      {"der_continuation", "discretised rod, load continuation from straight"},
      {"shoot_near", "shooting BVP (cantilever at the base pose), near start"},
      {"shoot_naive", "shooting BVP (cantilever at the base pose), start: unloaded rod"},
  };
  auto it = labels.find(m);
  return it == labels.end() ? m.c_str() : it->second;
}

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string fmtTime(double t) {
  if (!(t > 0.0)) return "-";
  if (t < 1e-6) return fmt("%.3g ns", t * 1e9);
  if (t < 1e-3) return fmt("%.3g us", t * 1e6);
  if (t < 1.0) return fmt("%.3g ms", t * 1e3);
  return fmt("%.3g s", t);
}

/// Error floor for log plots and tables: differences below this are not resolved by the long-double reference.
constexpr double kErrorFloor = 1e-17;

// ----------------------------------------------------------------------------------------------------------------

class Runner {
 public:
  explicit Runner(const Config& c) : cfg_(c) {}

  std::vector<Row> runLoad(const LoadCase& lc) {
    constexpr std::size_t kOut = 11;  // output points of the ODE and shooting rows
    std::vector<Row> rows;
    const Rod rod = Rod::fromParameters(lc.params);
    const double L = rod.length;
    const Solution sol = solveWrench(rod, lc.force, lc.torque);
    if (!sol.ok()) {
      std::fprintf(stderr, "load %s: no solution: %s\n", lc.id.c_str(), sol.message.c_str());
      return rows;
    }
    const int bi = nearestBranch(sol, lc.target_beta);
    const HelixBranch& br = sol.branches[bi];
    const ReferenceHelix ref = referenceFor(rod, lc.force, lc.torque, br);
    std::printf("\n=== %s: %s\n    %zu branches; compared branch beta = %.6f, R = %.4g m, turns = %.4g, %s, M3 = %.4g N m\n",
                lc.id.c_str(), lc.description.c_str(), sol.branches.size(), br.beta, br.radius, br.turns,
                br.tension ? "tension" : "compression", br.twist_moment);
    auto add = [&](Row r) {
      r.load = lc.id;
      rows.push_back(r);
      printRow(rows.back(), rows.front().time);
    };

    // 1. Closed form, every branch.
    {
      Row r;
      r.method = "cf_solve";
      r.setting = std::to_string(sol.branches.size()) + " branches";
      for (const HelixBranch& b : sol.branches) {
        const ReferenceHelix rb = referenceFor(rod, lc.force, lc.torque, b);
        r.error = std::max(r.error, closedFormError(rb, b));
        r.residual = std::max(r.residual, b.residual);
      }
      const Timing t = medianTime(
          [&] {
            const Solution s = solveWrench(rod, lc.force, lc.torque);
            return s.branches.empty() ? 0.0 : s.branches.back().beta;
          },
          cfg_.budget);
      r.time = t.median;
      r.samples = t.samples;
      r.work = static_cast<long>(sol.branches.size());
      printHeader();
      add(r);
    }
    const double t_cf = rows.front().time;

    // 1b. Closed form + centerline (+ tube).
    const std::vector<int> cfN = cfg_.quick ? std::vector<int>{10, 200} : std::vector<int>{10, 100, 200, 1000, 10000};
    std::vector<CenterlineSample> samples;
    std::vector<Vec3> verts, normals;
    for (int withTube = 0; withTube < 2; ++withTube) {
      for (int N : cfN) {
        if (withTube && N > 1000) continue;
        Row r;
        r.method = withTube ? "cf_tube" : "cf_centerline";
        r.setting = withTube ? "N = " + std::to_string(N) + " x 16" : "N = " + std::to_string(N);
        r.param = N;
        const double radius = 0.5 * lc.params.diameter;
        const Timing t = medianTime(
            [&] {
              const Solution s = solveWrench(rod, lc.force, lc.torque);
              const HelixBranch& b = s.branches[nearestBranch(s, lc.target_beta)];
              sampleCenterline(b, static_cast<std::size_t>(N), &samples);
              if (withTube) buildTube(samples, radius, 16, &verts, &normals);
              return samples.back().position.x() + (withTube ? verts.back().y() : 0.0);
            },
            cfg_.budget);
        std::vector<double> s;
        std::vector<Vec3> x;
        for (const CenterlineSample& c : samples) {
          s.push_back(c.s);
          x.push_back(c.position);
        }
        r.error = maxDeviation(ref, s, x);
        r.residual = br.residual;
        r.time = t.median;
        r.samples = t.samples;
        r.work = withTube ? static_cast<long>(verts.size()) : N;
        r.ratio = r.time / t_cf;
        add(r);
      }
    }

    // 2. The paper's steepest descent (steepest_descent.h): error against the iteration budget. Start: the compared
    // branch's angle moved by kPerturbation (see below), the free constants consistent with it (E1, E2); p = 2F/A and
    // l = M_par/A held. "work" is the number of iterations; status max_iterations = the cap was hit.
    {
      const DescentStart start = descentStart(sol, br);
      const std::vector<int> caps = cfg_.quick ? std::vector<int>{1, 10, 100, 1000, 100000}
                                               : std::vector<int>{1, 3, 10, 30, 100, 300, 1000, 3000, 10000, 100000};
      constexpr std::size_t kSdOut = 11;
      for (int cap : caps) {
        SteepestDescentOptions opt;
        opt.max_iterations = cap;
        const SteepestDescentResult res = steepestDescentWrench(rod, lc.force, lc.torque, &start, opt);
        Row r;
        r.method = "steepest_descent";
        r.param = cap;
        r.setting = cap >= 100000 ? "to tol 1e-13" : "iter <= " + std::to_string(cap);
        std::vector<double> s;
        std::vector<Vec3> x;
        for (std::size_t j = 0; j < kSdOut; ++j) {
          s.push_back(j + 1 == kSdOut ? L : L * j / (kSdOut - 1));
          x.push_back(positionAt(res.branch, s.back()));
        }
        r.error = maxDeviation(ref, s, x);
        r.residual = res.equation_residual;
        r.work = res.iterations;
        if (!res.converged) {
          r.status = res.iterations >= cap ? "max_iterations" : "no_convergence";
        } else if (std::fabs(std::remainder(res.beta - br.beta, 2.0 * kPi)) > 1e-6) {
          r.status = "other_equilibrium";
        }
        const Timing t = medianTime(
            [&] { return steepestDescentWrench(rod, lc.force, lc.torque, &start, opt).beta; },
            cap > 1000 ? std::min(cfg_.budget, 0.05) : cfg_.budget, cap > 1000 ? 3 : 5);
        r.time = t.median;
        r.samples = t.samples;
        r.ratio = r.time / t_cf;
        add(r);
        if (res.converged && cap >= res.iterations) break;  // larger budgets repeat the same run
      }
    }

    // 3. Cosserat ODE from the tip state.
    const CosseratState tip = tipState(br);
    auto odeRow = [&](const std::string& method, const CosseratOptions& opt, double param, const std::string& setting) {
      Row r;
      r.method = method;
      r.param = param;
      r.setting = setting;
      CosseratResult res = integrateCosserat(rod.stiffness, tip, L, 0.0, kOut, opt);
      if (!res.ok) r.status = "failed: " + res.message;
      std::vector<Vec3> x;
      for (const CosseratState& st : res.states) x.push_back(st.r);
      r.error = maxDeviation(ref, res.s, x);
      r.residual = odeResidual(rod.stiffness, res);
      if (r.status == "ok" && !(r.error <= 1.0 && std::isfinite(r.residual))) r.status = "diverged";
      r.work = static_cast<long>(res.evaluations);
      const Timing t = medianTime(
          [&] {
            const CosseratResult q = integrateCosserat(rod.stiffness, tip, L, 0.0, kOut, opt);
            return q.states.back().r.x();
          },
          cfg_.budget);
      r.time = t.median;
      r.samples = t.samples;
      r.ratio = r.time / t_cf;
      add(r);
    };
    const std::vector<double> tols =
        cfg_.quick ? std::vector<double>{1e-3, 1e-6, 1e-9, 1e-12}
                   : std::vector<double>{1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12};
    for (Stepper st : {Stepper::RK8PD, Stepper::RKF45}) {
      for (double tol : tols) {
        CosseratOptions opt;
        opt.stepper = st;
        opt.abs_tol = opt.rel_tol = tol;
        odeRow(st == Stepper::RK8PD ? "ode_rk8pd" : "ode_rkf45", opt, tol, "tol = " + fmt("%.0e", tol));
      }
    }
    const std::vector<int> rk4N = cfg_.quick ? std::vector<int>{10, 100, 1000, 10000}
                                             : std::vector<int>{10, 20, 50, 100, 200, 500, 1000, 2000, 5000,
                                                                10000, 20000, 50000, 100000};
    for (int N : rk4N) {
      CosseratOptions opt;
      opt.stepper = Stepper::RK4;
      opt.fixed_steps = static_cast<std::size_t>(N);
      odeRow("ode_rk4", opt, N, "N = " + std::to_string(N));
    }

    // 4. Discretised rod.
    const std::vector<int> derN = cfg_.quick ? std::vector<int>{8, 64, 512}
                                             : std::vector<int>{8, 16, 32, 64, 128, 256, 512, 1024, 2048, 4096};
    std::map<int, double> newtonErr;
    for (int N : derN) newtonErr[N] = derRow(rod, br, ref, N, false, t_cf, add);
    const std::vector<int> contN = cfg_.quick ? std::vector<int>{64} : std::vector<int>{16, 64, 256, 1024};
    for (int N : contN) {
      if (!newtonErr.count(N)) newtonErr[N] = -1.0;
      derRow(rod, br, ref, N, true, t_cf, add, newtonErr[N]);
    }

    // 5. What users without the closed form run: a boundary-value solve by shooting (reference/shooting.h, GSL
    // rk8pd + Levenberg-Marquardt on the 3 unknowns m(0)), the cantilever clamped at the branch's base pose under
    // the same (dead) tip wrench. Its answer set contains the helix (test_clamped_wrench.cpp). Starts: near = the
    // exact base moment moved by kPerturbation A/L per component; naive = the unloaded rod (m(0) = 0), status
    // other_equilibrium when it converges elsewhere. Error: the centerline integrated from the converged base
    // wrench (same tolerance) at kOut points, in the world frame, against the long-double reference. The time is
    // the shooting solve alone (the closed form's row includes every branch).
    {
      const Eigen::Matrix3d Rc = br.base_pose.orientation.toRotationMatrix();
      const Vec3 Fc = Rc.transpose() * lc.force, Mc = Rc.transpose() * lc.torque;
      const Vec3 m0_exact =
          Rc.transpose() * (lc.torque + (br.tip_pose.position - br.base_pose.position).cross(lc.force));
      const Vec3 m0_near = m0_exact + kPerturbation * rod.stiffness.A / L * Vec3(1.0, -1.0, 1.0);
      const std::vector<double> stols = cfg_.quick ? std::vector<double>{1e-6, 1e-9, 1e-12}
                                                   : std::vector<double>{1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10,
                                                                         1e-11, 1e-12, 1e-13};
      for (int naive = 0; naive < 2; ++naive) {
        const Vec3 guess = naive ? Vec3::Zero() : m0_near;
        for (double tol : stols) {
          ShootingOptions so;
          so.ode.stepper = Stepper::RK8PD;
          so.ode.abs_tol = so.ode.rel_tol = tol;
          so.tolerance = std::max(10.0 * tol, 1e-12);
          const ShootingResult sr = shootClampedWrench(rod, Fc, Mc, guess, so);
          Row r;
          r.method = naive ? "shoot_naive" : "shoot_near";
          r.param = tol;
          r.setting = "tol = " + fmt("%.0e", tol);
          r.work = sr.evaluations;
          r.residual = sr.residual;
          if (!sr.converged) {
            r.status = "no_convergence";
            r.error = 1.0;
          } else {
            const CosseratResult co =
                integrateCosserat(rod.stiffness, clampBaseState(sr.base_force, sr.base_moment), 0.0, L, kOut, so.ode);
            std::vector<Vec3> x;
            for (const CosseratState& st : co.states) x.push_back(br.base_pose.position + Rc * st.r);
            r.error = co.ok ? maxDeviation(ref, co.s, x) : 1.0;
            if (r.error > 1e-3) r.status = "other_equilibrium";
          }
          const Timing t = medianTime([&] { return shootClampedWrench(rod, Fc, Mc, guess, so).residual; },
                                      sr.converged ? cfg_.budget : 0.0, sr.converged ? 3 : 1);
          r.time = t.median;
          r.samples = t.samples;
          r.ratio = r.time / t_cf;
          add(r);
        }
      }
    }
    return rows;
  }

  /// One discretised-rod row; returns the error (or -1 when not converged).
  template <class Add>
  double derRow(const Rod& rod, const HelixBranch& br, const ReferenceHelix& ref, int N, bool continuation,
                double t_cf, Add& add, double newton_error = -1.0) {
    Row r;
    r.method = continuation ? "der_continuation" : "der_newton";
    r.param = N;
    r.setting = "N = " + std::to_string(N);
    DiscreteRod dr = discreteRodFor(rod, br, static_cast<std::size_t>(N));
    dr.perturb(kPerturbation, 1);
    const std::vector<Vec3> start = dr.tangents();
    DiscreteRodResult res;
    auto run = [&] {
      if (continuation) {
        dr.setStraight();
        res = dr.solveByContinuation(10);
      } else {
        dr.setTangents(start);
        res = dr.solve();
      }
      return res.residual;
    };
    run();
    const DiscreteRodResult first = res;
    std::vector<double> s(N + 1);
    for (int j = 0; j <= N; ++j) s[j] = (j == N) ? rod.length : rod.length * j / N;
    r.error = maxDeviation(ref, s, dr.nodes());
    r.residual = first.residual;
    r.work = first.iterations;
    if (!first.converged) {
      r.status = "no_convergence";
    } else if (continuation && newton_error >= 0.0 && std::fabs(r.error - newton_error) > 1e-9 + 1e-3 * newton_error) {
      r.status = "other_equilibrium";
    }
    // A failing setting is timed once (it can take the full iteration budget).
    const Timing t = medianTime(run, first.converged ? cfg_.budget : 0.0, first.converged ? 5 : 1);
    r.time = t.median;
    r.samples = t.samples;
    r.ratio = r.time / t_cf;
    add(r);
    return first.converged ? r.error : -1.0;
  }

  /// Cost growth with the number of turns at a fixed wrench (the "paper" load, L scaled).
  std::vector<Row> runTurns(const LoadCase& base) {
    std::vector<Row> rows;
    const std::vector<double> turns =
        cfg_.quick ? std::vector<double>{1, 10} : std::vector<double>{1, 2, 5, 10, 20, 50, 100};
    const double turns0 = 0.4;  // of the base case at its length
    std::printf("\n=== cost growth with the number of turns (wrench of '%s', L scaled)\n", base.id.c_str());
    std::printf("%-10s %-22s %-16s %12s %12s %10s %s\n", "turns", "method", "setting", "error/L", "median", "ratio",
                "status");
    for (double T : turns) {
      LoadCase lc = base;
      lc.params.length = base.params.length * T / turns0;
      const Rod rod = Rod::fromParameters(lc.params);
      const Solution sol = solveWrench(rod, lc.force, lc.torque);
      const HelixBranch& br = sol.branches[nearestBranch(sol, lc.target_beta)];
      const ReferenceHelix ref = referenceFor(rod, lc.force, lc.torque, br);
      const double L = rod.length;
      auto put = [&](Row r) {
        r.load = "turns";
        r.param = T;
        rows.push_back(r);
        std::printf("%-10g %-22s %-16s %12.3e %12s %10.4g %s\n", T, r.method.c_str(), r.setting.c_str(), r.error,
                    fmtTime(r.time).c_str(), r.ratio, r.status.c_str());
      };
      Row cf;
      cf.method = "cf_solve";
      cf.setting = "all branches";
      cf.error = closedFormError(ref, br);
      cf.time = medianTime([&] { return solveWrench(rod, lc.force, lc.torque).branches.back().beta; }, cfg_.budget).median;
      cf.ratio = 1.0;
      put(cf);
      const double t_cf = cf.time;
      {
        const int N = static_cast<int>(32 * T) + 1;
        std::vector<CenterlineSample> samples;
        std::vector<Vec3> verts, normals;
        Row r;
        r.method = "cf_tube";
        r.setting = "N = 32/turn x 16";
        r.time = medianTime(
                     [&] {
                       const Solution s = solveWrench(rod, lc.force, lc.torque);
                       sampleCenterline(s.branches[nearestBranch(s, lc.target_beta)], N, &samples);
                       buildTube(samples, 0.5 * lc.params.diameter, 16, &verts, &normals);
                       return verts.back().x();
                     },
                     cfg_.budget)
                     .median;
        std::vector<double> s;
        std::vector<Vec3> x;
        for (const CenterlineSample& c : samples) {
          s.push_back(c.s);
          x.push_back(c.position);
        }
        r.error = maxDeviation(ref, s, x);
        r.ratio = r.time / t_cf;
        put(r);
      }
      {
        // The paper's steepest descent to its default tolerance (1e-13), from the perturbed start of runLoad.
        const DescentStart start = descentStart(sol, br);
        const SteepestDescentResult res = steepestDescentWrench(rod, lc.force, lc.torque, &start);
        Row r;
        r.method = "steepest_descent";
        r.setting = "to tol 1e-13";
        std::vector<double> s;
        std::vector<Vec3> x;
        for (int j = 0; j <= 10; ++j) {
          s.push_back(j == 10 ? L : L * j / 10);
          x.push_back(positionAt(res.branch, s.back()));
        }
        r.error = maxDeviation(ref, s, x);
        r.residual = res.equation_residual;
        r.work = res.iterations;
        if (!res.converged) r.status = "no_convergence";
        r.time = medianTime([&] { return steepestDescentWrench(rod, lc.force, lc.torque, &start).beta; },
                            std::min(cfg_.budget, 0.05), 3)
                     .median;
        r.ratio = r.time / t_cf;
        put(r);
      }
      const CosseratState tip = tipState(br);
      auto ode = [&](const std::string& m, const CosseratOptions& opt, const std::string& setting) {
        Row r;
        r.method = m;
        r.setting = setting;
        const CosseratResult res = integrateCosserat(rod.stiffness, tip, L, 0.0, 11, opt);
        std::vector<Vec3> x;
        for (const CosseratState& st : res.states) x.push_back(st.r);
        r.error = maxDeviation(ref, res.s, x);
        r.work = static_cast<long>(res.evaluations);
        if (!res.ok) r.status = "failed";
        else if (!(r.error <= 1.0)) r.status = "diverged";
        r.time = medianTime([&] { return integrateCosserat(rod.stiffness, tip, L, 0.0, 11, opt).states.back().r.x(); },
                            cfg_.budget)
                     .median;
        r.ratio = r.time / t_cf;
        put(r);
      };
      CosseratOptions o8;
      o8.abs_tol = o8.rel_tol = 1e-10;
      ode("ode_rk8pd", o8, "tol = 1e-10");
      CosseratOptions o4;
      o4.stepper = Stepper::RK4;
      o4.fixed_steps = static_cast<std::size_t>(200 * T);
      ode("ode_rk4", o4, "N = 200/turn");
      {
        const int N = static_cast<int>(64 * T);
        Row r;
        r.method = "der_newton";
        r.setting = "N = 64/turn";
        DiscreteRod dr = discreteRodFor(rod, br, static_cast<std::size_t>(N));
        dr.perturb(kPerturbation, 1);
        const std::vector<Vec3> start = dr.tangents();
        DiscreteRodResult res;
        auto run = [&] {
          dr.setTangents(start);
          res = dr.solve();
          return res.residual;
        };
        run();
        const bool conv = res.converged;
        std::vector<double> s(N + 1);
        for (int j = 0; j <= N; ++j) s[j] = (j == N) ? L : L * j / N;
        r.error = maxDeviation(ref, s, dr.nodes());
        r.work = res.iterations;
        if (!conv) r.status = "no_convergence";
        r.time = medianTime(run, conv ? std::min(cfg_.budget, 0.5) : 0.0, conv ? 3 : 1).median;
        r.ratio = r.time / t_cf;
        put(r);
      }
    }
    return rows;
  }

  static constexpr double kPerturbation = 0.01;  // rad, smooth (DiscreteRod::perturb)

  /// Start of the steepest descent: the compared branch's angle moved by kPerturbation, at most a quarter of the
  /// gap to the nearest other branch (table1's two branches are 0.008 rad apart); the free constants are made
  /// consistent with it (E1, E2), p = 2F/A and l = M_par/A held (steepest_descent.h).
  static DescentStart descentStart(const Solution& sol, const HelixBranch& br) {
    double gap = kPi;
    for (const HelixBranch& o : sol.branches)
      if (&o != &br) gap = std::min(gap, std::fabs(std::remainder(o.beta - br.beta, 2.0 * kPi)));
    DescentStart start;
    start.beta = br.beta + std::min(kPerturbation, 0.25 * gap);
    return start;
  }

 private:
  void printHeader() const {
    std::printf("%-54s %-18s %11s %10s %11s %10s %s\n", "method", "setting", "error/L", "residual", "median",
                "ratio", "status");
  }
  void printRow(const Row& r, double /*t_cf*/) const {
    std::printf("%-54s %-18s %11.3e %10.2e %11s %10.4g %s\n", methodLabel(r.method), r.setting.c_str(),
                std::max(r.error, kErrorFloor), r.residual, fmtTime(r.time).c_str(),
                r.method == "cf_solve" ? 1.0 : r.ratio, r.status.c_str());
    std::fflush(stdout);
  }
  Config cfg_;
};

// ----------------------------------------------------------------------------------------------------------------
// Output: CSV, markdown, summary, gnuplot
// ----------------------------------------------------------------------------------------------------------------

std::string csvField(std::string v) {
  std::replace(v.begin(), v.end(), ',', ';');
  return v;
}

void writeCsv(const std::string& path, const std::vector<Row>& rows) {
  std::ofstream f(path);
  f << "load,method,setting,param,error,residual,time_s,ratio,samples,work,status\n";
  f.precision(6);
  for (const Row& r : rows) {
    f << r.load << ',' << r.method << ',' << csvField(r.setting) << ',' << r.param << ',' << std::max(r.error, kErrorFloor)
      << ',' << r.residual << ',' << r.time << ',' << (r.method == "cf_solve" ? 1.0 : r.ratio) << ',' << r.samples
      << ',' << r.work << ',' << csvField(r.status) << '\n';
  }
}

struct Best {
  bool found = false;
  Row row;
};

/// A row whose error is a valid measurement of a finished run: converged, or (steepest descent) stopped at its
/// iteration cap, which is the setting being varied.
bool usable(const Row& r) { return r.status == "ok" || (r.method == "steepest_descent" && r.status == "max_iterations"); }

/// Cheapest converged row of @p method with error <= @p target on @p load.
Best cheapest(const std::vector<Row>& rows, const std::string& load, const std::string& method, double target) {
  Best b;
  for (const Row& r : rows)
    if (r.load == load && r.method == method && usable(r) && r.error <= target &&
        (!b.found || r.time < b.row.time)) {
      b.found = true;
      b.row = r;
    }
  return b;
}

/// Most accurate converged row of @p method on @p load.
Best mostAccurate(const std::vector<Row>& rows, const std::string& load, const std::string& method) {
  Best b;
  for (const Row& r : rows)
    if (r.load == load && r.method == method && usable(r) && (!b.found || r.error < b.row.error)) {
      b.found = true;
      b.row = r;
    }
  return b;
}

const Row* find(const std::vector<Row>& rows, const std::string& load, const std::string& method, double param) {
  for (const Row& r : rows)
    if (r.load == load && r.method == method && (param < 0.0 || r.param == param)) return &r;
  return nullptr;
}

/// The cheapest row of @p method reaching @p target on @p load, as "setting, time" and "ratio"; else the most
/// accurate converged one ("not reached; best ..." and "> ratio").
void bestOf(const std::vector<Row>& rows, const std::string& load, const std::string& method, double target,
            std::string* what, std::string* ratio, bool* reached = nullptr, double* ratio_value = nullptr) {
  const Best b = cheapest(rows, load, method, target);
  if (reached) *reached = b.found;
  if (b.found) {
    *what = b.row.setting + ", " + fmtTime(b.row.time);
    *ratio = fmt("%.0f", b.row.ratio);
    if (ratio_value) *ratio_value = b.row.ratio;
    return;
  }
  const Best ba = mostAccurate(rows, load, method);
  if (ba.found) {
    *what = "not reached; best " + fmt("%.1e", ba.row.error) + " at " + ba.row.setting + ", " + fmtTime(ba.row.time);
    *ratio = "> " + fmt("%.0f", ba.row.ratio);
    if (ratio_value) *ratio_value = ba.row.ratio;
  } else {
    *what = "no converged setting";
    *ratio = "-";
  }
}

std::string summary(const std::vector<Row>& rows, const std::vector<LoadCase>& cases, bool markdown) {
  std::ostringstream os;
  const double target = 1e-9;
  const char* sep = markdown ? " | " : "  ";
  if (markdown) {
    os << "| load | closed form (all branches) | + centerline 200 + tube 200x16 | closed-form error / L | "
          "boundary-value solve by shooting, near start, cheapest with error <= 1e-9 L | ratio | "
          "shooting from the unloaded rod | "
          "cheapest ODE with error <= 1e-9 L | ratio | cheapest discretised rod with error <= 1e-9 L | ratio | "
          "paper's steepest descent, fewest iterations with error <= 1e-9 L | ratio |\n";
    os << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  } else {
    os << "Summary (ratios are time / closed-form solve time of the same load)\n";
  }
  for (const LoadCase& lc : cases) {
    const Row* cf = find(rows, lc.id, "cf_solve", -1);
    const Row* tube = find(rows, lc.id, "cf_tube", 200);
    if (!cf) continue;
    std::string ode = "not reached", oder = "-";
    double best_ratio = 1e300;
    for (const char* m : {"ode_rk8pd", "ode_rkf45", "ode_rk4"}) {
      const Best b = cheapest(rows, lc.id, m, target);
      if (b.found && b.row.ratio < best_ratio) {
        best_ratio = b.row.ratio;
        ode = std::string(m) + " " + b.row.setting + ", " + fmtTime(b.row.time);
        oder = fmt("%.0f", b.row.ratio);
      }
    }
    std::string der, derr, sd, sdr, sh, shr, shn, shnr;
    bestOf(rows, lc.id, "shoot_near", target, &sh, &shr);
    bestOf(rows, lc.id, "shoot_naive", target, &shn, &shnr);
    if (shn == "no converged setting") {
      int other = 0, total = 0;
      for (const Row& r : rows)
        if (r.load == lc.id && r.method == "shoot_naive") ++total, other += r.status == "other_equilibrium";
      if (other > 0) shn = "another equilibrium (" + std::to_string(other) + " of " + std::to_string(total) + " settings)";
    }
    bestOf(rows, lc.id, "der_newton", target, &der, &derr);
    bestOf(rows, lc.id, "steepest_descent", target, &sd, &sdr);
    if (markdown) {
      os << "| " << lc.id << sep << fmtTime(cf->time) << sep << (tube ? fmtTime(tube->time) : "-") << sep
         << fmt("%.1e", std::max(cf->error, kErrorFloor)) << sep << sh << sep << shr << sep << shn << sep << ode << sep << oder << sep << der << sep << derr
         << sep << sd << sep << sdr << " |\n";
    } else {
      os << "  " << lc.id << ": closed form " << fmtTime(cf->time) << " (error " << fmt("%.1e", cf->error)
         << " L); with centerline 200 + tube " << (tube ? fmtTime(tube->time) : "-")
         << "\n      shooting BVP to 1e-9 L: near start " << sh << " (x" << shr << "), from the unloaded rod " << shn
         << "\n      ODE to 1e-9 L: " << ode
         << " (x" << oder << ")\n      discretised rod to 1e-9 L: " << der << " (x" << derr << ")"
         << "\n      steepest descent to 1e-9 L: " << sd << " (x" << sdr << ")\n";
    }
  }
  return os.str();
}

std::string targets(const std::vector<Row>& rows, const std::vector<LoadCase>& cases) {
  std::ostringstream os;
  double cf_max = 0.0, tube_max = 0.0, err_max = 0.0, min_ratio_ode = 1e300, min_ratio_der = 1e300,
         min_ratio_sd = 1e300, der_best_ratio = 1e300;
  std::string cf_worst, tube_worst, err_worst, ode_worst, der_worst, sd_worst;
  int der_reached = 0, n_loads = 0;
  double min_ratio_shoot = 1e300;
  std::string shoot_worst;
  for (const LoadCase& lc : cases) {
    const Row* cf = find(rows, lc.id, "cf_solve", -1);
    const Row* tube = find(rows, lc.id, "cf_tube", 200);
    if (!cf) continue;
    ++n_loads;
    if (cf->time > cf_max) cf_max = cf->time, cf_worst = lc.id;
    if (tube && tube->time > tube_max) tube_max = tube->time, tube_worst = lc.id;
    if (cf->error > err_max) err_max = cf->error, err_worst = lc.id;
    for (const char* m : {"ode_rk8pd", "ode_rkf45", "ode_rk4"}) {
      const Best b = cheapest(rows, lc.id, m, 1e-9);
      if (b.found && b.row.ratio < min_ratio_ode) min_ratio_ode = b.row.ratio, ode_worst = lc.id + ", " + m + " " + b.row.setting;
    }
    const Best bd = cheapest(rows, lc.id, "der_newton", 1e-9);
    if (bd.found) {
      ++der_reached;
      if (bd.row.ratio < min_ratio_der) min_ratio_der = bd.row.ratio, der_worst = lc.id + ", " + bd.row.setting;
    } else {
      const Best ba = mostAccurate(rows, lc.id, "der_newton");
      if (ba.found && ba.row.ratio < der_best_ratio) der_best_ratio = ba.row.ratio;
    }
    const Best bsh = cheapest(rows, lc.id, "shoot_near", 1e-9);
    if (bsh.found && bsh.row.ratio < min_ratio_shoot)
      min_ratio_shoot = bsh.row.ratio, shoot_worst = lc.id + ", rk8pd " + bsh.row.setting;
    const Best bs = cheapest(rows, lc.id, "steepest_descent", 1e-9);
    if (bs.found && bs.row.ratio < min_ratio_sd) min_ratio_sd = bs.row.ratio, sd_worst = lc.id + ", " + bs.row.setting;
  }
  auto line = [&](const std::string& what, const std::string& got, const std::string& verdict) {
    os << "| " << what << " | " << got << " | " << verdict << " |\n";
  };
  auto met = [](bool m) { return std::string(m ? "met" : "NOT met"); };
  os << "| target | measured (worst load) | |\n|---|---|---|\n";
  line("closed-form solve, all branches <= 1 us (median)", fmtTime(cf_max) + " (" + cf_worst + ")", met(cf_max <= 1e-6));
  line("with 200-sample centerline and 200x16 tube <= 50 us", fmtTime(tube_max) + " (" + tube_worst + ")",
       met(tube_max <= 50e-6));
  line("(headline, no target in the issue) at error <= 1e-9 L, a boundary-value solve by shooting (near start) / "
       "closed form, all branches",
       min_ratio_shoot < 1e300 ? fmt("%.0fx", min_ratio_shoot) + " (" + shoot_worst + ")"
                               : std::string("shooting never reached 1e-9 L"),
       "-");
  line("at error <= 1e-9 L, >= 1000x faster than the best ODE setting",
       min_ratio_ode < 1e300 ? fmt("%.0fx", min_ratio_ode) + " (" + ode_worst + ")"
                             : std::string("no ODE setting reached 1e-9 L"),
       met(min_ratio_ode >= 1000.0));
  std::string der_got, der_verdict;
  if (der_reached == n_loads) {
    der_got = fmt("%.0fx", min_ratio_der) + " (" + der_worst + ")";
    der_verdict = met(min_ratio_der >= 1000.0);
  } else {
    der_got = "reaches 1e-9 L with N <= 4096 on " + std::to_string(der_reached) + " of " + std::to_string(n_loads) +
              " loads" + (der_reached ? ", there " + fmt("%.0fx", min_ratio_der) + " (" + der_worst + ")" : "") +
              "; elsewhere its most accurate setting (still > 1e-9 L) costs " + fmt("%.0fx", der_best_ratio) +
              " or more";
    der_verdict = der_reached ? met(min_ratio_der >= 1000.0) + " where comparable" : "not comparable (never reaches 1e-9 L)";
  }
  line("at error <= 1e-9 L, >= 1000x faster than the discretised rod", der_got, der_verdict);
  line("closed form within 1e-12 L of the long-double reference", fmt("%.1e L", err_max) + " (" + err_worst + ")",
       met(err_max <= 1e-12));
  line("(no target) at error <= 1e-9 L, paper's steepest descent / closed form",
       min_ratio_sd < 1e300 ? fmt("%.0fx", min_ratio_sd) + " (" + sd_worst + ")" : std::string("not reached"), "-");
  return os.str();
}

std::string markdownTable(const std::vector<Row>& rows, const std::string& load) {
  std::ostringstream os;
  os << "| method | setting | error / L | residual | median time | ratio to closed form | work | status |\n";
  os << "|---|---|---|---|---|---|---|---|\n";
  for (const Row& r : rows) {
    if (r.load != load) continue;
    os << "| " << methodLabel(r.method) << " | " << r.setting << " | " << fmt("%.2e", std::max(r.error, kErrorFloor))
       << " | " << fmt("%.1e", r.residual) << " | " << fmtTime(r.time) << " | "
       << fmt("%.3g", r.method == "cf_solve" ? 1.0 : r.ratio) << " | " << r.work << " | " << r.status << " |\n";
  }
  return os.str();
}

/// Least-squares slope of log(time) against log(x) over the upper half of the x range (at least two points):
/// the exponent p of time ~ x^p where the fixed costs no longer dominate. NaN with fewer than two points.
double growthExponent(std::vector<std::pair<double, double>> xy) {
  xy.erase(std::remove_if(xy.begin(), xy.end(), [](const std::pair<double, double>& v) {
             return !(v.first > 0.0 && v.second > 0.0);
           }), xy.end());
  std::sort(xy.begin(), xy.end());
  if (xy.size() < 2) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t from = xy.size() >= 4 ? xy.size() / 2 : 0;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double n = static_cast<double>(xy.size() - from);
  for (std::size_t i = from; i < xy.size(); ++i) {
    const double x = std::log(xy[i].first), y = std::log(xy[i].second);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  const double den = n * sxx - sx * sx;
  return den > 0.0 ? (n * sxy - sx * sy) / den : std::numeric_limits<double>::quiet_NaN();
}

std::string fmtExp(double p) { return std::isfinite(p) ? fmt("%.2f", p) : std::string("-"); }

const char* kTurnsMethods[] = {"cf_solve", "cf_tube", "steepest_descent", "ode_rk8pd", "ode_rk4", "der_newton"};

std::string turnsTable(const std::vector<Row>& rows) {
  std::ostringstream os;
  std::vector<double> T;
  for (const Row& r : rows)
    if (std::find(T.begin(), T.end(), r.param) == T.end()) T.push_back(r.param);
  os << "| turns | closed form | + centerline 32/turn + tube | paper's steepest descent to 1e-13 (error / L) | "
        "ODE rk8pd 1e-10 (error / L) | ODE RK4 200/turn (error / L) | discretised rod 64/turn (error / L) |\n"
        "|---|---|---|---|---|---|---|\n";
  for (double t : T) {
    os << "| " << t;
    for (const char* m : kTurnsMethods) {
      const Row* r = find(rows, "turns", m, t);
      if (!r) {
        os << " | -";
        continue;
      }
      os << " | " << fmtTime(r->time);
      if (std::string(m) != "cf_solve") os << " (x" << fmt("%.3g", r->ratio) << ")";
      if (std::string(m) != "cf_solve" && std::string(m) != "cf_tube")
        os << ", " << fmt("%.1e", std::max(r->error, kErrorFloor)) << (r->status == "ok" ? "" : " " + r->status);
    }
    os << " |\n";
  }
  os << "| exponent p, time ~ turns^p";
  for (const char* m : kTurnsMethods) {
    std::vector<std::pair<double, double>> xy;
    for (const Row& r : rows)
      if (r.load == "turns" && r.method == m && r.status == "ok") xy.push_back({r.param, r.time});
    os << " | " << fmtExp(growthExponent(xy));
  }
  os << " |\n";
  return os.str();
}

/// For the N-plot and table: the cost parameter of a row (N for the sampled / stepped / discretised methods, the
/// iterations taken for the steepest descent, right-hand-side evaluations for the adaptive ODE steppers).
double costParameter(const Row& r) {
  if (r.method == "steepest_descent" || r.method == "ode_rk8pd" || r.method == "ode_rkf45") return static_cast<double>(r.work);
  return r.param;
}

std::string nTable(const std::vector<Row>& rows, const std::string& load) {
  std::ostringstream os;
  struct M {
    const char* id;
    const char* n;
  };
  const M methods[] = {{"cf_centerline", "samples N"},
                       {"cf_tube", "samples N (x 16 sides)"},
                       {"steepest_descent", "iterations taken"},
                       {"ode_rk8pd", "rhs evaluations (tolerance 1e-3 .. 1e-12)"},
                       {"ode_rkf45", "rhs evaluations (tolerance 1e-3 .. 1e-12)"},
                       {"ode_rk4", "steps N"},
                       {"der_newton", "segments N"},
                       {"der_continuation", "segments N"}};
  os << "| method | N is | N: median time | exponent p, time ~ N^p (upper half of the range) |\n|---|---|---|---|\n";
  for (const M& m : methods) {
    std::vector<std::pair<double, double>> xy;
    std::ostringstream pts;
    for (const Row& r : rows) {
      if (r.load != load || r.method != m.id || !usable(r)) continue;
      const double x = costParameter(r);
      xy.push_back({x, r.time});
      pts << (xy.size() > 1 ? ", " : "") << fmt("%g", x) << ": " << fmtTime(r.time);
    }
    if (xy.empty()) continue;
    os << "| " << methodLabel(m.id) << " | " << m.n << " | " << pts.str() << " | " << fmtExp(growthExponent(xy))
       << " |\n";
  }
  return os.str();
}

bool runGnuplot(const std::string& dir, const std::string& script_name, const std::string& script) {
  const std::string path = dir + "/" + script_name;
  {
    std::ofstream f(path);
    f << script;
  }
  if (std::system("gnuplot --version > /dev/null 2>&1") != 0) {
    std::fprintf(stderr, "gnuplot not found: %s written, PNG not drawn\n", path.c_str());
    return false;
  }
  const std::string cmd = "cd '" + dir + "' && gnuplot '" + script_name + "'";
  if (std::system(cmd.c_str()) != 0) {
    std::fprintf(stderr, "gnuplot failed on %s\n", path.c_str());
    return false;
  }
  return true;
}

const char* kMethodStyles =
    "set style line 1 lc rgb '#000000' pt 7 ps 1.2\n"   // cf_solve
    "set style line 2 lc rgb '#1b9e77' pt 5 ps 0.8\n"   // cf_centerline
    "set style line 3 lc rgb '#66a61e' pt 4 ps 0.8\n"   // cf_tube
    "set style line 4 lc rgb '#d95f02' pt 9 ps 0.8\n"   // rk8pd
    "set style line 5 lc rgb '#e6ab02' pt 11 ps 0.8\n"  // rkf45
    "set style line 6 lc rgb '#7570b3' pt 13 ps 0.8\n"  // rk4
    "set style line 7 lc rgb '#e7298a' pt 6 ps 0.8\n"   // der_newton
    "set style line 8 lc rgb '#a6761d' pt 12 ps 0.8\n"  // der_continuation
    "set style line 9 lc rgb '#e41a1c' pt 3 ps 0.9\n";  // steepest_descent

std::string errorPlotScript(const std::vector<LoadCase>& cases) {
  std::ostringstream os;
  os << "# Generated by error_vs_runtime: log-log error against median run time per method and load.\n"
     << "set terminal pngcairo size 1500,1000 font 'Sans,9'\nset output 'error_vs_runtime.png'\n"
     << "set datafile separator ','\nset logscale xy\nset format x '10^{%L}'\nset format y '10^{%L}'\n"
     << "set xlabel 'median run time [s]'\nset ylabel 'max |r - r_{ref}| / L'\nset grid\nunset key\n"
     << "set yrange [1e-18:1]\n"
     << kMethodStyles << "set multiplot layout 2,3 title 'helix\\_rod: error against run time (error floor 1e-17)'\n";
  const char* methods[] = {"cf_solve", "cf_centerline", "cf_tube",          "ode_rk8pd",       "ode_rkf45",
                           "ode_rk4",  "der_newton",    "der_continuation", "steepest_descent"};
  const char* titles[] = {"closed form (all branches)", "+ centerline N",       "+ centerline + tube Nx16",
                          "ODE rk8pd (tolerance)",      "ODE rkf45 (tolerance)", "ODE RK4 (N steps)",
                          "discrete rod, Newton (N)",   "discrete rod, continuation (N)",
                          "steepest descent of the paper (iterations)"};
  for (const LoadCase& lc : cases) {
    os << "set title '" << lc.id << "' noenhanced\n";
    os << "plot 1e-9 with lines dt 2 lc rgb '#888888' title '1e-9 L'";
    for (int i = 0; i < 9; ++i) {
      os << ", \\\n  'error_vs_runtime.csv' using (strcol(1) eq '" << lc.id << "' && strcol(2) eq '" << methods[i]
         << "' && (strcol(11) eq 'ok' || strcol(11) eq 'max_iterations') ? $7 : 1/0):5 with linespoints ls " << i + 1
         << " title '" << titles[i] << "'";
    }
    os << "\n";
  }
  // The legend in a panel of its own (the curves fill the others).
  os << "set key center center font ',10' spacing 1.3\nunset border\nunset tics\nunset grid\nunset xlabel\n"
     << "unset ylabel\nunset title\nunset logscale\nset xrange [0:1]\nset yrange [0:1]\n"
     << "plot NaN with lines dt 2 lc rgb '#888888' title '1e-9 L'";
  for (int i = 0; i < 9; ++i) os << ", NaN with linespoints ls " << i + 1 << " title '" << titles[i] << "'";
  os << "\nunset multiplot\n";
  return os.str();
}

std::string costPlotScript(const std::string& nload) {
  std::ostringstream os;
  os << "# Generated by error_vs_runtime: cost growth with the number of turns and with N.\n"
     << "set terminal pngcairo size 1400,550 font 'Sans,9'\nset output 'cost_growth.png'\n"
     << "set datafile separator ','\nset logscale xy\nset format y '10^{%L}'\nset grid\nset key top left font ',8'\n"
     << kMethodStyles << "set multiplot layout 1,2\n"
     << "set title 'time against the number of turns (fixed wrench, L grows)'\nset xlabel 'turns'\n"
     << "set ylabel 'median run time [s]'\n"
     << "plot 'cost_growth.csv' using (strcol(2) eq 'cf_solve' ? $4 : 1/0):7 w lp ls 1 title 'closed form', \\\n"
     << "  '' using (strcol(2) eq 'cf_tube' ? $4 : 1/0):7 w lp ls 3 title '+ centerline 32/turn + tube', \\\n"
     << "  '' using (strcol(2) eq 'steepest_descent' ? $4 : 1/0):7 w lp ls 9 title 'paper steepest descent to 1e-13', \\\n"
     << "  '' using (strcol(2) eq 'ode_rk8pd' ? $4 : 1/0):7 w lp ls 4 title 'ODE rk8pd tol 1e-10', \\\n"
     << "  '' using (strcol(2) eq 'ode_rk4' ? $4 : 1/0):7 w lp ls 6 title 'ODE RK4 200/turn', \\\n"
     << "  '' using (strcol(2) eq 'der_newton' ? $4 : 1/0):7 w lp ls 7 title 'discrete rod 64/turn'\n"
     << "set title 'time against N (load " << nload << ")'\n"
     << "set xlabel 'N: samples, steps, segments; iterations (steepest descent); rhs evaluations (adaptive ODE)'\n"
     << "plot 'error_vs_runtime.csv' using (strcol(1) eq '" << nload << "' && strcol(2) eq 'cf_centerline' ? $4 : 1/0):7 "
        "w lp ls 2 title 'closed form + centerline N', \\\n"
     << "  '' using (strcol(1) eq '" << nload << "' && strcol(2) eq 'cf_tube' ? $4 : 1/0):7 w lp ls 3 title "
        "'+ tube N x 16', \\\n"
     << "  '' using (strcol(1) eq '" << nload << "' && strcol(2) eq 'ode_rk4' && strcol(11) eq 'ok' ? $4 : 1/0):7 w lp ls 6 "
        "title 'ODE RK4 N steps', \\\n"
     << "  '' using (strcol(1) eq '" << nload << "' && strcol(2) eq 'ode_rk8pd' ? $10 : 1/0):7 w lp ls 4 title "
        "'ODE rk8pd, N = rhs evaluations', \\\n"
     << "  '' using (strcol(1) eq '" << nload << "' && strcol(2) eq 'ode_rkf45' ? $10 : 1/0):7 w lp ls 5 title "
        "'ODE rkf45, N = rhs evaluations', \\\n"
     << "  '' using (strcol(1) eq '" << nload << "' && strcol(2) eq 'steepest_descent' ? $10 : 1/0):7 w lp ls 9 title "
        "'steepest descent, N = iterations', \\\n"
     << "  '' using (strcol(1) eq '" << nload << "' && strcol(2) eq 'der_continuation' && strcol(11) eq 'ok' ? $4 : 1/0):7 "
        "w lp ls 8 title 'discrete rod, continuation', \\\n"
     << "  '' using (strcol(1) eq '" << nload << "' && strcol(2) eq 'der_newton' && strcol(11) eq 'ok' ? $4 : 1/0):7 "
        "w lp ls 7 title 'discrete rod N segments', \\\n"
     << "  '' using (strcol(1) eq '" << nload << "' && strcol(2) eq 'cf_solve' ? 1 : 1/0):7 w p ls 1 title "
        "'closed form solve'\n"
     << "unset multiplot\n";
  return os.str();
}

std::string machine() {
  std::ifstream f("/proc/cpuinfo");
  std::string line, model = "unknown";
  while (std::getline(f, line))
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  std::FILE* p = popen("nproc 2>/dev/null", "r");
  char buf[32] = "?";
  if (p) {
    if (!std::fgets(buf, sizeof buf, p)) std::strcpy(buf, "?");
    pclose(p);
  }
  std::string n(buf);
  while (!n.empty() && (n.back() == '\n' || n.back() == ' ')) n.pop_back();
  return "nproc " + n + ", CPU " + model;
}

void usage() {
  std::printf(
      "usage: error_vs_runtime [--out DIR] [--quick] [--no-plot] [--budget SECONDS]\n"
      "  --out DIR         where to write error_vs_runtime.{csv,md,png}, cost_growth.{csv,png} (default .)\n"
      "  --quick           few settings and short timing (CI, a few seconds)\n"
      "  --no-plot         do not run gnuplot\n"
      "  --budget SECONDS  timing budget per setting (default 0.15, quick 0.003)\n"
      "  --stability-only  only the stability section (stability_cost.*, stability_map.*)\n");
}

}  // namespace

int main(int argc, char** argv) {
  Config cfg;
  bool budget_set = false, stability_only = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) {
      cfg.out = argv[++i];
    } else if (a == "--quick") {
      cfg.quick = true;
    } else if (a == "--no-plot") {
      cfg.plot = false;
    } else if (a == "--budget" && i + 1 < argc) {
      cfg.budget = std::atof(argv[++i]);
      budget_set = true;
    } else if (a == "--stability-only") {
      stability_only = true;
    } else if (a == "--help" || a == "-h") {
      usage();
      return 0;
    } else {
      std::fprintf(stderr, "unknown argument '%s'\n", a.c_str());
      usage();
      return 2;
    }
  }
  if (cfg.quick && !budget_set) cfg.budget = 0.003;
  mkdir(cfg.out.c_str(), 0755);

  const std::string mach = machine();
  if (stability_only) return runStabilityReport(cfg.out, cfg.quick, cfg.budget, cfg.plot, mach);
  std::printf("error_vs_runtime%s: %s\n", cfg.quick ? " (quick)" : "", mach.c_str());
  std::printf("error: max |r - r_ref| / L over the method's output points, r_ref = closed form in long double\n"
              "time: median of repeated runs; ratio: time / closed-form solve time of the same load\n");

  const std::vector<LoadCase> cases = standardCases();
  Runner run(cfg);
  std::vector<Row> rows;
  for (const LoadCase& lc : cases) {
    std::vector<Row> r = run.runLoad(lc);
    rows.insert(rows.end(), r.begin(), r.end());
  }
  const std::vector<Row> turns = run.runTurns(cases.front());

  writeCsv(cfg.out + "/error_vs_runtime.csv", rows);
  // Grouped by method, so that gnuplot draws each method's points as one line.
  std::vector<Row> turns_by_method = turns;
  std::stable_sort(turns_by_method.begin(), turns_by_method.end(),
                   [](const Row& a, const Row& b) { return a.method < b.method; });
  writeCsv(cfg.out + "/cost_growth.csv", turns_by_method);

  const std::string sum_txt = summary(rows, cases, false);
  const std::string tgt = targets(rows, cases);
  std::printf("\n%s\nTargets\n%s", sum_txt.c_str(), tgt.c_str());

  std::ofstream md(cfg.out + "/error_vs_runtime.md");
  md << "<!-- Generated by error_vs_runtime" << (cfg.quick ? " --quick" : "") << "; machine: " << mach << " -->\n\n";
  md << "Machine: " << mach << "\n\n### Summary\n\n" << summary(rows, cases, true) << "\n### Targets\n\n" << tgt;
  for (const LoadCase& lc : cases) md << "\n### Load `" << lc.id << "`: " << lc.description << "\n\n" << markdownTable(rows, lc.id);
  md << "\n### Cost growth with the number of turns (wrench of `" << cases.front().id << "`, L scaled)\n\n"
     << turnsTable(turns);
  for (const LoadCase& lc : cases)
    if (lc.id == "paper" || lc.id == "many_turns")
      md << "\n### Cost growth with N (load `" << lc.id << "`)\n\n" << nTable(rows, lc.id);
  md.close();

  if (cfg.plot) {
    runGnuplot(cfg.out, "error_vs_runtime.gp", errorPlotScript(cases));
    runGnuplot(cfg.out, "cost_growth.gp", costPlotScript(cases.front().id));
  }
  std::printf("\nwrote %s/{error_vs_runtime.csv,error_vs_runtime.md,cost_growth.csv}%s\n", cfg.out.c_str(),
              cfg.plot ? " and the PNGs" : "");
  const int clamped_rc = runClampedEvr(cfg.out, cfg.quick, cfg.plot, cfg.budget);  // issue 9 (bench/evr_clamped.h)
  const int stability_rc = runStabilityReport(cfg.out, cfg.quick, cfg.budget, cfg.plot, mach);  // issue 10
  return clamped_rc != 0 ? clamped_rc : stability_rc;
}
