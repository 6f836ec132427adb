// The multi-start of the shooting reference (multistart.h).
#include "helix_rod/reference/multistart.h"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <random>

namespace helix_rod::core {

namespace {

/// A random base wrench of the start distribution (scaled).
void drawStart(std::mt19937* g, const MultistartOptions& opt, Vec3* n, Vec3* m) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> nd(0.0, 1.0);
  auto dir = [&]() {
    Vec3 v(nd(*g), nd(*g), nd(*g));
    return Vec3(v / std::max(v.norm(), 1e-300));
  };
  const double a = u(*g), b = u(*g);
  *n = opt.force_box * a * a * a * dir();
  *m = opt.moment_box * b * b * dir();
}

/// (n, m0) turned about x so that m0.y = 0, m0.z >= 0 (symmetric targets).
void gauge(Vec3* n, Vec3* m) {
  const double ang = -std::atan2(-m->y(), m->z());
  const double c = std::cos(ang), s = std::sin(ang);
  for (Vec3* v : {n, m}) {
    const double y = v->y(), z = v->z();
    v->y() = c * y - s * z;
    v->z() = s * y + c * z;
  }
  m->y() = 0.0;
}

bool distinct(const std::vector<ShootingResult>& kept, const Vec3& n, const Vec3& m, double fs, double ms) {
  for (const ShootingResult& k : kept) {
    Eigen::Matrix<double, 6, 1> a, b;
    a << k.base_force * fs, k.base_moment * ms;
    b << n * fs, m * ms;
    const double sc = 1.0 + std::max(a.lpNorm<Eigen::Infinity>(), b.lpNorm<Eigen::Infinity>());
    if ((a - b).lpNorm<Eigen::Infinity>() <= 1e-6 * sc) return false;
  }
  return true;
}

template <class Solve>
MultistartResult run(const Rod& rod, const MultistartOptions& opt, Solve solve) {
  MultistartResult out;
  const double A = rod.stiffness.A, L = rod.length, fs = L * L / A, ms = L / A;
  std::mt19937 g(opt.seed);
  ShootingOptions search, polish;
  search.ode.abs_tol = search.ode.rel_tol = opt.search_tolerance;
  search.tolerance = 100.0 * opt.search_tolerance;
  polish.ode.abs_tol = polish.ode.rel_tol = opt.polish_tolerance;
  polish.tolerance = 1e-11;
  search.central_differences = polish.central_differences = true;  // stiff rods (shooting.h)
  for (int i = 0; i < opt.starts; ++i) {
    Vec3 n, m;
    drawStart(&g, opt, &n, &m);
    ShootingResult r = solve(n / fs, m / ms, search);
    out.integrations += r.integrations;
    if (!r.converged) continue;
    ShootingResult p = solve(r.base_force, r.base_moment, polish);
    out.integrations += p.integrations;
    if (!p.converged) continue;
    ++out.converged;
    if (opt.symmetric) gauge(&p.base_force, &p.base_moment);
    if (distinct(out.solutions, p.base_force, p.base_moment, fs, ms)) out.solutions.push_back(p);
  }
  return out;
}

}  // namespace

MultistartResult multistartClampedPose(const Rod& rod, const Pose& tip, const MultistartOptions& opt) {
  return run(rod, opt, [&](const Vec3& n, const Vec3& m, const ShootingOptions& so) {
    return shootClampedPose(rod, tip, n, m, so);
  });
}

MultistartResult multistartClampedWrench(const Rod& rod, const Vec3& force, const Vec3& torque,
                                         const MultistartOptions& opt) {
  return run(rod, opt, [&](const Vec3&, const Vec3& m, const ShootingOptions& so) {
    return shootClampedWrench(rod, force, torque, m, so);
  });
}

}  // namespace helix_rod::core
