// Core gtests for the paper's steepest descent (steepest_descent.h, physics.md §6): it must agree with the direct
// closed-form solvers (solveWrench, solveAxial) on the matching branch, and its constants must satisfy the helix's
// double-root identity f(g0) = f'(g0) = 0 and the equilibrium equations (1), (2), (4), evaluated here from the input
// load. Iteration counts and times are printed ([  sd  ] lines) so that they can be reported.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "helix_rod/equilibria/elliptic.h"
#include "helix_rod/equilibria/helix.h"
#include "helix_rod/equilibria/steepest_descent.h"
#include "helix_rod/util.h"

namespace {

using namespace helix_rod::core;

constexpr double kTol = 1e-9;

RodParameters rodParams(double E, double nu, double d, double L) {
  RodParameters p;
  p.youngs_modulus = E;
  p.poisson_ratio = nu;
  p.diameter = d;
  p.length = L;
  return p;
}
const RodParameters kPaper = rodParams(3.89e9, 0.25, 0.005, 0.04);
const RodParameters kSteel = rodParams(2.1e11, 0.30, 0.001, 1.0);
const RodParameters kRubber = rodParams(2.0e6, 0.49, 0.01, 0.25);
const RodParameters kWire = rodParams(2e11, 0.3, 5e-5, 0.01);

// Stiffness computed here (physics.md §1).
Rod rodOf(const RodParameters& p) {
  const double I = kPi * std::pow(p.diameter, 4) / 64.0;
  Rod r;
  r.stiffness.A = p.youngs_modulus * I;
  r.stiffness.C = p.youngs_modulus / (2.0 * (1.0 + p.poisson_ratio)) * 2.0 * I;
  r.length = p.length;
  return r;
}

/// A wrench case: the load that holds a helix of angle theta, sense chi, `turns` turns under axial force F (along the
/// force direction dir), from physics.md §3 (2) in the w-form: w = chi 2 pi turns / L, R = sin(theta)/|w|,
/// M_par = A w + F cos(theta)/w, M_perp = F R e_psi.
struct WrenchCase {
  std::string name;
  RodParameters params;
  Vec3 force, torque;
  double beta;  // the designed branch
};

WrenchCase designed(const std::string& name, const RodParameters& p, double theta, int chi, double turns, double F,
                    const Vec3& dir = Vec3::UnitZ(), const Vec3& e_psi_hint = Vec3::UnitX()) {
  const Rod rod = rodOf(p);
  const double A = rod.stiffness.A;
  const double w = chi * 2.0 * kPi * turns / p.length;
  const double R = std::sin(theta) / std::fabs(w);
  const Vec3 k = dir.normalized();
  const Vec3 e_psi = (e_psi_hint - e_psi_hint.dot(k) * k).normalized();
  WrenchCase c;
  c.name = name;
  c.params = p;
  c.force = F * k;
  c.torque = (A * w + F * std::cos(theta) / w) * k + F * R * e_psi;
  c.beta = chi * theta;
  return c;
}

std::vector<WrenchCase> wrenchCases() {
  const Vec3 tilted = Vec3(0.3, -0.5, 0.8);
  return {
      designed("paper_tension_right", kPaper, 1.0, +1, 0.4, 47.5),
      designed("paper_tension_left", kPaper, 1.0, -1, 0.4, 47.5, tilted, Vec3(1, 1, 0)),
      designed("paper_compression_right", kPaper, 2.0, -1, 0.7, 30.0),
      designed("paper_compression_left", kPaper, 2.0, +1, 0.7, 30.0, tilted, Vec3(0, 1, 0)),
      designed("paper_near_straight", kPaper, 0.15, +1, 0.5, 47.5),
      designed("many_turns_20", rodParams(3.89e9, 0.25, 0.005, 0.5), 1.2, +1, 20.0, 10.0),
      designed("many_turns_50_left", rodParams(3.89e9, 0.25, 0.005, 1.0), 0.8, -1, 50.0, 2.0, Vec3(1, 0, 0),
               Vec3(0, 0, 1)),
      designed("steel_flat_ring", kSteel, 1.5, +1, 3.0, 100.0),
      designed("steel_compression_many", kSteel, 2.6, +1, 12.0, 5.0, tilted, Vec3(1, 0, 0)),
      designed("rubber_tension", kRubber, 0.7, -1, 1.5, 0.05),
      designed("rubber_compression", kRubber, 2.3, +1, 1.2, 0.02),
      designed("microwire", kWire, 0.6, +1, 1.5, 1e-3),
  };
}

int nearest(const Solution& s, double beta) {
  int best = -1;
  double bd = 1e300;
  for (std::size_t i = 0; i < s.branches.size(); ++i) {
    const double d = std::fabs(std::remainder(s.branches[i].beta - beta, 2.0 * kPi));
    if (d < bd) {
      bd = d;
      best = static_cast<int>(i);
    }
  }
  return best;
}

double rel(double x, double y, double scale) { return std::fabs(x - y) / std::max(std::fabs(y), scale); }

double angleBetween(const Quat& a, const Quat& b) { return a.angularDistance(b); }

bool allFinite(const HelixBranch& b) {
  const double v[] = {b.beta, b.sin_beta, b.cos_beta, b.theta, b.radius, b.omega, b.twist_rate, b.axial_force,
                      b.axial_moment, b.twist_moment, b.curvature, b.torsion, b.pitch, b.turns, b.energy,
                      b.residual, b.a, b.l, b.m, b.p, b.fold_measure};
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return b.tip_pose.position.allFinite() && b.tip_pose.orientation.coeffs().allFinite() &&
         b.axis_point.allFinite() && b.axis_direction.allFinite();
}

bool allFinite(const SteepestDescentResult& r) {
  return std::isfinite(r.objective) && std::isfinite(r.equation_residual) && std::isfinite(r.beta) &&
         std::isfinite(r.constants.a) && std::isfinite(r.constants.l) && std::isfinite(r.constants.m) &&
         std::isfinite(r.constants.p) && allFinite(r.branch);
}

/// Every compared quantity of the descent's branch against the direct solver's, worst relative error.
double compare(const Rod& rod, const HelixBranch& sd, const HelixBranch& cf) {
  const double A = rod.stiffness.A, L = rod.length;
  const double kScale = std::fabs(cf.p) + cf.l * cf.l + cf.m * cf.m + std::fabs(cf.a);  // [1/m^2]
  const double lm = std::fabs(cf.l) + std::fabs(cf.m) + std::fabs(cf.p) * cf.radius;  // [1/m]
  double e = 0.0;
  auto put = [&](const char* what, double v) {
    EXPECT_LE(v, kTol) << what;
    e = std::max(e, v);
  };
  put("beta", std::fabs(std::remainder(sd.beta - cf.beta, 2.0 * kPi)));
  put("theta", std::fabs(sd.theta - cf.theta));
  EXPECT_EQ(sd.chi, cf.chi);
  EXPECT_EQ(sd.handedness, cf.handedness);
  EXPECT_EQ(sd.tension, cf.tension);
  put("R", rel(sd.radius, cf.radius, 0.0));
  put("u3", rel(sd.twist_rate, cf.twist_rate, A * lm / rod.stiffness.C));
  put("M3", rel(sd.twist_moment, cf.twist_moment, A * lm));
  put("tip position", (sd.tip_pose.position - cf.tip_pose.position).norm() / L);
  put("tip orientation", angleBetween(sd.tip_pose.orientation, cf.tip_pose.orientation));
  put("base orientation", angleBetween(sd.base_pose.orientation, cf.base_pose.orientation));
  put("a", rel(sd.a, cf.a, kScale));
  put("l", rel(sd.l, cf.l, lm));
  put("m", rel(sd.m, cf.m, lm));
  put("p", rel(sd.p, cf.p, 0.0));
  put("residual", sd.residual * 1e-3);  // equilibrium (1), (2), (4) to ~1e-12
  return e;
}

/// Independent checks of a converged wrench branch against the input load: the double root f(g0) = f'(g0) = 0
/// of the constants (physics.md §6), the third root, and equations (1), (2), (4) from the load.
void independentChecks(const Rod& rod, double F, double M_par, double R, const SteepestDescentResult& r);

void independentChecks(const Rod& rod, const Vec3& force, const Vec3& torque, const SteepestDescentResult& r) {
  const double F = force.norm();
  const Vec3 k = force / F;
  const double M_par = torque.dot(k);
  independentChecks(rod, F, M_par, (torque - M_par * k).norm() / F, r);
}

/// The same from the load along the axis: F signed, M_par, and the radius R.
void independentChecks(const Rod& rod, double F, double M_par, double R, const SteepestDescentResult& r) {
  const double A = rod.stiffness.A, C = rod.stiffness.C;
  const EllipticConstants& c = r.constants;
  const double g0 = std::cos(r.beta), s0 = std::sin(r.beta);
  // f(g0) and f'(g0), each relative to the size of its terms.
  const double f = ellipticF(c, g0);
  const double fmag = std::fabs(c.a - c.p * g0) * (1 - g0 * g0) + std::pow(std::fabs(c.m) + std::fabs(c.l * g0), 2);
  const double fp = -c.p * (1 - g0 * g0) - 2 * g0 * (c.a - c.p * g0) + 2 * c.l * (c.m - c.l * g0);
  const double fpmag = std::fabs(c.p) * (1 - g0 * g0) + 2 * std::fabs(g0) * (std::fabs(c.a) + std::fabs(c.p * g0)) +
                       2 * std::fabs(c.l) * (std::fabs(c.m) + std::fabs(c.l * g0));
  EXPECT_LE(std::fabs(f), 1e-11 * fmag) << "f(g0)";
  EXPECT_LE(std::fabs(fp), 1e-11 * fpmag) << "f'(g0)";
  // f < 0 just beside g0 (a maximum touching zero: a helix, not a split pair of roots).
  const double dg = 1e-3 * std::min(1 - g0, 1 + g0);
  EXPECT_LE(ellipticF(c, g0 + dg), 1e-9 * fmag);
  EXPECT_LE(ellipticF(c, g0 - dg), 1e-9 * fmag);
  // The load.
  EXPECT_NEAR(c.p, 2 * F / A, 1e-14 * std::fabs(c.p));
  EXPECT_NEAR(c.l, M_par / A, 1e-14 * std::fabs(c.l) + 1e-300);
  // R from the constants (E1) equals the load's.
  EXPECT_LE(rel(2.0 / std::fabs(c.p) * std::sqrt(std::max(0.0, c.a - c.p * g0)), R, 0.0), 1e-8);
  // (1) M_par = chi A sin^3(theta)/R + C u3 cos(theta), chi sin^3(theta) = sin^3(beta), C u3 = M3 = m A.
  const double M3 = c.m * A;
  const double t1 = A * s0 * s0 * s0 / R, t2 = M3 * g0;
  EXPECT_LE(std::fabs(M_par - t1 - t2) / (std::fabs(M_par) + std::fabs(t1) + std::fabs(t2)), 1e-10);
  EXPECT_LE(rel(r.branch.twist_rate, M3 / C, 0.0), 1e-15);
  // (2) F R^2 cos + A sin^2 - R M_par sin = 0 (signed beta).
  EXPECT_LE(std::fabs(F * R * R * g0 + A * s0 * s0 - R * M_par * s0) /
                (std::fabs(F * R * R * g0) + A * s0 * s0 + std::fabs(R * M_par * s0)),
            1e-10);
  // (4) M3 = M_par cos + F R sin.
  EXPECT_LE(std::fabs(M3 - M_par * g0 - F * R * s0) / (std::fabs(M3) + std::fabs(M_par * g0) + std::fabs(F * R * s0)),
            1e-10);
  // The elliptic module sees a helix with these constants.
  const EllipticCurve curve = prepareElliptic(rod.stiffness, c);
  // (Its helix detection is a rounding-noise test of max f; a double root is resolved only to sqrt(eps), physics.md §8, so k^2 up to ~1e-7 is a helix.)
  if (curve.ok) {
    EXPECT_TRUE(curve.is_helix || curve.k2 < 1e-6) << "k^2 = " << curve.k2;
  }
}

void printSd(const std::string& name, const char* start, const SteepestDescentResult& r, double err) {
  std::printf("[  sd  ] %-26s %-12s beta %+9.5f iterations %6d  time %8.1f us  residual %.1e  worst rel err %.1e\n",
              name.c_str(), start, r.beta, r.iterations, r.solve_time * 1e6, r.equation_residual, err);
}

// ---------------------------------------------------------------------------------------------------------------

TEST(SteepestDescentWrench, ContinuationStartMatchesSolveWrench) {
  for (const WrenchCase& wc : wrenchCases()) {
    SCOPED_TRACE(wc.name);
    const Rod rod = rodOf(wc.params);
    const Solution sol = solveWrench(rod, wc.force, wc.torque);
    ASSERT_TRUE(sol.ok());
    const HelixBranch& target = sol.branches[nearest(sol, wc.beta)];
    ASSERT_NEAR(target.beta, wc.beta, 1e-9);
    // Start: the branch of a neighbouring load (force +2 %, torque +1 %), as in the paper's simulation loop.
    const Solution prev = solveWrench(rod, 1.02 * wc.force, 1.01 * wc.torque);
    ASSERT_TRUE(prev.ok());
    const DescentStart st = DescentStart::fromBranch(prev.branches[selectBranch(prev, &target)]);
    const SteepestDescentResult r = steepestDescentWrench(rod, wc.force, wc.torque, &st);
    ASSERT_TRUE(r.converged) << r.message;
    EXPECT_TRUE(r.message.empty());
    EXPECT_EQ(r.branch.status, Status::OK);
    const double err = compare(rod, r.branch, target);
    independentChecks(rod, wc.force, wc.torque, r);
    printSd(wc.name, "continuation", r, err);
    // The Solution view.
    const Solution s = r.solution();
    ASSERT_EQ(s.branches.size(), 1u);
    EXPECT_EQ(s.status, Status::OK);
  }
}

TEST(SteepestDescentWrench, EveryBranchFromPerturbedStart) {
  // Start at each branch with beta moved by 1e-3 of the gap to its neighbours and the shifted constants by 1 %.
  for (const WrenchCase& wc : wrenchCases()) {
    SCOPED_TRACE(wc.name);
    const Rod rod = rodOf(wc.params);
    const Solution sol = solveWrench(rod, wc.force, wc.torque);
    for (std::size_t i = 0; i < sol.branches.size(); ++i) {
      const HelixBranch& b = sol.branches[i];
      if (b.fold_measure < 1e-2) continue;  // near a fold: see FoldIsSlow
      double gap = kPi;
      for (std::size_t j = 0; j < sol.branches.size(); ++j)
        if (j != i) gap = std::min(gap, std::fabs(std::remainder(sol.branches[j].beta - b.beta, 2.0 * kPi)));
      DescentStart st = DescentStart::fromBranch(b);
      const double g0 = std::cos(b.beta);
      const double Q = (b.a - b.p * g0) * 1.01, D = (b.m - b.l * g0) * 0.99;
      st.beta = b.beta + 0.01 * gap;
      st.constants.a = Q + b.p * std::cos(st.beta);
      st.constants.m = D + b.l * std::cos(st.beta);
      const SteepestDescentResult r = steepestDescentWrench(rod, wc.force, wc.torque, &st);
      ASSERT_TRUE(r.converged) << r.message << " branch " << b.beta;
      const double err = compare(rod, r.branch, b);
      independentChecks(rod, wc.force, wc.torque, r);
      printSd(wc.name, ("branch " + std::to_string(i)).c_str(), r, err);
    }
  }
}

TEST(SteepestDescentWrench, DefaultStartFindsABranch) {
  for (const WrenchCase& wc : wrenchCases()) {
    SCOPED_TRACE(wc.name);
    const Rod rod = rodOf(wc.params);
    const Solution sol = solveWrench(rod, wc.force, wc.torque);
    const SteepestDescentResult r = steepestDescentWrench(rod, wc.force, wc.torque);
    ASSERT_TRUE(r.converged) << r.message;
    const HelixBranch& cf = sol.branches[nearest(sol, r.beta)];
    const double err = compare(rod, r.branch, cf);
    independentChecks(rod, wc.force, wc.torque, r);
    printSd(wc.name, "default", r, err);
  }
}

TEST(SteepestDescentWrench, StraightAndPureCouple) {
  const Rod rod = rodOf(kPaper);
  // Torque parallel to the force: straight, no descent.
  const SteepestDescentResult s = steepestDescentWrench(rod, Vec3(0, 0, 10), Vec3(0, 0, 0.01));
  EXPECT_TRUE(s.converged);
  EXPECT_EQ(s.iterations, 0);
  EXPECT_EQ(s.branch.status, Status::STRAIGHT);
  EXPECT_TRUE(allFinite(s));
  const Solution cf = solveWrench(rod, Vec3(0, 0, 10), Vec3(0, 0, 0.01));
  const HelixBranch& b = cf.branches[nearest(cf, s.beta)];
  EXPECT_NEAR(s.branch.twist_rate, b.twist_rate, 1e-12 * std::fabs(b.twist_rate));
  EXPECT_LE((s.branch.tip_pose.position - b.tip_pose.position).norm(), 1e-15);
  // Pure couple: not handled (the descent's axis, radius and p do not exist there), finite, with the reason; the
  // every-branch search says so too, without branches.
  const SteepestDescentResult pc = steepestDescentWrench(rod, Vec3::Zero(), Vec3(0.01, 0, 0));
  EXPECT_FALSE(pc.converged);
  EXPECT_NE(pc.message.find("pure couple"), std::string::npos) << pc.message;
  EXPECT_TRUE(allFinite(pc));
  EXPECT_FALSE(pc.solution().ok());
  const SteepestDescentBranches all = steepestDescentWrenchBranches(rod, Vec3(1e-18, 0, 0), Vec3(0.01, 0.02, 0));
  EXPECT_EQ(all.solution.status, Status::PURE_COUPLE);
  EXPECT_TRUE(all.solution.branches.empty());
  EXPECT_EQ(all.total_iterations, 0);
  // Straight, every branch: both straight rods, as solveWrench orders them.
  const SteepestDescentBranches st = steepestDescentWrenchBranches(rod, Vec3(0, 0, 10), Vec3(0, 0, 0.01));
  ASSERT_EQ(st.solution.branches.size(), 2u);
  EXPECT_EQ(st.solution.status, Status::STRAIGHT);
  for (std::size_t i = 0; i < 2; ++i) EXPECT_EQ(st.solution.branches[i].cos_beta, cf.branches[i].cos_beta);
}

TEST(SteepestDescentWrench, FailureModesAreFiniteWithMessage) {
  const Rod rod = rodOf(kPaper);
  const WrenchCase wc = wrenchCases().front();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<SteepestDescentResult> rs;
  rs.push_back(steepestDescentWrench(rod, Vec3(nan, 0, 1), wc.torque));
  rs.push_back(steepestDescentWrench(rod, wc.force, Vec3(0, inf, 1)));
  DescentStart bad;
  bad.beta = nan;
  rs.push_back(steepestDescentWrench(rod, wc.force, wc.torque, &bad));
  DescentStart badc;
  badc.beta = 1.0;
  badc.has_constants = true;
  badc.constants.a = nan;
  rs.push_back(steepestDescentWrench(rod, wc.force, wc.torque, &badc));
  Rod broken = rod;
  broken.stiffness.A = -1.0;
  rs.push_back(steepestDescentWrench(broken, wc.force, wc.torque));
  rs.push_back(steepestDescentWrench(rod, Vec3::Zero(), Vec3::Zero()));
  rs.push_back(steepestDescentAxial(rod, nan, 0.1, 0.05));
  rs.push_back(steepestDescentAxial(rod, 0.0, 0.1, 0.05));
  rs.push_back(steepestDescentGeometry(rod, nan, 1.0, 10.0));
  rs.push_back(steepestDescentGeometry(rod, 0.01, 0.0, 10.0));
  rs.push_back(steepestDescentGeometry(rod, -0.01, 1.0, 10.0));
  for (const SteepestDescentResult& r : rs) {
    EXPECT_FALSE(r.converged);
    EXPECT_FALSE(r.message.empty());
    EXPECT_TRUE(allFinite(r)) << r.message;
    EXPECT_FALSE(r.solution().ok());
  }
  // max_iterations reached.
  SteepestDescentOptions o;
  o.max_iterations = 3;
  const SteepestDescentResult m = steepestDescentWrench(rod, wc.force, wc.torque, nullptr, o);
  EXPECT_FALSE(m.converged);
  EXPECT_EQ(m.iterations, 3);
  EXPECT_NE(m.message.find("max_iterations"), std::string::npos) << m.message;
  EXPECT_TRUE(allFinite(m));
  EXPECT_EQ(m.branch.status, Status::NO_EQUILIBRIUM);
  EXPECT_FALSE(m.solution().ok());
  // The objective history decreases.
  o.max_iterations = 20000;
  o.record_history = true;
  const SteepestDescentResult h = steepestDescentWrench(rod, wc.force, wc.torque, nullptr, o);
  ASSERT_TRUE(h.converged);
  EXPECT_EQ(static_cast<int>(h.history.size()), h.iterations);
  EXPECT_LT(h.history.back(), h.history.front());
}

TEST(SteepestDescentWrench, FoldIsSlowButHonest) {
  // h(beta) = h'(beta) = 0 nearly: a double branch. The descent's rate degrades; it must either converge to a
  // branch (matching solveWrench) or stop with converged = false and a message, never NaN.
  const Rod rod = rodOf(kPaper);
  const double A = rod.stiffness.A;
  // Fold of h: in dimensionless form X cos + sin^2 - Y sin with X = F R^2/A, Y = R M_par/A; pick beta_f, X and solve
  // h = h' = 0 for Y and X: from h' = 0: Y = (2 s c - X s)/c; h = 0: X c + s^2 - Y s = 0.
  const double bf = 1.1, s = std::sin(bf), c = std::cos(bf);
  // X c + s^2 - s (2 s c - X s)/c = 0 -> X (c + s^2/c) = 2 s^2 - s^2 -> X = s^2 c.
  const double X = s * s * c, Y = (2 * s * c - X * s) / c;
  const double R = 0.01, F = X * A / (R * R), M_par = Y * A / R;
  const Vec3 force(0, 0, F), torque(F * R, 0, M_par * (1 + 1e-7));
  const Solution sol = solveWrench(rod, force, torque);
  DescentStart st;
  st.beta = bf + 0.01;
  const SteepestDescentResult r = steepestDescentWrench(rod, force, torque, &st);
  EXPECT_TRUE(allFinite(r));
  if (r.converged) {
    ASSERT_TRUE(sol.ok());
    const HelixBranch& b = sol.branches[nearest(sol, r.beta)];
    EXPECT_LE(std::fabs(r.beta - b.beta), 1e-6);  // a fold: beta conditioned only to sqrt(residual)
  } else {
    EXPECT_FALSE(r.message.empty());
  }
  std::printf("[  sd  ] near fold (fold measure %.1e): converged %d, iterations %d, %s\n",
              sol.ok() ? sol.branches[nearest(sol, bf)].fold_measure : -1.0, r.converged, r.iterations,
              r.message.c_str());
}

// ---------------------------------------------------------------------------------------------------------------

TEST(SteepestDescentAxial, MatchesSolveAxial) {
  struct AC {
    RodParameters p;
    double F, Mpar, M3;
  };
  const std::vector<AC> cases = {
      {kPaper, 47.5, 0.2, 0.1},   {kPaper, 47.5, 0.01, 0.002}, {kPaper, -30, 0.05, 0.01},
      {kPaper, 5, 0.05, -0.03},   {kPaper, 100, 0.02, 0.019},  {kPaper, -1, 0.01, 0.005},
      {kPaper, 1000, 0.3, 0.2},   {kPaper, 0.5, 0.1, 0.05},    {kSteel, 10, -0.02, 0.001},
      {kRubber, 0.01, 1e-3, 5e-4}, {kWire, 1e-3, 1e-6, 2e-7},
  };
  for (const AC& ac : cases) {
    const Rod rod = rodOf(ac.p);
    const Solution s = solveAxial(rod, ac.F, ac.Mpar, ac.M3);
    ASSERT_TRUE(s.ok());
    const HelixBranch& cf = s.branches.front();
    if (cf.status != Status::OK) continue;
    char name[64];
    std::snprintf(name, sizeof name, "axial F=%g Mpar=%g M3=%g", ac.F, ac.Mpar, ac.M3);
    SCOPED_TRACE(name);
    const SteepestDescentResult r = steepestDescentAxial(rod, ac.F, ac.Mpar, ac.M3);
    ASSERT_TRUE(r.converged) << r.message;
    const double err = compare(rod, r.branch, cf);
    // Independent: the double root and (1), (2), (4) from the axial load (R: the descent's, from physics.md §5).
    independentChecks(rod, ac.F, ac.Mpar, r.branch.radius, r);
    EXPECT_NEAR(r.constants.m, ac.M3 / rod.stiffness.A, 1e-15 * std::fabs(ac.M3 / rod.stiffness.A));
    printSd(name, "default", r, err);
    // From the closed-form branch's neighbour (continuation).
    const Solution prev = solveAxial(rod, 1.03 * ac.F, ac.Mpar, ac.M3);
    const DescentStart st = DescentStart::fromBranch(prev.branches.front());
    const SteepestDescentResult rc = steepestDescentAxial(rod, ac.F, ac.Mpar, ac.M3, &st);
    ASSERT_TRUE(rc.converged) << rc.message;
    compare(rod, rc.branch, cf);
  }
}

// ---------------------------------------------------------------------------------------------------------------

TEST(SteepestDescentGeometry, RankDeficiencyAndHeldP) {
  // physics.md §6: at fixed R and beta the Jacobian of E1..E4 in (a, l, m, p) has rank 3.
  for (const WrenchCase& wc : wrenchCases()) {
    SCOPED_TRACE(wc.name);
    const Rod rod = rodOf(wc.params);
    const Solution sol = solveWrench(rod, wc.force, wc.torque);
    const HelixBranch& b = sol.branches[nearest(sol, wc.beta)];
    const EllipticConstants c0 = constantsOf(b);
    // Dimensionless in R: (a R^2, l R, m R, p R^2); central differences.
    const double R = b.radius;
    const double x0[4] = {c0.a * R * R, c0.l * R, c0.m * R, c0.p * R * R};
    const double unit[4] = {R * R, R, R, R * R};
    Eigen::Matrix4d J;
    double scale[4];
    {
      const PaperEquations e = paperEquations(c0, R, b.beta);
      scale[0] = e.s1;
      scale[1] = e.s2;
      scale[2] = e.s3;
      scale[3] = e.s4;
      EXPECT_LE(std::fabs(e.e1), 1e-12 * e.s1);
      EXPECT_LE(std::fabs(e.e2), 1e-12 * e.s2);
      EXPECT_LE(std::fabs(e.e3), 1e-11 * e.s3);
      EXPECT_LE(std::fabs(e.e4), 1e-11 * e.s4);
    }
    for (int j = 0; j < 4; ++j) {
      const double h = 1e-6 * std::max(1e-3, std::fabs(x0[j]));
      double xp[4], xm[4];
      std::copy(x0, x0 + 4, xp);
      std::copy(x0, x0 + 4, xm);
      xp[j] += h;
      xm[j] -= h;
      const EllipticConstants cp{xp[0] / unit[0], xp[1] / unit[1], xp[2] / unit[2], xp[3] / unit[3]};
      const EllipticConstants cm{xm[0] / unit[0], xm[1] / unit[1], xm[2] / unit[2], xm[3] / unit[3]};
      const PaperEquations ep = paperEquations(cp, R, b.beta), em = paperEquations(cm, R, b.beta);
      const double dp[4] = {ep.e1, ep.e2, ep.e3, ep.e4}, dm[4] = {em.e1, em.e2, em.e3, em.e4};
      for (int i = 0; i < 4; ++i) J(i, j) = (dp[i] - dm[i]) / (2 * h) * unit[0] / scale[i];
    }
    Eigen::JacobiSVD<Eigen::Matrix4d> svd(J);
    const Eigen::Vector4d sv = svd.singularValues();
    EXPECT_LT(sv[3], 1e-6 * sv[2]) << "rank 3 expected";
    // With p held, the paper's problem has a unique solution: the branch's constants.
    const SteepestDescentResult g = steepestDescentGeometry(rod, b.radius, b.beta, b.axial_force);
    ASSERT_TRUE(g.converged) << g.message;
    const double lm = std::fabs(b.l) + std::fabs(b.m) + std::fabs(b.p) * R;
    EXPECT_LE(rel(g.constants.a, b.a, std::fabs(b.p) + b.l * b.l + b.m * b.m), kTol);
    EXPECT_LE(rel(g.constants.l, b.l, lm), kTol);
    EXPECT_LE(rel(g.constants.m, b.m, lm), kTol);
    EXPECT_EQ(g.constants.p, 2.0 * b.axial_force / rod.stiffness.A);
    EXPECT_LE(rel(g.branch.twist_rate, b.twist_rate, lm * rod.stiffness.A / rod.stiffness.C), kTol);
    std::printf("[  sd  ] %-26s geometry     iterations %6d  time %8.1f us  sv %.2e %.2e %.2e %.2e\n",
                wc.name.c_str(), g.iterations, g.solve_time * 1e6, sv[0], sv[1], sv[2], sv[3]);
    // Another p on the same geometry is another member of the family: different moments, same R and beta.
    const SteepestDescentResult g2 = steepestDescentGeometry(rod, b.radius, b.beta, 2.0 * b.axial_force);
    ASSERT_TRUE(g2.converged) << g2.message;
    const PaperEquations e2 = paperEquations(g2.constants, R, b.beta);
    EXPECT_LE(std::fabs(e2.e4), 1e-11 * e2.s4);
    EXPECT_GT(std::fabs(g2.constants.l - b.l), 1e-6 * lm);
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------------------------
// Issue 11 item 5: one answer per load, whatever the method. Over a scan of loads with several branches (designed
// tension and compression helices on four rods, random loads around the natural scales, loads near folds), the
// steepest descent without a start finds the same branch set as solveWrench (every branch, to 1e-9 in beta) and
// the default rule selects the same branch. Iterations are printed ([  sd  ] lines) for the report.
namespace {

struct ScanLoad {
  std::string name;
  RodParameters params;
  Vec3 force, torque;
  bool near_fold = false;
};

std::vector<ScanLoad> scanLoads() {
  std::vector<ScanLoad> v;
  const RodParameters rods[] = {kPaper, kSteel, kRubber, kWire};
  const char* names[] = {"paper", "steel", "rubber", "wire"};
  // Designed helices: tension (theta < pi/2) and compression (theta > pi/2), both senses, a few turn counts.
  for (int r = 0; r < 4; ++r) {
    const Rod rod = rodOf(rods[r]);
    const double L = rods[r].length, A = rod.stiffness.A;
    for (double theta : {0.35, 0.9, 1.3, 1.85, 2.5})
      for (int chi : {+1, -1})
        for (double turns : {0.4, 2.0}) {
          const double F = A / (L * L) * (theta < 1.0 ? 30.0 : 3.0);
          const WrenchCase c = designed("", rods[r], theta, chi, turns, F, Vec3(0.2, -0.4, 0.9), Vec3(1, 0.3, 0));
          char n[96];
          std::snprintf(n, sizeof n, "%s theta %.2f chi %+d turns %.1f", names[r], theta, chi, turns);
          v.push_back({n, rods[r], c.force, c.torque, false});
        }
  }
  // Random loads around F ~ A/L^2, M ~ A/L (2 or 4 branches).
  std::srand(20240611);
  auto uni = [](double lo, double hi) { return lo + (hi - lo) * (std::rand() / (RAND_MAX + 1.0)); };
  for (int i = 0; i < 40; ++i) {
    const RodParameters& p = rods[i % 4];
    const Rod rod = rodOf(p);
    const double A = rod.stiffness.A, L = p.length;
    const double F = A / (L * L) * std::pow(10.0, uni(-1, 1.5));
    const Vec3 k = Vec3(uni(-1, 1), uni(-1, 1), uni(-1, 1)).normalized();
    const Vec3 e = (Vec3(uni(-1, 1), uni(-1, 1), uni(-1, 1)) - 0.0 * k).cross(k).normalized();
    const double Mpar = std::sqrt(A * F) * std::pow(10.0, uni(-0.5, 1.0)) * (i % 2 ? 1 : -1);
    // (Not the near-straight corner R = M_perp / F << L: there p R^2 = 2 F R^2 / A ~ 1e-5 and the descent stalls at
    // its rounding floor, equation residual ~2e-12 > its tolerance 1e-13; see steepest_descent.h.)
    const double Mperp = A / L * std::pow(10.0, uni(-1, 0.5));
    v.push_back({"random " + std::to_string(i), p, F * k, Mpar * k + Mperp * e, false});
  }
  // Near folds: h = h' = 0 at beta_f (X = sin^2 cos, Y = (2 s c - X s) / c in the dimensionless form), the force
  // moved by a relative 1e-1, 1e-2, 1e-3 to either side (a pair of branches about to appear or just disappeared).
  for (double bf : {0.5, 1.1}) {
    const Rod rod = rodOf(kPaper);
    const double A = rod.stiffness.A, s = std::sin(bf), c = std::cos(bf);
    const double X = s * s * c, Y = (2 * s * c - X * s) / c, R = 0.01;
    for (double d : {2e-1, 1e-1, 5e-2, 3e-2})
      for (double sg : {1.0, -1.0}) {
        const double F = X * A / (R * R) * (1 + sg * d), Mpar = Y * A / R;
        char n[64];
        std::snprintf(n, sizeof n, "fold beta %.1f F (1 %+g)", bf, sg * d);
        v.push_back({n, kPaper, Vec3(0, 0, F), Vec3(F * R, 0, Mpar), true});
      }
  }
  return v;
}

}  // namespace

TEST(SteepestDescentBranches, SameBranchSetAndSelectionAsDirectEverywhere) {
  int two = 0, four = 0, tension_sel = 0, compression_sel = 0, folds = 0, loads = 0;
  std::vector<int> per_branch;
  long total = 0;
  double worst = 0.0, worst_fold = 1.0;
  for (const ScanLoad& sl : scanLoads()) {
    SCOPED_TRACE(sl.name);
    const Rod rod = rodOf(sl.params);
    const Solution cf = solveWrench(rod, sl.force, sl.torque);
    ASSERT_EQ(cf.status, Status::OK);
    const SteepestDescentBranches sd = steepestDescentWrenchBranches(rod, sl.force, sl.torque);
    EXPECT_EQ(sd.missing, 0) << sd.solution.message;
    ASSERT_EQ(sd.solution.branches.size(), cf.branches.size()) << sd.solution.message;
    for (std::size_t i = 0; i < cf.branches.size(); ++i) {
      const double d = std::fabs(std::remainder(sd.solution.branches[i].beta - cf.branches[i].beta, 2 * kPi));
      EXPECT_LE(d, 1e-9) << "branch " << i << " beta " << cf.branches[i].beta;
      worst = std::max(worst, d);
      EXPECT_EQ(sd.solution.branches[i].tension, cf.branches[i].tension);
      per_branch.push_back(sd.results[i].iterations);
      worst_fold = std::min(worst_fold, cf.branches[i].fold_measure);
    }
    const int sel_cf = selectBranch(cf), sel_sd = selectBranch(sd.solution);
    EXPECT_EQ(sel_sd, sel_cf);
    // The method's own answer (no start): the same branch as solveWrench + selectBranch.
    const SteepestDescentResult one = steepestDescentWrench(rod, sl.force, sl.torque);
    ASSERT_TRUE(one.converged) << one.message;
    EXPECT_LE(std::fabs(std::remainder(one.branch.beta - cf.branches[sel_cf].beta, 2 * kPi)), 1e-9);
    EXPECT_LE((one.branch.tip_pose.position - cf.branches[sel_cf].tip_pose.position).norm(), 1e-9 * sl.params.length);
    EXPECT_EQ(one.total_iterations, sd.total_iterations);
    total += sd.total_iterations;
    ++loads;
    (cf.branches.size() == 4 ? four : two) += (cf.branches.size() == 4 || cf.branches.size() == 2) ? 1 : 0;
    (cf.branches[sel_cf].tension ? tension_sel : compression_sel) += 1;
    folds += sl.near_fold ? 1 : 0;
    if (sl.near_fold)
      std::printf("[  sd  ] %-28s branches %zu  starts %2d  iterations %6d  fold measure %.1e\n", sl.name.c_str(),
                  cf.branches.size(), sd.starts, sd.total_iterations, cf.branches[sel_cf].fold_measure);
  }
  std::sort(per_branch.begin(), per_branch.end());
  std::printf("[  sd  ] scan: %d loads (%d with 2 branches, %d with 4, %d near folds; selected %d tension, %d "
              "compression); worst |beta_sd - beta_direct| %.1e; iterations per branch min %d median %d max %d, "
              "per load mean %.0f\n",
              loads, two, four, folds, tension_sel, compression_sel, worst, per_branch.front(),
              per_branch[per_branch.size() / 2], per_branch.back(), double(total) / loads);
  EXPECT_GE(two, 20);
  EXPECT_GE(four, 20);
  EXPECT_GE(tension_sel, 20);
  EXPECT_GE(compression_sel, 5);
  EXPECT_EQ(folds, 16);
}

// Closer to a fold than the scan above the descent's linear rate degrades until it stalls short of its tolerance
// (FoldIsSlowButHonest): then a bracket yields no branch, and the method says so. Every branch it does return is a
// branch of solveWrench; its own answer is solveWrench's selection when the missing branches cannot change the
// rule's choice (only compression ones, a tension branch found), and converged = false otherwise, never another
// equilibrium.
TEST(SteepestDescentBranches, CloserToFoldsHonest) {
  const Rod rod = rodOf(kPaper);
  const double A = rod.stiffness.A, bf = 0.5, s = std::sin(bf), c = std::cos(bf);
  const double X = s * s * c, Y = (2 * s * c - X * s) / c, R = 0.01;
  int incomplete = 0;
  SteepestDescentOptions opt;
  opt.max_iterations = 30000;  // (the stall is reached within it; keeps the test short)
  for (double d : {1e-2, 1e-3, 1e-4}) {
    const double F = X * A / (R * R) * (1 - d), Mpar = Y * A / R;
    const Vec3 force(0, 0, F), torque(F * R, 0, Mpar);
    const Solution cf = solveWrench(rod, force, torque);
    const SteepestDescentBranches sd = steepestDescentWrenchBranches(rod, force, torque, opt);
    for (const HelixBranch& b : sd.solution.branches) {
      double best = 1e300;
      for (const HelixBranch& o : cf.branches) best = std::min(best, std::fabs(std::remainder(b.beta - o.beta, 2 * kPi)));
      EXPECT_LE(best, 1e-9) << "a descent branch that solveWrench does not have, beta " << b.beta;
    }
    EXPECT_EQ(sd.solution.branches.size() + sd.missing, cf.branches.size());
    if (sd.missing > 0) {
      ++incomplete;
      EXPECT_FALSE(sd.solution.message.empty());
    }
    const SteepestDescentResult one = steepestDescentWrench(rod, force, torque, nullptr, opt);
    const HelixBranch& sel = cf.branches[selectBranch(cf)];
    if (sd.selectionReliable()) {
      ASSERT_TRUE(one.converged) << one.message;
      EXPECT_LE(std::fabs(std::remainder(one.branch.beta - sel.beta, 2 * kPi)), 1e-9);
    } else {
      EXPECT_FALSE(one.converged);
      EXPECT_NE(one.message.find("every branch"), std::string::npos) << one.message;
    }
    std::printf("[  sd  ] fold beta 0.5 F (1 - %g): %zu of %zu branches found, %d iterations, selection %s\n", d,
                sd.solution.branches.size(), cf.branches.size(), sd.total_iterations,
                sd.selectionReliable() ? (one.converged ? "as solveWrench" : "FAILED") : "refused (converged = false)");
  }
  EXPECT_GE(incomplete, 1);  // the case exists (else this test would not test it)
}
