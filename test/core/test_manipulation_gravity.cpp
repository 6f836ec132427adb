// Gravity, honestly (manipulation/gravity.h): the gravity number and the sag estimates against an independent
// integration of the Kirchhoff rod WITH its weight (a distributed load, which the closed form and the package's
// Cosserat reference do not have): classical RK4 on r' = d3, D' = D u^, n' = -f, m' = -d3 x n, shot to its boundary
// conditions by Newton.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <cstdio>
#include <functional>

#include "helix_rod/manipulation/gravity.h"
#include "manipulation_testing.h"

namespace helix_rod::core {
namespace {

using manipulation_testing::steelRod;

struct HeavyState {
  Vec3 r = Vec3::Zero();
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();  // columns d1, d2, d3
  Vec3 n = Vec3::Zero();
  Vec3 m = Vec3::Zero();
};

/// RK4 over [0, L] in @p steps from the clamp (d1 = y, d2 = z, d3 = x) with base wrench (n0, m0) under the weight
/// f = -w z per length; @p largest_drop gets max_s (-r(s).z).
HeavyState integrateHeavy(const Stiffness& k, double L, double w, const Vec3& n0, const Vec3& m0, int steps,
                          double* largest_drop) {
  HeavyState s;
  s.D.col(0) = Vec3::UnitY();
  s.D.col(1) = Vec3::UnitZ();
  s.D.col(2) = Vec3::UnitX();
  s.n = n0;
  s.m = m0;
  const Vec3 f = -w * Vec3::UnitZ();
  auto rhs = [&](const HeavyState& x) {
    HeavyState d;
    const Vec3 d3 = x.D.col(2);
    const Vec3 mb = x.D.transpose() * x.m;  // material components
    const Vec3 u(mb.x() / k.A, mb.y() / k.A, mb.z() / k.C);
    const Vec3 omega = x.D * u;  // spatial angular rate: d_i' = omega x d_i
    d.r = d3;
    for (int i = 0; i < 3; ++i) d.D.col(i) = omega.cross(x.D.col(i));
    d.n = -f;
    d.m = -d3.cross(x.n);
    return d;
  };
  auto axpy = [](const HeavyState& x, double a, const HeavyState& y) {
    HeavyState z;
    z.r = x.r + a * y.r;
    z.D = x.D + a * y.D;
    z.n = x.n + a * y.n;
    z.m = x.m + a * y.m;
    return z;
  };
  const double h = L / steps;
  *largest_drop = 0.0;
  for (int i = 0; i < steps; ++i) {
    const HeavyState k1 = rhs(s), k2 = rhs(axpy(s, h / 2, k1)), k3 = rhs(axpy(s, h / 2, k2)), k4 = rhs(axpy(s, h, k3));
    s.r += h / 6 * (k1.r + 2 * k2.r + 2 * k3.r + k4.r);
    s.D += h / 6 * (k1.D + 2 * k2.D + 2 * k3.D + k4.D);
    s.n += h / 6 * (k1.n + 2 * k2.n + 2 * k3.n + k4.n);
    s.m += h / 6 * (k1.m + 2 * k2.m + 2 * k3.m + k4.m);
    *largest_drop = std::max(*largest_drop, -s.r.z());
  }
  return s;
}

/// Newton with a forward-difference Jacobian on residual(x) = 0 from x = 0 (small, smooth problems).
Eigen::VectorXd newton(int n, const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& residual) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  for (int it = 0; it < 20; ++it) {
    const Eigen::VectorXd R = residual(x);
    if (R.norm() < 1e-13) break;
    Eigen::MatrixXd J(R.size(), n);
    for (int j = 0; j < n; ++j) {
      Eigen::VectorXd xp = x;
      xp[j] += 1e-7 * std::max(1.0, std::fabs(x[j]));
      J.col(j) = (residual(xp) - R) / (xp[j] - x[j]);
    }
    x -= J.colPivHouseholderQr().solve(R);
  }
  return x;
}

TEST(ManipulationGravity, TheGravityNumberAndItsSagsMatchTheHeavyRod) {
  const core::RodParameters p = steelRod();
  const double density = 7850.0;  // steel [kg/m^3]
  const GravityEstimate g = gravityEstimate(p, density);
  ASSERT_TRUE(g.given);
  const Stiffness k = stiffness(p);
  const double L = p.length, w = g.weight_per_length;
  EXPECT_NEAR(w, density * kStandardGravity * 3.14159265358979 * 1e-6, 1e-9);
  EXPECT_NEAR(g.gravity_number, w * L * L * L / k.A, 1e-12);
  std::printf("[ gravity ] steel 2 mm x 0.5 m: w = %.4g N/m, gamma = %.4g, sag held %.3g L, cantilever %.3g L\n", w,
              g.gravity_number, g.sag_held, g.sag_cantilever);
  EXPECT_FALSE(g.beyond_bound);

  // Held at both ends, horizontal, the tip free to slide along the axis (no axial force): unknowns n_y, n_z, m(0);
  // the tip's lateral position and its frame held.
  double drop = 0.0;
  auto held = [&](const Eigen::VectorXd& x) {
    const HeavyState t = integrateHeavy(k, L, w, Vec3(0.0, x[0], x[1]), Vec3(x[2], x[3], x[4]), 400, &drop);
    Eigen::VectorXd R(5);
    R << t.r.y() / L, t.r.z() / L, t.D.col(2).y(), t.D.col(2).z(), t.D.col(0).z();
    return R;
  };
  const Eigen::VectorXd xh = newton(5, held);
  ASSERT_LT(held(xh).norm(), 1e-10);
  std::printf("[ gravity ] heavy rod held at both ends: sag %.5g L, estimate gamma/384 = %.5g L\n", drop / L,
              g.sag_held);
  EXPECT_NEAR(drop / L, g.sag_held, 1e-3 * g.sag_held);

  // Held by one end (a cantilever): n(L) = 0 gives n(0) = -w L z (the rod hangs on the clamp), m(L) = 0 fixes m(0).
  auto cantilever = [&](const Eigen::VectorXd& x) {
    const HeavyState t = integrateHeavy(k, L, w, Vec3(0.0, 0.0, -w * L), Vec3(x[0], x[1], x[2]), 400, &drop);
    return Eigen::VectorXd(t.m * (L / k.A));
  };
  const Eigen::VectorXd xc = newton(3, cantilever);
  ASSERT_LT(cantilever(xc).norm(), 1e-10);
  std::printf("[ gravity ] heavy cantilever: tip drop %.5g L, estimate gamma/8 = %.5g L\n", drop / L,
              g.sag_cantilever);
  EXPECT_NEAR(drop / L, g.sag_cantilever, 0.005 * g.sag_cantilever);  // gamma = 0.19: the nonlinear part is small
}

TEST(ManipulationGravity, TheBoundAndTheInputs) {
  core::RodParameters p = steelRod();
  EXPECT_FALSE(gravityEstimate(p, 0.0).given);
  EXPECT_FALSE(gravityEstimate(p, -1.0).given);
  EXPECT_FALSE(gravityEstimate(p, std::nan("")).given);
  // A soft silicone cord 2 mm x 1 m: gamma ~ 1e4, far beyond.
  p.youngs_modulus = 1e6;
  p.poisson_ratio = 0.49;
  p.length = 1.0;
  const GravityEstimate soft = gravityEstimate(p, 1100.0);
  EXPECT_TRUE(soft.beyond_bound);
  EXPECT_GT(soft.gravity_number, 1e3);
  EXPECT_NE(soft.note.find("wrong"), std::string::npos) << soft.note;
  // The bound is on the held sag: gamma = 384 * bound is the edge.
  const double A = stiffness(p).A;
  const double rho_edge = kGravitySagBound * 384.0 * A / (kStandardGravity * 3.14159265358979 / 4 * p.diameter *
                                                          p.diameter * p.length * p.length * p.length);
  EXPECT_FALSE(gravityEstimate(p, 0.99 * rho_edge).beyond_bound);
  EXPECT_TRUE(gravityEstimate(p, 1.01 * rho_edge).beyond_bound);
}

// What every configuration reports (RodConfiguration gravity_number, gravity_sag): the estimate's number, and the
// sag of how that configuration is held.
TEST(ManipulationGravity, EveryConfigurationReportsTheNumberAndTheSagOfItsBoundary) {
  const GravityEstimate g = gravityEstimate(steelRod(), 7850.0);
  ASSERT_TRUE(g.given);
  RodReport held, cantilever, free_rod, none;
  held.boundary = Boundary::BOTH_CLAMPED;
  cantilever.boundary = Boundary::CLAMPED;
  applyGravity(g, &held);
  applyGravity(g, &cantilever);
  applyGravity(g, &free_rod);
  EXPECT_DOUBLE_EQ(held.gravity_number, g.gravity_number);
  EXPECT_DOUBLE_EQ(held.gravity_sag, g.gravity_number / 384.0);
  EXPECT_DOUBLE_EQ(cantilever.gravity_sag, g.gravity_number / 8.0);
  EXPECT_DOUBLE_EQ(free_rod.gravity_sag, g.gravity_number / 8.0);
  applyGravity(gravityEstimate(steelRod(), 0.0), &none);  // no density: nothing reported
  EXPECT_EQ(none.gravity_number, 0.0);
  EXPECT_EQ(none.gravity_sag, 0.0);
}

}  // namespace
}  // namespace helix_rod::core
