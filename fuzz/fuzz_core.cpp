// libFuzzer target for the ROS-free core's entry points (docs/stability.md, fuzz/README in scripts/run_fuzz.sh):
// solveWrench, solveAxial, selectBranch, branchWrench, positionAt, frameAt, sampleCenterline,
// adaptiveSampleCount, buildTube, prepareElliptic, evaluateAt and solveConstants.
//
// The first byte picks how the remaining bytes become numbers:
//   even: "physical" loads, log-uniform magnitudes over the documented range (|F| 1e-9..1e6 N, |M| 1e-12..1e3
//         N m, E 1e3..1e12 Pa, d 1e-8..0.1 m, up to 1e4 turns) with arbitrary directions, exact zeros and
//         exactly parallel / perpendicular force and torque now and then;
//   odd:  raw IEEE bit patterns (NaN, Inf, subnormals, 1e308, -0 ...), which must give INVALID_INPUT or a
//         finite answer.
// It aborts (a libFuzzer crash) on any NaN/Inf in any output, on a returned branch whose residual exceeds
// 1e-10, on an index out of range, and (physical mode) on a difference from the long-double reference
// (test/core/stability_reference.h) beyond max(1e-12, condition * eps).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "helix_rod/geometry/centerline.h"
#include "helix_rod/equilibria/elliptic.h"
#include "helix_rod/equilibria/helix.h"
#ifdef HELIX_FUZZ_REFERENCE
#include "../test/core/stability_reference.h"
#endif

using namespace helix_rod::core;

namespace {

struct Bytes {
  const uint8_t* p;
  size_t n;
  uint64_t u64() {
    uint64_t v = 0;
    const size_t k = n < 8 ? n : 8;
    std::memcpy(&v, p, k);
    p += k;
    n -= k;
    return v;
  }
  double raw() {
    const uint64_t v = u64();
    double d;
    std::memcpy(&d, &v, 8);
    return d;
  }
  double unit() { return static_cast<double>(u64() >> 11) * 0x1.0p-53; }  // [0, 1)
  double logUniform(double lo, double hi) { return lo * std::pow(hi / lo, unit()); }
  uint8_t byte() {
    if (n == 0) return 0;
    --n;
    return *p++;
  }
};

[[noreturn]] void fail(const char* what, double v) {
  std::fprintf(stderr, "fuzz_core: %s (%.17g)\n", what, v);
  std::abort();
}

void checkFinite(double x, const char* what) {
  if (!std::isfinite(x)) fail(what, x);
}
void checkFinite(const Vec3& v, const char* what) {
  for (int i = 0; i < 3; ++i) checkFinite(v[i], what);
}
void checkFinite(const Quat& q, const char* what) {
  checkFinite(q.w(), what);
  checkFinite(q.vec(), what);
}

void checkBranch(const HelixBranch& b) {
  for (double x : {b.beta, b.sin_beta, b.cos_beta, b.theta, b.radius, b.omega, b.twist_rate, b.axial_force,
                   b.axial_moment, b.twist_moment, b.curvature, b.torsion, b.pitch, b.turns, b.helix_angle,
                   b.fold_measure, b.a, b.l, b.m, b.p, b.energy, b.residual, b.length, b.condition})
    checkFinite(x, "branch scalar");
  for (double x : b.roots) checkFinite(x, "branch root");
  checkFinite(b.axis_point, "axis_point");
  checkFinite(b.axis_direction, "axis_direction");
  checkFinite(b.e_psi_tip, "e_psi_tip");
  checkFinite(b.e_rho_tip, "e_rho_tip");
  checkFinite(b.tip_pose.position, "tip position");
  checkFinite(b.tip_pose.orientation, "tip orientation");
  checkFinite(b.base_pose.orientation, "base orientation");
  if (!(b.residual <= 1e-10)) fail("residual above 1e-10", b.residual);
  if (!(b.condition >= 1.0)) fail("condition below 1", b.condition);
}

void checkSolution(const Solution& sol) {
  if (sol.status == Status::INVALID_INPUT || sol.status == Status::NO_EQUILIBRIUM) {
    if (sol.message.empty()) fail("error status without a message", 0);
    if (sol.status == Status::INVALID_INPUT && !sol.branches.empty()) fail("INVALID_INPUT with branches", 0);
  }
  checkFinite(sol.solve_time, "solve_time");
  for (const auto& b : sol.branches) checkBranch(b);
  const int i = selectBranch(sol);
  if (i < -1 || i >= static_cast<int>(sol.branches.size()) || (i < 0) != sol.branches.empty())
    fail("selectBranch index", i);
  if (!sol.branches.empty()) {
    const int j = selectBranch(sol, &sol.branches.back());
    if (j < 0 || j >= static_cast<int>(sol.branches.size())) fail("selectBranch(previous) index", j);
    checkFinite(branchDistance(sol.branches.front(), sol.branches.back()), "branchDistance");
  }
}

void exerciseBranch(const HelixBranch& b, Bytes* in) {
  Vec3 f, m;
  branchWrench(b, &f, &m);
  checkFinite(f, "branchWrench force");
  checkFinite(m, "branchWrench torque");
  const double s = b.length * in->unit();
  checkFinite(positionAt(b, s), "positionAt");
  if (!frameAt(b, s).allFinite()) fail("frameAt", 0);
  const std::size_t n = 2 + in->byte() % 9;
  const auto samples = sampleCenterline(b, n);
  for (const auto& c : samples) {
    checkFinite(c.position, "sample position");
    checkFinite(c.orientation, "sample orientation");
  }
  const double tol = std::pow(10.0, -12.0 + 12.0 * in->unit()) * b.length;
  const std::size_t cnt = adaptiveSampleCount(b, tol, 2, 64);
  if (cnt < 2 || cnt > 64) fail("adaptiveSampleCount out of range", static_cast<double>(cnt));
  std::vector<Vec3> v, nn;
  buildTube(samples, 1e-3 * b.length, 3 + in->byte() % 4, &v, &nn);
  for (const auto& x : v) checkFinite(x, "tube vertex");
  for (const auto& x : nn) checkFinite(x, "tube normal");
}

void exerciseElliptic(const Stiffness& st, const EllipticConstants& c, double L, Bytes* in) {
  if (std::getenv("HELIX_FUZZ_VERBOSE"))
    std::fprintf(stderr, "elliptic A=%.17g C=%.17g a=%.17g l=%.17g m=%.17g p=%.17g L=%.17g\n", st.A, st.C, c.a, c.l,
                 c.m, c.p, L);
  const EllipticCurve cv = prepareElliptic(st, c);
  for (double x : {cv.k2, cv.kp2, cv.lambda, cv.rho_max, cv.rho_min, cv.force, cv.axial_moment, cv.twist_moment,
                   cv.twist_rate, cv.g1, cv.g2, cv.g3})
    checkFinite(x, "elliptic curve scalar");
  if (!cv.ok) {
    if (cv.message.empty()) fail("elliptic failure without a message", 0);
    return;
  }
  const double s = L * (2.0 * in->unit() - 0.5);
  const EllipticPoint pt = evaluateAt(cv, s);
  checkFinite(pt.position, "elliptic position");
  checkFinite(pt.orientation, "elliptic orientation");
  checkFinite(pt.moment, "elliptic moment");
  for (double x : {pt.cos_theta, pt.sin_theta, pt.theta, pt.dcos_theta, pt.rho, pt.psi, pt.zeta, pt.phi, pt.spin})
    checkFinite(x, "elliptic point scalar");
  const EllipticConfiguration conf = solveConstants(st, L, c, 3);
  if (conf.ok) {
    checkFinite(conf.residual, "elliptic residual");
    for (const auto& x : conf.position) checkFinite(x, "elliptic sample");
    checkFinite(conf.tip_torque, "elliptic tip torque");
  }
}

Vec3 direction(Bytes* in) {
  // Uniform on the sphere, or an axis, or a special relative direction chosen by the caller.
  const double z = 2.0 * in->unit() - 1.0, ph = 2.0 * M_PI * in->unit();
  const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
  return Vec3(r * std::cos(ph), r * std::sin(ph), z);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 2) return 0;
  Bytes in{data, size};
  const uint8_t mode = in.byte();
  Rod rod;
  Vec3 F, M;
  double Fa, Mpar, M3;
  if (mode & 1) {
    rod.stiffness.A = in.raw();
    rod.stiffness.C = in.raw();
    rod.length = in.raw();
    F = Vec3(in.raw(), in.raw(), in.raw());
    M = Vec3(in.raw(), in.raw(), in.raw());
    Fa = in.raw();
    Mpar = in.raw();
    M3 = in.raw();
  } else {
    const double E = in.logUniform(1e3, 1e12), d = in.logUniform(1e-8, 0.1);
    const double nu = -0.99 + 1.49 * in.unit();
    const double I = M_PI * std::pow(d, 4) / 64.0;
    rod.stiffness.A = E * I;
    rod.stiffness.C = rod.stiffness.A / (1.0 + nu);
    const double Fm = in.logUniform(1e-9, 1e6), Mm = in.logUniform(1e-12, 1e3);
    const uint8_t shape = in.byte();
    F = Fm * direction(&in);
    Vec3 md = direction(&in);
    switch (shape % 8) {
      case 0: md = F.normalized(); break;                                             // straight twisted
      case 1: md = (md - md.dot(F.normalized()) * F.normalized()).normalized(); break;  // M perpendicular to F
      case 2: F.setZero(); break;                                                       // pure couple
      case 3: md = (F.normalized() + std::pow(10.0, -16 * in.unit()) * md).normalized(); break;  // nearly parallel
      default: break;
    }
    M = Mm * md;
    if (shape & 8) M.setZero();
    // Length: up to 1e4 turns of the pure-couple helix scale A/|M|, or of the load scale sqrt(A/F).
    const double scale = std::min(rod.stiffness.A / std::max(Mm, 1e-300), std::sqrt(rod.stiffness.A / Fm));
    rod.length = scale * in.logUniform(1e-6, 6.3e4);
    Fa = (in.byte() & 1 ? -1.0 : 1.0) * in.logUniform(1e-9, 1e6);
    Mpar = (in.byte() & 1 ? -1.0 : 1.0) * in.logUniform(1e-12, 1e3);
    M3 = (in.byte() & 1 ? -1.0 : 1.0) * in.logUniform(1e-12, 1e3);
    if (shape & 16) M3 = Mpar;
    if (shape & 32) M3 = -Mpar;
  }

  static const bool verbose = std::getenv("HELIX_FUZZ_VERBOSE") != nullptr;
  if (verbose) {
    std::fprintf(stderr, "A=%.17g C=%.17g L=%.17g\nF=(%.17g, %.17g, %.17g)\nM=(%.17g, %.17g, %.17g)\n"
                 "axial F=%.17g M_par=%.17g M3=%.17g\n", rod.stiffness.A, rod.stiffness.C, rod.length, F.x(), F.y(),
                 F.z(), M.x(), M.y(), M.z(), Fa, Mpar, M3);
  }
  const Solution sw = solveWrench(rod, F, M);
  if (verbose) {
    std::fprintf(stderr, "wrench: %s, %zu branches\n", toString(sw.status), sw.branches.size());
    for (const auto& b : sw.branches)
      std::fprintf(stderr, "  beta=%.17g R=%.17g res=%.3g cond=%.3g fold=%.3g\n", b.beta, b.radius, b.residual,
                   b.condition, b.fold_measure);
  }
  checkSolution(sw);
  const Solution sa = solveAxial(rod, Fa, Mpar, M3);
  if (verbose) {
    std::fprintf(stderr, "axial: %s\n", toString(sa.status));
    for (const auto& b : sa.branches)
      std::fprintf(stderr, "  beta=%.17g R=%.17g res=%.3g cond=%.3g\n", b.beta, b.radius, b.residual, b.condition);
  }
  checkSolution(sa);
#ifdef HELIX_FUZZ_REFERENCE
  if (!(mode & 1)) {
    const double eps = std::numeric_limits<double>::epsilon();
    if (sw.status != Status::INVALID_INPUT) {
      const stability::Comparison c = stability::compareWrench(rod, F, M, sw);
      if (verbose)
        std::fprintf(stderr, "wrench vs long double: sin %.3g cos %.3g R %.3g u3 %.3g tip %.3g\n", c.d_sin, c.d_cos,
                     c.d_R, c.d_u3, c.d_tip);
      if (!c.same_count) fail("branch count differs from the long-double reference", sw.branches.size());
      if (!(c.excess <= 1.0)) fail("difference from long double beyond max(1e-12, condition eps)", c.worst);
    }
    if (sa.status != Status::INVALID_INPUT) {
      const stability::Comparison c = stability::compareAxial(rod, Fa, Mpar, M3, sa);
      if (verbose)
        std::fprintf(stderr, "axial vs long double: sin %.3g cos %.3g R %.3g u3 %.3g tip %.3g\n", c.d_sin, c.d_cos,
                     c.d_R, c.d_u3, c.d_tip);
      if (!(c.excess <= 1.0)) fail("axial: difference from long double beyond max(1e-12, condition eps)", c.worst);
    }
    (void)eps;
  }
#endif
  for (const auto& b : sw.branches) exerciseBranch(b, &in);
  for (const auto& b : sa.branches) exerciseBranch(b, &in);
  // Elliptic: the helix's own constants, and constants perturbed off the helix (k small) or raw.
  if (!sw.branches.empty()) {
    const HelixBranch& b = sw.branches[in.byte() % sw.branches.size()];
    EllipticConstants c = constantsOf(b);
    const double da = std::pow(10.0, -16.0 + 16.0 * in.unit());
    c.a += da * (std::fabs(c.a) + std::fabs(c.p) + c.l * c.l + c.m * c.m);
    exerciseElliptic(rod.stiffness, c, rod.length, &in);
  }
  if (mode & 2) {
    EllipticConstants c{in.raw(), in.raw(), in.raw(), in.raw()};
    exerciseElliptic(rod.stiffness, c, rod.length, &in);
  }
  return 0;
}
