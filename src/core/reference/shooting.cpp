// Shooting over the Cosserat ODE with Levenberg-Marquardt (shooting.h).
#include "helix_rod/reference/shooting.h"

#include <Eigen/Dense>

#include <cmath>
#include <functional>

namespace helix_rod::core {

namespace {

template <int N>
using VecN = Eigen::Matrix<double, N, 1>;
template <int N>
using MatN = Eigen::Matrix<double, N, N>;

/// Rotation vector of the rotation from frame a to frame b (directors as columns) [rad].
Vec3 rotationBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  Eigen::Matrix3d R = a.transpose() * b;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  R = svd.matrixU() * svd.matrixV().transpose();
  Quat q(R);
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const double s = q.vec().norm();
  return s == 0.0 ? Vec3::Zero() : Vec3((2.0 * std::atan2(s, q.w()) / s) * q.vec());
}

/// Generic LM over N scaled unknowns; f(x, R, tip) integrates once.
template <int N>
ShootingResult solve(const std::function<bool(const VecN<N>&, VecN<N>*, CosseratState*, long*)>& f, VecN<N> x,
                     const ShootingOptions& opt, const std::function<void(const VecN<N>&, ShootingResult*)>& unscale) {
  ShootingResult out;
  VecN<N> R;
  CosseratState tip;
  long evals = 0;
  auto eval = [&](const VecN<N>& y, VecN<N>* r, CosseratState* t) {
    ++out.integrations;
    return f(y, r, t, &evals);
  };
  if (!eval(x, &R, &tip)) {
    out.message = "integration failed at the initial guess";
    out.evaluations = evals;
    return out;
  }
  double rn = R.template lpNorm<Eigen::Infinity>();
  double mu = 1e-3;
  for (int it = 0; it < opt.max_iterations && !(rn <= opt.tolerance); ++it) {
    MatN<N> J;
    bool jok = true;
    for (int j = 0; j < N && jok; ++j) {
      VecN<N> xp = x, xm = x;
      const double h = 1e-7 * std::max(1.0, std::fabs(x[j]));
      xp[j] += h;
      VecN<N> Rp, Rm = R;
      CosseratState tp;
      jok = eval(xp, &Rp, &tp);
      if (jok && opt.central_differences) {
        xm[j] -= h;
        jok = eval(xm, &Rm, &tp);
      }
      J.col(j) = (Rp - Rm) / (xp[j] - xm[j]);
    }
    if (!jok || !J.allFinite()) {
      out.message = "integration failed while differencing";
      break;
    }
    ++out.iterations;
    bool improved = false;
    for (int tries = 0; tries < 12 && !improved; ++tries) {
      VecN<N> d;
      if (opt.levenberg_marquardt) {
        MatN<N> H = J.transpose() * J;
        for (int i = 0; i < N; ++i) H(i, i) += mu * std::max(H(i, i), 1e-12);
        d = -H.ldlt().solve(J.transpose() * R);
      } else {
        d = -J.fullPivLu().solve(R) * std::pow(0.5, tries);
      }
      if (!d.allFinite()) break;
      const VecN<N> xn = x + d;
      VecN<N> Rn;
      CosseratState tn;
      if (eval(xn, &Rn, &tn) && Rn.template lpNorm<Eigen::Infinity>() < rn) {
        x = xn;
        R = Rn;
        tip = tn;
        rn = Rn.template lpNorm<Eigen::Infinity>();
        mu = std::max(1e-12, mu / 5.0);
        improved = true;
      } else {
        mu *= 8.0;
      }
    }
    if (!improved) {
      out.message = "no decrease of the residual (a local minimum of |R| or a singular Jacobian)";
      break;
    }
  }
  out.converged = rn <= opt.tolerance;
  if (!out.converged && out.message.empty()) out.message = "iteration limit reached";
  out.residual = rn;
  out.tip = tip;
  out.evaluations = evals;
  unscale(x, &out);
  return out;
}

}  // namespace

CosseratState clampBaseState(const Vec3& n, const Vec3& m0) {
  CosseratState st;
  st.D.col(0) = Vec3::UnitY();
  st.D.col(1) = Vec3::UnitZ();
  st.D.col(2) = Vec3::UnitX();
  st.n = n;
  st.m = m0;
  return st;
}

ShootingResult shootClampedWrench(const Rod& rod, const Vec3& F, const Vec3& M, const Vec3& m0_guess,
                                  const ShootingOptions& opt) {
  const double A = rod.stiffness.A, L = rod.length;
  if (!rodError(rod).empty() || !F.allFinite() || !M.allFinite() || !m0_guess.allFinite()) {
    ShootingResult r;
    r.message = "invalid input";
    return r;
  }
  auto f = [&](const VecN<3>& x, VecN<3>* R, CosseratState* tip, long* evals) {
    const CosseratResult co = integrateCosserat(rod.stiffness, clampBaseState(F, x * (A / L)), 0.0, L, 2, opt.ode);
    *evals += static_cast<long>(co.evaluations);
    if (!co.ok) return false;
    *tip = co.states.back();
    *R = (tip->m - M) * (L / A);
    return R->allFinite();
  };
  auto unscale = [&](const VecN<3>& x, ShootingResult* out) {
    out->base_force = F;
    out->base_moment = x * (A / L);
  };
  return solve<3>(f, m0_guess * (L / A), opt, unscale);
}

ShootingResult shootClampedPose(const Rod& rod, const Pose& tip, const Vec3& n_guess, const Vec3& m0_guess,
                                const ShootingOptions& opt) {
  const double A = rod.stiffness.A, L = rod.length;
  if (!rodError(rod).empty() || !tip.position.allFinite() || !tip.orientation.coeffs().allFinite() ||
      !n_guess.allFinite() || !m0_guess.allFinite()) {
    ShootingResult r;
    r.message = "invalid input";
    return r;
  }
  const Eigen::Matrix3d Q = tip.orientation.normalized().toRotationMatrix();
  Eigen::Matrix3d Dt;
  Dt << Q.col(1), Q.col(2), Q.col(0);
  auto f = [&](const VecN<6>& x, VecN<6>* R, CosseratState* st, long* evals) {
    const Vec3 n = x.head<3>() * (A / (L * L)), m0 = x.tail<3>() * (A / L);
    const CosseratResult co = integrateCosserat(rod.stiffness, clampBaseState(n, m0), 0.0, L, 2, opt.ode);
    *evals += static_cast<long>(co.evaluations);
    if (!co.ok) return false;
    *st = co.states.back();
    R->head<3>() = (st->r - tip.position) / L;
    R->tail<3>() = rotationBetween(Dt, st->D);
    return R->allFinite();
  };
  auto unscale = [&](const VecN<6>& x, ShootingResult* out) {
    out->base_force = x.head<3>() * (A / (L * L));
    out->base_moment = x.tail<3>() * (A / L);
  };
  VecN<6> x0;
  x0 << n_guess * (L * L / A), m0_guess * (L / A);
  return solve<6>(f, x0, opt, unscale);
}

}  // namespace helix_rod::core
