#include "helix_rod/reference/cosserat.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>

#include <algorithm>
#include <cmath>

namespace helix_rod::core {

namespace {

// The state is integrated in scaled variables so one tolerance fits every rod:
// lengths by L0, forces by N0, moments by N0 L0 (stiffness by N0 L0^2).
struct Params {
  double A, C;  // scaled
  std::size_t evals = 0;
};

int rhs(double /*s*/, const double y[], double dydt[], void* vp) {
  Params* p = static_cast<Params*>(vp);
  ++p->evals;
  Eigen::Map<const Eigen::Matrix3d> D(y + 3);
  const Vec3 d3 = D.col(2);
  const Vec3 n(y[12], y[13], y[14]);
  const Vec3 m(y[15], y[16], y[17]);
  const double m3 = m.dot(d3);
  const Vec3 u = (m - m3 * d3) / p->A + (m3 / p->C) * d3;
  dydt[0] = d3.x();
  dydt[1] = d3.y();
  dydt[2] = d3.z();
  Eigen::Map<Eigen::Matrix3d> dD(dydt + 3);
  for (int i = 0; i < 3; ++i) dD.col(i) = u.cross(D.col(i));
  dydt[12] = dydt[13] = dydt[14] = 0.0;
  const Vec3 dm = -d3.cross(n);
  dydt[15] = dm.x();
  dydt[16] = dm.y();
  dydt[17] = dm.z();
  return GSL_SUCCESS;
}

void pack(const CosseratState& st, double L0, double N0, double y[18]) {
  for (int i = 0; i < 3; ++i) y[i] = st.r[i] / L0;
  Eigen::Map<Eigen::Matrix3d>(y + 3) = st.D;
  for (int i = 0; i < 3; ++i) y[12 + i] = st.n[i] / N0;
  for (int i = 0; i < 3; ++i) y[15 + i] = st.m[i] / (N0 * L0);
}

CosseratState unpack(const double y[18], double L0, double N0) {
  CosseratState st;
  for (int i = 0; i < 3; ++i) st.r[i] = y[i] * L0;
  st.D = Eigen::Map<const Eigen::Matrix3d>(y + 3);
  for (int i = 0; i < 3; ++i) st.n[i] = y[12 + i] * N0;
  for (int i = 0; i < 3; ++i) st.m[i] = y[15 + i] * (N0 * L0);
  return st;
}

void rk4Step(double s, double h, double y[18], Params* p) {
  double k1[18], k2[18], k3[18], k4[18], t[18];
  rhs(s, y, k1, p);
  for (int i = 0; i < 18; ++i) t[i] = y[i] + 0.5 * h * k1[i];
  rhs(s + 0.5 * h, t, k2, p);
  for (int i = 0; i < 18; ++i) t[i] = y[i] + 0.5 * h * k2[i];
  rhs(s + 0.5 * h, t, k3, p);
  for (int i = 0; i < 18; ++i) t[i] = y[i] + h * k3[i];
  rhs(s + h, t, k4, p);
  for (int i = 0; i < 18; ++i) y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

}  // namespace

CosseratResult integrateCosserat(const Stiffness& k, const CosseratState& start, double s0, double s1,
                                 std::size_t n_out, const CosseratOptions& opt) {
  CosseratResult res;
  n_out = std::max<std::size_t>(n_out, 2);
  const double span = s1 - s0;
  if (!(std::isfinite(span) && span != 0.0 && k.A > 0.0 && k.C > 0.0)) {
    res.message = "invalid span or stiffness";
    return res;
  }
  const double L0 = std::fabs(span);
  const double N0 = k.A / (L0 * L0);
  Params p{k.A / (N0 * L0 * L0), k.C / (N0 * L0 * L0)};
  double y[18];
  pack(start, L0, N0, y);
  res.s.reserve(n_out);
  res.states.reserve(n_out);
  res.s.push_back(s0);
  res.states.push_back(start);
  // Integrate in scaled arc length x = (s - s0) / L0 * sign, from 0 to 1 (scaled lengths, so dr/dx = d3).
  const double dir = span > 0.0 ? 1.0 : -1.0;
  gsl_odeiv2_system sys{rhs, nullptr, 18, &p};
  gsl_odeiv2_driver* drv = nullptr;
  if (opt.stepper != Stepper::RK4) {
    const gsl_odeiv2_step_type* T = opt.stepper == Stepper::RK8PD ? gsl_odeiv2_step_rk8pd : gsl_odeiv2_step_rkf45;
    drv = gsl_odeiv2_driver_alloc_y_new(&sys, T, dir * 1e-3, opt.abs_tol, opt.rel_tol);
    gsl_odeiv2_driver_set_nmax(drv, 0);
  }
  const std::size_t per = opt.stepper == Stepper::RK4
                              ? std::max<std::size_t>(1, (opt.fixed_steps + n_out - 2) / (n_out - 1))
                              : 0;
  double x = 0.0;
  res.ok = true;
  for (std::size_t i = 1; i < n_out; ++i) {
    const double xi = dir * static_cast<double>(i) / static_cast<double>(n_out - 1);
    if (drv) {
      const int st = gsl_odeiv2_driver_apply(drv, &x, xi, y);
      if (st != GSL_SUCCESS) {
        res.ok = false;
        res.message = std::string("gsl_odeiv2_driver_apply: ") + gsl_strerror(st);
        break;
      }
    } else {
      const double h = (xi - x) / static_cast<double>(per);
      for (std::size_t j = 0; j < per; ++j) rk4Step(x + j * h, h, y, &p);
      x = xi;
    }
    res.s.push_back(s0 + span * static_cast<double>(i) / static_cast<double>(n_out - 1));
    res.states.push_back(unpack(y, L0, N0));
  }
  if (drv) gsl_odeiv2_driver_free(drv);
  res.evaluations = p.evals;
  return res;
}

CosseratState tipState(const HelixBranch& b) {
  CosseratState st;
  st.r = b.tip_pose.position;
  const Eigen::Matrix3d F = b.tip_pose.orientation.toRotationMatrix();  // x = tangent
  // Material frame with d3 = tangent: d1 = normal, d2 = binormal, d3 = tangent (right-handed).
  st.D.col(0) = F.col(1);
  st.D.col(1) = F.col(2);
  st.D.col(2) = F.col(0);
  branchWrench(b, &st.n, &st.m);
  return st;
}

}  // namespace helix_rod::core
