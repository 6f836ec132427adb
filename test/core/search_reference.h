// Shared by test_clamped_search.cpp and bench/search_coverage.cpp: hard targets for the search of every equilibrium
// of a clamped rod (clamped_search.h), and its comparison with an independent multi-start of the shooting reference
// (reference/multistart.h; verdicts by the conjugate-point test along the integrated Cosserat state, no chart, and
// by the discrete Hessian).
#pragma once

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include "helix_rod/equilibria/clamped.h"
#include "helix_rod/equilibria/clamped_search.h"
#include "helix_rod/reference/discrete_rod.h"
#include "helix_rod/reference/multistart.h"
#include "helix_rod/stability/clamped_stability.h"
#include "helix_rod/util.h"

namespace helix_rod::core {
namespace search_reference {

/// The steel rod: E = 200 GPa, nu = 0.3, d = 2 mm, L = 0.5 m.
inline RodParameters steelParameters() {
  RodParameters p;
  p.youngs_modulus = 200e9;
  p.poisson_ratio = 0.3;
  p.diameter = 2e-3;
  p.length = 0.5;
  return p;
}
inline Rod steelRod() { return Rod::fromParameters(steelParameters()); }

/// A held pose of the steel rod at 0.97 L with the end turned by 2 rad, whose stable equilibrium carries ~3000 A/L^2
/// of tension: one base-wrench chart's tip is off by ~L there, the answer is a segmented chart (clamped.h).
inline Pose farBeyondOneChartTip(double L) {
  return Pose{Vec3(-0.304869, -0.908113, 0.143831) * L,
              Quat(Eigen::AngleAxisd(2.040252, Vec3(-0.810690, 0.298671, 0.503564).normalized()))};
}

/// One target: a held tip pose (held) or a dead tip load.
struct Target {
  std::string name;
  bool held = true;
  Pose tip;                                  // held: position in units of L (scaled on use), material frame
  Vec3 force = Vec3::Zero(), torque = Vec3::Zero();  // dead load, scaled: F L^2/A, M L/A
};

inline Target pose(const std::string& name, const Vec3& r_over_L, double angle = 0.0,
                   const Vec3& axis = Vec3::UnitZ()) {
  Target t;
  t.name = name;
  t.tip.position = r_over_L;
  t.tip.orientation = Quat(Eigen::AngleAxisd(angle, axis.normalized()));
  return t;
}

inline Target load(const std::string& name, const Vec3& F, const Vec3& M) {
  Target t;
  t.name = name;
  t.held = false;
  t.force = F;
  t.torque = M;
  return t;
}

/// The dead load: axial compression f pi^2 A/(4 L^2) with a lateral bias 1e-3 A/L^2 along @p dir.
inline Target eulerLoad(double f, const Vec3& dir) {
  const Vec3 d = dir.normalized();
  return load("compression " + std::to_string(f).substr(0, 4) + " x Euler, bias 1e-3 along (" +
                  std::to_string(d.x()).substr(0, 5) + ", " + std::to_string(d.y()).substr(0, 5) + ", " +
                  std::to_string(d.z()).substr(0, 5) + ")",
              Vec3(-f * kPi * kPi / 4.0, 0.0, 0.0) + 1e-3 * d, Vec3::Zero());
}

/// Hard held-tip poses (the four with the base's orientation, and tip pulled in, behind the base, beside
/// it, turned by large angles, near the reach).
inline std::vector<Target> hardPoses() {
  return {pose("issue (0.3, 0.2, 0) L", Vec3(0.3, 0.2, 0.0)),
          pose("issue (-0.5, 0, 0) L (symmetric)", Vec3(-0.5, 0.0, 0.0)),
          pose("issue (0, 0.9, 0) L", Vec3(0.0, 0.9, 0.0)),
          pose("issue (0.1, 0.1, 0.1) L", Vec3(0.1, 0.1, 0.1)),
          pose("issue first pose (0.99, 0.01, 0) L", Vec3(0.99, 0.01, 0.0)),
          pose("pulled in (0.2, 0, 0) L, twisted 2 rad", Vec3(0.2, 0.0, 0.0), 2.0, Vec3::UnitX()),
          pose("behind (-0.7, 0.1, 0.2) L, turned 3 rad about z", Vec3(-0.7, 0.1, 0.2), 3.0),
          pose("beside (0, 0.5, 0.3) L, turned 1.5 rad about (1, 1, 0)", Vec3(0.0, 0.5, 0.3), 1.5, Vec3(1, 1, 0)),
          pose("(0.5, 0.3, 0.1) L turned 2.5 rad about (0.3, 1, 0.2)", Vec3(0.5, 0.3, 0.1), 2.5, Vec3(0.3, 1, 0.2)),
          pose("near the reach (0.95, 0.2, 0.1) L, turned 0.5 rad about y", Vec3(0.95, 0.2, 0.1).normalized() * 0.97,
               0.5, Vec3::UnitY()),
          pose("on the axis (0.6, 0, 0) L, twisted 1 rad (symmetric)", Vec3(0.6, 0.0, 0.0), 1.0, Vec3::UnitX()),
          pose("folded back (0.3, -0.1, 0) L, tangent reversed", Vec3(0.3, -0.1, 0.0), kPi - 0.1)};
}

/// Hard dead loads (scaled): the compressions past Euler with a 3-D bias, and 3-D loads.
inline std::vector<Target> hardLoads() {
  std::vector<Target> t;
  const Vec3 dirs[] = {Vec3(0.2, 0.7, -0.4), Vec3(-0.1, -0.3, 0.9), Vec3(0.5, 0.5, 0.5)};
  int k = 0;
  for (double f : {1.5, 2.5, 4.0, 6.0, 9.0, 12.0}) t.push_back(eulerLoad(f, dirs[k++ % 3]));
  t.push_back(load("lateral 5 with tip twist 1.5", Vec3(0.0, 5.0, 0.0), Vec3(1.5, 0.0, 0.0)));
  t.push_back(load("backwards 8 with a bend moment", Vec3(-8.0, 0.5, 0.3), Vec3(0.0, 2.0, 0.5)));
  t.push_back(load("3-D (-3, 2, 0.5), (0.3, -0.8, 0.4)", Vec3(-3.0, 2.0, 0.5), Vec3(0.3, -0.8, 0.4)));
  t.push_back(load("3-D (1, -4, 2), (-0.5, 1.5, -2)", Vec3(1.0, -4.0, 2.0), Vec3(-0.5, 1.5, -2.0)));
  t.push_back(load("tension 20 twisted 4", Vec3(20.0, 1.0, 0.0), Vec3(4.0, 0.3, 0.0)));
  t.push_back(load("compression 15 with a tip moment", Vec3(-15.0, 0.0, 1.0), Vec3(0.5, 1.0, 0.0)));
  return t;
}

/// One equilibrium of the comparison.
struct Found {
  Eigen::Matrix<double, 6, 1> x;  // (n L^2/A, m(0) L/A)
  Stability stability = Stability::UNKNOWN;
  double margin = 0.0;
  double hessian = 0.0;  // smallest eigenvalue of the discrete Hessian (0: not computed)
  bool in_product = false, in_reference = false;
};

/// The comparison of one target.
struct Coverage {
  std::vector<Found> all;   // union of both sets
  int reference = 0;        // distinct equilibria of the reference
  int stable_both = 0, stable_reference_only = 0, stable_product_only = 0;
  double product_seconds = 0.0, reference_seconds = 0.0;
  std::string product_message;
};

/// Rotation-invariant comparison of two scaled base wrenches (symmetric targets: every turn about x).
inline bool sameWrench(const Eigen::Matrix<double, 6, 1>& a, const Eigen::Matrix<double, 6, 1>& b, bool symmetric) {
  const double sc = 1.0 + std::max(a.lpNorm<Eigen::Infinity>(), b.lpNorm<Eigen::Infinity>());
  if (!symmetric) return (a - b).lpNorm<Eigen::Infinity>() <= 1e-5 * sc;
  auto inv = [](const Eigen::Matrix<double, 6, 1>& x) {
    Eigen::Matrix<double, 6, 1> v;
    const Eigen::Vector2d n(x[1], x[2]), m(x[4], x[5]);
    v << x[0], n.norm(), x[3], m.norm(), n.dot(m), n.x() * m.y() - n.y() * m.x();
    return v;
  };
  return (inv(a) - inv(b)).lpNorm<Eigen::Infinity>() <= 1e-5 * sc * sc;
}

/// Verdict of a reference solution: the conjugate-point test along the integrated state (no chart).
inline StabilityVerdict referenceVerdict(const Rod& rod, const Vec3& n, const Vec3& m0, bool held) {
  const CosseratState base = clampBaseState(n, m0);
  return held ? bothClampedStability(rod, base) : cantileverStability(rod, base);
}

/// The discrete Hessian's smallest eigenvalue (N = 48) of the equilibrium with base wrench (n, m0), set up from the
/// integrated Cosserat state.
inline double discreteHessian(const Rod& rod, const Vec3& n, const Vec3& m0, bool held) {
  const std::size_t N = 48;
  CosseratOptions o;
  o.abs_tol = o.rel_tol = 1e-12;
  const CosseratResult co = integrateCosserat(rod.stiffness, clampBaseState(n, m0), 0.0, rod.length, N + 1, o);
  if (!co.ok) return 0.0;
  if (held) {
    HeldDiscreteRod dr = heldDiscreteRodFrom(rod.stiffness, rod.length, co.states);
    DiscreteRodOptions dopt;
    dopt.tolerance = 1e-10;
    if (!dr.solve(dopt).converged) return 0.0;
    const DiscreteHessian H = dr.hessian();
    return H.ok ? H.min_eigenvalue : 0.0;
  }
  DiscreteRod dr(rod.stiffness, rod.length, N);
  dr.setClamp(co.states.front().r, co.states.front().D);
  dr.setLoad(co.states.back().n, co.states.back().m);
  std::vector<Vec3> x(co.states.size());
  for (std::size_t j = 0; j < x.size(); ++j) x[j] = co.states[j].r;
  dr.setFromNodes(x);
  const DiscreteRodResult r = dr.solve();
  if (!(r.converged || r.residual < 1e-8)) return 0.0;
  const DiscreteHessian H = dr.cantileverHessian();
  return H.ok ? H.min_eigenvalue : 0.0;
}

/// The product's set (the solver with its search: selected and others) against the reference multi-start with
/// @p starts starts. A stable equilibrium counts when its verdict (the product's along the chart, the reference's
/// along the integration) is STABLE; with @p hessian the discrete Hessian is computed for every stable one.
inline Coverage compare(const Rod& rod, const Target& t, int starts, bool hessian) {
  Coverage c;
  const double A = rod.stiffness.A, L = rod.length;
  const Vec3 F = t.force * (A / (L * L)), M = t.torque * (A / L);
  const Pose tip{t.tip.position * L, t.tip.orientation};
  const bool symmetric = t.held ? axisymmetricTarget(tip) : axisymmetricLoad(F, M);
  auto scaled = [&](const Vec3& n, const Vec3& m) {
    Eigen::Matrix<double, 6, 1> x;
    x << n * (L * L / A), m * (L / A);
    return x;
  };
  const auto t0 = std::chrono::steady_clock::now();
  const ClampedSolution sol = t.held ? solveClampedPose(rod, tip) : solveClampedWrench(rod, F, M);
  c.product_seconds = secondsSince(t0);
  c.product_message = sol.message;
  std::vector<const ClampedEquilibrium*> product;
  if (sol.ok()) product.push_back(&sol.selected);
  for (const ClampedEquilibrium& e : sol.others) product.push_back(&e);
  for (const ClampedEquilibrium* e : product) {
    Found f;
    f.x = scaled(e->base_force, e->base_moment);
    const StabilityVerdict v = clampedStability(rod, *e, clampedBoundary(t.held));
    f.stability = v.stability;
    f.margin = v.margin;
    f.in_product = true;
    c.all.push_back(f);
  }
  MultistartOptions mo;
  mo.starts = starts;
  mo.symmetric = symmetric;
  const auto t1 = std::chrono::steady_clock::now();
  const MultistartResult ref = t.held ? multistartClampedPose(rod, tip, mo) : multistartClampedWrench(rod, F, M, mo);
  c.reference_seconds = secondsSince(t1);
  c.reference = static_cast<int>(ref.solutions.size());
  for (const ShootingResult& r : ref.solutions) {
    const Eigen::Matrix<double, 6, 1> x = scaled(r.base_force, r.base_moment);
    bool matched = false;
    for (Found& f : c.all)
      if (f.in_product && sameWrench(f.x, x, symmetric)) {
        f.in_reference = matched = true;
        break;
      }
    if (matched) continue;
    Found f;
    f.x = x;
    const StabilityVerdict v = referenceVerdict(rod, r.base_force, r.base_moment, t.held);
    f.stability = v.stability;
    f.margin = v.margin;
    f.in_reference = true;
    c.all.push_back(f);
  }
  for (Found& f : c.all) {
    if (f.stability != Stability::STABLE) continue;
    if (hessian)
      f.hessian = discreteHessian(rod, f.x.head<3>() * (A / (L * L)), f.x.tail<3>() * (A / L), t.held);
    if (f.in_product && f.in_reference) ++c.stable_both;
    else if (f.in_reference) ++c.stable_reference_only;
    else ++c.stable_product_only;
  }
  return c;
}

}  // namespace search_reference
}  // namespace helix_rod::core
