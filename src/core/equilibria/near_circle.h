// Internal to the core (not installed): the tools for solutions beside a circle of solutions (a target near one
// invariant under rotations about the base tangent x), shared by the search (clamped_search.cpp: circle starts, flat
// arcs) and the continuation (clamped_solve.cpp: the corrector along a near-circle). There the residual's Jacobian
// has one singular value ~ the target's asymmetry (squared, for a held tip) below the others, along the turn about x:
// Newton's step along it rests on the Jacobian's least accurate direction, so the circle is followed on the
// residual's valley instead (valleyThrough), where one scalar g is what is left of the residual.
#pragma once

#include <Eigen/Core>
#include <Eigen/SVD>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "helix_rod/util.h"

namespace helix_rod::core {
namespace clamped_internal {

/// The scaled unknowns x (N = 6: (n L^2/A, m(0) L/A); N = 3: m(0) L/A) turned by angle @p a about x.
template <int N>
Eigen::Matrix<double, N, 1> turnedAboutX(Eigen::Matrix<double, N, 1> x, double a) {
  const double c = std::cos(a), s = std::sin(a);
  for (int off = 0; off + 2 < N; off += 3) {
    const double y = x[off + 1], z = x[off + 2];
    x[off + 1] = c * y - s * z;
    x[off + 2] = s * y + c * z;
  }
  return x;
}

/// One step of regula falsi (Illinois): the bracket [*a, *b] with values *ga, *gb of opposite signs after the value
/// gc at c inside it; the end kept twice in a row has its value halved (*side: the end replaced last, -1 a, +1 b).
inline void illinois(double c, double gc, double* a, double* b, double* ga, double* gb, int* side) {
  if ((gc > 0.0) == (*ga > 0.0)) {
    *a = c, *ga = gc;
    if (*side == -1) *gb *= 0.5;
    *side = -1;
  } else {
    *b = c, *gb = gc;
    if (*side == +1) *ga *= 0.5;
    *side = +1;
  }
}

/**
 * The valley of the residual beside a circle of solutions through @p x: two Gauss-Newton steps across the circle
 * (the SVD pseudo-inverse without its smallest singular direction, the circle's; forward differences) bring x onto
 * it. *y the point, *g the residual's component along the smallest left singular vector *u (signed as @p u_ref), *rn
 * the residual's |R|_inf there; false where the chart fails (@p residual(x, &R) false).
 */
template <int N, class Residual>
bool valleyThrough(Eigen::Matrix<double, N, 1> x, const Eigen::Matrix<double, N, 1>& u_ref, Residual& residual,
                   Eigen::Matrix<double, N, 1>* y, double* g, Eigen::Matrix<double, N, 1>* u, double* rn = nullptr) {
  using VecN = Eigen::Matrix<double, N, 1>;
  using MatN = Eigen::Matrix<double, N, N>;
  VecN R;
  MatN J;
  for (int it = 0; it < 3; ++it) {
    if (!residual(x, &R)) return false;
    for (int j = 0; j < N; ++j) {
      VecN xp = x, Rp;
      const double h = 1e-7 * std::max(1.0, std::fabs(x[j]));
      xp[j] += h;
      if (!residual(xp, &Rp)) return false;
      J.col(j) = (Rp - R) / h;
    }
    Eigen::JacobiSVD<MatN> svd(J, Eigen::ComputeFullU | Eigen::ComputeFullV);
    if (it == 2) {  // after two steps: the point, g and u
      *u = svd.matrixU().col(N - 1);
      if (u->dot(u_ref) < 0.0) *u = -*u;
      *g = u->dot(R);
      *y = x;
      if (rn) *rn = R.template lpNorm<Eigen::Infinity>();
      return true;
    }
    VecN c = svd.matrixU().transpose() * R;
    const auto& sv = svd.singularValues();
    for (int i = 0; i < N; ++i) c[i] = (i < N - 1 && sv[i] > 1e-12 * sv[0]) ? c[i] / sv[i] : 0.0;
    const VecN d = svd.matrixV() * c;
    const double dn = d.norm(), cap = 0.5 + 0.05 * x.norm();
    x -= (dn > cap ? cap / dn : 1.0) * d;
  }
  return false;
}

/**
 * Whether @p J (at the scaled unknowns @p x) is that of a point beside a circle of solutions: its reciprocal
 * condition below 1e-6 and its smallest right singular vector along the turn about x (|cos| > 0.99). *u then the
 * smallest left singular vector (valleyThrough's sign reference).
 */
template <int N>
bool besideACircle(const Eigen::Matrix<double, N, N>& J, const Eigen::Matrix<double, N, 1>& x,
                   Eigen::Matrix<double, N, 1>* u) {
  using VecN = Eigen::Matrix<double, N, 1>;
  Eigen::JacobiSVD<Eigen::Matrix<double, N, N>> svd(J, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  if (!(sv[0] > 0.0) || !(sv[N - 1] < 1e-6 * sv[0])) return false;
  const VecN w = (turnedAboutX<N>(x, 1e-6) - turnedAboutX<N>(x, -1e-6)) / 2e-6;  // the turn's direction
  if (!(w.norm() > 1e-9 * (1.0 + x.norm()))) return false;
  if (!(std::fabs(svd.matrixV().col(N - 1).dot(w.normalized())) > 0.99)) return false;
  *u = svd.matrixU().col(N - 1);
  return true;
}

/**
 * Solutions on the valley beside a circle, nearest in angle to @p x0 (a point beside the circle, e.g. a
 * continuation's predicted point): g along the turn of the valley's point through x0 about x (valleyThrough, sign
 * from @p u_ref) is bracketed at angles +-0.01 rad growing by 2 up to @p max_angle (the last one max_angle itself),
 * and the first bracket's root refined by regula falsi (Illinois, at most 16 valleys): the nearest root on either side
 * (the sides searched alternately). *n = 1 with the root in *root, 0 where none lies within max_angle; *y0 the
 * valley's point through x0 and *rn0 its |R|_inf; false where the chart fails there.
 */
template <int N, class Residual>
bool circleRoots(const Eigen::Matrix<double, N, 1>& x0, const Eigen::Matrix<double, N, 1>& u_ref,
                 Residual residual, double max_angle, Eigen::Matrix<double, N, 1>* root, int* n,
                 Eigen::Matrix<double, N, 1>* y0, double* rn0) {
  using VecN = Eigen::Matrix<double, N, 1>;
  VecN u;
  double g0;
  *n = 0;
  if (!valleyThrough<N>(x0, u_ref, residual, y0, &g0, &u, rn0)) return false;
  if (g0 == 0.0) {
    *root = *y0;
    *n = 1;
    return true;
  }
  double prev[2] = {0.0, 0.0}, gprev[2] = {g0, g0};
  for (double r = std::min(0.01, max_angle); r <= max_angle;
       r = r < max_angle ? std::min(2.0 * r, max_angle) : 2.0 * r) {
    for (int side = 0; side < 2; ++side) {
      const double t = side == 0 ? r : -r;
      VecN yt, ut;
      double gt;
      if (!valleyThrough<N>(turnedAboutX<N>(*y0, t), u, residual, &yt, &gt, &ut)) continue;
      if ((gt > 0.0) == (gprev[side] > 0.0) && gt != 0.0) {
        prev[side] = t, gprev[side] = gt;
        continue;
      }
      double a = prev[side], b = t, ga = gprev[side], gb = gt;
      VecN best = std::fabs(ga) < std::fabs(gb) && a == 0.0 ? *y0 : yt;
      int last = 0;
      for (int i = 0; i < 16 && ga != gb && std::fabs(b - a) > 1e-12; ++i) {
        const double c = (a * gb - b * ga) / (gb - ga);
        VecN yc, uc;
        double gc;
        if (!valleyThrough<N>(turnedAboutX<N>(*y0, c), u, residual, &yc, &gc, &uc)) break;
        best = yc;
        if (gc == 0.0) break;
        illinois(c, gc, &a, &b, &ga, &gb, &last);
      }
      *root = best;
      *n = 1;
      return true;
    }
    if (r >= max_angle) break;
  }
  return true;
}

/**
 * Starts beside a circle of solutions (a target near a symmetric one, whose circle passes through xc; the unknowns
 * turned about x by turnedAboutX). Newton meets a nearly singular Jacobian there (the circle is broken only by the target's
 * small asymmetry), so the circle is followed instead, on the valley of the residual (valleyThrough), where g is
 * what is left of the residual; g changes sign where the valley meets a solution. The valley is sampled at 36 turns
 * of xc; in each interval where g changes sign the angle is refined (regula falsi, Illinois, on the valley through
 * the interval's first point turned), and the point of the valley there is a start: on the solution to the
 * residual's accuracy, so Newton needs no step along the circle. (A chord of the samples instead misses the valley
 * by ~ r (1 - cos 5 deg) on a circle of radius r, and Newton from there meets the valley's curvature: at (0.5,
 * 1.9e-4, 0) L it lost the circle's stable members.) xc itself when it is on the axis (no circle). *gmax: the
 * largest |g| of the samples (how far the circle's breaking is resolved above the residual's floor).
 */
template <int N, class Residual>
std::vector<Eigen::Matrix<double, N, 1>> circleStarts(const Eigen::Matrix<double, N, 1>& xc, Residual residual,
                                                       double* gmax = nullptr) {
  using VecN = Eigen::Matrix<double, N, 1>;
  auto turn = [](const VecN& x, double a) { return turnedAboutX<N>(x, a); };
  std::vector<VecN> out;
  if ((turn(xc, 0.5 * kPi) - xc).norm() <= 1e-9 * (1.0 + xc.norm())) {
    out.push_back(xc);
    return out;
  }
  auto valley = [&](const VecN& x, const VecN& u_ref, VecN* y, double* g, VecN* u) {
    return valleyThrough<N>(x, u_ref, residual, y, g, u);
  };
  constexpr int K = 36;
  constexpr double kStep = 2.0 * kPi / K;
  std::array<VecN, K> y, u;
  std::array<double, K> g;
  std::array<bool, K> ok;
  VecN u_prev = VecN::Zero();
  if (gmax) *gmax = 0.0;
  for (int k = 0; k < K; ++k) {
    ok[k] = valley(turn(xc, kStep * k), u_prev, &y[k], &g[k], &u[k]);
    if (ok[k]) u_prev = u[k];
    if (ok[k] && gmax) *gmax = std::max(*gmax, std::fabs(g[k]));
  }
  for (int k = 0; k < K; ++k) {
    const int k1 = (k + 1) % K;
    if (!ok[k] || !ok[k1] || !(g[k] * g[k1] <= 0.0)) continue;
    // Regula falsi on the angle t from y[k] (g[k1] at t = kStep), at most 8 valleys.
    double ta = 0.0, tb = kStep, ga = g[k], gb = g[k1];
    VecN best = turn(y[k], ga == gb ? 0.5 * kStep : kStep * ga / (ga - gb));
    int side = 0;
    for (int i = 0; i < 8 && ga != gb; ++i) {
      const double t = (ta * gb - tb * ga) / (gb - ga);
      VecN ym, um;
      double gm;
      if (!valley(turn(y[k], t), u[k], &ym, &gm, &um)) break;
      best = ym;
      if (gm == 0.0 || std::fabs(tb - ta) < 1e-12) break;
      illinois(t, gm, &ta, &tb, &ga, &gb, &side);
    }
    out.push_back(best);
  }
  return out;
}

}  // namespace clamped_internal
}  // namespace helix_rod::core
