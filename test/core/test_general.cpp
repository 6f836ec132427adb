// Self-contact and energy (general.h) against independent computations: a brute-force distance search over a
// dense sampling of the closed-form helix, and a quadrature of the energy density along a Cosserat integration
// (kappa from the integrated moment, not from the constants).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "elliptic_designs.h"
#include "helix_rod/reference/cosserat.h"
#include "helix_rod/equilibria/elliptic.h"
#include "helix_rod/equilibria/general.h"
#include "helix_rod/equilibria/helix.h"
#include "helix_rod/util.h"

using namespace helix_rod::core;
using namespace helix_rod::core::testing;

namespace {

SelfContact bruteForce(const HelixBranch& b, double d, std::size_t n) {
  std::vector<double> s(n);
  std::vector<Vec3> r(n);
  for (std::size_t i = 0; i < n; ++i) {
    s[i] = b.length * i / (n - 1);
    r[i] = positionAt(b, s[i]);
  }
  return sampledSelfContact(s, r, d, b.curvature);
}

}  // namespace

TEST(SelfContact, HelixClosedFormMatchesBruteForce) {
  const Rod rod = Rod::fromParameters(RodParameters{});
  const double d = RodParameters{}.diameter;
  int contacts = 0, clear = 0;
  std::vector<Solution> sols;
  for (double F : {5.0, 20.0, 47.5, 200.0})
    for (const Vec3& M : {Vec3(6.0, 0, 0), Vec3(0.5, 0, 0.3), Vec3(0.05, 0, 0.04), Vec3(9.5e-3, 0, 0)})
      sols.push_back(solveWrench(rod, Vec3(0, 0, F), M));
  // Coils with cos(theta) = 0.2 and R = 2, 4, 8 mm (pitch 2.6, 5.1, 10 mm against d = 5 mm), see below.
  for (double R0 : {0.002, 0.004, 0.008}) {
    const double g = 0.2, Mpar = rod.stiffness.A * std::sqrt(1 - g * g) / R0;
    sols.push_back(solveAxial(rod, 1e-9, Mpar, g * Mpar));
  }
  for (const Solution& sol : sols) {
      for (const HelixBranch& b : sol.branches) {
        if (b.status != Status::OK) continue;
        const std::size_t n = 6000;
        const SelfContact cf = helixSelfContact(b, d), bf = bruteForce(b, d, n);
        ASSERT_EQ(cf.applies, bf.applies) << "R " << b.radius << " beta " << b.beta;
        if (!cf.applies) continue;
        // The sampled minimum lies above the true one by at most the spacing; the closed form is never above.
        const double h = b.length / (n - 1);
        EXPECT_LE(cf.distance, bf.distance + 1e-12 * b.length);
        EXPECT_GE(cf.distance, bf.distance - h);
        if (std::fabs(cf.distance - d) > h) {
          EXPECT_EQ(cf.contact, bf.contact);
        }
        (cf.contact ? contacts : clear)++;
      }
    }
  EXPECT_GT(contacts, 0);
  EXPECT_GT(clear, 0);
}

TEST(SelfContact, HelixClosedFormIsTheExactMinimumDistance) {
  // The closest approach of parts at least pi d/2 apart, against the geometry itself: on a helix the distance of
  // r(s) and r(s + sigma) depends on sigma only, so a dense scan of |r(sigma) - r(0)| over sigma in
  // [pi d/2, min(L, pi d/2 + one turn)] (positionAt, 20000 samples, then golden section on the best bracket) gives
  // the true minimum; the closed form must agree to 1e-10 of the rod length, over coils of every pitch.
  const Rod rod = Rod::fromParameters(RodParameters{});
  const double A = rod.stiffness.A;
  int checked = 0, interior = 0;
  for (double d : {0.0005, 0.002, 0.005, 0.012})
    for (double R0 : {0.001, 0.002, 0.004, 0.008, 0.03})
      for (double g : {0.02, 0.1, 0.2, 0.45, 0.7, 0.95}) {
        const double Mpar = A * std::sqrt(1 - g * g) / R0;
        const Solution sol = solveAxial(rod, 1e-9, Mpar, g * Mpar);
        if (!sol.ok()) continue;
        for (const HelixBranch& b : sol.branches) {
          if (b.status != Status::OK) continue;
          const SelfContact cf = helixSelfContact(b, d);
          const double sep = 0.5 * kPi * d, turn = 2.0 * kPi * b.radius / std::fabs(b.sin_beta);
          const double hi = std::min(b.length, sep + turn);
          ASSERT_EQ(cf.applies, hi >= sep) << "R " << b.radius;
          if (!cf.applies) continue;
          const Vec3 r0 = positionAt(b, 0.0);
          auto dist = [&](double sg) { return (positionAt(b, sg) - r0).norm(); };
          const int n = 20000;
          double best = dist(sep), bs = sep;
          for (int i = 1; i <= n; ++i) {
            const double sg = sep + (hi - sep) * i / n, v = dist(sg);
            if (v < best) best = v, bs = sg;
          }
          double lo = std::max(sep, bs - (hi - sep) / n), up = std::min(hi, bs + (hi - sep) / n);
          const double gr = 0.5 * (std::sqrt(5.0) - 1.0);
          for (int it = 0; it < 200 && up - lo > 1e-14 * b.length; ++it) {
            const double x1 = up - gr * (up - lo), x2 = lo + gr * (up - lo);
            if (dist(x1) < dist(x2)) up = x2;
            else lo = x1;
          }
          best = std::min({best, dist(0.5 * (lo + up))});
          interior += bs > sep && bs < hi;
          EXPECT_NEAR(cf.distance, best, 1e-10 * b.length) << "R " << b.radius << " d " << d << " g " << g;
          EXPECT_EQ(cf.contact, cf.distance < d || b.curvature * d > 2.0);
          ++checked;
        }
      }
  std::printf("[ contact  ] %d helices checked against the dense geometric minimum, %d with an interior minimum\n",
              checked, interior);
  EXPECT_GT(checked, 50);
  EXPECT_GT(interior, 10);
}

TEST(SelfContact, PitchAgainstDiameter) {
  // A helix made by hand through the axial problem: cos(theta) = M3/M_par at F -> 0 (physics.md §5).
  const Rod rod = Rod::fromParameters(RodParameters{});
  const double d = RodParameters{}.diameter, A = rod.stiffness.A;
  for (double R0 : {0.002, 0.005, 0.02}) {
    // R = A sin^3(theta) / (M_par (1 - g^2)) at F -> 0 with M3 = g M_par.
    const double g = 0.2, Mpar = A * std::sqrt(1 - g * g) / R0, M3 = g * Mpar;
    const Solution sol = solveAxial(rod, 1e-9, Mpar, M3);
    ASSERT_TRUE(sol.ok());
    const HelixBranch& b = sol.branches.front();
    const SelfContact c = helixSelfContact(b, d);
    const double pitch = std::fabs(b.pitch);
    // Adjacent turns: the closest distance is below the pitch; a pitch well above d is clear.
    if (b.turns > 1.2) {
      ASSERT_TRUE(c.applies);
      EXPECT_LE(c.distance, pitch * (1 + 1e-12));
    }
    if (pitch < 0.9 * d && b.turns > 1.2) {
      EXPECT_TRUE(c.contact) << "pitch " << pitch;
    }
    if (pitch > 1.5 * d || b.turns < 0.5) {
      EXPECT_FALSE(c.contact) << "pitch " << pitch << " turns " << b.turns;
    }
  }
}

TEST(SelfContact, GentleArcIsNeverFlagged) {
  // A circle of radius >= d/2 never comes closer than d at arc separations >= pi d/2.
  const double d = 0.005;
  for (double rc : {0.5 * d, 0.6 * d, d, 10 * d}) {
    std::vector<double> s;
    std::vector<Vec3> r;
    const double L = 0.999 * kPi * rc;  // less than half a turn: nothing can touch
    for (int i = 0; i <= 2000; ++i) {
      s.push_back(L * i / 2000.0);
      r.push_back(rc * Vec3(std::cos(s.back() / rc), std::sin(s.back() / rc), 0.0));
    }
    EXPECT_FALSE(sampledSelfContact(s, r, d, 1.0 / rc).contact) << rc;
  }
  std::vector<double> s{0.0, 1.0};
  std::vector<Vec3> r{Vec3::Zero(), Vec3(1, 0, 0)};
  EXPECT_TRUE(sampledSelfContact(s, r, d, 3.0 / d).contact);  // radius of curvature below d/2
}

TEST(GeneralEnergy, MatchesQuadratureAlongCosseratIntegration) {
  const Stiffness k = paperStiffness();
  for (const Design& d : designs()) {
    SCOPED_TRACE(d.name);
    const EllipticConstants c = constantsFromRoots(d);
    const double L = d.periods * designPeriod(d);
    const EllipticConfiguration cf = solveConstants(k, L, c, 3);
    ASSERT_TRUE(cf.ok) << cf.message;
    const std::size_t n = 4001;  // Simpson on n points
    const CosseratResult co = integrateCosserat(k, tipOf(cf), L, 0.0, n);
    ASSERT_TRUE(co.ok);
    double E = 0.0, kmax = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const CosseratState& st = co.states[i];
      const Vec3 t = st.D.col(2);
      const double m3 = st.m.dot(t);
      const double kap = (st.m - m3 * t).norm() / k.A;
      kmax = std::max(kmax, kap);
      const double e = 0.5 * k.A * kap * kap + 0.5 * m3 * m3 / k.C;
      const double w = (i == 0 || i == n - 1) ? 1.0 : (i % 2 ? 4.0 : 2.0);
      E += w * e;
    }
    E *= (L / (n - 1)) / 3.0;
    EXPECT_NEAR(elasticEnergy(cf), E, 1e-9 * E);
    EXPECT_NEAR(maxCurvature(cf.curve), kmax, 1e-6 * kmax);  // sampled max: below the true one
    EXPECT_GE(maxCurvature(cf.curve), kmax * (1 - 1e-12));
  }
}
