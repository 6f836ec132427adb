// The Jacobi equations integrated along a general equilibrium with GSL rk8pd (integrated.h).
#include "integrated.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>

#include <Eigen/LU>
#include <Eigen/SVD>

#include <algorithm>
#include <array>
#include <cmath>

namespace helix_rod::core {
namespace stability_detail {

namespace {

// Scaled state y: d3 (3), m (3), then per Jacobi column either (dr, dphi, dm) [width 9, both ends; dn constant,
// kept in the parameters] or (dphi, dm) [width 6, cantilever: dn = 0, dr does not feed back].
struct OdeParams {
  double inv_c_minus_1 = 0.0;
  Vec3 n = Vec3::Zero();
  int ncols = 0;
  int width = 9;
  std::vector<Vec3> dn;
  double dir = 1.0;  // ds/dx
};

int rhs(double /*x*/, const double y[], double f[], void* vp) {
  const OdeParams* p = static_cast<const OdeParams*>(vp);
  const Vec3 d3(y[0], y[1], y[2]), m(y[3], y[4], y[5]);
  const double dir = p->dir;
  const Vec3 dd3 = m.cross(d3), dmm = p->n.cross(d3);
  for (int i = 0; i < 3; ++i) {
    f[i] = dir * dd3[i];
    f[3 + i] = dir * dmm[i];
  }
  for (int j = 0; j < p->ncols; ++j) {
    const int b = 6 + p->width * j;
    if (p->width == 9) {
      const Vec3 dphi(y[b + 3], y[b + 4], y[b + 5]), dm(y[b + 6], y[b + 7], y[b + 8]);
      const Vec3 dphi_x_d3 = dphi.cross(d3);
      const Vec3 fr = dphi_x_d3;
      const Vec3 fp = complianceTimes(d3, p->inv_c_minus_1, dm + m.cross(dphi));
      const Vec3 fm = p->dn[j].cross(d3) + p->n.cross(dphi_x_d3);
      for (int i = 0; i < 3; ++i) {
        f[b + i] = dir * fr[i];
        f[b + 3 + i] = dir * fp[i];
        f[b + 6 + i] = dir * fm[i];
      }
    } else {
      const Vec3 dphi(y[b], y[b + 1], y[b + 2]), dm(y[b + 3], y[b + 4], y[b + 5]);
      const Vec3 fp = complianceTimes(d3, p->inv_c_minus_1, dm + m.cross(dphi));
      const Vec3 fm = p->n.cross(dphi.cross(d3));
      for (int i = 0; i < 3; ++i) {
        f[b + i] = dir * fp[i];
        f[b + 3 + i] = dir * fm[i];
      }
    }
  }
  const int dim = 6 + p->width * p->ncols;
  for (int i = 0; i < dim; ++i)
    if (!std::isfinite(f[i])) return GSL_EBADFUNC;
  return GSL_SUCCESS;
}

/// One rk8pd integrator (step, control, evolve) for a system of the given parameters.
class Integrator {
 public:
  Integrator(OdeParams* p, double tol) : p_(p) {
    dim_ = static_cast<std::size_t>(6 + p->width * p->ncols);
    sys_ = gsl_odeiv2_system{rhs, nullptr, dim_, p};
    step_ = gsl_odeiv2_step_alloc(gsl_odeiv2_step_rk8pd, dim_);
    control_ = gsl_odeiv2_control_y_new(tol, tol);
    evolve_ = gsl_odeiv2_evolve_alloc(dim_);
  }
  ~Integrator() {
    gsl_odeiv2_evolve_free(evolve_);
    gsl_odeiv2_control_free(control_);
    gsl_odeiv2_step_free(step_);
  }
  Integrator(const Integrator&) = delete;
  Integrator& operator=(const Integrator&) = delete;

  /// One accepted step from *x towards x1 (step <= h_max); *h carries the step size between calls.
  int step(double* x, double x1, double* h, double h_max, double* y) {
    *h = std::min(*h, std::min(h_max, x1 - *x));
    return gsl_odeiv2_evolve_apply(evolve_, control_, step_, &sys_, x, x1, h, y);
  }
  /// Integrates from *x to x1 exactly (several steps).
  int to(double* x, double x1, double h_max, double* y) {
    reset();
    double h = std::min(h_max, x1 - *x);
    int guard = 0;
    while (*x < x1) {
      if (!(h > 0.0)) h = x1 - *x;
      const int st = step(x, x1, &h, h_max, y);
      if (st != GSL_SUCCESS) return st;
      if (++guard > 1000000) return GSL_EMAXITER;
    }
    return GSL_SUCCESS;
  }
  void reset() {
    gsl_odeiv2_evolve_reset(evolve_);
    gsl_odeiv2_step_reset(step_);
  }
  std::size_t dim() const { return dim_; }

 private:
  OdeParams* p_;
  std::size_t dim_;
  gsl_odeiv2_system sys_;
  gsl_odeiv2_step* step_;
  gsl_odeiv2_control* control_;
  gsl_odeiv2_evolve* evolve_;
};

/// Column j of the Jacobi frame Z (rows: dr, dphi, dn, dm for width 9; dphi, dm for width 6).
void toZ(const double* y, const OdeParams& p, Eigen::MatrixXd* Z) {
  const int ns = p.width == 9 ? 12 : 6;
  Z->resize(ns, p.ncols);
  for (int j = 0; j < p.ncols; ++j) {
    const int b = 6 + p.width * j;
    if (p.width == 9) {
      for (int i = 0; i < 6; ++i) (*Z)(i, j) = y[b + i];
      for (int i = 0; i < 3; ++i) (*Z)(6 + i, j) = p.dn[j][i];
      for (int i = 0; i < 3; ++i) (*Z)(9 + i, j) = y[b + 6 + i];
    } else {
      for (int i = 0; i < 6; ++i) (*Z)(i, j) = y[b + i];
    }
  }
}

void fromZ(const Eigen::MatrixXd& Z, double* y, OdeParams* p) {
  for (int j = 0; j < p->ncols; ++j) {
    const int b = 6 + p->width * j;
    if (p->width == 9) {
      for (int i = 0; i < 6; ++i) y[b + i] = Z(i, j);
      for (int i = 0; i < 3; ++i) p->dn[j][i] = Z(6 + i, j);
      for (int i = 0; i < 3; ++i) y[b + 6 + i] = Z(9 + i, j);
    } else {
      for (int i = 0; i < 6; ++i) y[b + i] = Z(i, j);
    }
  }
}

/// Modified Gram-Schmidt (twice); *Rinv = inverse of the triangular factor (positive diagonal).
bool orthonormalise(Eigen::MatrixXd* Z, Eigen::MatrixXd* Rinv) {
  const Eigen::Index nc = Z->cols();
  Eigen::MatrixXd R = Eigen::MatrixXd::Zero(nc, nc);
  for (Eigen::Index j = 0; j < nc; ++j) {
    for (int pass = 0; pass < 2; ++pass)
      for (Eigen::Index i = 0; i < j; ++i) {
        const double r = Z->col(i).dot(Z->col(j));
        Z->col(j) -= r * Z->col(i);
        R(i, j) += r;
      }
    const double nrm = Z->col(j).norm();
    if (!(nrm > 0.0) || !std::isfinite(nrm)) return false;
    Z->col(j) /= nrm;
    R(j, j) = nrm;
  }
  *Rinv = R.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(nc, nc));
  return true;
}

double normalisedDet(const Eigen::MatrixXd& Z, int nx) {
  const double gram = (Z.transpose() * Z).determinant();
  return gram > 0.0 ? Z.topRows(nx).determinant() / std::sqrt(gram) : 0.0;
}

/// g and g' at an orthonormal frame Z of the state y (g' = g (tr(X^{-1} X') - tr(Z^T Z')), X the pose rows).
double sampleSlope(const double* y, const OdeParams& p, const Eigen::MatrixXd& Z, int nx, double g,
                   std::vector<double>* work) {
  if (!(std::fabs(g) > 0.0)) return 0.0;
  work->resize(static_cast<std::size_t>(6 + p.width * p.ncols));
  if (rhs(0.0, y, work->data(), const_cast<OdeParams*>(&p)) != GSL_SUCCESS) return std::nan("");
  OdeParams pd = p;
  for (Vec3& v : pd.dn) v.setZero();  // dn is constant
  Eigen::MatrixXd Zd;
  toZ(work->data(), pd, &Zd);
  const Eigen::MatrixXd X = Z.topRows(nx), Xd = Zd.topRows(nx);
  return g * (X.partialPivLu().solve(Xd).trace() - Z.cwiseProduct(Zd).sum());
}

struct Checkpoint {
  double x = 0.0;
  std::vector<double> y;
  std::vector<Vec3> dn;
  Eigen::MatrixXd T;
};

/// Writes the scaled coefficients of the exact state at physical s into y[0..5].
bool anchor(const IntegrationSetup& su, double s, double* y) {
  const CosseratState st = (*su.exact)(s);
  const Vec3 d3 = st.D.col(2);
  const double nd = d3.norm();
  const Vec3 m = st.m * (su.L / su.A);
  if (!(nd > 0.0) || !d3.allFinite() || !m.allFinite()) return false;
  for (int i = 0; i < 3; ++i) {
    y[i] = d3[i] / nd;
    y[3 + i] = m[i];
  }
  return true;
}

void normaliseTangent(double* y) {
  const double nd = std::sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2]);
  for (int i = 0; i < 3; ++i) y[i] /= nd;
}

/**
 * The scan: x from 0 to horizon (scaled), s = s0 + dir x. Columns start at Z0 (ns x nc); rows 0..nx-1 of Z are the
 * pose part (dr, dphi for both ends; dphi for a cantilever).
 */
ScanOutcome scanIntegrated(const IntegrationSetup& su, const Coefficients& q0, double s0, double dir, int width,
                           const Eigen::MatrixXd& Z0, int nx, double horizon) {
  ScanOutcome out;
  OdeParams p;
  p.inv_c_minus_1 = 1.0 / su.c - 1.0;
  p.n = q0.n;
  p.ncols = static_cast<int>(Z0.cols());
  p.width = width;
  p.dn.assign(p.ncols, Vec3::Zero());
  p.dir = dir;
  OdeParams pe = p;  // for evaluations between samples
  Integrator main(&p, su.tolerance), side(&pe, su.tolerance);
  const std::size_t dim = main.dim();
  std::vector<double> y(dim, 0.0);
  for (int i = 0; i < 3; ++i) {
    y[i] = q0.d3[i];
    y[3 + i] = q0.m[i];
  }
  Eigen::MatrixXd Z = Z0, Rinv, T;
  if (!orthonormalise(&Z, &Rinv)) {
    out.message = "dependent start columns";
    return out;
  }
  T = Rinv;
  fromZ(Z, y.data(), &p);
  const double h_max = stepCap(q0, su.c, su.spacing);
  std::array<Checkpoint, 3> ring;
  int count = 0;
  auto push = [&](double x) {
    Checkpoint& c = ring[count % 3];
    c.x = x;
    c.y = y;
    c.dn = p.dn;
    c.T = T;
    ++count;
  };
  auto checkpointBelow = [&](double x) -> const Checkpoint& {
    int best = -1;
    for (int i = 0; i < std::min(count, 3); ++i)
      if (ring[i].x <= x && (best < 0 || ring[i].x > ring[best].x)) best = i;
    return ring[best < 0 ? 0 : best];
  };
  bool eval_failed = false;
  auto propagate = [&](const Checkpoint& c, double x, Eigen::MatrixXd* Zx) {
    std::vector<double> yy = c.y;
    pe.dn = c.dn;
    double xx = c.x;
    if (x > xx && side.to(&xx, x, h_max, yy.data()) != GSL_SUCCESS) eval_failed = true;
    toZ(yy.data(), pe, Zx);
  };
  // Both ends (nx = 6): g(0) = 0 and g ~ x^12 at the clamp (RootScanner).
  RootScanner scanner(
      [&](double x) {
        Eigen::MatrixXd Zx;
        propagate(checkpointBelow(x), x, &Zx);
        return normalisedDet(Zx, nx);
      },
      nx == 6 ? kBothEndsLeadingPower : 0);
  push(0.0);
  std::vector<double> work;
  {
    const double g0 = normalisedDet(Z, nx);
    scanner.add(0.0, g0, sampleSlope(y.data(), p, Z, nx, g0, &work));
  }
  double x = 0.0, h = h_max;
  bool found = false;
  while (x < horizon) {
    const int st = main.step(&x, horizon, &h, h_max, y.data());
    if (st != GSL_SUCCESS) {
      out.message = std::string("integration failed: ") + gsl_strerror(st);
      return out;
    }
    if (++out.steps > 200000) {
      out.message = "integration needs more than 200000 steps (load too large for the test)";
      return out;
    }
    if (su.exact) {
      if (!anchor(su, (s0 + dir * x) * su.L, y.data())) {
        out.message = "the exact state evaluator returned a non-finite state";
        return out;
      }
    } else {
      normaliseTangent(y.data());
    }
    toZ(y.data(), p, &Z);
    if (!orthonormalise(&Z, &Rinv)) {
      out.message = "Jacobi fields became dependent";
      return out;
    }
    T = T * Rinv;
    fromZ(Z, y.data(), &p);
    main.reset();
    push(x);
    const double g = Z.topRows(nx).determinant();  // Z orthonormal
    if (scanner.add(x, g, sampleSlope(y.data(), p, Z, nx, g, &work))) {
      found = true;
      break;
    }
    if (eval_failed) break;
  }
  if (eval_failed) {
    out.message = "integration failed while locating the conjugate point";
    return out;
  }
  if (!completeScan(&out, scanner, found)) return out;
  const Checkpoint& c = checkpointBelow(out.x_root);
  Eigen::MatrixXd Zr;
  propagate(c, out.x_root, &Zr);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Zr.topRows(nx), Eigen::ComputeFullV);
  out.combination = (c.T * svd.matrixV().col(nx - 1)).normalized();
  return out;
}

}  // namespace

/// The largest step (scaled) that resolves g(x): the constant-coefficient rule h |A|_inf <= 1 with the start's
/// coefficients, |m| allowed to grow by |n| L along the rod, at least 4 samples per unit length.
double stepCap(const Coefficients& q, double c, double spacing) {
  Coefficients qq = q;
  qq.m = q.m + q.n.norm() * q.m.normalized();
  if (!(q.m.norm() > 0.0)) qq.m = Vec3(q.n.norm(), 0.0, 0.0);
  const double norm = jacobiMatrix(qq, c, Vec3::Zero()).cwiseAbs().rowwise().sum().maxCoeff();
  return spacing * std::min(0.25, 1.0 / std::max(norm, 1e-300));
}

bool coefficientsAt(const IntegrationSetup& su, const Coefficients& q0, double s, Coefficients* out,
                    std::string* message) {
  *out = q0;
  std::vector<double> y(6);
  if (su.exact) {
    if (!anchor(su, s, y.data())) {
      *message = "the exact state evaluator returned a non-finite state";
      return false;
    }
  } else {
    OdeParams p;
    p.inv_c_minus_1 = 1.0 / su.c - 1.0;
    p.n = q0.n;
    p.ncols = 0;
    p.dir = s >= 0.0 ? 1.0 : -1.0;
    for (int i = 0; i < 3; ++i) {
      y[i] = q0.d3[i];
      y[3 + i] = q0.m[i];
    }
    Integrator ig(&p, std::min(su.tolerance, 1e-12));
    double x = 0.0;
    const int st = ig.to(&x, std::fabs(s) / su.L, stepCap(q0, su.c, 1.0), y.data());
    if (st != GSL_SUCCESS) {
      *message = std::string("integration of the equilibrium failed: ") + gsl_strerror(st);
      return false;
    }
    normaliseTangent(y.data());
  }
  out->d3 = Vec3(y[0], y[1], y[2]);
  out->m = Vec3(y[3], y[4], y[5]);
  return true;
}

ScanOutcome scanIntegratedBothClamped(const IntegrationSetup& su, const Coefficients& q0, double horizon) {
  Eigen::MatrixXd Z0 = Eigen::MatrixXd::Zero(12, 6);
  Z0.bottomRows(6).setIdentity();  // columns: dn, dm(0)
  return scanIntegrated(su, q0, 0.0, 1.0, 9, Z0, 6, horizon);
}

ScanOutcome scanIntegratedCantilever(const IntegrationSetup& su, const Coefficients& qL, bool semi_tangential,
                                     double horizon) {
  Eigen::MatrixXd Z0 = Eigen::MatrixXd::Zero(6, 3);
  Z0.topRows(3).setIdentity();  // columns: dphi(L) = e_i
  if (semi_tangential) Z0.bottomRows(3) = -0.5 * hat(qL.m);  // dm(L) = (1/2) dphi x m(L)
  return scanIntegrated(su, qL, 1.0, -1.0, 6, Z0, 3, horizon);
}

bool sampleIntegratedMode(const IntegrationSetup& su, const Coefficients& q0, const Coefficients& qL, bool cantilever,
                          bool semi_tangential, const Eigen::VectorXd& combination, double x_root,
                          std::size_t n_samples, std::vector<double>* s, std::vector<Vec3>* dr,
                          std::vector<Vec3>* dphi) {
  OdeParams p;
  p.inv_c_minus_1 = 1.0 / su.c - 1.0;
  p.n = q0.n;
  p.ncols = 1;
  p.width = 9;
  p.dn.assign(1, Vec3::Zero());
  p.dir = cantilever ? -1.0 : 1.0;
  Integrator ig(&p, su.tolerance);
  std::vector<double> y(15, 0.0);
  const Coefficients& q = cantilever ? qL : q0;
  for (int i = 0; i < 3; ++i) {
    y[i] = q.d3[i];
    y[3 + i] = q.m[i];
  }
  if (!cantilever) {
    p.dn[0] = combination.head<3>();
    for (int i = 0; i < 3; ++i) y[12 + i] = combination[3 + i];
  } else {
    const Vec3 w = combination.head<3>();
    const Vec3 dm = semi_tangential ? Vec3(0.5 * w.cross(qL.m)) : Vec3::Zero();
    for (int i = 0; i < 3; ++i) {
      y[9 + i] = w[i];
      y[12 + i] = dm[i];
    }
  }
  const double h_max = stepCap(q, su.c, su.spacing);
  const std::size_t n = n_samples;
  s->assign(n, 0.0);
  dr->assign(n, Vec3::Zero());
  dphi->assign(n, Vec3::Zero());
  for (std::size_t i = 0; i < n; ++i) (*s)[i] = n > 1 ? static_cast<double>(i) / static_cast<double>(n - 1) : 0.0;
  // Visit the samples in the propagation order, x = distance from the start.
  double x = 0.0;
  const double x_end = std::min(x_root, 1.0);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = cantilever ? n - 1 - k : k;
    const double xi = cantilever ? 1.0 - (*s)[i] : (*s)[i];
    if (xi > x_end + 1e-15) break;
    if (xi > x && ig.to(&x, xi, h_max, y.data()) != GSL_SUCCESS) return false;
    if (su.exact && !anchor(su, (cantilever ? 1.0 - x : x) * su.L, y.data())) return false;
    (*dr)[i] = Vec3(y[6], y[7], y[8]);
    (*dphi)[i] = Vec3(y[9], y[10], y[11]);
  }
  if (cantilever) {
    // The free translation: dr(sigma*) = 0.
    if (x_root > x && ig.to(&x, x_root, h_max, y.data()) != GSL_SUCCESS) return false;
    const Vec3 r_root(y[6], y[7], y[8]);
    for (std::size_t i = 0; i < n; ++i)
      if (1.0 - (*s)[i] <= x_end + 1e-15) (*dr)[i] -= r_root;
  }
  return true;
}

}  // namespace stability_detail
}  // namespace helix_rod::core
