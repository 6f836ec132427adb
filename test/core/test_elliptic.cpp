// The general elliptic configuration (elliptic.h) against independent numerical integrations:
//  (i)  the paper's Euler-angle equations (1), second order in theta and phi, integrated with GSL odeiv2
//       from the design turning point, with the position integrated from the tangent;
//  (ii) the Cosserat equations (cosserat.h) integrated from the closed form's tip state to the base.
// Test constants are built from chosen roots (g1, g2, g3) and p, so the roots are known independently.
#include <gtest/gtest.h>

#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>
#include <gsl/gsl_sf_ellint.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "helix_rod/reference/cosserat.h"
#include "helix_rod/equilibria/elliptic.h"
#include "helix_rod/equilibria/helix.h"
#include "helix_rod/util.h"
#include "elliptic_designs.h"

using namespace helix_rod::core;
using namespace helix_rod::core::testing;

namespace {

// ---------------------------------------------------------------------------------------------------------
// (i) The paper's equations (1), divided by A: with u3 = psi_E' + phi' cos(theta) = m A/C (third equation),
//   theta'' = phi'^2 cos sin - m phi' sin + (p/2) sin,   phi'' = (m theta' - 2 phi' theta' cos)/sin,
//   psi_E' = u3 - phi' cos,   r' = (sin cos(phi), sin sin(phi), cos).
// State (scaled by the length L so every component is O(1)): theta, L theta', phi, L phi', psi_E, r/L.
struct EulerParams {
  double p, m, u3, L;
};

int eulerRhs(double /*x*/, const double y[], double dy[], void* vp) {
  const EulerParams* e = static_cast<const EulerParams*>(vp);
  const double L = e->L;
  const double th = y[0], thd = y[1] / L, ph = y[2], phd = y[3] / L;
  const double st = std::sin(th), ct = std::cos(th);
  const double thdd = phd * phd * ct * st - e->m * phd * st + 0.5 * e->p * st;
  const double phdd = (e->m * thd - 2.0 * phd * thd * ct) / st;
  dy[0] = L * thd;
  dy[1] = L * L * thdd;
  dy[2] = L * phd;
  dy[3] = L * L * phdd;
  dy[4] = L * (e->u3 - phd * ct);
  dy[5] = st * std::cos(ph);
  dy[6] = st * std::sin(ph);
  dy[7] = ct;
  return GSL_SUCCESS;
}

struct EulerSample {
  double theta, phi, spin;
  Vec3 r;
};

std::vector<EulerSample> integrateEuler(const Stiffness& k, const EllipticConstants& c, double g_start,
                                        double phi0, double L, std::size_t n) {
  EulerParams prm{c.p, c.m, c.m * k.A / k.C, L};
  gsl_odeiv2_system sys{eulerRhs, nullptr, 8, &prm};
  gsl_odeiv2_driver* drv = gsl_odeiv2_driver_alloc_y_new(&sys, gsl_odeiv2_step_rk8pd, 1e-4, 1e-14, 1e-14);
  gsl_odeiv2_driver_set_nmax(drv, 0);
  const double s2 = (1 - g_start) * (1 + g_start);
  double y[8] = {std::acos(g_start), 0.0, phi0, L * (c.l - c.m * g_start) / s2, 0.0, 0.0, 0.0, 0.0};
  std::vector<EulerSample> out;
  double x = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double xi = static_cast<double>(i) / static_cast<double>(n - 1);
    if (i > 0) {
      const int st = gsl_odeiv2_driver_apply(drv, &x, xi, y);
      EXPECT_EQ(st, GSL_SUCCESS);
    }
    out.push_back({y[0], y[2], y[4], Vec3(y[5], y[6], y[7]) * L});
  }
  gsl_odeiv2_driver_free(drv);
  return out;
}

Eigen::Matrix3d eulerFrame(double phi, double theta, double spin) {
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(phi, Vec3::UnitZ()) * Eigen::AngleAxisd(theta, Vec3::UnitY()) *
                             Eigen::AngleAxisd(spin, Vec3::UnitZ()))
                                .toRotationMatrix();
  Eigen::Matrix3d Q;  // x = d3, y = d1, z = d2
  Q.col(0) = R.col(2);
  Q.col(1) = R.col(0);
  Q.col(2) = R.col(1);
  return Q;
}

struct Errors {
  double pos = 0, frame = 0, theta = 0, rho = 0, zeta = 0;
};

}  // namespace

// The roots found from (a, l, m, p) are the design roots; f >= 0 on [g1, g2] and < 0 between g2 and g3.
TEST(Elliptic, RootsAndSignOfF) {
  const Stiffness k = paperStiffness();
  for (const Design& d : designs()) {
    SCOPED_TRACE(d.name);
    const EllipticConstants c = constantsFromRoots(d);
    const EllipticCurve cv = prepareElliptic(k, c);
    ASSERT_TRUE(cv.ok) << cv.message;
    // Root accuracy: simple roots to ~1e-15; near-double roots to eps / separation.
    const double sep12 = std::fabs(d.g2 - d.g1), sep23 = std::fabs(d.g3 - d.g2);
    // A near-double root moves by (rounding of f) / |f'| ~ eps * (size of f's terms) / (|p| * separation).
    const double tol1 = 1e-14 + 2e-15 / sep12;
    const double tol2 = 1e-14 + 2e-15 / std::min(sep12, sep23);
    EXPECT_NEAR(cv.g1, d.g1, tol1);
    EXPECT_NEAR(cv.g2, d.g2, tol2);
    EXPECT_NEAR(cv.g3, d.g3, tol2 + 1e-14 * std::fabs(d.g3));
    EXPECT_NEAR(cv.k2, designK2(d), 1e-15 / std::min(sep12, sep23) + 1e-13 * designK2(d));
    EXPECT_NEAR(cv.kp2, 1.0 - designK2(d), 1e-12 * (1.0 - designK2(d)) + 2.0 * tol2);
    EXPECT_LE(cv.roots[0], cv.roots[1]);
    EXPECT_LE(cv.roots[1], cv.roots[2]);
    EXPECT_NEAR(cv.period, designPeriod(d), 1e-11 * designPeriod(d));
    // f >= 0 between g1 and g2 (up to its rounding), f < 0 strictly between g2 and g3 and beyond g1.
    const double scale = std::fabs(c.a) + std::fabs(c.p) + (c.l * c.l + c.m * c.m);
    for (int i = 0; i <= 1000; ++i) {
      const double g = cv.g1 + (cv.g2 - cv.g1) * i / 1000.0;
      EXPECT_GE(ellipticF(c, g), -1e-14 * scale) << "g = " << g;
    }
    for (int i = 1; i < 100; ++i) {
      const double g = cv.g2 + (cv.g3 - cv.g2) * i / 100.0;
      EXPECT_LT(ellipticF(c, g), 0.0) << "g = " << g;
    }
    // Just outside [g1, g2] on the g1 side (g2 - g1 carries the sign of p): no real configuration there.
    const double beyond = cv.g1 - 1e-3 * (cv.g2 - cv.g1);
    EXPECT_LT(ellipticF(c, beyond), 0.0);
  }
}

// (i) and (ii): the closed form against the Euler-angle equations (1) and the Cosserat equations.
TEST(Elliptic, MatchesEulerAndCosseratIntegration) {
  const Stiffness k = paperStiffness();
  const std::size_t N = 401;
  std::printf("%-24s %9s %9s %9s | %9s %9s %9s %9s | %9s %9s %9s\n", "case", "k2", "L/period", "residual",
              "Eu pos/L", "Eu frame", "Eu theta", "Eu rho/L", "Co pos/L", "Co frame", "Co m/|m|");
  for (const Design& d : designs()) {
    SCOPED_TRACE(d.name);
    const EllipticConstants c = constantsFromRoots(d);
    const double L = d.periods * designPeriod(d);
    const EllipticConfiguration cf = solveConstants(k, L, c, N);
    ASSERT_TRUE(cf.ok) << cf.message;
    ASSERT_EQ(cf.s.size(), N);
    EXPECT_LT(cf.residual, 1e-12);
    EXPECT_DOUBLE_EQ(cf.s.front(), 0.0);
    EXPECT_DOUBLE_EQ(cf.s.back(), L);
    EXPECT_EQ(cf.position.front().norm(), 0.0);
    // Base at a turning point of largest radius, theta = acos(g1).
    EXPECT_NEAR(std::cos(cf.theta.front()), cf.curve.g1, 1e-15);
    EXPECT_NEAR(cf.curve.g1, d.g1, 1e-14 + 2e-15 / std::fabs(d.g2 - d.g1));

    // (i) Euler-angle integration from the design turning point; phi(0) by the documented convention.
    const double phi0 = cf.curve.phi0;
    EXPECT_NEAR(std::fabs(phi0), 0.5 * kPi, 0.0);
    const std::vector<EulerSample> eu = integrateEuler(k, c, d.g1, phi0, L, N);
    Errors ee;
    for (std::size_t i = 0; i < N; ++i) {
      ee.pos = std::max(ee.pos, (eu[i].r - cf.position[i]).norm() / L);
      ee.frame = std::max(ee.frame, (eulerFrame(eu[i].phi, eu[i].theta, eu[i].spin) -
                                     cf.orientation[i].toRotationMatrix()).norm());
      ee.theta = std::max(ee.theta, std::fabs(eu[i].theta - cf.theta[i]));
      const Vec3 rel = eu[i].r - cf.axis_point;
      ee.rho = std::max(ee.rho, std::fabs(std::hypot(rel.x(), rel.y()) - cf.rho[i]) / L);
      ee.zeta = std::max(ee.zeta, std::fabs(rel.z() - cf.zeta[i]) / L);
    }
    // (ii) Cosserat integration from the tip state to the base.
    CosseratOptions tight;
    tight.abs_tol = tight.rel_tol = 1e-15;
    const CosseratResult co = integrateCosserat(k, tipOf(cf), L, 0.0, N, tight);
    ASSERT_TRUE(co.ok) << co.message;
    Errors ce;
    double merr = 0.0;
    for (std::size_t i = 0; i < N; ++i) {
      const std::size_t j = N - 1 - i;  // co.s[i] = s[j]
      ASSERT_NEAR(co.s[i], cf.s[j], 1e-15 * L);
      ce.pos = std::max(ce.pos, (co.states[i].r - cf.position[j]).norm() / L);
      const Eigen::Matrix3d Q = cf.orientation[j].toRotationMatrix();
      Eigen::Matrix3d D;
      D << Q.col(1), Q.col(2), Q.col(0);
      ce.frame = std::max(ce.frame, (co.states[i].D - D).norm());
      const EllipticPoint pt = evaluateAt(cf.curve, cf.s[j]);
      merr = std::max(merr, (co.states[i].m - pt.moment).norm() / co.states[i].m.norm());
    }
    std::printf("%-24s %9.3g %9.3g %9.2e | %9.2e %9.2e %9.2e %9.2e | %9.2e %9.2e %9.2e\n", d.name, cf.k2,
                L / cf.period, cf.residual, ee.pos, ee.frame, ee.theta, ee.rho, ce.pos, ce.frame, merr);
    EXPECT_LT(ee.pos, 1e-9);
    EXPECT_LT(ee.frame, 1e-9);
    EXPECT_LT(ee.theta, 1e-9);
    EXPECT_LT(ee.rho, 1e-9);
    EXPECT_LT(ee.zeta, 1e-9);
    EXPECT_LT(ce.pos, 1e-9);
    // Near the homoclinic orbit (k -> 1) the backward Cosserat integration from the tip amplifies the tip
    // state's rounding by about 1/(1 - k^2) per pass of the turning point (the forward Euler integration from
    // the exact base root agrees to ~1e-11): its frame is compared at that conditioning, the positions are not.
    EXPECT_LT(ce.frame, 1e-9 * std::max(1.0, 1e-2 / cf.curve.kp2));
    EXPECT_LT(merr, 1e-9);
  }
}
