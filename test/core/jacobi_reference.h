// The reference for the chart's derivative (ClampedJacobian): the Jacobi (linearised Kirchhoff) equations integrated
// by GSL rk8pd along the chart's exact state, independently of the dual-number derivative. Test use, header-only.
//   dr' = dphi x d3,  dphi' = K^-1 (dm + m x dphi),  dn' = 0,  dm' = dn x d3 + n x (dphi x d3),
//   K^-1 x = x/A + (1/C - 1/A)(d3 . x) d3,
// six columns from (dr, dphi) = 0, (dn, dm(0)) = the unit vectors at s = 0 (Bretl & McCarthy's J(s)).
#pragma once

#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>

#include <Eigen/Core>

#include <cmath>
#include <vector>

#include "helix_rod/equilibria/clamped.h"

namespace helix_rod::core {
namespace testing {

struct JacobiOde {
  const ClampedRod* c;
  double L, A, cr;  // scaled variables: length L, force A/L^2, moment A/L; cr = C/A
};

inline int jacobiRhs(double x, const double y[], double f[], void* vp) {
  const JacobiOde* p = static_cast<const JacobiOde*>(vp);
  const CosseratState st = clampedState(*p->c, x * p->L);
  const Vec3 d3 = st.D.col(2), m = st.m * (p->L / p->A), n = st.n * (p->L * p->L / p->A);
  for (int j = 0; j < 6; ++j) {
    const double* z = y + 9 * j;
    double* fz = f + 9 * j;
    const Vec3 dphi(z[3], z[4], z[5]), dm(z[6], z[7], z[8]);
    const Vec3 dn = j < 3 ? Vec3(Vec3::Unit(j)) : Vec3::Zero();
    const Vec3 a = dm + m.cross(dphi);
    const Vec3 fr = dphi.cross(d3), fp = a + (1.0 / p->cr - 1.0) * d3.dot(a) * d3;
    const Vec3 fm = dn.cross(d3) + n.cross(dphi.cross(d3));
    for (int i = 0; i < 3; ++i) fz[i] = fr[i], fz[3 + i] = fp[i], fz[6 + i] = fm[i];
  }
  return GSL_SUCCESS;
}

/// J(s_i) at each of @p s (rows dr [m], dphi [rad]; columns dn [N], dm(0) [N m]) by rk8pd along the chart at tolerance
/// @p tol, integrated from 0 in the direction of each s_i (s of one sign, ascending in |s|); *ok false if the
/// integration failed.
inline std::vector<Eigen::Matrix<double, 6, 6>> integratedJacobians(const ClampedRod& c, const std::vector<double>& s,
                                                                    bool* ok, double tol = 1e-13) {
  JacobiOde p{&c, c.rod.length, c.rod.stiffness.A, c.rod.stiffness.C / c.rod.stiffness.A};
  double y[54] = {0.0};
  for (int j = 3; j < 6; ++j) y[9 * j + 6 + (j - 3)] = 1.0;
  gsl_odeiv2_system sys{jacobiRhs, nullptr, 54, &p};
  const double h0 = (s.empty() || s.back() >= 0.0) ? 1e-3 : -1e-3;
  gsl_odeiv2_driver* d = gsl_odeiv2_driver_alloc_y_new(&sys, gsl_odeiv2_step_rk8pd, h0, tol, tol);
  double x = 0.0;
  *ok = true;
  std::vector<Eigen::Matrix<double, 6, 6>> out;
  for (double si : s) {
    if (gsl_odeiv2_driver_apply(d, &x, si / p.L, y) != GSL_SUCCESS) *ok = false;
    Eigen::Matrix<double, 6, 6> J;
    for (int j = 0; j < 6; ++j)
      for (int i = 0; i < 6; ++i) J(i, j) = y[9 * j + i];
    // Scaled -> physical: dr = L dr~, dn = (A/L^2) dn~, dm = (A/L) dm~.
    J.topRows<3>() *= p.L;
    J.leftCols<3>() *= p.L * p.L / p.A;
    J.rightCols<3>() *= p.L / p.A;
    out.push_back(J);
  }
  gsl_odeiv2_driver_free(d);
  return out;
}

/// The cantilever's tip-side Jacobi fields (dead force: dn = 0; semi-tangential tip moment: dm(L) = dphi(L) x m(L) / 2;
/// dphi(L) = the unit vectors) integrated by rk8pd along the chart from the tip towards the base: the 3 x 3 rotation
/// block dphi at each of @p s (descending from L) [rad per rad]. A focal point at s: the block is singular there.
inline std::vector<Eigen::Matrix3d> tipSideRotationFields(const ClampedRod& c, const std::vector<double>& s, bool* ok,
                                                         double tol = 1e-11) {
  JacobiOde p{&c, c.rod.length, c.rod.stiffness.A, c.rod.stiffness.C / c.rod.stiffness.A};
  double y[54] = {0.0};
  const Vec3 mL = clampedState(c, c.rod.length).m * (p.L / p.A);
  for (int j = 3; j < 6; ++j) {  // columns 3..5 of jacobiRhs have dn = 0
    const Vec3 e = Vec3::Unit(j - 3), dm = 0.5 * e.cross(mL);
    for (int i = 0; i < 3; ++i) y[9 * j + 3 + i] = e[i], y[9 * j + 6 + i] = dm[i];
  }
  gsl_odeiv2_system sys{jacobiRhs, nullptr, 54, &p};
  gsl_odeiv2_driver* d = gsl_odeiv2_driver_alloc_y_new(&sys, gsl_odeiv2_step_rk8pd, -1e-3, tol, tol);
  double x = 1.0;
  *ok = true;
  std::vector<Eigen::Matrix3d> out;
  for (double si : s) {
    if (gsl_odeiv2_driver_apply(d, &x, si / p.L, y) != GSL_SUCCESS) *ok = false;
    Eigen::Matrix3d P;
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) P(i, j) = y[9 * (j + 3) + 3 + i];
    out.push_back(P);
  }
  gsl_odeiv2_driver_free(d);
  return out;
}

/// J(s) alone (integratedJacobians).
inline Eigen::Matrix<double, 6, 6> integratedJacobian(const ClampedRod& c, double s, bool* ok, double tol = 1e-13) {
  return integratedJacobians(c, {s}, ok, tol).front();
}

}  // namespace testing
}  // namespace helix_rod::core
