// The chart's derivative (clamped.h ClampedJacobian, issue 17) against two independent computations: the Jacobi
// equations integrated by rk8pd along the chart's exact state (jacobi_reference.h, tolerance 1e-13), and central
// differences of the chart itself (Richardson, step 1e-4 in scaled units), over the chart's test rods and zones
// (test_clamped_chart.cpp): random wrenches on rods over six decades, n = 0, a tiny force, the exact helix, k -> 1,
// the base tangent near the force axis, straight, planar, the base on the axis; at s inside the rod, at its tip,
// beyond it (the stability horizon) and before its base (the cantilever's tip-side scan). Errors are measured in
// the scaled matrix d(r/L, phi)/d(n L^2/A, m(0) L/A), relative to max(1, its norm).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "clamped_testing.h"
#include "helix_rod/equilibria/clamped.h"
#include "helix_rod/equilibria/helix.h"
#include "jacobi_reference.h"
// The multiple shooting's Newton matrix and the Carlson integrals' closed partials are internal to the core (not
// installed): their tests reach in.
#include "../../src/core/equilibria/elliptic_impl.h"
#include "../../src/core/equilibria/segmented_pose.h"

using namespace helix_rod::core;
using namespace helix_rod::core::testing;

namespace {

using M6 = Eigen::Matrix<double, 6, 6>;

/// d(r/L, phi)/d(n L^2/A, m(0) L/A) of a physical J.
M6 scaled(M6 J, const Rod& rod) {
  const double A = rod.stiffness.A, L = rod.length;
  J.topRows<3>() /= L;
  J.leftCols<3>() *= A / (L * L);
  J.rightCols<3>() *= A / L;
  return J;
}

/// Central differences of the chart's pose (Richardson from steps h and h/2, scaled units), physical J.
M6 chartDifferences(const ClampedRod& c, double s, double h = 1e-4) {
  const Rod& rod = c.rod;
  const double A = rod.stiffness.A, L = rod.length;
  const Pose P0 = clampedPose(c, s);
  M6 J;
  for (int j = 0; j < 6; ++j) {
    auto at = [&](double t) {
      Vec3 n = c.base_force, m = c.base_moment;
      if (j < 3) n[j] += t * A / (L * L);
      else m[j - 3] += t * A / L;
      const Pose P = clampedPose(clampedRod(rod, n, m), s);
      Eigen::Matrix<double, 6, 1> v;
      const Eigen::AngleAxisd aa(P.orientation * P0.orientation.conjugate());
      const double ang = aa.angle() > 3.14159265358979 ? aa.angle() - 2.0 * 3.14159265358979323846 : aa.angle();
      v << P.position - P0.position, ang * aa.axis();
      return v;
    };
    const Eigen::Matrix<double, 6, 1> d1 = (at(h) - at(-h)) / (2.0 * h), d2 = (at(0.5 * h) - at(-0.5 * h)) / h;
    J.col(j) = (4.0 * d2 - d1) / 3.0;
    J.col(j) *= j < 3 ? L * L / A : L / A;
  }
  return J;
}

struct Errors {
  double integrated = 0.0, differences = 0.0;
  int displaced = 0, constant = 0, n = 0;
};

/// Compares ClampedJacobian(c) with both references at s = 0.5 L, L, 2 L and -0.5 L; accumulates into *e.
void compare(const ClampedRod& c, Errors* e, double tol_int, double tol_fd, const std::string& name) {
  SCOPED_TRACE(name);
  ASSERT_TRUE(c.ok) << c.message;
  const ClampedJacobian J(c);
  ASSERT_TRUE(J.ok()) << J.message();
  const double L = c.rod.length;
  bool ok_f = false, ok_b = false;
  const std::vector<double> fw = {0.5 * L, L, 2.0 * L}, bw = {-0.5 * L};
  const std::vector<M6> If = integratedJacobians(c, fw, &ok_f), Ib = integratedJacobians(c, bw, &ok_b);
  ASSERT_TRUE(ok_f && ok_b);
  std::vector<double> s = fw;
  s.push_back(bw[0]);
  std::vector<M6> ref = If;
  ref.push_back(Ib[0]);
  for (std::size_t i = 0; i < s.size(); ++i) {
    Pose P;
    const M6 Ja = scaled(J.at(s[i], &P), c.rod), Jr = scaled(ref[i], c.rod);
    const double den = std::max(1.0, Jr.norm());
    const double ei = (Ja - Jr).norm() / den;
    const double ed = (Ja - scaled(chartDifferences(c, s[i]), c.rod)).norm() / den;
    EXPECT_LT(ei, tol_int) << "s/L " << s[i] / L;
    EXPECT_LT(ed, tol_fd) << "s/L " << s[i] / L;
    // The pose at s from the same computation is the chart's.
    EXPECT_LT((P.position - clampedPose(c, s[i]).position).norm(), 1e-14 * L + 1e-13 * std::fabs(s[i]));
    e->integrated = std::max(e->integrated, ei);
    e->differences = std::max(e->differences, ed);
  }
  e->displaced += J.displaced();
  e->constant += J.constantCoefficients();
  ++e->n;
}

ClampedRod chart(const Rod& rod, const Vec3& nh, const Vec3& mh) {
  const double A = rod.stiffness.A, L = rod.length;
  return clampedRod(rod, nh * A / (L * L), mh * A / L);
}

void report(const char* zone, const Errors& e) {
  std::printf("  %-44s charts %3d (displaced %2d, constant %2d) | vs integrated %9.2e | vs differences %9.2e\n", zone, e.n,
              e.displaced, e.constant, e.integrated, e.differences);
}

}  // namespace

TEST(ClampedJacobian, RandomBaseWrenchesOverSixDecades) {
  // The chart test's random wrenches (dimensionless |n| L^2/A in [1e-3, 30], |m0| L/A in [1e-3, 12], 5 rods from a
  // micro wire to a steel bar): exact to the reference's own accuracy where the chart is regular.
  std::mt19937_64 g(20240901);
  Errors regular, displaced;
  for (const NamedRod& nr : decadeRods())
    for (int i = 0; i < 12; ++i) {
      const Vec3 nh = logUniform(g, 1e-3, 30.0) * randomUnit(g), mh = logUniform(g, 1e-3, 12.0) * randomUnit(g);
      Errors e;
      compare(chart(nr.rod, nh, mh), &e, 1e-8, 1e-6, std::string(nr.name) + " #" + std::to_string(i));
      Errors& t = e.displaced ? displaced : regular;
      t.integrated = std::max(t.integrated, e.integrated);
      t.differences = std::max(t.differences, e.differences);
      t.displaced += e.displaced;
      t.n += e.n;
    }
  report("random, regular (dual numbers)", regular);
  report("random, near a degenerate form (displaced)", displaced);
  EXPECT_LT(regular.integrated, 1e-9);
  EXPECT_GE(regular.n, 30);
}

TEST(ClampedJacobian, DegenerateZonesOfTheChart) {
  const Rod rod = makeRod(3.89e9, 0.25, 5e-3, 0.04);
  Errors e;
  // n = 0 (COUPLE) and straight (constant coefficients: the matrix exponential).
  compare(chart(rod, Vec3::Zero(), Vec3(1.3, -2.1, 0.7)), &e, 1e-11, 1e-6, "n = 0");
  compare(chart(rod, Vec3(3.0, 0.0, 0.0), Vec3(0.5, 0.0, 0.0)), &e, 1e-11, 1e-6, "straight, tension");
  compare(chart(rod, Vec3(-2.0, 0.0, 0.0), Vec3(-0.3, 0.0, 0.0)), &e, 1e-11, 1e-6, "straight, compression");
  report("n = 0 and straight", e);
  EXPECT_EQ(e.constant, 3);
  // A tiny force, p L^2 from 1e-2 down to the COUPLE cut.
  e = Errors();
  for (int k = 2; k <= 14; k += 4)
    compare(chart(rod, std::pow(10.0, -k) * Vec3(0.3, 0.8, -0.5), Vec3(1.3, -2.1, 0.7)), &e, 1e-8, 1e-6,
            "tiny force " + std::to_string(k));
  report("tiny force, |n| L^2/A = 1e-2 .. 1e-14", e);
  // The exact helix (every branch of a wrench clamped at its base) and helices perturbed by 1e-4 .. 1e-12.
  e = Errors();
  const Solution sol = solveWrench(rod, Vec3(3, 1, 10), Vec3(0.02, -0.05, 0.3));
  for (const HelixBranch& hb : sol.branches) {
    if (hb.status != Status::OK) continue;
    const Eigen::Matrix3d Rc =
        hb.base_pose.orientation.toRotationMatrix() * Eigen::AngleAxisd(0.3, Vec3::UnitX()).toRotationMatrix();
    Vec3 F, M;
    branchWrench(hb, &F, &M);
    const Vec3 n = Rc.transpose() * F, m0 = Rc.transpose() * (M + hb.tip_pose.position.cross(F));
    compare(clampedRod(rod, n, m0), &e, 1e-9, 1e-6, "helix");
    for (int k = 4; k <= 12; k += 4) {
      const double d = std::pow(10.0, -k) * rod.stiffness.A / rod.length;
      compare(clampedRod(rod, n, m0 + d * Vec3(1.0, -1.0, 0.5)), &e, 1e-8, 1e-6, "near helix " + std::to_string(k));
    }
  }
  report("exact helix and near it (1e-4 .. 1e-12)", e);
  EXPECT_GE(e.constant, 1);
  // k -> 1: tension below Greenhill's twist, a small lateral base moment (the base at the pole: l = m exactly). The
  // tension amplifies by ~exp(2 sqrt(|n| L^2/A)) at s = 2 L: 1e-7 there (both references agree with each other).
  e = Errors();
  for (int k = 2; k <= 12; k += 5)
    compare(chart(rod, Vec3(9.0, 0.0, 0.0), Vec3(1.0, std::pow(10.0, -k), 0.5 * std::pow(10.0, -k))), &e, 1e-6, 1e-5,
            "near homoclinic " + std::to_string(k));
  compare(chart(rod, Vec3(9.0, 0.3, 0.0), Vec3(1.0, 1e-9, 0.5e-9)), &e, 1e-6, 1e-5, "near homoclinic, off axis");
  report("k -> 1 (near the homoclinic orbit)", e);
  // theta(0) -> 0 and pi, generic and nearly straight base moments.
  e = Errors();
  for (double sgn : {1.0, -1.0})
    for (int k = 3; k <= 15; k += 6) {
      const double eps = std::pow(10.0, -k);
      const Vec3 nh = 4.0 * Vec3(sgn * std::cos(eps), std::sin(eps), 0.0);
      compare(chart(rod, nh, Vec3(0.8, -1.5, 2.0)), &e, 1e-8, 1e-6, "theta(0) near 0/pi");
      compare(chart(rod, nh, Vec3(0.8, eps, -eps)), &e, 1e-8, 1e-6, "nearly straight");
    }
  report("base tangent near the force axis", e);
  // Planar (l = m = 0: the orbit through the axis and a pole), nearly planar, the base on the axis.
  e = Errors();
  compare(chart(rod, Vec3(-2.0, 5.0, 0.0), Vec3(0.0, 0.0, 1.5)), &e, 1e-8, 1e-6, "planar, inflectional");
  compare(chart(rod, Vec3(3.0, 1.0, 0.0), Vec3(0.0, 0.0, 6.0)), &e, 1e-8, 1e-6, "planar, looping");
  compare(chart(rod, Vec3(1.0, 8.0, 0.0), Vec3::Zero()), &e, 1e-8, 1e-6, "planar, base moment 0");
  compare(chart(rod, Vec3(-20.0, 0.0, 0.0), Vec3(0.0, 0.0, 3.0)), &e, 1e-8, 1e-6, "planar, through the pole");
  for (int k = 4; k <= 12; k += 4) {
    const double eps = std::pow(10.0, -k);
    compare(chart(rod, Vec3(-2.0, 5.0, 0.0), Vec3(eps, -eps, 1.5)), &e, 1e-8, 1e-6, "nearly planar");
  }
  compare(chart(rod, Vec3(1.0, 3.0, -2.0), 0.4 * Vec3(1.0, 3.0, -2.0)), &e, 1e-8, 1e-6, "m0 parallel to n");
  compare(chart(rod, Vec3(-4.0, 1.0, 2.0), -0.2 * Vec3(-4.0, 1.0, 2.0)), &e, 1e-8, 1e-6, "m0 antiparallel to n");
  report("planar, nearly planar, base on the axis", e);
  EXPECT_GE(e.displaced, 6);
  // Large forces and moments (many waves and turns).
  e = Errors();
  const Rod steel = makeRod(200e9, 0.3, 0.05, 20.0);
  compare(chart(steel, Vec3(-1e3, 2.0, -1.0), Vec3(0.3, 5.0, 2.0)), &e, 1e-8, 1e-5, "compression 1e3");
  compare(chart(steel, Vec3(0.0, 300.0, 50.0), Vec3(1.0, -3.0, 8.0)), &e, 1e-8, 1e-5, "lateral force 300");
  compare(chart(steel, Vec3(5.0, 1.0, 0.0), Vec3(200.0, 150.0, -80.0)), &e, 1e-8, 1e-5, "twist and bending 200");
  report("large forces and moments", e);
}

TEST(ClampedJacobian, TipMomentJacobianIsTheCantileversNewtonMatrix) {
  // d m(L)/d m(0) at fixed n against central differences of m(L) = m(0) - r(L) x n.
  const Rod rod = makeRod(3.89e9, 0.25, 5e-3, 0.04);
  const double A = rod.stiffness.A, L = rod.length;
  for (const auto& w : std::vector<std::pair<Vec3, Vec3>>{{Vec3(0.56, -3.7, 0.74), Vec3(0.08, 1.6, -2.4)},
                                                          {Vec3(-12.0, 1.5, -0.7), Vec3(0.4, 2.0, -1.1)},
                                                          {Vec3(-2.0, 5.0, 0.0), Vec3(0.0, 0.0, 1.5)}}) {
    const ClampedRod c = chart(rod, w.first, w.second);
    const Eigen::Matrix3d G = clampedTipMomentJacobian(c);
    Eigen::Matrix3d F;
    const double h = 1e-5 * A / L;
    for (int j = 0; j < 3; ++j) {
      Vec3 mp = c.base_moment, mm = c.base_moment;
      mp[j] += h;
      mm[j] -= h;
      F.col(j) = (clampedState(clampedRod(rod, c.base_force, mp), L).m -
                  clampedState(clampedRod(rod, c.base_force, mm), L).m) / (2.0 * h);
    }
    EXPECT_LT((G - F).norm(), 1e-7 * std::max(1.0, F.norm()));
  }
  EXPECT_EQ(clampedTipMomentJacobian(ClampedRod()).norm(), 0.0);
  const ClampedJacobian none;
  EXPECT_FALSE(none.ok());
  EXPECT_EQ(none.at(0.01).norm(), 0.0);
  EXPECT_EQ(clampedJacobian(clampedRod(rod, Vec3(std::nan(""), 0, 0), Vec3::Zero()), 0.01).norm(), 0.0);
}

TEST(ClampedJacobian, MultipleShootingMatrixMatchesDifferencesHeldAndDead) {
  // The Newton matrix of the multiple shooting (segmented_pose.cpp: each segment's chart derivative composed with
  // its start pose, the comparison with the next segment's start, and for a dead load the last block
  // ((n - F) L^2/A, (m(L) - M) L/A)) against central differences of its residual, at states off the solution (the
  // inner poses moved, so that the rotation-vector terms are not at their identity), from a mild load to a
  // tension of 300 A/L^2.
  const Rod rod = makeRod(3.89e9, 0.25, 5e-3, 0.04);
  const double A = rod.stiffness.A, L = rod.length;
  const int K = 12;
  std::mt19937 g(5);
  std::normal_distribution<double> nd(0.0, 1.0);
  int checked = 0;
  for (double tension : {3.0, 40.0, 120.0, 300.0}) {
    for (int i = 0; i < 3; ++i) {
      const Vec3 n = tension * A / (L * L) * Vec3(nd(g), nd(g), nd(g)).normalized();
      const Vec3 m0 = (1.0 + 4.0 * i) * A / L * Vec3(nd(g), nd(g), nd(g)).normalized();
      Eigen::VectorXd offset = Eigen::VectorXd::Zero(6 * K);
      for (int j = 6; j < 6 * K; ++j) offset[j] = (j % 6 < 3 ? 0.01 : 0.03) * nd(g);
      const Pose tip = clampedPose(clampedRod(rod, n, m0), L);
      const Pose moved{tip.position + Vec3(0.01, -0.02, 0.015) * L,
                       (tip.orientation * Quat(Eigen::AngleAxisd(0.2, Vec3(1, 2, 3).normalized()))).normalized()};
      const Vec3 F = n + 0.1 * tension * A / (L * L) * Vec3(nd(g), nd(g), nd(g)).normalized();
      const Vec3 M = 3.0 * A / L * Vec3(nd(g), nd(g), nd(g)).normalized();
      for (bool dead : {false, true}) {
        const clamped_internal::SegmentedJacobians J =
            clamped_internal::segmentedJacobians(rod, n, m0, offset, dead, moved, F, M, K);
        ASSERT_TRUE(J.ok) << tension << " " << i << " dead " << dead;
        const double scale = std::max(1.0, J.differences.cwiseAbs().maxCoeff());
        const double err = (J.exact - J.differences).cwiseAbs().maxCoeff() / scale;
        const double err_end = (J.exact.bottomRows(6) - J.differences.bottomRows(6)).cwiseAbs().maxCoeff() / scale;
        EXPECT_LT(err, 2e-7) << "tension " << tension << " case " << i << " dead " << dead;
        EXPECT_LT(err_end, 2e-7) << "the last block, tension " << tension << " case " << i << " dead " << dead;
        std::printf("[ segments ] |n| L^2/A %5.0f case %d %-5s: largest entry %.3g, |exact - differences| %.2e\n",
                    tension, i, dead ? "dead" : "held", scale, err);
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 24);
}

// The closed partial derivatives of Carlson's R_J(x, y, 1, p) and R_D(x, y, 1) at a phase (elliptic_impl.h
// PhaseCarlson, what the verdicts' ClampedJacobian uses) against central differences of the double integrals
// (Richardson, relative step 1e-3: truncation ~1e-13, rounding ~1e-13), and against the exact derivative of the
// duplication algorithm in dual numbers (the other PhaseCarlson), at random phases (sn^2, k^2) and characteristics n
// of either sign, including n near 0, 1 and k^2 (where the closed form falls back to the duplication).
TEST(ClampedJacobianTest, CarlsonClosedPartialsMatchDifferencesOfTheIntegrals) {
  using detail::Dual;
  using D = Dual<3>;
  std::mt19937 g(17);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double worst_fd = 0.0, worst_dual = 0.0;
  int closed = 0, total = 0;
  for (int i = 0; i < 3000; ++i) {
    const double sn2 = i % 10 == 0 ? std::pow(10.0, -6.0 * u(g)) : u(g), k2 = u(g);
    double n;
    switch (i % 5) {
      case 0: n = k2 + (u(g) - 0.5) * 1e-4; break;   // near k^2
      case 1: n = 1.0 + (u(g) - 0.5) * 1e-4; break;  // near 1
      case 2: n = -30.0 * u(g); break;                // negative (the 1 + g pole's characteristic)
      default: n = 0.99 * u(g) / sn2; break;           // up to P = 0.01
    }
    const double x = 1.0 - sn2, y = 1.0 - k2 * sn2, p = 1.0 - n * sn2;
    if (!(p > 1e-3) || !(x > 1e-8)) continue;
    const D X = D::variable(x, 0), Y = D::variable(y, 1), P = D::variable(p, 2);
    const detail::PhaseCarlson<D, true> fast(X, Y, sn2);
    const detail::PhaseCarlson<D, false> dup(X, Y, sn2);
    const D rj = fast.rj(P), rd = fast.rd(), rj_dup = dup.rj(P), rd_dup = dup.rd();
    ++total;
    if (rj.d[0] != rj_dup.d[0]) ++closed;
    // Central differences of the double integrals, Richardson from steps h and h/2.
    const double args[3] = {x, y, p};
    for (int a = 0; a < 3; ++a) {
      const double h = 1e-3 * std::min(args[a], 1.0);
      auto rjAt = [&](double t) {
        double v[3] = {x, y, p};
        v[a] += t;
        return detail::rjImpl(v[0], v[1], 1.0, v[2]);
      };
      auto rdAt = [&](double t) {
        double v[3] = {x, y, p};
        v[a] += t;
        return detail::rdImpl(v[0], v[1], 1.0);
      };
      auto cd = [&](auto f) {
        const double d1 = (f(h) - f(-h)) / (2 * h), d2 = (f(0.5 * h) - f(-0.5 * h)) / h;
        return (4.0 * d2 - d1) / 3.0;
      };
      const double scale_j = std::fabs(rj.v) / std::min({x, y, p}), scale_d = std::fabs(rd.v) / std::min(x, y);
      const double e_fd = std::fabs(rj.d[a] - cd(rjAt)) / scale_j;
      // Against the duplication: the error each contributes to T = sn^3 R_J / 3 (and D = sn^3 R_D / 3), whose arguments
      // move by O(sn) per unit phase (d cn^2 = -2 sn cn dn du), relative to R: |partial error| sn^4 / R. (The closed
      // partials divide by argument differences of order sn^2: their own relative error grows like eps / sn^2 as the
      // phase nears a turning point, where T's derivative does not need it.)
      const double w = sn2 * sn2;
      const double e_dual = std::fabs(rj.d[a] - rj_dup.d[a]) * w / scale_j;
      worst_fd = std::max(worst_fd, e_fd);
      worst_dual = std::max(worst_dual, e_dual);
      // Relative to the partial where the phase is away from a turning point (sn^2 >= 0.01); the weighted error (as
      // for the duplication below) everywhere.
      if (sn2 >= 0.01) {
        EXPECT_LT(e_fd, 1e-8) << "R_J partial " << a << " at x " << x << " y " << y << " p " << p;
      }
      EXPECT_LT(e_fd * sn2 * sn2, 1e-12) << "R_J partial " << a << " at x " << x << " y " << y << " p " << p;
      EXPECT_LT(e_dual, 1e-13) << "R_J partial " << a << " at x " << x << " y " << y << " p " << p;
      if (a < 2) {
        const double e_rd = std::fabs(rd.d[a] - cd(rdAt)) / scale_d;
        if (sn2 >= 0.01) {
          EXPECT_LT(e_rd, 1e-8) << "R_D partial " << a << " at x " << x << " y " << y;
        }
        EXPECT_LT(e_rd * sn2 * sn2, 1e-12) << "R_D partial " << a << " at x " << x << " y " << y;
        EXPECT_LT(std::fabs(rd.d[a] - rd_dup.d[a]) * w / scale_d, 1e-13) << "R_D partial " << a;
      } else {
        EXPECT_EQ(rd.d[a], 0.0);
      }
    }
    EXPECT_EQ(rj.v, rj_dup.v);
    EXPECT_EQ(rd.v, rd_dup.v);
  }
  std::printf("[ carlson  ] %d phases, %d on the closed partials; worst R_J |partial - differences| %.2e, |partial - dual "
              "duplication| sn^4 / (R / smallest argument) %.2e\n", total, closed, worst_fd, worst_dual);
  EXPECT_GT(closed, total / 2) << "the closed partials are the common case";
}
