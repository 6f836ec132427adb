/**
 * @file bench_common.h
 * @brief Shared by error_vs_runtime and bench_core: the load cases, a long-double reference evaluation of the
 * closed-form centerline, the error measures and a median-of-repeats timer.
 */
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "helix_rod/reference/cosserat.h"
#include "helix_rod/equilibria/helix.h"
#include "helix_rod/util.h"

namespace helix_rod::core {
namespace bench {

// --------------------------------------------------------------------------------------------------------------
// Load cases
// --------------------------------------------------------------------------------------------------------------

/// One rod and tip wrench, with the branch the iterative methods are compared on (nearest to target_beta).
struct LoadCase {
  std::string id;           ///< short name used in the CSV and the plots
  std::string description;  ///< one line for the report
  RodParameters params;
  Vec3 force = Vec3::Zero(), torque = Vec3::Zero();
  double target_beta = 0.0;
};

/**
 * @brief The tip wrench that holds a helix of tangent-axis angle @p theta (chi = +1) making @p turns turns over
 * the rod's length under axial force @p F: w = 2 pi turns / L, R = sin(theta)/w, M_par = A w + F cos(theta)/w
 * (equation (2) of physics.md in the w-form), M_perp = F R; force along +z, M_perp along +x.
 */
inline LoadCase designedCase(const std::string& id, const std::string& description, const RodParameters& p,
                             double theta, double turns, double F) {
  LoadCase c;
  c.id = id;
  c.description = description;
  c.params = p;
  const double A = stiffness(p).A;
  const double w = 2.0 * kPi * turns / p.length;
  const double R = std::sin(theta) / w;
  c.force = Vec3(0.0, 0.0, F);
  c.torque = Vec3(F * R, 0.0, A * w + F * std::cos(theta) / w);
  c.target_beta = theta;
  return c;
}

inline RodParameters paperRod(double length = 0.040) {
  RodParameters p;  // E = 3.89e9, nu = 0.25, d = 0.005 (paper Table 1)
  p.length = length;
  return p;
}

inline RodParameters steelMicrowire() {
  RodParameters p;
  p.youngs_modulus = 2e11;
  p.poisson_ratio = 0.3;
  p.diameter = 5e-5;
  p.length = 0.01;
  return p;
}

/// The report's load set.
inline std::vector<LoadCase> standardCases() {
  std::vector<LoadCase> v;
  v.push_back(designedCase("paper", "paper rod (E 3.89 GPa, nu 0.25, d 5 mm, L 40 mm), F 47.5 N, 0.4 turn, tension",
                           paperRod(), 1.0, 0.4, 47.5));
  v.push_back(designedCase("many_turns", "paper material, L 0.5 m, F 10 N, 20 turns, tension", paperRod(0.5), 1.2,
                           20.0, 10.0));
  v.push_back(designedCase("microwire", "steel microwire (E 200 GPa, nu 0.3, d 50 um, L 10 mm), F 1 mN, 1.5 turns",
                           steelMicrowire(), 0.6, 1.5, 1e-3));
  v.push_back(designedCase("compressed", "paper rod, F 30 N against the tangent (compression), 0.7 turn",
                           paperRod(), 2.0, 0.7, 30.0));
  LoadCase t1;
  t1.id = "table1";
  t1.description = "paper Table 1 read as F 47.5 N, torque 9.5e-3 N m perpendicular to F (compression branch)";
  t1.params = paperRod();
  t1.force = Vec3(0.0, 0.0, 47.5);
  t1.torque = Vec3(9.5e-3, 0.0, 0.0);
  t1.target_beta = 3.0;  // the beta > 0 compression branch
  v.push_back(t1);
  return v;
}

/// Index of the branch of @p sol nearest to @p beta (-1 if none).
inline int nearestBranch(const Solution& sol, double beta) {
  int best = -1;
  double bd = 1e300;
  for (std::size_t i = 0; i < sol.branches.size(); ++i) {
    const double d = std::fabs(std::remainder(sol.branches[i].beta - beta, 2.0 * kPi));
    if (d < bd) {
      bd = d;
      best = static_cast<int>(i);
    }
  }
  return best;
}

// --------------------------------------------------------------------------------------------------------------
// Long-double reference of the closed-form centerline
// --------------------------------------------------------------------------------------------------------------

using LD = long double;
using Vec3L = Eigen::Matrix<LD, 3, 1>;

/**
 * @brief Helix of physics.md §4 recomputed in long double from the raw inputs (the double F_vec, M_vec, A, L taken
 * as exact): the frame, R and M_par, then the branch angle beta by Newton on
 * h(beta) = F R^2 cos(beta) + A sin^2(beta) - R M_par sin(beta) started at a double estimate.
 */
struct ReferenceHelix {
  bool ok = false;
  int newton_iterations = 0;
  Vec3L k, e_psi, e_rho;
  LD R = 0, sigma = 0, c = 1, omega = 0, L = 0;
  Vec3L tip_rel_base;  ///< r(0) - r(L)

  Vec3L tipRelative(LD s) const {
    const LD ds = s - L;
    Vec3L d = (ds * c) * k;
    if (R > 0) {
      const LD phi = omega * ds;
      const LD half = std::sin(phi / 2);
      d += R * (LD(-2) * half * half * e_rho + std::sin(phi) * e_psi);
    }
    return d;
  }
  /// r(s) with the base at the origin.
  Vec3L position(LD s) const { return tipRelative(s) - tip_rel_base; }
};

inline ReferenceHelix referenceHelix(const Rod& rod, const Vec3& force, const Vec3& torque, double beta_guess) {
  ReferenceHelix h;
  const Vec3L Fv = force.cast<LD>(), Mv = torque.cast<LD>();
  const LD A = rod.stiffness.A;
  h.L = rod.length;
  const LD F = Fv.norm();
  if (!(F > 0)) return h;
  h.k = Fv / F;
  const LD Mpar = Mv.dot(h.k);
  const Vec3L Mperp = Mv - Mpar * h.k;
  const LD mp = Mperp.norm();
  if (!(mp > 0)) return h;
  h.e_psi = Mperp / mp;
  h.e_rho = h.e_psi.cross(h.k);
  h.R = mp / F;
  // Dimensionless: h/A = X cos + sin^2 - Y sin, X = F R^2 / A, Y = R M_par / A.
  const LD X = F * h.R * h.R / A, Y = h.R * Mpar / A;
  LD b = beta_guess;
  for (int it = 0; it < 200; ++it) {
    const LD s = std::sin(b), c = std::cos(b);
    const LD f = X * c + s * s - Y * s;
    const LD d = -X * s + 2 * s * c - Y * c;
    if (d == 0) break;
    const LD step = f / d;
    b -= step;
    h.newton_iterations = it + 1;
    if (std::fabs(step) <= 4 * std::numeric_limits<LD>::epsilon() * std::max<LD>(1, std::fabs(b))) break;
  }
  h.sigma = std::sin(b);
  h.c = std::cos(b);
  h.omega = h.sigma / h.R;
  h.tip_rel_base = h.tipRelative(0);
  h.ok = std::isfinite(static_cast<double>(b));
  return h;
}

inline ReferenceHelix referenceFor(const Rod& rod, const Vec3& force, const Vec3& torque, const HelixBranch& b) {
  return referenceHelix(rod, force, torque, b.beta);
}

/// max_i |x_i - r_ref(s_i)| / L over positions x_i at arc lengths s_i.
inline double maxDeviation(const ReferenceHelix& ref, const std::vector<double>& s, const std::vector<Vec3>& x) {
  LD e = 0;
  for (std::size_t i = 0; i < s.size() && i < x.size(); ++i)
    e = std::max(e, (x[i].cast<LD>() - ref.position(s[i])).norm());
  return static_cast<double>(e / ref.L);
}

/// Error of the double closed form of branch @p b on @p n uniform points: max |positionAt - r_ref| / L.
inline double closedFormError(const ReferenceHelix& ref, const HelixBranch& b, int n = 1001) {
  LD e = 0;
  for (int i = 0; i < n; ++i) {
    const double s = (i + 1 == n) ? b.length : b.length * i / (n - 1);
    e = std::max(e, (positionAt(b, s).cast<LD>() - ref.position(s)).norm());
  }
  return static_cast<double>(e / ref.L);
}

/**
 * @brief Equilibrium residual of an integrated Cosserat solution: the largest drift along the output of the two
 * first integrals of the isotropic Kirchhoff rod, M3 = m . d3 and H = |m_perp|^2/(2A) + M3^2/(2C) + n . d3,
 * relative to |m|^2/A + |n|, plus the frame's orthonormality defect.
 */
inline double odeResidual(const Stiffness& k, const CosseratResult& r) {
  if (r.states.empty()) return 0.0;
  auto invariants = [&](const CosseratState& st, double* m3, double* H, double* scale) {
    const Vec3 d3 = st.D.col(2);
    *m3 = st.m.dot(d3);
    const Vec3 mp = st.m - *m3 * d3;
    *H = mp.squaredNorm() / (2.0 * k.A) + *m3 * *m3 / (2.0 * k.C) + st.n.dot(d3);
    *scale = st.m.squaredNorm() / k.A + st.n.norm();
  };
  double m30, H0, sc;
  invariants(r.states.front(), &m30, &H0, &sc);
  const double msc = std::sqrt(sc * k.A);
  double res = 0.0;
  for (const CosseratState& st : r.states) {
    double m3, H, s2;
    invariants(st, &m3, &H, &s2);
    res = std::max({res, std::fabs(m3 - m30) / msc, std::fabs(H - H0) / sc,
                    (st.D.transpose() * st.D - Eigen::Matrix3d::Identity()).lpNorm<Eigen::Infinity>()});
  }
  return res;
}

// --------------------------------------------------------------------------------------------------------------
// Timing
// --------------------------------------------------------------------------------------------------------------

struct Timing {
  double median = 0.0;  ///< median wall time of one call [s]
  int samples = 0;
  int batch = 0;        ///< calls per sample
};

/// Keeps a computed value alive so the optimiser cannot drop the timed work.
inline void doNotOptimize(double v) { asm volatile("" : : "g"(v) : "memory"); }

/**
 * @brief Median wall time of one call of @p f (returning a double, consumed): samples of @p batch calls each,
 * batch chosen so a sample lasts >= 20 us, about @p budget seconds in total, between @p min_samples and
 * @p max_samples samples; one warm-up call first.
 */
template <class Fn>
Timing medianTime(Fn&& f, double budget, int min_samples = 5, int max_samples = 201) {
  using clk = std::chrono::steady_clock;
  Timing t;
  auto t0 = clk::now();
  doNotOptimize(f());
  const double first = std::max(1e-9, secondsSince(t0));
  t.batch = static_cast<int>(std::clamp(std::ceil(20e-6 / first), 1.0, 1e6));
  const double per_sample = first * t.batch;
  const int n = static_cast<int>(std::clamp(std::floor(budget / per_sample), double(min_samples), double(max_samples)));
  std::vector<double> v;
  v.reserve(n);
  for (int i = 0; i < n; ++i) {
    t0 = clk::now();
    double acc = 0.0;
    for (int j = 0; j < t.batch; ++j) acc += f();
    v.push_back(secondsSince(t0) / t.batch);
    doNotOptimize(acc);
  }
  std::nth_element(v.begin(), v.begin() + n / 2, v.end());
  t.median = v[n / 2];
  t.samples = n;
  return t;
}

}  // namespace bench
}  // namespace helix_rod::core
