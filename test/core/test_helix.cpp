// Core gtests for the helix solver (physics.md §2–6, §8): every relation is pinned against an independent
// computation, never against the solver's own output:
//  - an independent numerical integration of the Cosserat equations (GSL rk8pd, tol 1e-13) started from the
//    solved tip state with the *input* wrench, integrated back to the base;
//  - an independent root finder for h(beta) (dense sign-change scan + long-double bisection);
//  - physics.md identities evaluated here from the input wrench and the branch's primary fields.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "helix_rod/reference/cosserat.h"
#include "helix_rod/equilibria/helix.h"
#include "helix_rod/material.h"
#include "helix_rod/util.h"

namespace {

using namespace helix_rod::core;
using LD = long double;

constexpr LD kPiL = 3.141592653589793238462643383279502884L;

// ---------------------------------------------------------------------------------------------------------
// Bookkeeping: worst errors per test, printed so that the numbers can be reported.
struct Worst {
  std::map<std::string, double> v;
  void note(const std::string& key, double e) {
    double& x = v[key];
    if (!(e <= x)) x = e;  // NaN propagates
  }
  void print(const char* test) const {
    for (const auto& kv : v) std::printf("[  worst   ] %s: %-28s %.3e\n", test, kv.first.c_str(), kv.second);
  }
};

RodParameters rodParams(double E, double nu, double d, double L) {
  RodParameters p;
  p.youngs_modulus = E;
  p.poisson_ratio = nu;
  p.diameter = d;
  p.length = L;
  return p;
}
// The paper's rod (Table 1) and a few others spanning ten decades of stiffness.
const RodParameters kPaper = rodParams(3.89e9, 0.25, 0.005, 0.04);
const RodParameters kSteel = rodParams(2.1e11, 0.30, 0.001, 1.0);
const RodParameters kNylon = rodParams(2.5e9, 0.40, 0.0005, 0.3);
const RodParameters kRubber = rodParams(2.0e6, 0.49, 0.01, 0.25);
const RodParameters kAuxetic = rodParams(1.0e9, -0.5, 0.002, 0.1);

// Stiffness computed here (physics.md §1), not by the library.
Rod rodOf(const RodParameters& p) {
  Rod r;
  const double I = kPi * std::pow(p.diameter, 4) / 64.0;
  r.stiffness.A = p.youngs_modulus * I;
  r.stiffness.C = p.youngs_modulus / (2.0 * (1.0 + p.poisson_ratio)) * (2.0 * I);
  r.length = p.length;
  return r;
}

Vec3 tangentOf(const HelixBranch& b) { return b.tip_pose.orientation * Vec3::UnitX(); }

bool allFinite(const HelixBranch& b) {
  auto f3 = [](const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); };
  auto fq = [](const Quat& q) {
    return std::isfinite(q.w()) && std::isfinite(q.x()) && std::isfinite(q.y()) && std::isfinite(q.z());
  };
  bool ok = true;
  for (double x : {b.beta, b.sin_beta, b.cos_beta, b.theta, b.radius, b.omega, b.twist_rate, b.axial_force,
                   b.axial_moment, b.twist_moment, b.curvature, b.torsion, b.pitch, b.turns, b.helix_angle,
                   b.fold_measure, b.a, b.l, b.m, b.p, b.energy, b.residual, b.length})
    ok = ok && std::isfinite(x);
  for (double x : b.roots) ok = ok && std::isfinite(x);
  ok = ok && f3(b.axis_point) && f3(b.axis_direction) && f3(b.e_psi_tip) && f3(b.e_rho_tip) &&
       f3(b.tip_pose.position) && f3(b.base_pose.position) && fq(b.tip_pose.orientation) &&
       fq(b.base_pose.orientation);
  return ok;
}

// ---------------------------------------------------------------------------------------------------------
// Independent root finder for h(beta) = F R^2 cos b + A sin^2 b - R M_par sin b (physics.md §4), written in
// the dimensionless form ft cos b + sin^2 b - mu sin b, ft = F R^2 / A, mu = R M_par / A, in long double.
struct HFun {
  LD ft, mu;
  LD operator()(LD b) const {
    const LD s = std::sin(b);
    return ft * std::cos(b) + s * s - mu * s;
  }
};

/// Every sign change of h on a grid over the circle (-pi, pi], refined by bisection: n uniform points plus
/// log-spaced points (100 per decade, down to 1e-17) on both sides of 0 and pi, where the near-straight
/// branches of small-radius helices sit closer together than any uniform grid could resolve.
std::vector<double> scanRoots(const HFun& h, int n = 20000) {
  std::vector<LD> grid;
  for (int i = 1; i <= n; ++i) grid.push_back(-kPiL + 2.0L * kPiL * i / n);
  for (int j = 300; j <= 1700; ++j) {
    const LD d = std::pow(10.0L, -j / 100.0L);
    for (LD b : {d, -d, kPiL - d, -kPiL + d}) grid.push_back(b);
  }
  std::sort(grid.begin(), grid.end());
  std::vector<double> out;
  LD b0 = -kPiL, h0 = h(b0);
  for (const LD b1 : grid) {
    const LD h1 = h(b1);
    if (h1 == 0.0L) {
      out.push_back(static_cast<double>(b1));
    } else if ((h0 < 0.0L && h1 > 0.0L) || (h0 > 0.0L && h1 < 0.0L)) {
      LD lo = b0, hi = b1, hlo = h0;
      for (int it = 0; it < 200 && hi - lo > 0.0L; ++it) {
        const LD mid = 0.5L * (lo + hi);
        if (mid == lo || mid == hi) break;
        const LD hm = h(mid);
        if (hm == 0.0L) {
          lo = hi = mid;
          break;
        }
        if ((hm < 0.0L) == (hlo < 0.0L)) {
          lo = mid;
          hlo = hm;
        } else {
          hi = mid;
        }
      }
      out.push_back(static_cast<double>(0.5L * (lo + hi)));
    }
    b0 = b1;
    h0 = h1;
  }
  std::sort(out.begin(), out.end());
  return out;
}

/// h for the input wrench, in dimensionless form.
HFun hOfWrench(const Rod& rod, const Vec3& force, const Vec3& torque) {
  const LD F = force.norm();
  const Vec3 k = force / force.norm();
  const LD Mpar = torque.dot(k);
  const LD Mperp = (torque - torque.dot(k) * k).norm();
  const LD R = Mperp / F;
  const LD A = rod.stiffness.A;
  return HFun{F * R * R / A, R * Mpar / A};
}

// ---------------------------------------------------------------------------------------------------------
// Independent Cosserat integration of one branch, from its tip (solved position and tangent, INPUT wrench)
// back to s = 0. Returns the worst errors of the closed form along the rod.
struct OdeErrors {
  double position = 0;     // max |r_ode(s) - positionAt(s)| / L
  double tangent = 0;      // max |t_ode(s) - frameAt(s).col(0)|
  double base = 0;         // |r_ode(0)| / L
  double m_axial = 0;      // max |m.k - axial_moment| / |M|
  double m_twist = 0;      // max |m.t - twist_moment| / |M|
  double m_perp = 0;       // max ||m_perp| - |F| R| / |M|
  double curvature = 0;    // max ||t'| - curvature| / max(curvature, 1/L)
  double torsion = 0;      // max |tau_ode - torsion| / max(|torsion|, curvature), on well-conditioned branches
  double torsion_any = 0;  // the same, after subtracting the ODE torsion's rounding noise (every branch)
  bool torsion_conditioned = false;
  double angle = 0;        // max |angle(t, k) - theta|
  double axis = 0;         // max distance of r + n x m / |n|^2 from the branch's axis line, / L
  double turns = 0;        // |accumulated rotation about k / 2 pi - turns|
  double force_axis = 0;   // |n x k| / |n|: the force lies along the branch's axis
  int handedness_mismatch = 0;  // samples whose torsion sign disagrees with handedness
  bool handedness_checked = false;  // the ODE's torsion was well enough conditioned to check the sign
  bool ok = false;
};

OdeErrors odeCheck(const Rod& rod, const HelixBranch& b, const Vec3& force, const Vec3& torque,
                   std::size_t n_out) {
  OdeErrors e;
  const double A = rod.stiffness.A, L = rod.length;
  CosseratState st;
  st.r = b.tip_pose.position;
  const Vec3 t0 = tangentOf(b).normalized();
  const Vec3 d1 = t0.unitOrthogonal();  // the material frame about t is arbitrary for an isotropic rod
  st.D.col(0) = d1;
  st.D.col(1) = t0.cross(d1);
  st.D.col(2) = t0;
  st.n = force;
  st.m = torque;
  CosseratOptions opt;
  opt.stepper = Stepper::RK8PD;
  opt.abs_tol = 1e-13;
  opt.rel_tol = 1e-13;
  const CosseratResult res = integrateCosserat(rod.stiffness, st, L, 0.0, n_out, opt);
  if (!res.ok || res.states.size() != n_out) return e;
  e.ok = true;
  const double Fn = force.norm();
  const double Mn = torque.norm();
  const Vec3 k = b.axis_direction;  // F is signed along k (solveAxial may have F < 0)
  if (Fn > 0) e.force_axis = force.cross(k).norm() / Fn;
  const double kap_scale = std::max(b.curvature, 1.0 / L);
  // The torsion is a third derivative: tau = (t x r'').r''' / kappa^2 with |r'''| ~ (|m|/A)^2 + |n|/A, so a
  // tangent error dt of the integration (~1e-13) gives |d tau| ~ dt ((|m|/A)^2 + |n|/A) / kappa: huge for
  // nearly straight branches and flat rings. Checked to 1e-9 where that noise is small, else up to the noise.
  const double tau_noise =
      b.curvature > 0 ? 1e-12 * ((Mn / A) * (Mn / A) + Fn / A) / b.curvature : 0.0;
  const double tau_scale = std::max(std::fabs(b.torsion), b.curvature);
  e.torsion_conditioned = tau_noise <= 1e-6 * tau_scale;
  e.handedness_checked = b.handedness != 0 && std::fabs(b.torsion) > 100.0 * tau_noise;
  double turned = 0.0;
  Vec3 prev_perp = Vec3::Zero();
  for (std::size_t i = 0; i < n_out; ++i) {
    const double s = res.s[i];
    const CosseratState& x = res.states[i];
    const Vec3 t = x.D.col(2);
    e.position = std::max(e.position, (x.r - positionAt(b, s)).norm() / L);
    e.tangent = std::max(e.tangent, (t - frameAt(b, s).col(0)).norm());
    e.m_axial = std::max(e.m_axial, std::fabs(x.m.dot(k) - b.axial_moment) / Mn);
    e.m_twist = std::max(e.m_twist, std::fabs(x.m.dot(t) - b.twist_moment) / Mn);
    const Vec3 mperp = x.m - x.m.dot(t) * t;  // = A t x t'
    e.m_perp = std::max(e.m_perp, std::fabs((x.m - x.m.dot(k) * k).norm() - Fn * b.radius) / Mn);
    // Derivatives of the centerline from the balance and constitutive laws (no closed form involved):
    // r' = t, r'' = t' = m x t / A, r''' = (m' x t + m x t') / A with m' = -t x n.
    const Vec3 r2 = x.m.cross(t) / A;
    const Vec3 r3 = ((-t.cross(x.n)).cross(t) + x.m.cross(r2)) / A;
    e.curvature = std::max(e.curvature, std::fabs(mperp.norm() / A - b.curvature) / kap_scale);
    const Vec3 tb = t.cross(r2);
    if (b.curvature > 0.0 && tb.squaredNorm() > 0.0) {
      const double tau = tb.dot(r3) / tb.squaredNorm();
      if (e.torsion_conditioned) e.torsion = std::max(e.torsion, std::fabs(tau - b.torsion) / tau_scale);
      e.torsion_any = std::max(e.torsion_any, std::max(0.0, std::fabs(tau - b.torsion) - tau_noise) / tau_scale);
      const double triple = t.dot(r2.cross(r3));  // r' . (r'' x r''')
      if (e.handedness_checked && (triple > 0) != (b.handedness > 0)) ++e.handedness_mismatch;
    }
    e.angle = std::max(e.angle, std::fabs(std::atan2(t.cross(k).norm(), t.dot(k)) - b.theta));
    if (Fn > 0.0) {
      const Vec3 rc = x.r + x.n.cross(x.m) / x.n.squaredNorm();  // Saint-Venant: central axis of the wrench
      const Vec3 d = rc - b.axis_point;
      e.axis = std::max(e.axis, (d - d.dot(b.axis_direction) * b.axis_direction).norm() / L);
    }
    // Rotation of the tangent's perpendicular part about k (counts turns independently of the closed form).
    const Vec3 tp = t - t.dot(k) * k;
    if (i > 0 && tp.norm() > 1e-12 && prev_perp.norm() > 1e-12)
      turned += std::atan2(prev_perp.cross(tp).dot(k), prev_perp.dot(tp));
    prev_perp = tp;
  }
  e.base = res.states.back().r.norm() / L;
  e.turns = std::fabs(std::fabs(turned) / (2.0 * kPi) - b.turns);
  return e;
}

void noteOde(Worst* w, const OdeErrors& e) {
  w->note("ode position/L", e.position);
  w->note("ode base/L", e.base);
  w->note("ode tangent", e.tangent);
  w->note("ode m.k", e.m_axial);
  w->note("ode m.t", e.m_twist);
  w->note("ode |m_perp|-FR", e.m_perp);
  w->note("ode curvature", e.curvature);
  w->note("ode torsion", e.torsion);
  w->note("ode angle", e.angle);
  w->note("ode axis/L", e.axis);
}

void expectOde(const OdeErrors& e, const std::string& what, double tol = 1e-9) {
  ASSERT_TRUE(e.ok) << what;
  EXPECT_LE(e.position, tol) << what;
  EXPECT_LE(e.base, tol) << what;
  EXPECT_LE(e.tangent, tol) << what;
  EXPECT_LE(e.m_axial, tol) << what;
  EXPECT_LE(e.m_twist, tol) << what;
  EXPECT_LE(e.m_perp, tol) << what;
  EXPECT_LE(e.curvature, tol) << what;
  EXPECT_LE(e.torsion, tol) << what;
  EXPECT_LE(e.torsion_any, tol) << what;
  EXPECT_LE(e.angle, tol) << what;
  EXPECT_LE(e.axis, tol) << what;
  EXPECT_LE(e.force_axis, 1e-14) << what;
  EXPECT_EQ(e.handedness_mismatch, 0) << what;
}

// ---------------------------------------------------------------------------------------------------------
// The wrench table: loads in arbitrary directions on rods of very different stiffness.
struct WrenchCase {
  std::string name;
  RodParameters rod;
  Vec3 force, torque;
  std::size_t samples = 201;
  double constructed_beta = 0.0;  // for cases built from a chosen helix: its signed angle (else 0)
};

Vec3 dir(double x, double y, double z) { return Vec3(x, y, z).normalized(); }
Vec3 perpTo(const Vec3& k, const Vec3& seed) { return (seed - seed.dot(k) * k).normalized(); }

/// F along k, M = M_par k + M_perp e (e: seed made perpendicular to k).
WrenchCase byLoad(const std::string& name, const RodParameters& rod, double F, double Mpar, double Mperp,
                  const Vec3& k, const Vec3& seed) {
  WrenchCase c;
  c.name = name;
  c.rod = rod;
  c.force = F * k;
  c.torque = Mpar * k + Mperp * perpTo(k, seed);
  return c;
}

/// The wrench that holds the helix of angle theta, sense chi, with the given number of turns, under tension
/// magnitude F along k: R from the turns, M_par from (2), |M_perp| = F R from (3).
WrenchCase byHelix(const std::string& name, const RodParameters& p, double F, double theta, int chi, double turns,
                   const Vec3& k, const Vec3& seed, std::size_t samples) {
  const Rod rod = rodOf(p);
  const double A = rod.stiffness.A, L = p.length;
  const double s = std::sin(theta), c = std::cos(theta);
  const double R = L * s / (2.0 * kPi * turns);
  const double Mpar = (F * R * R * c + A * s * s) / (chi * R * s);
  WrenchCase w = byLoad(name, p, F, Mpar, F * R, k, seed);
  w.samples = samples;
  w.constructed_beta = chi * theta;
  return w;
}

std::vector<WrenchCase> wrenchTable() {
  std::vector<WrenchCase> t;
  const Vec3 z = Vec3::UnitZ(), x = Vec3::UnitX();
  // The paper's scene (§9), three readings of "torque 9.5e-3 N m": perpendicular, at 45 deg, mostly axial.
  t.push_back(byLoad("paper_perp", kPaper, 47.5, 0.0, 9.5e-3, z, x));
  t.push_back(byLoad("paper_45deg", kPaper, 47.5, 9.5e-3 * std::sqrt(0.5), 9.5e-3 * std::sqrt(0.5),
                     dir(1, -2, 0.5), dir(0.3, 1, 1)));
  t.push_back(byLoad("paper_axialish", kPaper, 47.5, -9.4e-3, 1.3e-3, dir(-1, 0.2, 3), dir(1, 1, 0)));
  // Greenhill-supercritical: M_par^2 > 4 A F, 4 branches.
  t.push_back(byLoad("paper_greenhill4", kPaper, 2.0, 1.5, 0.05, dir(0.2, 0.9, -0.4), dir(1, 0, 0)));
  t.push_back(byLoad("paper_negMpar", kPaper, 0.5, -0.8, 0.02, dir(-3, -1, -2), dir(0, 0, 1)));
  t.push_back(byLoad("steel_soft", kSteel, 0.05, 0.03, 0.01, dir(1, 1, 1), dir(1, -1, 0)));
  t.push_back(byLoad("steel_hard", kSteel, 100.0, 0.2, 0.05, dir(0, -1, 0.01), dir(1, 0, 0)));
  t.push_back(byLoad("nylon", kNylon, 1e-3, 2e-4, 5e-5, dir(0.5, -0.5, 0.7), dir(0, 1, 0)));
  t.push_back(byLoad("rubber", kRubber, 0.02, -0.01, 0.004, dir(-1, 0, 0), dir(0, 1, 1)));
  t.push_back(byLoad("auxetic", kAuxetic, 0.3, 0.04, 0.03, dir(2, 3, -1), dir(-1, 1, 1)));
  t.push_back(byLoad("large_radius", kPaper, 1e-3, 0.01, 0.01, dir(1, 0, 1), dir(0, 1, 0)));
  t.push_back(byLoad("tiny_radius", kPaper, 10.0, 3.0, 1e-7, dir(0.1, 0.2, 0.97), dir(1, 0, 0)));
  // Many turns (>= 50): right-handed tension and left-handed compression helices, built from their shape.
  t.push_back(byHelix("many_turns_tension_right", kPaper, 100.0, 1.0, +1, 60.0, dir(1, -1, 2), dir(0, 0, 1), 2401));
  t.push_back(byHelix("many_turns_compression_left", kSteel, 5.0, 2.2, +1, 80.0, dir(-2, 1, 1), dir(1, 0, 0), 3201));
  t.push_back(byHelix("ring_like_left_tension", kNylon, 1e-3, 1.4, -1, 3.0, dir(0, 1, 0), dir(1, 0, 1), 401));
  return t;
}

// ---------------------------------------------------------------------------------------------------------
// Physics.md identities for one branch, evaluated here from the input wrench and the branch's primary fields.
void checkIdentities(const Rod& rod, const HelixBranch& b, const Vec3& force, const Vec3& torque, Worst* w,
                     const std::string& what) {
  const double A = rod.stiffness.A, C = rod.stiffness.C, L = rod.length;
  const double F = force.norm();
  const Vec3 k = force / F;
  const double Mpar = torque.dot(k);
  // M_perp = (F x M) x F / F^2 with F x M formed exactly (fma): torque - Mpar k cancels as M_perp -> 0, with a
  // relative error eps |M| / |M_perp| (2e-10 in tiny_radius), far above what the solver achieves.
  auto dop = [](LD a, LD b, LD c, LD d) {
    const LD w = c * d;
    return std::fma(a, b, -w) + std::fma(-c, d, w);
  };
  const Eigen::Matrix<LD, 3, 1> fl = force.cast<LD>(), ml = torque.cast<LD>();
  const Eigen::Matrix<LD, 3, 1> fxm(dop(fl.y(), ml.z(), fl.z(), ml.y()), dop(fl.z(), ml.x(), fl.x(), ml.z()),
                                    dop(fl.x(), ml.y(), fl.y(), ml.x()));
  const Vec3 Mperp = (fxm.cross(fl) / fl.squaredNorm()).cast<double>();
  const double R = Mperp.norm() / F;  // §4
  const Vec3 e_psi = Mperp / Mperp.norm();
  const Vec3 e_rho = -(k.cross(Mperp)) / Mperp.norm();
  const double Mn = torque.norm();

  // Primary fields.
  EXPECT_NEAR(b.radius, R, 1e-14 * R) << what;
  EXPECT_LE((b.axis_direction - k).norm(), 1e-15) << what;
  EXPECT_LE((b.e_psi_tip - e_psi).norm(), 1e-14) << what;
  EXPECT_LE((b.e_rho_tip - e_rho).norm(), 1e-14) << what;
  EXPECT_NEAR(b.axial_force, F, 1e-15 * F) << what;
  EXPECT_NEAR(b.axial_moment, Mpar, 1e-15 * Mn) << what;
  EXPECT_EQ(b.length, L) << what;
  EXPECT_NEAR(std::hypot(b.sin_beta, b.cos_beta), 1.0, 4e-16) << what;
  EXPECT_NEAR(std::atan2(b.sin_beta, b.cos_beta), b.beta, 4e-16 * (1 + std::fabs(b.beta))) << what;
  EXPECT_EQ(b.theta, std::fabs(b.beta)) << what;
  EXPECT_EQ(b.chi, b.beta > 0 ? 1 : -1) << what;
  const double sT = std::fabs(b.sin_beta), cT = b.cos_beta;
  const int chi = b.chi;
  const Vec3 t_tip = b.sin_beta * e_psi + b.cos_beta * k;  // §4
  w->note("tip tangent", (tangentOf(b) - t_tip).norm());
  EXPECT_LE((tangentOf(b) - t_tip).norm(), 1e-13) << what;
  // Frame at the tip: x = t, y = principal normal = -e_rho, z = binormal.
  const Eigen::Matrix3d Rt = b.tip_pose.orientation.toRotationMatrix();
  EXPECT_LE((Rt.col(1) + e_rho).norm(), 1e-13) << what;
  EXPECT_LE((Rt.col(2) - t_tip.cross(-e_rho)).norm(), 1e-13) << what;
  EXPECT_LE(b.base_pose.position.norm(), 0.0) << what;

  // (3) Saint-Venant: the axis passes through r_tip + F x M / F^2.
  const Vec3 rc = b.tip_pose.position + force.cross(torque) / (F * F);
  const Vec3 d = rc - b.axis_point;
  const double axis_err = (d - d.dot(k) * k).norm() / (L + R);
  w->note("axis point (Saint-Venant)", axis_err);
  EXPECT_LE(axis_err, 1e-13) << what;

  // (2) h(beta) = 0, relative to its terms.
  const double t1 = F * R * R * cT, t2 = A * sT * sT, t3 = -chi * R * Mpar * sT;
  const double e2 = std::fabs(t1 + t2 + t3) / (std::fabs(t1) + std::fabs(t2) + std::fabs(t3));
  w->note("eq (2)", e2);
  EXPECT_LE(e2, 1e-13) << what;
  // (4) M3 = M_par cos + chi F R sin and C u3 = M3.
  const double M3 = Mpar * cT + chi * F * R * sT;
  const double e4 = std::fabs(b.twist_moment - M3) / Mn;
  w->note("eq (4)", e4);
  EXPECT_LE(e4, 1e-13) << what;
  EXPECT_NEAR(C * b.twist_rate, M3, 1e-13 * Mn) << what;
  // (1) M_par = chi A sin^3 / R + C u3 cos.
  const double e1 = std::fabs(chi * A * sT * sT * sT / R + M3 * cT - Mpar) / Mn;
  w->note("eq (1)", e1);
  EXPECT_LE(e1, 1e-12) << what;
  // Geometry of §2.
  const double kappa = sT * sT / R, tau = chi * sT * cT / R;
  const double ks = std::max(kappa, 1.0 / L);
  EXPECT_NEAR(b.curvature, kappa, 1e-14 * kappa) << what;
  EXPECT_NEAR(b.torsion, tau, 1e-14 * ks) << what;
  EXPECT_NEAR(b.omega, chi * sT / R, 1e-14 * sT / R) << what;
  EXPECT_EQ(b.handedness, chi * cT > 0 ? 1 : -1) << what;
  EXPECT_EQ(b.tension, F * cT > 0) << what;
  const double pitch = 2.0 * kPi * R * cT / sT, turns = L * sT / (2.0 * kPi * R);
  EXPECT_NEAR(b.pitch, pitch, 1e-14 * std::fabs(pitch) + 1e-300) << what;
  EXPECT_NEAR(b.turns, turns, 1e-14 * turns) << what;
  EXPECT_NEAR(b.helix_angle, 0.5 * kPi - b.theta, 1e-15) << what;
  // Energy L/2 (A kappa^2 + C u3^2).
  const double energy = 0.5 * L * (A * kappa * kappa + M3 * M3 / C);
  const double ee = std::fabs(b.energy - energy) / energy;
  w->note("energy", ee);
  EXPECT_LE(ee, 1e-13) << what;

  // §6 paper constants (zeta axis = k), from the input wrench.
  const double p = 2.0 * F / A, l = Mpar / A, m = M3 / A;
  const double a = Mperp.squaredNorm() / (A * A) + p * cT;
  EXPECT_NEAR(b.p, p, 1e-15 * p) << what;
  EXPECT_NEAR(b.l, l, 1e-15 * std::fabs(l) + 1e-300) << what;
  EXPECT_NEAR(b.m, m, 1e-13 * Mn / A) << what;
  EXPECT_NEAR(b.a, a, 1e-13 * (std::fabs(a) + std::fabs(p))) << what;
  // a = kappa^2 + p cos + m^2 - l^2 (the paper's form).
  EXPECT_NEAR(a, kappa * kappa + p * cT + m * m - l * l, 1e-11 * (kappa * kappa + std::fabs(p) + m * m + l * l))
      << what;
  auto f = [&](double g) { return (a - p * g) * (1 - g * g) - (m - l * g) * (m - l * g); };
  auto fd = [&](double g) { return -p * (1 - g * g) - 2 * g * (a - p * g) + 2 * l * (m - l * g); };
  auto fscale = [&](double g) {
    return (std::fabs(a) + std::fabs(p * g)) * (1 + g * g) + std::pow(std::fabs(m) + std::fabs(l * g), 2);
  };
  const double ef = std::fabs(f(cT)) / fscale(cT);
  const double efd = std::fabs(fd(cT)) / (std::fabs(p) + 2 * (std::fabs(a) + std::fabs(p)) + 2 * std::fabs(l) * (std::fabs(m) + std::fabs(l)));
  w->note("f(g0)", ef);
  w->note("f'(g0)", efd);
  EXPECT_LE(ef, 1e-12) << what;
  EXPECT_LE(efd, 1e-12) << what;
  ASSERT_EQ(b.roots.size(), 3u) << what;
  EXPECT_TRUE(std::is_sorted(b.roots.begin(), b.roots.end())) << what;
  const double g3 = (a + l * l) / p - 2.0 * cT;
  int n_g0 = 0, n_g3 = 0;
  for (double r : b.roots) {
    if (std::fabs(r - cT) <= 1e-14) ++n_g0;
    else if (std::fabs(r - g3) <= 1e-12 * std::max(1.0, std::fabs(g3))) ++n_g3;
  }
  EXPECT_EQ(n_g0, 2) << what;
  EXPECT_EQ(n_g3, 1) << what;
  const double eg3 = std::fabs(f(g3)) / fscale(g3);
  w->note("f(g3)", eg3);
  EXPECT_LE(eg3, 1e-11) << what;
  // rho = (2/|p|) sqrt(a - p cos) is R, and psi' = (p/2)(m - l g)/(a - p g) = l/2 - (a l - m p)/(2 (a - p g)).
  // Both cancel catastrophically as R -> 0 (physics.md §8): the tolerance carries their condition numbers.
  const double cond_a = (std::fabs(a) + std::fabs(p * cT)) / std::fabs(a - p * cT);
  const double cond_m = (std::fabs(m) + std::fabs(l * cT)) / std::fabs(m - l * cT);
  const double rho = 2.0 / std::fabs(p) * std::sqrt(a - p * cT);
  w->note("rho - R (/cond)", std::fabs(rho - R) / R / cond_a);
  EXPECT_NEAR(rho, R, 1e-14 * cond_a * R) << what;
  const double psi1 = 0.5 * p * (m - l * cT) / (a - p * cT);
  const double psi2 = 0.5 * l - (a * l - m * p) / (2 * (a - p * cT));
  w->note("psi' (/cond)", std::fabs(psi1 - chi * sT / R) / (sT / R) / (cond_a + cond_m));
  EXPECT_NEAR(psi1, chi * sT / R, 1e-14 * (cond_a + cond_m) * sT / R) << what;
  EXPECT_NEAR(psi2, psi1, 1e-14 * (cond_a + cond_m) * (std::fabs(l) + std::fabs(psi1))) << what;
}

// =========================================================================================================
TEST(HelixWrenchTable, EveryBranchMatchesCosseratIntegration) {
  Worst w;
  int n_tension = 0, n_compression = 0, n_right = 0, n_left = 0, n_branches = 0, n_right_ode = 0, n_left_ode = 0,
      n_tau_cond = 0;
  const auto table = wrenchTable();
  ASSERT_GE(table.size(), 12u);
  for (const WrenchCase& c : table) {
    const Rod rod = rodOf(c.rod);
    const Solution sol = solveWrench(rod, c.force, c.torque);
    ASSERT_EQ(sol.status, Status::OK) << c.name << ": " << sol.message;
    ASSERT_GE(sol.branches.size(), 2u) << c.name;
    ASSERT_LE(sol.branches.size(), 4u) << c.name;
    for (std::size_t i = 0; i < sol.branches.size(); ++i) {
      const HelixBranch& b = sol.branches[i];
      const std::string what = c.name + " branch " + std::to_string(i) + " beta=" + std::to_string(b.beta);
      ASSERT_EQ(b.status, Status::OK) << what;
      // The ODE start uses the tip position/tangent of the branch and the INPUT wrench; tipState must agree.
      const CosseratState ts = tipState(b);
      EXPECT_LE((ts.n - c.force).norm(), 1e-14 * c.force.norm()) << what;
      EXPECT_LE((ts.m - c.torque).norm(), 1e-14 * c.torque.norm()) << what;
      EXPECT_LE((ts.D.col(2) - tangentOf(b)).norm(), 1e-14) << what;
      EXPECT_LE((ts.D.transpose() * ts.D - Eigen::Matrix3d::Identity()).norm(), 1e-14) << what;
      const OdeErrors e = odeCheck(rod, b, c.force, c.torque, c.samples);
      noteOde(&w, e);
      expectOde(e, what);
      // Turns counted on the integrated rod (needs several samples per turn).
      if (c.samples >= 20 * b.turns) {
        w.note("ode turns", e.turns);
        EXPECT_LE(e.turns, 1e-6) << what;
      }
      n_branches++;
      if (e.handedness_checked) (b.handedness > 0 ? n_right_ode : n_left_ode)++;
      n_tau_cond += e.torsion_conditioned;
      (b.tension ? n_tension : n_compression)++;
      (b.handedness > 0 ? n_right : n_left)++;
    }
    if (c.constructed_beta != 0.0) {
      const auto it = std::min_element(sol.branches.begin(), sol.branches.end(), [&](const auto& x, const auto& y) {
        return std::fabs(x.beta - c.constructed_beta) < std::fabs(y.beta - c.constructed_beta);
      });
      w.note("constructed beta", std::fabs(it->beta - c.constructed_beta));
      EXPECT_NEAR(it->beta, c.constructed_beta, 1e-10) << c.name;
      if (c.name.rfind("many_turns", 0) == 0) {
        EXPECT_GE(it->turns, 50.0) << c.name;
      }
    }
  }
  EXPECT_GT(n_tension, 4);
  EXPECT_GT(n_compression, 4);
  EXPECT_GT(n_right, 4);
  EXPECT_GT(n_left, 4);
  EXPECT_GT(n_right_ode, 4);  // handedness confirmed by the sign of r' . (r'' x r''') on the integrated rod
  EXPECT_GT(n_left_ode, 4);
  EXPECT_GT(n_tau_cond, 10);  // torsion pinned to 1e-9 on the ODE for that many branches
  std::printf("[  info    ] %d branches: %d tension, %d compression, %d right-, %d left-handed (%d, %d checked "
              "on the ODE; torsion well conditioned on %d)\n", n_branches, n_tension, n_compression, n_right, n_left,
              n_right_ode, n_left_ode, n_tau_cond);
  w.print("EveryBranchMatchesCosseratIntegration");
}

TEST(HelixWrenchTable, PhysicsIdentities) {
  Worst w;
  for (const WrenchCase& c : wrenchTable()) {
    const Rod rod = rodOf(c.rod);
    const Solution sol = solveWrench(rod, c.force, c.torque);
    ASSERT_EQ(sol.status, Status::OK) << c.name;
    EXPECT_TRUE(sol.message.empty()) << c.name;
    EXPECT_TRUE(std::is_sorted(sol.branches.begin(), sol.branches.end(),
                               [](const auto& x, const auto& y) { return x.beta < y.beta; }))
        << c.name;
    int pos = 0, neg = 0;
    for (std::size_t i = 0; i < sol.branches.size(); ++i) {
      const HelixBranch& b = sol.branches[i];
      const std::string what = c.name + " branch " + std::to_string(i);
      checkIdentities(rod, b, c.force, c.torque, &w, what);
      w.note("residual", b.residual);
      EXPECT_LE(b.residual, 1e-12) << what;
      EXPECT_TRUE(allFinite(b)) << what;
      (b.beta > 0 ? pos : neg)++;
    }
    // physics.md §4: at least one branch with beta > 0 and one with beta < 0.
    EXPECT_GE(pos, 1) << c.name;
    EXPECT_GE(neg, 1) << c.name;
  }
  w.print("PhysicsIdentities");
}

// Completeness: an independent dense scan of h finds the same branches, to 1e-9 in beta.
TEST(HelixWrenchTable, BranchesMatchIndependentDenseScan) {
  Worst w;
  for (const WrenchCase& c : wrenchTable()) {
    const Rod rod = rodOf(c.rod);
    const Solution sol = solveWrench(rod, c.force, c.torque);
    const std::vector<double> ref = scanRoots(hOfWrench(rod, c.force, c.torque));
    ASSERT_EQ(sol.branches.size(), ref.size()) << c.name;
    for (std::size_t i = 0; i < ref.size(); ++i) {
      const double err = std::fabs(sol.branches[i].beta - ref[i]);
      w.note("|beta - beta_ref|", err);
      w.note("|beta - beta_ref| / |beta|", err / std::fabs(ref[i]));
      EXPECT_LE(err, 1e-9 * std::max(1.0, std::fabs(ref[i]))) << c.name << " branch " << i;
      EXPECT_LE(err, 1e-9 * std::fabs(ref[i])) << c.name << " branch " << i;
      // Away from folds (the scan cannot separate roots closer than its grid).
      EXPECT_GT(sol.branches[i].fold_measure, 1e-4) << c.name;
      EXPECT_EQ(sol.branches[i].root_type, RootType::SIMPLE) << c.name;
    }
  }
  w.print("BranchesMatchIndependentDenseScan");
}

// Many random wrenches: the solver's branch set equals the dense scan's (count and values) whenever the scan
// can resolve it (roots farther apart than a few grid cells), and every branch is an equilibrium.
TEST(HelixWrenchRandom, BranchSetMatchesScan) {
  Worst w;
  std::srand(12345);
  auto uni = [](double lo, double hi) { return lo + (hi - lo) * (std::rand() / (RAND_MAX + 1.0)); };
  int compared = 0, four = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const RodParameters p = rodParams(std::pow(10.0, uni(6, 11)), uni(-0.9, 0.5), std::pow(10.0, uni(-4, -2)),
                                      std::pow(10.0, uni(-2, 0.5)));
    const Rod rod = rodOf(p);
    const double A = rod.stiffness.A, L = p.length;
    // Loads around the natural scales F ~ A/L^2, M ~ A/L, over several decades.
    const double F = A / (L * L) * std::pow(10.0, uni(-3, 3));
    const Vec3 k = dir(uni(-1, 1), uni(-1, 1), uni(-1, 1));
    const Vec3 e = perpTo(k, Vec3(uni(-1, 1), uni(-1, 1), uni(-1, 1)));
    // Half of them around the Greenhill scale sqrt(A F), where four branches are common.
    const double Mpar = (trial % 2 ? A / L * std::pow(10.0, uni(-3, 3)) : std::sqrt(A * F) * std::pow(10.0, uni(0, 1.5))) *
                        (uni(0, 1) < 0.5 ? -1 : 1);
    const double Mperp = A / L * std::pow(10.0, uni(-3, 2));
    const Vec3 force = F * k, torque = Mpar * k + Mperp * e;
    const Solution sol = solveWrench(rod, force, torque);
    ASSERT_EQ(sol.status, Status::OK);
    const std::vector<double> ref = scanRoots(hOfWrench(rod, force, torque));
    double min_gap = 2 * kPi;
    for (std::size_t i = 0; i + 1 < ref.size(); ++i) min_gap = std::min(min_gap, ref[i + 1] - ref[i]);
    if (ref.size() > 1) min_gap = std::min(min_gap, ref.front() + 2 * kPi - ref.back());
    bool folded = false;
    for (const auto& b : sol.branches) folded = folded || b.fold_measure < 1e-3;
    if (min_gap < 0.01 || folded) continue;
    ++compared;
    if (ref.size() == 4) ++four;
    ASSERT_EQ(sol.branches.size(), ref.size()) << "trial " << trial;
    for (std::size_t i = 0; i < ref.size(); ++i) {
      const double err = std::fabs(sol.branches[i].beta - ref[i]);
      w.note("|beta - beta_ref| / |beta|", err / std::fabs(ref[i]));
      EXPECT_LE(err, 1e-9 * std::fabs(ref[i])) << "trial " << trial;
      w.note("residual", sol.branches[i].residual);
      EXPECT_LE(sol.branches[i].residual, 1e-12) << "trial " << trial;
    }
    if (trial % 10 == 0) {  // a sample of them through the ODE as well
      for (const auto& b : sol.branches) {
        const OdeErrors oe = odeCheck(rod, b, force, torque, std::max<std::size_t>(101, 20 * b.turns));
        noteOde(&w, oe);
        expectOde(oe, "trial " + std::to_string(trial) + " beta=" + std::to_string(b.beta) + " R=" +
                          std::to_string(b.radius) + " kappa=" + std::to_string(b.curvature) +
                          " tau=" + std::to_string(b.torsion) + " |M|/A=" + std::to_string(torque.norm() / A));
      }
    }
  }
  EXPECT_GT(compared, 150);
  EXPECT_GT(four, 20);
  std::printf("[  info    ] compared %d wrenches, %d with four branches\n", compared, four);
  w.print("BranchSetMatchesScan");
}

// =========================================================================================================
// Folds: two branches that nearly coincide. With ft = F R^2 / A, h = h' = 0 gives sin^2(b) cos(b) = ft and
// R M_par = (F R^2 cos b + A sin^2 b) / sin b (eliminate M_par between h = 0 and h' = 0).
struct Fold {
  double F, R, Mpar, beta;
};
Fold makeFold(const Rod& rod, double F, double ft, bool upper, int chi) {
  const double A = rod.stiffness.A;
  // c (1 - c^2) = ft has two roots in (0, 1), on either side of 1/sqrt(3).
  double lo = upper ? 1.0 / std::sqrt(3.0) : 0.0, hi = upper ? 1.0 : 1.0 / std::sqrt(3.0);
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    const double g = mid * (1 - mid * mid) - ft;
    if ((g > 0) == upper) lo = mid;
    else hi = mid;
  }
  const double c = 0.5 * (lo + hi);
  const double s = chi * std::sqrt((1 - c) * (1 + c));
  const double R = std::sqrt(ft * A / F);
  return Fold{F, R, (F * R * R * c + A * s * s) / (R * s), std::atan2(s, c)};
}

TEST(HelixFold, NearFoldBranchesFoundAndFlagged) {
  Worst w;
  const Rod rod = rodOf(kPaper);
  const Vec3 k = dir(1, 2, 3), e = perpTo(k, Vec3::UnitX());
  int cases = 0;
  for (double ft : {0.05, 0.2, 0.3, 0.38})
    for (bool upper : {false, true})
      for (int chi : {1, -1}) {
        const Fold fd = makeFold(rod, 20.0, ft, upper, chi);
        // Which side of the fold has two roots: h at the fold angle moves with M_par as -R sin(b) dM.
        for (double rel : {1e-5, 1e-8, 1e-13}) {
          for (double sgn : {1.0, -1.0}) {
            const double Mpar = fd.Mpar * (1 + sgn * rel);
            const Vec3 force = fd.F * k, torque = Mpar * k + fd.F * fd.R * e;
            const Solution sol = solveWrench(rod, force, torque);
            ASSERT_EQ(sol.status, Status::OK);
            ASSERT_LE(sol.branches.size(), 4u);
            const HFun h = hOfWrench(rod, force, torque);
            std::vector<const HelixBranch*> near;
            for (const auto& b : sol.branches)
              if (std::fabs(b.beta - fd.beta) < 0.05) near.push_back(&b);
            // Independent count: h at the fold angle vs its extremum.
            // h(beta_f) after the perturbation = -R sin(beta_f) dM_par (exactly 0 before), and the extremum of
            // h is at the fold, so two roots iff h(beta_f) has the sign opposite to h''(beta_f).
            const LD bf = fd.beta, dd = 1e-4L;
            const LD h2 = (h(bf + dd) - 2 * h(bf) + h(bf - dd)) / (dd * dd);
            const LD hf = -(LD)fd.R * std::sin(bf) * (Mpar - fd.Mpar) * fd.R / (LD)rod.stiffness.A;
            const bool two = (hf > 0) != (h2 > 0);
            ASSERT_EQ(near.size(), two ? 2u : 0u) << "ft=" << ft << " upper=" << upper << " chi=" << chi
                                                  << " rel=" << sgn * rel;
            for (const HelixBranch* b : near) {
              // Each is a genuine root of h (long double) and an equilibrium of the Cosserat equations.
              const double hv = std::fabs((double)h(b->beta));
              w.note("|h(beta)| near fold", hv);
              EXPECT_LE(hv, 1e-14);
              const OdeErrors oe = odeCheck(rod, *b, force, torque, 101);
              noteOde(&w, oe);
              expectOde(oe, "near fold");
              // fold_measure = |h'| normalised: tends to 0 like sqrt(rel).
              EXPECT_LT(b->fold_measure, 10 * std::sqrt(rel));
              if (rel >= 1e-5) {
                EXPECT_EQ(b->root_type, RootType::SIMPLE) << b->fold_measure;
              }
            }
            if (two) {
              EXPECT_LT(near[0]->beta, fd.beta);
              EXPECT_GT(near[1]->beta, fd.beta);
              // and the two are distinct shapes
              EXPECT_GT(std::fabs(near[0]->beta - near[1]->beta), 0.1 * std::sqrt(rel));
            }
            ++cases;
          }
        }
        // Exactly at the (rounded) fold: one or two branches at the fold angle, flagged, never three.
        const Vec3 force = fd.F * k, torque = fd.Mpar * k + fd.F * fd.R * e;
        const Solution sol = solveWrench(rod, force, torque);
        ASSERT_EQ(sol.status, Status::OK);
        EXPECT_LE(sol.branches.size(), 4u) << "ft=" << ft << " upper=" << upper << " chi=" << chi;
        int near = 0;
        for (const auto& b : sol.branches) {
          if (std::fabs(b.beta - fd.beta) > 1e-6) continue;
          ++near;
          w.note("fold: |beta - beta_fold|", std::fabs(b.beta - fd.beta));
          w.note("fold: fold_measure", b.fold_measure);
          EXPECT_TRUE(b.root_type == RootType::FOLD) << b.fold_measure;
          EXPECT_LT(b.fold_measure, 1e-6);
          EXPECT_TRUE(b.tension);  // folds with F > 0 have cos(beta) = ft / sin^2 > 0
        }
        EXPECT_GE(near, 1) << "ft=" << ft << " upper=" << upper << " chi=" << chi;
        EXPECT_LE(near, 2) << "ft=" << ft << " upper=" << upper << " chi=" << chi;
      }
  EXPECT_EQ(cases, 96);
  w.print("NearFoldBranchesFoundAndFlagged");
}

// Random folds in arbitrary directions: never more than 4 branches, never 3 near one fold, all roots of h.
TEST(HelixFold, RandomFoldsNeverSpuriousBranches) {
  std::srand(777);
  auto uni = [](double lo, double hi) { return lo + (hi - lo) * (std::rand() / (RAND_MAX + 1.0)); };
  Worst w;
  for (int trial = 0; trial < 3000; ++trial) {
    const RodParameters p = rodParams(std::pow(10.0, uni(6, 11)), 0.3, std::pow(10.0, uni(-4, -2)), 0.1);
    const Rod rod = rodOf(p);
    const Fold fd = makeFold(rod, std::pow(10.0, uni(-3, 3)), uni(0.001, 0.3849), uni(0, 1) < 0.5,
                             uni(0, 1) < 0.5 ? 1 : -1);
    const Vec3 k = dir(uni(-1, 1), uni(-1, 1), uni(-1, 1)), e = perpTo(k, dir(uni(-1, 1), uni(-1, 1), uni(-1, 1)));
    const Vec3 force = fd.F * k, torque = fd.Mpar * (1 + uni(-1e-13, 1e-13)) * k + fd.F * fd.R * e;
    const Solution sol = solveWrench(rod, force, torque);
    ASSERT_EQ(sol.status, Status::OK);
    ASSERT_GE(sol.branches.size(), 2u) << trial;
    ASSERT_LE(sol.branches.size(), 4u) << trial;
    int near = 0;
    for (const auto& b : sol.branches) near += std::fabs(b.beta - fd.beta) < 1e-4;
    EXPECT_LE(near, 2) << trial;
    const HFun h = hOfWrench(rod, force, torque);
    for (const auto& b : sol.branches) {
      const double hv = std::fabs((double)h(b.beta)) / (h.ft + 1 + std::fabs(h.mu));
      w.note("|h(beta)|", hv);
      EXPECT_LE(hv, 1e-14) << trial;
    }
  }
  w.print("RandomFoldsNeverSpuriousBranches");
}

// =========================================================================================================
// Greenhill (physics.md §4): for small R, tension branches near the straight rod exist iff M_par^2 >= 4 A F.
TEST(HelixGreenhill, TensionBranchesNearStraightIffSupercritical) {
  Worst w;
  for (const RodParameters& p : {kPaper, kSteel, kRubber}) {
    const Rod rod = rodOf(p);
    const double A = rod.stiffness.A, L = p.length;
    const double F = 10.0 * A / (L * L);
    const double Mc = std::sqrt(4.0 * A * F);
    const Vec3 k = dir(0.3, -0.4, 0.8), e = perpTo(k, Vec3::UnitY());
    for (double ratio : {0.2, 0.9, 0.99, 1.01, 1.1, 3.0})
      for (double sgn : {1.0, -1.0}) {
        const double Mpar = sgn * ratio * Mc;
        const double Mperp = 1e-6 * Mc;  // R = 1e-6 Mc / F: tiny
        const Solution sol = solveWrench(rod, F * k, Mpar * k + Mperp * e);
        ASSERT_EQ(sol.status, Status::OK);
        int near_tension = 0, compression = 0;
        for (const auto& b : sol.branches) {
          if (b.tension && b.theta < 1e-3) ++near_tension;
          if (!b.tension) {
            ++compression;
            EXPECT_GT(b.theta, kPi - 1e-3);  // all branches are near straight for small R
          }
          const OdeErrors oe = odeCheck(rod, b, F * k, Mpar * k + Mperp * e, 101);
          noteOde(&w, oe);
          expectOde(oe, "greenhill");
        }
        EXPECT_EQ(near_tension, ratio > 1 ? 2 : 0) << "ratio " << ratio * sgn;
        EXPECT_EQ(compression, 2) << "ratio " << ratio * sgn;
        EXPECT_EQ(sol.branches.size(), ratio > 1 ? 4u : 2u);
        // The two near-straight tension helices have opposite handedness... and the sense of psi follows M_par.
        for (const auto& b : sol.branches)
          if (b.tension) {
            EXPECT_EQ(b.chi, sgn > 0 ? 1 : -1);
          }
      }
  }
  w.print("TensionBranchesNearStraightIffSupercritical");
}

// =========================================================================================================
// Inverse problem B (physics.md §5).
TEST(HelixAxial, SolvesQAndRoundTripsThroughSolveWrench) {
  Worst w;
  struct AxialCase {
    RodParameters rod;
    double F, Mpar, M3;
  };
  const Rod paper = rodOf(kPaper);
  const double A = paper.stiffness.A;
  std::vector<AxialCase> cases = {
      {kPaper, 47.5, 9.5e-3, 5e-3},          // tension, M3/M_par in (0,1), F < M_par M3/A? no: compression
      {kPaper, 1e-4, 0.5, 0.2},              // 0 < F < M_par M3 / A: tension
      {kPaper, -3.0, 0.5, 0.2},              // compression F < 0
      {kPaper, -200.0, -0.3, 0.1},           // compression, mixed signs
      {kPaper, 0.0, 0.5, 0.2},               // F = 0: cos(theta) = M3 / M_par
      {kPaper, 0.0, -0.4, 0.1},              // F = 0, negative
      {kPaper, 5.0, 0.2, 0.2},               // M3 = M_par special case
      {kPaper, -5.0, 0.2, -0.2},             // M3 = -M_par special case
      {kPaper, 1.0, 0.0, 0.3},               // M_par = 0
      {kSteel, 0.3, 0.01, -0.004},
      {kRubber, -0.01, 1e-3, 4e-4},
      {kNylon, 1e-4, 3e-5, 2.5e-5},
      {kPaper, 0.5 * 0.5 * 1.0 / A, 0.5, 1.0},  // M3/M_par = 2: tension helix too (see report)
  };
  for (const AxialCase& c : cases) {
    const Rod rod = rodOf(c.rod);
    const double Ar = rod.stiffness.A, L = c.rod.length;
    const std::string what = "F=" + std::to_string(c.F) + " Mpar=" + std::to_string(c.Mpar) + " M3=" +
                             std::to_string(c.M3);
    const Solution sol = solveAxial(rod, c.F, c.Mpar, c.M3);
    ASSERT_EQ(sol.branches.size(), 1u) << what;
    const HelixBranch& b = sol.branches[0];
    ASSERT_TRUE(allFinite(b)) << what;
    ASSERT_GT(b.radius, 0.0) << what;
    EXPECT_EQ(b.status, c.F == 0.0 ? Status::PURE_COUPLE : Status::OK) << what;
    // Q(g) = 0.
    const double g = b.cos_beta;
    const double s2 = (1 - g) * (1 + g);
    const double q = c.F * Ar * s2 * s2 - (c.Mpar - c.M3 * g) * (c.M3 - c.Mpar * g);
    const double qs = std::fabs(c.F * Ar) * s2 * s2 + std::fabs(c.Mpar - c.M3 * g) * std::fabs(c.M3 - c.Mpar * g) +
                      (std::fabs(c.Mpar) + std::fabs(c.M3)) * (std::fabs(c.Mpar) + std::fabs(c.M3)) * 1e-3;
    w.note("Q(g)", std::fabs(q) / qs);
    EXPECT_LE(std::fabs(q) / qs, 1e-12) << what;
    // R and chi from §5; loads reported as given.
    const double lead = c.Mpar - c.M3 * g;
    EXPECT_NEAR(b.radius, Ar * std::pow(s2, 1.5) / std::fabs(lead), 1e-12 * b.radius) << what;
    EXPECT_EQ(b.chi, lead > 0 ? 1 : -1) << what;
    EXPECT_EQ(b.axial_force, c.F) << what;
    EXPECT_EQ(b.axial_moment, c.Mpar) << what;
    const double Ms = std::fabs(c.Mpar) + std::fabs(c.M3);
    w.note("M3 reported", std::fabs(b.twist_moment - c.M3) / Ms);
    EXPECT_NEAR(b.twist_moment, c.M3, 1e-11 * Ms) << what;
    EXPECT_NEAR(b.twist_rate * rod.stiffness.C, c.M3, 1e-11 * Ms) << what;
    if (c.F == 0.0) {
      EXPECT_NEAR(g, c.M3 / c.Mpar, 1e-14) << what;
      EXPECT_NEAR(b.radius, Ar * std::sqrt(s2) / std::fabs(c.Mpar), 1e-12 * b.radius) << what;  // §4, F = 0
    }
    // The wrench: axis +z, e_psi +x at the tip.
    Vec3 force, torque;
    branchWrench(b, &force, &torque);
    EXPECT_LE((force - c.F * Vec3::UnitZ()).norm(), 0.0) << what;
    EXPECT_NEAR(torque.z(), c.Mpar, 1e-15 * Ms) << what;
    EXPECT_NEAR(torque.y(), 0.0, 0.0) << what;
    EXPECT_NEAR(torque.dot(tangentOf(b)), c.M3, 1e-11 * Ms) << what;
    EXPECT_LE((b.e_psi_tip - Vec3::UnitX()).norm(), 0.0) << what;
    // Independent integration of the Cosserat equations with that wrench.
    const OdeErrors oe = odeCheck(rod, b, force, torque, std::max<std::size_t>(201, 20 * b.turns));
    noteOde(&w, oe);
    expectOde(oe, what);
    // solveWrench on that wrench contains the same helix (tip tangent, radius, tip position).
    if (c.F != 0.0) {
      const Solution sw = solveWrench(rod, force, torque);
      ASSERT_EQ(sw.status, Status::OK) << what;
      double best = 1e300;
      const HelixBranch* match = nullptr;
      for (const auto& x : sw.branches) {
        const double d = (tangentOf(x) - tangentOf(b)).norm();
        if (d < best) {
          best = d;
          match = &x;
        }
      }
      ASSERT_NE(match, nullptr);
      w.note("A vs B: tip tangent", best);
      w.note("A vs B: radius", std::fabs(match->radius - b.radius) / b.radius);
      w.note("A vs B: tip position/L", (match->tip_pose.position - b.tip_pose.position).norm() / L);
      EXPECT_LE(best, 1e-9) << what;
      EXPECT_NEAR(match->radius, b.radius, 1e-9 * b.radius) << what;
      EXPECT_LE((match->tip_pose.position - b.tip_pose.position).norm(), 1e-9 * L) << what;
      EXPECT_NEAR(match->twist_moment, c.M3, 1e-9 * Ms) << what;
      EXPECT_EQ(match->tension, b.tension) << what;
      EXPECT_EQ(match->handedness, b.handedness) << what;
      EXPECT_NEAR(match->energy, b.energy, 1e-9 * b.energy) << what;
    }
  }
  w.print("SolvesQAndRoundTripsThroughSolveWrench");
}

// Uniqueness (§5): one root of Q in (-1, 1), and theta increases strictly with F at fixed M_par, M3.
TEST(HelixAxial, ThetaMonotoneInForceAndRootUnique) {
  const Rod rod = rodOf(kPaper);
  const double A = rod.stiffness.A;
  for (const auto& mm : std::vector<std::pair<double, double>>{{0.5, 0.2}, {0.3, -0.1}, {-0.2, 0.6}, {0.1, 0.1}}) {
    const double Mpar = mm.first, M3 = mm.second;
    const double F0 = (std::fabs(Mpar) + std::fabs(M3)) * (std::fabs(Mpar) + std::fabs(M3)) / A;
    double prev = -1.0;
    for (int i = -300; i <= 300; ++i) {
      const double F = F0 * std::sinh(i / 30.0);  // spans +-1e4 F0 with fine steps near 0
      const Solution sol = solveAxial(rod, F, Mpar, M3);
      ASSERT_EQ(sol.branches.size(), 1u);
      const double theta = sol.branches[0].theta;
      if (sol.branches[0].status == Status::STRAIGHT) continue;  // M3 = M_par and F <= M^2/(4A): straight
      EXPECT_GT(theta, prev) << "F=" << F << " Mpar=" << Mpar << " M3=" << M3;
      prev = theta;
      // Independent: exactly one sign change of Q on a dense grid of g in (-1, 1).
      if (i % 25 == 0) {
        int changes = 0;
        auto Q = [&](double g) {
          const double s2 = (1 - g) * (1 + g);
          return F * A * s2 * s2 - (Mpar - M3 * g) * (M3 - Mpar * g);
        };
        double q0 = Q(-1 + 1e-9);
        for (int j = 1; j <= 20000; ++j) {
          const double q1 = Q(-1 + 1e-9 + (2 - 2e-9) * j / 20000.0);
          changes += (q0 < 0) != (q1 < 0);
          q0 = q1;
        }
        if (Mpar != M3) {
          EXPECT_EQ(changes, 1) << "F=" << F;
        }
      }
    }
  }
}

// =========================================================================================================
// Limits (physics.md §4, §8).
TEST(HelixLimits, PureCoupleAndStraight) {
  const Rod rod = rodOf(kPaper);
  const double L = kPaper.length;
  Worst w;
  // F = 0: pure couple, straight rod along +-M.
  const Vec3 M(0.3, -0.2, 0.5);
  Solution sol = solveWrench(rod, Vec3::Zero(), M);
  EXPECT_EQ(sol.status, Status::PURE_COUPLE);
  EXPECT_FALSE(sol.message.empty());
  ASSERT_EQ(sol.branches.size(), 2u);
  for (const auto& b : sol.branches) {
    EXPECT_TRUE(allFinite(b));
    EXPECT_EQ(b.status, Status::PURE_COUPLE);
    EXPECT_EQ(b.radius, 0.0);
    EXPECT_EQ(b.curvature, 0.0);
    EXPECT_EQ(b.turns, 0.0);
    EXPECT_EQ(b.pitch, 0.0);
    EXPECT_EQ(b.handedness, 0);
    EXPECT_NEAR(std::fabs(tangentOf(b).dot(M.normalized())), 1.0, 1e-15);
    EXPECT_LE((b.tip_pose.position - L * tangentOf(b)).norm(), 1e-15 * L);
    EXPECT_NEAR(std::fabs(b.twist_moment), M.norm(), 1e-15 * M.norm());
    const OdeErrors oe = odeCheck(rod, b, Vec3::Zero(), M, 51);
    noteOde(&w, oe);
    expectOde(oe, "pure couple");
  }
  // Torque parallel to force: straight, t = +-k.
  const Vec3 F(1.0, 2.0, -2.0);
  sol = solveWrench(rod, F, -0.7 * F);
  EXPECT_EQ(sol.status, Status::STRAIGHT);
  ASSERT_EQ(sol.branches.size(), 2u);
  int tension = 0;
  for (const auto& b : sol.branches) {
    EXPECT_TRUE(allFinite(b));
    EXPECT_EQ(b.status, Status::STRAIGHT);
    EXPECT_EQ(b.radius, 0.0);
    EXPECT_NEAR(std::fabs(tangentOf(b).dot(F.normalized())), 1.0, 1e-15);
    EXPECT_NEAR(b.twist_moment, -0.7 * F.norm() * b.cos_beta, 1e-15 * F.norm());
    EXPECT_LE((b.tip_pose.position - L * tangentOf(b)).norm(), 1e-15 * L);
    tension += b.tension;
    const OdeErrors oe = odeCheck(rod, b, F, -0.7 * F, 51);
    noteOde(&w, oe);
    expectOde(oe, "straight");
  }
  EXPECT_EQ(tension, 1);
  // Invalid input: NaN/Inf, zero load, bad rod.
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  for (const auto& fm : std::vector<std::pair<Vec3, Vec3>>{{Vec3(nan, 0, 1), Vec3(0, 1, 0)},
                                                         {Vec3(0, 0, 1), Vec3(0, inf, 0)},
                                                         {Vec3(-inf, 0, 1), Vec3(0, 1, 0)},
                                                         {Vec3(0, 0, 1), Vec3(nan, nan, nan)},
                                                         {Vec3::Zero(), Vec3::Zero()},
                                                         {Vec3(1e300, 1e300, 1e300), Vec3(0, 1, 0)}}) {
    sol = solveWrench(rod, fm.first, fm.second);
    EXPECT_EQ(sol.status, Status::INVALID_INPUT) << fm.first.transpose() << " / " << fm.second.transpose();
    EXPECT_FALSE(sol.message.empty());
    EXPECT_TRUE(sol.branches.empty());
  }
  EXPECT_NE(solveWrench(rod, Vec3(nan, 0, 1), Vec3(0, 1, 0)).message.find("force"), std::string::npos);
  EXPECT_NE(solveWrench(rod, Vec3(0, 0, 1), Vec3(0, inf, 0)).message.find("torque"), std::string::npos);
  EXPECT_NE(solveWrench(rod, Vec3::Zero(), Vec3::Zero()).message.find("zero"), std::string::npos);
  Rod bad = rod;
  bad.stiffness.A = 0.0;
  EXPECT_EQ(solveWrench(bad, Vec3(0, 0, 1), Vec3(0, 1, 0)).status, Status::INVALID_INPUT);
  bad = rod;
  bad.length = -1.0;
  EXPECT_EQ(solveWrench(bad, Vec3(0, 0, 1), Vec3(0, 1, 0)).status, Status::INVALID_INPUT);
  bad = rod;
  bad.stiffness.C = nan;
  EXPECT_EQ(solveWrench(bad, Vec3(0, 0, 1), Vec3(0, 1, 0)).status, Status::INVALID_INPUT);
  EXPECT_EQ(solveAxial(rod, nan, 1, 1).status, Status::INVALID_INPUT);
  EXPECT_EQ(solveAxial(rod, 1, inf, 1).status, Status::INVALID_INPUT);
  EXPECT_EQ(solveAxial(rod, 0, 0, 0).status, Status::INVALID_INPUT);
  EXPECT_FALSE(solveAxial(rod, 0, 0, 0).message.empty());
  w.print("PureCoupleAndStraight");
}

// F -> 0 at fixed M: the branches converge to the pure couple's straight rods along +-M, with no NaN/Inf.
TEST(HelixLimits, ForceToZeroConverges) {
  const Rod rod = rodOf(kPaper);
  const double L = kPaper.length;
  const Vec3 M(0.02, -0.05, 0.03), f = dir(1, 1, -0.5);
  const Solution pc = solveWrench(rod, Vec3::Zero(), M);
  ASSERT_EQ(pc.branches.size(), 2u);
  Worst w;
  for (const HelixBranch& limit : pc.branches) {
    const Vec3 t_lim = tangentOf(limit);
    const double theta_lim = std::atan2(t_lim.cross(f).norm(), t_lim.dot(f));  // angle to the force axis
    double prev_err = 1e300;
    HelixBranch prev;
    bool have_prev = false, saw_pure = false;
    for (int e = 1; e <= 17; ++e) {
      const double Fm = std::pow(10.0, -e);
      const Solution sol = solveWrench(rod, Fm * f, M);
      ASSERT_TRUE(sol.status == Status::OK || sol.status == Status::PURE_COUPLE) << Fm;
      ASSERT_EQ(sol.branches.size(), 2u) << Fm;
      for (const auto& b : sol.branches) {
        ASSERT_TRUE(allFinite(b)) << Fm;
        if (sol.status == Status::OK) {
          EXPECT_TRUE(std::isfinite(b.radius) && b.radius > 0) << Fm;
        }
      }
      // The continuation of the limit branch: nearest tip tangent (independent of the library's rule).
      int j = 0;
      if ((tangentOf(sol.branches[1]) - t_lim).norm() < (tangentOf(sol.branches[0]) - t_lim).norm()) j = 1;
      const HelixBranch& b = sol.branches[j];
      // While the axis k = F/|F| is fixed, selectBranch with the previous branch follows the same continuation.
      if (have_prev && sol.status == Status::OK) {
        EXPECT_EQ(selectBranch(sol, &prev), j) << Fm;
      }
      // Tip position, tangent and angle converge to the straight rod along +-M, like O(F).
      const double err = (b.tip_pose.position - limit.tip_pose.position).norm() / L + (tangentOf(b) - t_lim).norm();
      if (sol.status == Status::OK) {
        EXPECT_NEAR(b.theta, theta_lim, 10 * err + 1e-14) << Fm;
        EXPECT_LE(b.curvature, 10 * err / L + 1e-14 / L) << Fm;
      } else {
        saw_pure = true;
      }
      EXPECT_LE(err, 0.5 * prev_err + 1e-14) << Fm;
      prev_err = err;
      prev = b;
      have_prev = true;
      if (sol.status == Status::OK && e <= 4) {  // still a proper helix: an equilibrium
        const OdeErrors oe = odeCheck(rod, b, Fm * f, M, 51);
        expectOde(oe, "F->0");
      }
    }
    EXPECT_TRUE(saw_pure);
    w.note("F->0: final tip+tangent error", prev_err);
    EXPECT_LE(prev_err, 1e-14);
  }
  w.print("ForceToZeroConverges");
}

// |M_perp| -> 0 at fixed F, M_par: R -> 0, branches converge to the straight rods t = +-k.
TEST(HelixLimits, PerpendicularMomentToZeroConverges) {
  const Rod rod = rodOf(kPaper);
  const double A = rod.stiffness.A, L = kPaper.length;
  const double F = 30.0;
  const Vec3 k = dir(-1, 0.5, 0.2), e = perpTo(k, Vec3::UnitZ());
  Worst w;
  for (double Mpar : {0.5 * std::sqrt(4 * A * F), 2.0 * std::sqrt(4 * A * F), -2.0 * std::sqrt(4 * A * F)}) {
    std::size_t nb = 0;
    bool saw_straight = false;
    std::vector<double> prev_theta;
    for (int ex = 2; ex <= 20; ++ex) {
      const double Mp = std::pow(10.0, -ex);
      const Vec3 force = F * k, torque = Mpar * k + Mp * e;
      const Solution sol = solveWrench(rod, force, torque);
      ASSERT_TRUE(sol.status == Status::OK || sol.status == Status::STRAIGHT) << Mp;
      for (const auto& b : sol.branches) ASSERT_TRUE(allFinite(b)) << Mp;
      if (sol.status == Status::STRAIGHT) {
        saw_straight = true;
        continue;
      }
      EXPECT_FALSE(saw_straight) << "helix again after the straight limit, Mp=" << Mp;
      if (nb == 0) nb = sol.branches.size();
      EXPECT_EQ(sol.branches.size(), nb) << Mp;  // the branch set persists to the limit
      // |M_perp| of the actual double input, in long double (M_perp = M - (M.k) k cancels in double).
      Eigen::Matrix<LD, 3, 1> fl = force.cast<LD>(), ml = torque.cast<LD>();
      const Eigen::Matrix<LD, 3, 1> kl = fl / fl.norm();
      const LD Rl = (ml - ml.dot(kl) * kl).norm() / fl.norm();
      std::vector<double> theta;
      for (const auto& b : sol.branches) {
        const double R = static_cast<double>(Rl);
        w.note("R relative error x |M_perp|/|M|", std::fabs(b.radius - R) / R * Mp / torque.norm());
        EXPECT_NEAR(b.radius, R, 1e-14 * R + 4e-16 * torque.norm() / F) << Mp;
        // t -> +-k, tip -> +-L k, linearly in R.
        const double c = b.cos_beta > 0 ? 1.0 : -1.0;
        const double err = (b.tip_pose.position - c * L * k).norm() / L;
        EXPECT_LE(err, 1e4 * Mp / (F * L) + 1e-15) << Mp;
        EXPECT_LE(std::min(b.theta, kPi - b.theta), 1e4 * Mp / std::sqrt(A * F)) << Mp;
        theta.push_back(std::min(b.theta, kPi - b.theta));
        if (ex <= 6) {
          const OdeErrors oe = odeCheck(rod, b, force, torque, 51);
          expectOde(oe, "Mperp->0");
        }
      }
      if (Mp > 1e-13 * torque.norm() && prev_theta.size() == theta.size()) {
        for (std::size_t j = 0; j < theta.size(); ++j) EXPECT_LT(theta[j], 0.2 * prev_theta[j]) << Mp;
      }
      prev_theta = theta;
    }
    EXPECT_TRUE(saw_straight);
    EXPECT_EQ(nb, Mpar * Mpar > 4 * A * F ? 4u : 2u);
  }
  w.print("PerpendicularMomentToZeroConverges");
}

// =========================================================================================================
// selectBranch / branchDistance.
TEST(HelixSelect, RuleWithAndWithoutPrevious) {
  const Rod rod = rodOf(kPaper);
  const double A = rod.stiffness.A, C = rod.stiffness.C, L = kPaper.length;
  auto energy = [&](const HelixBranch& b) {  // independent: L/2 (A kappa^2 + M3^2/C) from (4)
    const double s = b.sin_beta, c = b.cos_beta, R = b.radius, F = b.axial_force;
    const double kap = s * s / R, M3 = b.axial_moment * c + F * R * s;
    return 0.5 * L * (A * kap * kap + M3 * M3 / C);
  };
  int with_tension = 0, without_tension = 0;
  for (const WrenchCase& c : wrenchTable()) {
    if (c.rod.length != kPaper.length || c.rod.diameter != kPaper.diameter) continue;
    const Solution sol = solveWrench(rod, c.force, c.torque);
    ASSERT_TRUE(sol.ok());
    int expect = -1;
    double be = 1e300;
    for (std::size_t i = 0; i < sol.branches.size(); ++i)
      if (sol.branches[i].tension && energy(sol.branches[i]) < be) be = energy(sol.branches[expect = i]);
    if (expect < 0) {
      ++without_tension;
      for (std::size_t i = 0; i < sol.branches.size(); ++i)
        if (energy(sol.branches[i]) < be) be = energy(sol.branches[expect = i]);
    } else {
      ++with_tension;
    }
    EXPECT_EQ(selectBranch(sol), expect) << c.name;
    // With a previous branch: the nearest in beta (for a slightly changed load, its own continuation).
    const Solution sol2 = solveWrench(rod, c.force * (1 + 1e-6), c.torque);
    ASSERT_EQ(sol2.branches.size(), sol.branches.size()) << c.name;
    for (std::size_t j = 0; j < sol.branches.size(); ++j) {
      int nearest = -1;
      double bd = 1e300;
      for (std::size_t i = 0; i < sol2.branches.size(); ++i) {
        const double d = std::fabs(std::remainder(sol2.branches[i].beta - sol.branches[j].beta, 2 * kPi));
        if (d < bd) bd = d, nearest = i;
      }
      EXPECT_EQ(selectBranch(sol2, &sol.branches[j]), nearest) << c.name;
      EXPECT_EQ(nearest, (int)j) << c.name;
    }
  }
  EXPECT_GE(with_tension, 2);
  EXPECT_GE(without_tension, 1);

  // Synthetic solutions: the rule alone.
  Solution s;
  EXPECT_EQ(selectBranch(s), -1);
  HelixBranch b;
  auto add = [&](double beta, bool tension, double e) {
    b.beta = beta;
    b.sin_beta = std::sin(beta);
    b.cos_beta = std::cos(beta);
    b.tension = tension;
    b.energy = e;
    b.tip_pose.orientation = Quat(Eigen::AngleAxisd(beta, Vec3::UnitZ()));
    s.branches.push_back(b);
  };
  add(-2.0, false, 1.0);
  add(-0.5, true, 5.0);
  add(0.4, true, 3.0);
  add(2.9, false, 0.5);
  EXPECT_EQ(selectBranch(s), 2);  // tension of lowest energy, although branch 3 has lower energy
  s.branches[1].tension = s.branches[2].tension = false;
  EXPECT_EQ(selectBranch(s), 3);  // no tension: lowest energy
  HelixBranch prev;
  prev.beta = -3.0;  // nearest in beta across the cut at +-pi: 2.9 (distance 0.383) beats -2.0 (1.0)
  prev.tip_pose.orientation = Quat(Eigen::AngleAxisd(-3.0, Vec3::UnitZ()));
  EXPECT_EQ(selectBranch(s, &prev), 3);
  prev.beta = -0.1;
  prev.tip_pose.orientation = Quat(Eigen::AngleAxisd(-0.1, Vec3::UnitZ()));
  EXPECT_EQ(selectBranch(s, &prev), 1);  // |0.4 + 0.1| = 0.5 > |-0.5 + 0.1| = 0.4 -> branch 1
  EXPECT_NEAR(branchDistance(s.branches[0], s.branches[0]), 0.0, 1e-15);
  EXPECT_NEAR(branchDistance(s.branches[0], s.branches[2]), branchDistance(s.branches[2], s.branches[0]), 1e-15);
}

// =========================================================================================================
// The reference integrator itself, against closed-form solutions that involve no helix code.
TEST(CosseratReference, ExactSolutions) {
  const Rod rod = rodOf(kPaper);
  const double A = rod.stiffness.A, C = rod.stiffness.C, L = kPaper.length;
  // (a) Pure bending couple M perpendicular to t: a circle of radius A / |M| (Euler's elastica, F = 0).
  {
    CosseratState st;
    st.m = Vec3(0, 0, 2.0);  // about z; t = x: bends in the x-y plane with curvature M/A
    st.D.col(0) = Vec3::UnitY();
    st.D.col(1) = Vec3::UnitZ();
    st.D.col(2) = Vec3::UnitX();
    const CosseratResult r = integrateCosserat(rod.stiffness, st, 0.0, L, 101);
    ASSERT_TRUE(r.ok) << r.message;
    const double kap = 2.0 / A;
    double worst = 0;
    for (std::size_t i = 0; i < r.s.size(); ++i) {
      const double s = r.s[i];
      const Vec3 exact(std::sin(kap * s) / kap, (1 - std::cos(kap * s)) / kap, 0.0);
      worst = std::max(worst, (r.states[i].r - exact).norm() / L);
    }
    std::printf("[  worst   ] reference circle: position/L %.3e\n", worst);
    EXPECT_LE(worst, 1e-12);
    EXPECT_NEAR(r.s.back(), L, 1e-15);
  }
  // (b) Twist only (m = M3 t): straight, the frame spins at u3 = M3 / C about t.
  {
    CosseratState st;
    st.m = Vec3(0, 0, 0.7);
    st.n = Vec3(0, 0, 5.0);
    const CosseratResult r = integrateCosserat(rod.stiffness, st, L, 0.0, 11);
    ASSERT_TRUE(r.ok);
    const double u3 = 0.7 / C, ang = u3 * (0.0 - L);
    EXPECT_LE((r.states.back().r + L * Vec3::UnitZ()).norm(), 1e-13 * L);  // from r(L) = 0 back to s = 0
    EXPECT_NEAR(r.states.back().D.col(0).dot(Vec3(std::cos(ang), std::sin(ang), 0)), 1.0, 1e-12);
  }
  // (c) Helix from first principles (no library helix code): r = (R cos(w s), R sin(w s), s cos th),
  // chi = +1; its wrench from (1)-(4) derived by hand, then integrate and compare the whole curve.
  {
    const double th = 0.7, R = 3e-3, w = std::sin(th) / R, F = 12.0;
    const double sT = std::sin(th), cT = std::cos(th);
    const double Mpar = (F * R * R * cT + A * sT * sT) / (R * sT);
    auto pos = [&](double s) { return Vec3(R * std::cos(w * s), R * std::sin(w * s), s * cT); };
    auto tan = [&](double s) { return Vec3(-sT * std::sin(w * s), sT * std::cos(w * s), cT); };
    CosseratState st;
    st.r = pos(0);
    st.D.col(2) = tan(0);
    st.D.col(0) = Vec3(-std::cos(0.0), -std::sin(0.0), 0);  // principal normal
    st.D.col(1) = st.D.col(2).cross(st.D.col(0));
    st.n = F * Vec3::UnitZ();
    st.m = Mpar * Vec3::UnitZ() + F * R * Vec3(-std::sin(0.0), std::cos(0.0), 0);  // F R e_psi
    const CosseratResult r = integrateCosserat(rod.stiffness, st, 0.0, L, 201);
    ASSERT_TRUE(r.ok);
    double worst = 0;
    for (std::size_t i = 0; i < r.s.size(); ++i) worst = std::max(worst, (r.states[i].r - pos(r.s[i])).norm() / L);
    std::printf("[  worst   ] reference hand-made helix: position/L %.3e\n", worst);
    EXPECT_LE(worst, 1e-11);
    // The same wrench through solveWrench (tip moment about the tip = m(L)): contains this helix.
    const CosseratState tip = r.states.back();
    const Solution sol = solveWrench(rod, tip.n, tip.m);
    ASSERT_TRUE(sol.ok());
    double best = 1e300;
    for (const auto& b : sol.branches) {
      double e = 0;
      for (std::size_t i = 0; i < r.s.size(); i += 10)
        e = std::max(e, (positionAt(b, r.s[i]) - (r.states[i].r - pos(0))).norm() / L);
      best = std::min(best, e);
    }
    std::printf("[  worst   ] hand-made helix vs solveWrench: position/L %.3e\n", best);
    EXPECT_LE(best, 1e-10);
  }
}

}  // namespace

// =========================================================================================================
// solveWrenchSelected (the node's path) is solveWrench + selectBranch, field for field, with the same status and
// message: over loads of every regime (helices of 2 and 4 branches, folds, near-straight, pure couples, straight
// rods, loads beyond double range, invalid input), without and with a previous branch.
namespace {

void expectSameBranch(const HelixBranch& a, const HelixBranch& b, const std::string& what) {
  const double fa[] = {a.beta, a.sin_beta, a.cos_beta, a.theta, a.radius, a.omega, a.twist_rate, a.axial_force,
                       a.axial_moment, a.twist_moment, a.curvature, a.torsion, a.pitch, a.turns, a.helix_angle,
                       a.fold_measure, a.a, a.l, a.m, a.p, a.energy, a.residual, a.length, a.condition};
  const double fb[] = {b.beta, b.sin_beta, b.cos_beta, b.theta, b.radius, b.omega, b.twist_rate, b.axial_force,
                       b.axial_moment, b.twist_moment, b.curvature, b.torsion, b.pitch, b.turns, b.helix_angle,
                       b.fold_measure, b.a, b.l, b.m, b.p, b.energy, b.residual, b.length, b.condition};
  for (std::size_t i = 0; i < sizeof fa / sizeof fa[0]; ++i) EXPECT_EQ(fa[i], fb[i]) << what << " field " << i;
  EXPECT_EQ(a.status, b.status) << what;
  EXPECT_EQ(a.chi, b.chi) << what;
  EXPECT_EQ(a.handedness, b.handedness) << what;
  EXPECT_EQ(a.tension, b.tension) << what;
  EXPECT_EQ(a.root_type, b.root_type) << what;
  ASSERT_EQ(a.roots.size(), b.roots.size()) << what;
  for (std::size_t i = 0; i < a.roots.size(); ++i) EXPECT_EQ(a.roots[i], b.roots[i]) << what;
  EXPECT_EQ(a.axis_point, b.axis_point) << what;
  EXPECT_EQ(a.axis_direction, b.axis_direction) << what;
  EXPECT_EQ(a.e_psi_tip, b.e_psi_tip) << what;
  EXPECT_EQ(a.e_rho_tip, b.e_rho_tip) << what;
  EXPECT_EQ(a.tip_pose.position, b.tip_pose.position) << what;
  EXPECT_EQ(a.base_pose.position, b.base_pose.position) << what;
  EXPECT_EQ(a.tip_pose.orientation.coeffs(), b.tip_pose.orientation.coeffs()) << what;
  EXPECT_EQ(a.base_pose.orientation.coeffs(), b.base_pose.orientation.coeffs()) << what;
}

/// One load through both paths; returns the selected index (or -1).
int expectSelectedMatches(const Rod& rod, const Vec3& force, const Vec3& torque, const HelixBranch* previous,
                          const std::string& what) {
  const Solution sol = solveWrench(rod, force, torque);
  const SelectedBranch sel = solveWrenchSelected(rod, force, torque, previous);
  const int idx = selectBranch(sol, previous);
  EXPECT_EQ(sel.status, sol.status) << what;
  EXPECT_EQ(sel.message, sol.message) << what;
  EXPECT_EQ(sel.branch_count, static_cast<int>(sol.branches.size())) << what;
  EXPECT_EQ(sel.index, idx) << what;
  EXPECT_EQ(sel.ok(), sol.ok()) << what;
  for (std::size_t i = 1; i < sol.branches.size(); ++i)
    if (sol.status == Status::OK) {
      EXPECT_LE(sol.branches[i - 1].beta, sol.branches[i].beta) << what << " (ascending beta)";
    }
  if (idx >= 0 && sel.ok()) expectSameBranch(sel.branch, sol.branches[idx], what);
  return idx;
}

}  // namespace

TEST(HelixSelected, SameAsSolveWrenchAndSelectBranchEverywhere) {
  std::srand(424242);
  auto uni = [](double lo, double hi) { return lo + (hi - lo) * (std::rand() / (RAND_MAX + 1.0)); };
  auto logu = [&](double lo, double hi) { return std::pow(10.0, uni(std::log10(lo), std::log10(hi))); };
  auto rdir = [&]() { return dir(uni(-1, 1), uni(-1, 1), uni(-1, 1)); };
  int with_prev = 0, four = 0, two = 0, straight = 0, couple = 0, invalid = 0, fold = 0;
  HelixBranch other;  // a branch of an unrelated load, as a far previous
  bool have_other = false;
  for (int trial = 0; trial < 6000; ++trial) {
    const RodParameters p = rodParams(logu(1e3, 1e12), uni(-0.9, 0.5), logu(1e-7, 0.1), logu(1e-4, 1e2));
    Rod rod = rodOf(p);
    const double A = rod.stiffness.A, L = p.length;
    Vec3 force = A / (L * L) * logu(1e-4, 1e4) * rdir();
    Vec3 torque = A / L * logu(1e-4, 1e4) * rdir();
    const int shape = trial % 12;
    if (shape == 0) torque = torque.norm() * force.normalized();                                 // straight
    if (shape == 1) force *= 1e-17;                                                              // pure couple
    if (shape == 2) torque = torque.norm() * (force.normalized() + 1e-12 * rdir()).normalized();  // near straight
    if (shape == 3) {  // near a fold: h = h' = 0 at beta_f, then F moved by 1e-e
      const double bf = uni(0.1, 1.4), s = std::sin(bf), c = std::cos(bf), R = L * logu(1e-3, 1e2);
      const double Ff = A * s * s * c / (R * R), Mpar = A * s * (1 + c * c) / R;
      const Vec3 k = rdir(), e = perpTo(k, rdir());
      const double F = Ff * (1 + (uni(0, 1) < 0.5 ? -1 : 1) * std::pow(10.0, -uni(1, 15)));
      force = F * k;
      torque = Mpar * k + F * R * e;
      ++fold;
    }
    if (shape == 4) force *= 1e300;       // beyond double range
    if (shape == 5 && trial % 24 == 5) {  // invalid input
      force.x() = std::numeric_limits<double>::quiet_NaN();
    } else if (shape == 5) {
      rod.stiffness.A = -1.0;
    }
    const std::string what = "trial " + std::to_string(trial);
    const Solution sol = solveWrench(rod, force, torque);
    if (sol.status == Status::INVALID_INPUT) ++invalid;
    if (sol.status == Status::STRAIGHT) ++straight;
    if (sol.status == Status::PURE_COUPLE) ++couple;
    if (sol.status == Status::OK && sol.branches.size() == 4) ++four;
    if (sol.status == Status::OK && sol.branches.size() == 2) ++two;
    expectSelectedMatches(rod, force, torque, nullptr, what + " default rule");
    if (!sol.ok()) continue;
    // A previous branch: each branch of a load 1e-3 away (continuation), and an unrelated one.
    const Solution near = solveWrench(rod, force * (1 + 1e-3), torque * (1 - 1e-3));
    for (const HelixBranch& b : near.branches) {
      expectSelectedMatches(rod, force, torque, &b, what + " previous beta " + std::to_string(b.beta));
      ++with_prev;
    }
    if (have_other) expectSelectedMatches(rod, force, torque, &other, what + " unrelated previous");
    other = sol.branches.back();
    have_other = true;
  }
  std::printf("[  info    ] 4-branch %d, 2-branch %d, straight %d, pure couple %d, invalid %d, fold %d; with a "
              "previous branch %d\n", four, two, straight, couple, invalid, fold, with_prev);
  EXPECT_GT(four, 300);
  EXPECT_GT(two, 500);
  EXPECT_GT(straight, 100);
  EXPECT_GT(couple, 100);
  EXPECT_GT(invalid, 500);
  EXPECT_GT(with_prev, 5000);
}
