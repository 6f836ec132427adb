// Tests of the discretised rod (discrete_rod.h): Jacobian and linear solve consistency, convergence of Newton,
// and convergence of the discrete equilibrium to the closed-form helix as the number of segments grows.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "helix_rod/reference/discrete_rod.h"
#include "helix_rod/equilibria/helix.h"
#include "helix_rod/util.h"

namespace helix_rod::core {
namespace {

/// The tip wrench of a helix with given tangent-axis angle theta (cos(theta) = c), rotation rate w = chi sin/R,
/// axial force F and twist moment M3: from (2) M_par = A w + F cos/w, then solveWrench on that wrench.
struct Designed {
  Rod rod;
  Vec3 force, torque;
  HelixBranch branch;
};

Designed design(const RodParameters& p, double theta, double turns, double F) {
  Designed d;
  d.rod = Rod::fromParameters(p);
  const double A = d.rod.stiffness.A, L = p.length;
  const double w = 2.0 * kPi * turns / L;  // chi = +1
  const double R = std::sin(theta) / w;
  const double M_par = A * w + F * std::cos(theta) / w;
  d.force = Vec3(0.0, 0.0, F);
  d.torque = Vec3(F * R, 0.0, M_par);
  const Solution s = solveWrench(d.rod, d.force, d.torque);
  EXPECT_TRUE(s.ok());
  // The branch with the designed angle.
  double best = 1e9;
  for (const HelixBranch& b : s.branches) {
    const double e = std::fabs(b.beta - theta);
    if (e < best) {
      best = e;
      d.branch = b;
    }
  }
  EXPECT_LT(best, 1e-9);
  return d;
}

/// Largest node deviation from the closed-form centerline, divided by L.
double nodeError(const DiscreteRod& dr, const HelixBranch& b) {
  const std::vector<Vec3> x = dr.nodes();
  const double L = b.length;
  double e = 0.0;
  for (std::size_t j = 0; j < x.size(); ++j) {
    const double s = L * static_cast<double>(j) / static_cast<double>(x.size() - 1);
    e = std::max(e, (x[j] - positionAt(b, s)).norm());
  }
  return e / L;
}

RodParameters paperRod() { return RodParameters(); }

TEST(DiscreteRod, JacobianMatchesFiniteDifferences) {
  const Designed d = design(paperRod(), 1.0, 0.4, 47.5);
  for (double lambda : {1.0, 0.37}) {
    DiscreteRod dr = discreteRodFor(d.rod, d.branch, 7);
    dr.perturb(0.1, 3);
    const Eigen::MatrixXd J = dr.denseJacobian(lambda);
    const Eigen::Index n = J.rows();
    const std::vector<Vec3> t0 = dr.tangents();
    // Central differences along each coordinate. r is expressed in the basis at the current point, so compare
    // the covariant derivative: project the 3D generalised force difference onto the base point's tangent plane.
    for (Eigen::Index k = 0; k < n; ++k) {
      const double eps = 1e-6;
      Eigen::VectorXd e = Eigen::VectorXd::Zero(n);
      e[k] = eps;
      std::vector<Eigen::Matrix<double, 3, 2>> B0(dr.segments());
      for (std::size_t j = 0; j < dr.segments(); ++j) B0[j] = dr.tangentBasis(j);
      auto projected = [&](const Eigen::VectorXd& xi) {
        dr.setTangents(t0);
        dr.retract(xi);
        const Eigen::VectorXd r = dr.residualVector(lambda);
        // Back to the base point's bases: r_j lives in the basis at the moved point; transport by re-expressing
        // the tangent vector B_j(moved) r_j in B0_j (first-order accurate, error O(eps^2) in the difference).
        Eigen::VectorXd out(n);
        for (std::size_t j = 0; j < dr.segments(); ++j)
          out.segment<2>(2 * j) = B0[j].transpose() * (dr.tangentBasis(j) * r.segment<2>(2 * j));
        return out;
      };
      const Eigen::VectorXd col = (projected(e) - projected(-e)) / (2.0 * eps);
      dr.setTangents(t0);
      const double scale = J.cwiseAbs().maxCoeff();
      EXPECT_LT((col - J.col(k)).lpNorm<Eigen::Infinity>(), 1e-6 * scale) << "column " << k << " lambda " << lambda;
    }
  }
}

TEST(DiscreteRod, BandedSolveMatchesDenseSolve) {
  const Designed d = design(paperRod(), 2.0, 0.7, 30.0);  // a compression branch (cos(theta) < 0)
  DiscreteRod dr = discreteRodFor(d.rod, d.branch, 25);
  dr.perturb(0.05, 7);
  const Eigen::MatrixXd J = dr.denseJacobian();
  const Eigen::VectorXd r = dr.residualVector();
  const Eigen::VectorXd ref = J.fullPivLu().solve(-r);
  const Eigen::VectorXd xi = dr.newtonStep();
  EXPECT_LT((xi - ref).norm(), 1e-9 * ref.norm());
}

TEST(DiscreteRod, StraightRodUnderAxialWrenchIsEquilibrium) {
  const Rod rod = Rod::fromParameters(paperRod());
  DiscreteRod dr(rod.stiffness, rod.length, 16);
  dr.setClamp(Vec3::Zero(), Eigen::Matrix3d::Identity());
  dr.setLoad(Vec3(0.0, 0.0, 10.0), Vec3(0.0, 0.0, 0.3));
  EXPECT_LT(dr.residualNorm(), 1e-15);
  const DiscreteRodResult res = dr.solve();
  EXPECT_TRUE(res.converged);
  EXPECT_NEAR(dr.tipPosition().z(), rod.length, 1e-15);
  EXPECT_NEAR(dr.twistAngle(), rod.length * 0.3 / rod.stiffness.C, 1e-14);
}

/// Errors against the closed form for N = 16, 32, 64, 128 must fall like 1/N^2 (order ~2).
void expectSecondOrder(const Designed& d, double perturbation) {
  std::vector<double> err;
  for (std::size_t N : {16u, 32u, 64u, 128u}) {
    DiscreteRod dr = discreteRodFor(d.rod, d.branch, N);
    dr.perturb(perturbation, 11);
    const DiscreteRodResult res = dr.solve();
    EXPECT_TRUE(res.converged) << "N = " << N << ": " << res.message;
    EXPECT_LT(res.iterations, 30);
    err.push_back(nodeError(dr, d.branch));
  }
  for (std::size_t i = 1; i < err.size(); ++i) {
    const double order = std::log2(err[i - 1] / err[i]);
    EXPECT_GT(order, 1.7) << "N = " << (16 << i) << " errors " << err[i - 1] << " -> " << err[i];
    EXPECT_LT(order, 2.3) << "N = " << (16 << i) << " errors " << err[i - 1] << " -> " << err[i];
  }
  EXPECT_LT(err.back(), 1e-3);
}

TEST(DiscreteRod, ConvergesSecondOrderTensionBranch) {
  const Designed d = design(paperRod(), 1.0, 0.4, 47.5);
  ASSERT_TRUE(d.branch.tension);
  expectSecondOrder(d, 0.05);
}

TEST(DiscreteRod, ConvergesSecondOrderCompressionBranch) {
  const Designed d = design(paperRod(), 2.0, 0.7, 30.0);
  ASSERT_FALSE(d.branch.tension);
  expectSecondOrder(d, 0.05);
}

TEST(DiscreteRod, ConvergesSecondOrderTwistDominatedMicrowire) {
  // Steel microwire, many SI orders of magnitude away from the paper rod; strong twist (holonomy term matters).
  RodParameters p;
  p.youngs_modulus = 2e11;
  p.poisson_ratio = 0.3;
  p.diameter = 5e-5;
  p.length = 0.01;
  const Designed d = design(p, 0.6, 1.5, 1e-3);
  ASSERT_GT(std::fabs(d.branch.twist_moment), 0.5 * std::fabs(d.branch.axial_moment));
  expectSecondOrder(d, 0.02);
}

TEST(DiscreteRod, ContinuationFromStraightReachesTensionHelix) {
  const Designed d = design(paperRod(), 1.0, 0.4, 47.5);
  DiscreteRod dr = discreteRodFor(d.rod, d.branch, 64);
  dr.setStraight();
  const DiscreteRodResult res = dr.solveByContinuation(10);
  ASSERT_TRUE(res.converged) << res.message;
  EXPECT_LT(nodeError(dr, d.branch), 1e-3);
}

TEST(DiscreteRod, TipFrameTangentAndTwist) {
  const Designed d = design(paperRod(), 1.0, 0.4, 47.5);
  DiscreteRod dr = discreteRodFor(d.rod, d.branch, 256);
  ASSERT_TRUE(dr.solve().converged);
  const Eigen::Matrix3d D = dr.tipFrame();
  EXPECT_LT((D.transpose() * D - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_GT(D.determinant(), 0.0);
  // The last segment's tangent approximates t(L - h/2).
  const Vec3 t_ref = frameAt(d.branch, d.rod.length - 0.5 * dr.segmentLength()).col(0);
  EXPECT_LT((D.col(2) - t_ref).norm(), 1e-4);
  EXPECT_NEAR(dr.twistMoment(), d.branch.twist_moment, 1e-4 * std::fabs(d.branch.twist_moment));
}

}  // namespace
}  // namespace helix_rod::core
