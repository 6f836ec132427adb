// Discretised Kirchhoff rod (discrete elastic rod, isotropic, quasistatic twist): see discrete_rod.h.
#include "helix_rod/reference/discrete_rod.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>
#include <functional>
#include <random>

#include "helix_rod/util.h"

namespace helix_rod::core {

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr int kBand = 3;                      // lower = upper bandwidth of the block-tridiagonal (2x2) Jacobian
constexpr int kLdab = 3 * kBand + 1;          // LAPACK gbtrf layout: 2 kl + ku + 1 rows
using Mat32 = Eigen::Matrix<double, 3, 2>;

inline Eigen::Matrix3d skew(const Vec3& x) {
  Eigen::Matrix3d S;
  S << 0.0, -x.z(), x.y(), x.z(), 0.0, -x.x(), -x.y(), x.x(), 0.0;
  return S;
}

Mat32 basisOf(const Vec3& t) {
  Mat32 B;
  const Vec3 u = t.unitOrthogonal();
  B.col(0) = u;
  B.col(1) = t.cross(u);
  return B;
}

/// Minimal rotation taking unit a to unit b, applied to v (parallel transport).
inline Vec3 transport(const Vec3& a, const Vec3& b, const Vec3& v) {
  const Vec3 k = a.cross(b);
  const double c = a.dot(b);
  return v + k.cross(v) + k.cross(k.cross(v)) / (1.0 + c);
}

/// v rotated about unit axis n by angle phi.
inline Vec3 rotateAbout(const Vec3& n, double phi, const Vec3& v) {
  const double c = std::cos(phi), s = std::sin(phi);
  return c * v + s * n.cross(v) + (1.0 - c) * n.dot(v) * n;
}

}  // namespace

DiscreteRod::DiscreteRod(const Stiffness& k, double length, std::size_t segments)
    : A_(k.A), C_(k.C), L_(length), h_(0.0), N_(std::max<std::size_t>(segments, 1)) {
  h_ = L_ / static_cast<double>(N_);
  t_.assign(N_, Vec3::UnitZ());
  B_.resize(N_);
  g_.resize(N_);
  k_.resize(N_ + 1);
  const Eigen::Index n = static_cast<Eigen::Index>(2 * N_);
  r_.resize(n);
  u_.resize(n);
  v_.resize(n);
  y_.resize(n);
  z_.resize(n);
  xi_.resize(n);
  band_.resize(static_cast<std::size_t>(kLdab) * 2 * N_);
  ipiv_.resize(2 * N_);
  t_save_.resize(N_);
  setStraight();
}

void DiscreteRod::setClamp(const Vec3& base_position, const Eigen::Matrix3d& base_frame) {
  base_pos_ = base_position;
  base_frame_ = base_frame;
}

void DiscreteRod::setLoad(const Vec3& force, const Vec3& moment) {
  F_ = force;
  M_ = moment;
}

void DiscreteRod::updateBases() {
  for (std::size_t j = 0; j < N_; ++j) B_[j] = basisOf(t_[j]);
}

void DiscreteRod::setStraight() {
  const Vec3 tb = base_frame_.col(2).normalized();
  std::fill(t_.begin(), t_.end(), tb);
  updateBases();
}

void DiscreteRod::setTangents(const std::vector<Vec3>& tangents) {
  for (std::size_t j = 0; j < N_ && j < tangents.size(); ++j) t_[j] = tangents[j].normalized();
  updateBases();
}

void DiscreteRod::setFromNodes(const std::vector<Vec3>& nodes) {
  for (std::size_t j = 0; j < N_ && j + 1 < nodes.size(); ++j) t_[j] = (nodes[j + 1] - nodes[j]).normalized();
  updateBases();
}

void DiscreteRod::perturb(double angle, std::uint32_t seed) {
  // A smooth perturbation: tangent-plane angles alpha(s), beta(s) made of the first three sine modes in s with
  // pseudo-random amplitudes and phases, in a basis parallel-transported along the rod; scaled so that the
  // largest rotation is @p angle. Smooth, so it perturbs the shape, not the discretisation.
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  double amp[2][3], ph[2][3];
  for (int c = 0; c < 2; ++c)
    for (int m = 0; m < 3; ++m) {
      amp[c][m] = uni(gen);
      ph[c][m] = kPi * uni(gen);
    }
  std::vector<Eigen::Vector2d> ab(N_);
  double mx = 0.0;
  for (std::size_t j = 0; j < N_; ++j) {
    const double s = (static_cast<double>(j) + 0.5) / static_cast<double>(N_);
    for (int c = 0; c < 2; ++c) {
      double v = 0.0;
      for (int m = 0; m < 3; ++m) v += amp[c][m] * std::sin((m + 1) * kPi * s + ph[c][m]);
      ab[j][c] = v;
    }
    mx = std::max(mx, ab[j].norm());
  }
  if (!(mx > 0.0)) return;
  Vec3 u = t_[0].unitOrthogonal();
  for (std::size_t j = 0; j < N_; ++j) {
    if (j > 0) u = transport(t_[j - 1], t_[j], u);
    u = (u - u.dot(t_[j]) * t_[j]).normalized();
    const Vec3 d = (angle / mx) * (ab[j][0] * u + ab[j][1] * t_[j].cross(u));
    const double th = d.norm();
    if (th > 0.0) t_save_[j] = (std::cos(th) * t_[j] + (std::sin(th) / th) * d).normalized();
    else t_save_[j] = t_[j];
  }
  t_ = t_save_;
  updateBases();
}

void DiscreteRod::nodes(std::vector<Vec3>* out) const {
  out->resize(N_ + 1);
  (*out)[0] = base_pos_;
  // Compensated summation keeps the rounding of x_N at O(eps L) for large N.
  Vec3 sum = Vec3::Zero(), comp = Vec3::Zero();
  for (std::size_t j = 0; j < N_; ++j) {
    const Vec3 yv = h_ * t_[j] - comp;
    const Vec3 ts = sum + yv;
    comp = (ts - sum) - yv;
    sum = ts;
    (*out)[j + 1] = base_pos_ + sum;
  }
}

std::vector<Vec3> DiscreteRod::nodes() const {
  std::vector<Vec3> v;
  nodes(&v);
  return v;
}

Vec3 DiscreteRod::tipPosition() const {
  Vec3 sum = Vec3::Zero();
  for (const Vec3& t : t_) sum += t;
  return base_pos_ + h_ * sum;
}

double DiscreteRod::twistMoment() const { return M_.dot(t_[N_ - 1]); }

double DiscreteRod::twistAngle() const { return L_ * twistMoment() / C_; }

Eigen::Matrix3d DiscreteRod::tipFrame() const {
  Vec3 d1 = base_frame_.col(0);
  Vec3 a = base_frame_.col(2).normalized();
  for (std::size_t j = 0; j < N_; ++j) {
    d1 = transport(a, t_[j], d1);
    a = t_[j];
  }
  const Vec3 d3 = t_[N_ - 1];
  d1 = (d1 - d1.dot(d3) * d3).normalized();
  d1 = rotateAbout(d3, twistAngle(), d1);
  Eigen::Matrix3d D;
  D.col(0) = d1;
  D.col(1) = d3.cross(d1);
  D.col(2) = d3;
  return D;
}

double DiscreteRod::elasticEnergy() const {
  double e = 0.0;
  Vec3 a = base_frame_.col(2).normalized();
  for (std::size_t i = 0; i < N_; ++i) {
    const double c = a.dot(t_[i]);
    e += jointWeight(i) * (1.0 - c) / (1.0 + c);
    a = t_[i];
  }
  const double M3 = twistMoment();
  return e + 0.5 * L_ * M3 * M3 / C_;
}

double DiscreteRod::residualScale() const {
  const double s = h_ * (F_.norm() + M_.norm() / L_ + A_ / (L_ * L_));
  return s > 0.0 ? s : 1.0;
}

void DiscreteRod::computeForces(double lambda) {
  const Vec3 F = lambda * F_, M = lambda * M_;
  const Vec3& tN = t_[N_ - 1];
  M3_ = M.dot(tN);
  const Vec3 hF = h_ * F;
  for (std::size_t j = 0; j < N_; ++j) g_[j] = -hF;
  g_[N_ - 1] -= M.cross(tN);
  Vec3 a = base_frame_.col(2).normalized();
  for (std::size_t i = 0; i < N_; ++i) {
    const Vec3& b = t_[i];
    const double op = 1.0 + a.dot(b);
    const double fp = -2.0 / (op * op);  // f'(c), f = (1 - c)/(1 + c)
    const double al = jointWeight(i);
    k_[i] = a.cross(b) / op;
    g_[i] += al * fp * a + M3_ * k_[i];
    if (i > 0) g_[i - 1] += al * fp * b + M3_ * k_[i];
    a = b;
  }
  k_[N_] = Vec3::Zero();
  for (std::size_t j = 0; j < N_; ++j) r_.segment<2>(2 * j) = B_[j].transpose() * g_[j];
}

void DiscreteRod::assemble(double lambda) {
  const Vec3 M = lambda * M_;
  const Eigen::Index n = static_cast<Eigen::Index>(2 * N_);
  std::fill(band_.begin(), band_.end(), 0.0);
  // A(i, j) lives at band_[(2 kl + i - j) + j * ldab] for -ku <= i - j <= kl (LAPACK gbtrf layout, kl = ku).
  auto at = [&](Eigen::Index i, Eigen::Index j) -> double& {
    return band_[static_cast<std::size_t>(2 * kBand + i - j) + static_cast<std::size_t>(j) * kLdab];
  };
  auto addBlock = [&](std::size_t bj, std::size_t bk, const Eigen::Matrix3d& H) {
    const Eigen::Matrix2d J = B_[bj].transpose() * H * B_[bk];
    for (int p = 0; p < 2; ++p)
      for (int q = 0; q < 2; ++q) at(2 * bj + p, 2 * bk + q) += J(p, q);
  };
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  Vec3 a = base_frame_.col(2).normalized();
  for (std::size_t i = 0; i < N_; ++i) {
    const Vec3& b = t_[i];
    const double op = 1.0 + a.dot(b);
    const double fp = -2.0 / (op * op), fpp = 4.0 / (op * op * op);
    const double al = jointWeight(i);
    const Vec3 axb = a.cross(b);
    const Eigen::Matrix3d dka = (-skew(b) * op - axb * b.transpose()) / (op * op);
    const Eigen::Matrix3d dkb = (skew(a) * op - axb * a.transpose()) / (op * op);
    addBlock(i, i, al * fpp * a * a.transpose() + M3_ * dkb);
    if (i > 0) {
      addBlock(i - 1, i - 1, al * fpp * b * b.transpose() + M3_ * dka);
      addBlock(i - 1, i, al * (fpp * b * a.transpose() + fp * I) + M3_ * dkb);
      addBlock(i, i - 1, al * (fpp * a * b.transpose() + fp * I) + M3_ * dka);
    }
    a = b;
  }
  addBlock(N_ - 1, N_ - 1, -skew(M));
  // Riemannian (sphere) correction: -(t_j . g_j) on the diagonal.
  for (std::size_t j = 0; j < N_; ++j) {
    const double tg = t_[j].dot(g_[j]);
    at(2 * j, 2 * j) -= tg;
    at(2 * j + 1, 2 * j + 1) -= tg;
  }
  // Rank-one part: column block N-1 gets (k_j + k_{j+1}) M^T, i.e. J += u v^T.
  for (std::size_t j = 0; j < N_; ++j) u_.segment<2>(2 * j) = B_[j].transpose() * (k_[j] + k_[j + 1]);
  v_.setZero(n);
  v_.segment<2>(2 * (N_ - 1)) = B_[N_ - 1].transpose() * M;
}

bool DiscreteRod::factorAndSolve(Eigen::VectorXd* xi) {
  const int n = static_cast<int>(2 * N_);
  const int kl = kBand, ku = kBand, kv = kl + ku;
  auto at = [&](int i, int j) -> double& {
    return band_[static_cast<std::size_t>(kv + i - j) + static_cast<std::size_t>(j) * kLdab];
  };
  // Banded LU with partial pivoting (as LAPACK dgbtf2).
  int ju = 0;
  for (int j = 0; j < n; ++j) {
    const int km = std::min(kl, n - 1 - j);
    int jp = 0;
    double best = std::fabs(at(j, j));
    for (int p = 1; p <= km; ++p) {
      const double v = std::fabs(at(j + p, j));
      if (v > best) {
        best = v;
        jp = p;
      }
    }
    ipiv_[j] = j + jp;
    if (!(best > 0.0) || !std::isfinite(best)) return false;
    ju = std::max(ju, std::min(j + ku + jp, n - 1));
    if (jp != 0)
      for (int c = j; c <= ju; ++c) std::swap(at(j, c), at(j + jp, c));
    const double inv = 1.0 / at(j, j);
    for (int p = 1; p <= km; ++p) at(j + p, j) *= inv;
    for (int c = j + 1; c <= ju; ++c) {
      const double ujc = at(j, c);
      if (ujc == 0.0) continue;
      for (int p = 1; p <= km; ++p) at(j + p, c) -= at(j + p, j) * ujc;
    }
  }
  auto solveLU = [&](Eigen::VectorXd* x) {
    Eigen::VectorXd& b = *x;
    for (int j = 0; j < n; ++j) {
      const int km = std::min(kl, n - 1 - j);
      if (ipiv_[j] != j) std::swap(b[j], b[ipiv_[j]]);
      for (int p = 1; p <= km; ++p) b[j + p] -= at(j + p, j) * b[j];
    }
    for (int j = n - 1; j >= 0; --j) {
      b[j] /= at(j, j);
      const double bj = b[j];
      for (int i = std::max(0, j - kv); i < j; ++i) b[i] -= at(i, j) * bj;
    }
  };
  y_ = -r_;
  solveLU(&y_);
  z_ = u_;
  solveLU(&z_);
  const double den = 1.0 + v_.dot(z_);
  if (!(std::fabs(den) > 1e-14)) return false;
  *xi = y_ - z_ * (v_.dot(y_) / den);
  return xi->allFinite();
}

void DiscreteRod::retract(const Eigen::VectorXd& xi) {
  for (std::size_t j = 0; j < N_; ++j) {
    const Vec3 d = B_[j] * xi.segment<2>(2 * j);
    const double th = d.norm();
    if (th > 0.0) t_[j] = (std::cos(th) * t_[j] + (std::sin(th) / th) * d).normalized();
  }
  updateBases();
}

Eigen::VectorXd DiscreteRod::residualVector(double load_factor) {
  computeForces(load_factor);
  return r_;
}

double DiscreteRod::residualNorm(double load_factor) {
  computeForces(load_factor);
  return r_.lpNorm<Eigen::Infinity>() / residualScale();
}

Eigen::MatrixXd DiscreteRod::denseJacobian(double load_factor) {
  computeForces(load_factor);
  assemble(load_factor);
  const Eigen::Index n = static_cast<Eigen::Index>(2 * N_);
  Eigen::MatrixXd J = u_ * v_.transpose();
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index i = std::max<Eigen::Index>(0, j - kBand); i <= std::min<Eigen::Index>(n - 1, j + kBand); ++i)
      J(i, j) += band_[static_cast<std::size_t>(2 * kBand + i - j) + static_cast<std::size_t>(j) * kLdab];
  return J;
}

Eigen::VectorXd DiscreteRod::newtonStep(double load_factor) {
  computeForces(load_factor);
  assemble(load_factor);
  Eigen::VectorXd xi(2 * N_);
  if (!factorAndSolve(&xi)) xi.setConstant(std::numeric_limits<double>::quiet_NaN());
  return xi;
}

DiscreteRodResult DiscreteRod::solve(const DiscreteRodOptions& opt) {
  DiscreteRodResult res;
  const double lambda = opt.load_factor;
  const double scale = residualScale();
  computeForces(lambda);
  double phi = 0.5 * r_.squaredNorm();
  double rn = r_.lpNorm<Eigen::Infinity>() / scale;
  if (!std::isfinite(rn)) {
    res.message = "residual is not finite";
    res.residual = rn;
    return res;
  }
  double prev_rn = std::numeric_limits<double>::infinity();
  for (int it = 0; it < opt.max_iterations; ++it) {
    if (rn <= opt.tolerance) {
      res.converged = true;
      break;
    }
    assemble(lambda);
    ++res.iterations;
    if (!factorAndSolve(&xi_)) {
      res.message = "singular Jacobian";
      break;
    }
    double mx = 0.0;
    for (std::size_t j = 0; j < N_; ++j) mx = std::max(mx, xi_.segment<2>(2 * j).norm());
    if (mx > opt.max_rotation) xi_ *= opt.max_rotation / mx;
    const double step_max = std::min(mx, opt.max_rotation);
    t_save_ = t_;
    double step = 1.0, phi_new = phi;
    bool accepted = false;
    for (int ls = 0; ls < 40; ++ls) {
      retract(step * xi_);
      computeForces(lambda);
      phi_new = 0.5 * r_.squaredNorm();
      if (!opt.line_search || (std::isfinite(phi_new) && phi_new <= (1.0 - 2e-4 * step) * phi)) {
        accepted = true;
        break;
      }
      t_ = t_save_;
      updateBases();
      step *= 0.5;
    }
    if (!accepted) {
      // No decrease along the Newton direction: either at the rounding floor (tiny step) or stuck.
      computeForces(lambda);
      if (step_max <= 1e-6) {
        res.converged = true;
        res.rounding_floor = true;
      } else {
        res.message = "line search failed";
      }
      break;
    }
    phi = phi_new;
    const double new_rn = r_.lpNorm<Eigen::Infinity>() / scale;
    // Rounding floor: a full Newton step that is tiny and no longer reduces the residual by much.
    if (new_rn > opt.tolerance && step == 1.0 && step_max <= 1e-6 && new_rn > 0.25 * rn && rn < 0.25 * prev_rn) {
      rn = new_rn;
      res.converged = true;
      res.rounding_floor = true;
      break;
    }
    prev_rn = rn;
    rn = new_rn;
  }
  if (!res.converged && rn <= opt.tolerance) res.converged = true;
  if (!res.converged && res.message.empty()) res.message = "no convergence within max_iterations";
  res.residual = rn;
  return res;
}

DiscreteRodResult DiscreteRod::solveByContinuation(int steps, const DiscreteRodOptions& opt) {
  DiscreteRodResult total;
  steps = std::max(steps, 1);
  double lam = 0.0, dlam = 1.0 / steps;
  int halvings = 0;
  std::vector<Vec3> good = t_;
  while (lam < 1.0) {
    const double next = std::min(1.0, lam + dlam);
    DiscreteRodOptions o = opt;
    o.load_factor = next;
    if (next < 1.0) o.tolerance = std::max(opt.tolerance, 1e-8);
    const DiscreteRodResult r = solve(o);
    total.iterations += r.iterations;
    if (r.converged) {
      lam = next;
      good = t_;
      total.residual = r.residual;
      total.rounding_floor = r.rounding_floor;
    } else {
      t_ = good;
      updateBases();
      dlam *= 0.5;
      if (++halvings > 8) {
        total.message = "continuation failed at load factor " + std::to_string(lam) + ": " + r.message;
        total.residual = r.residual;
        return total;
      }
    }
  }
  total.converged = true;
  return total;
}

DiscreteRod discreteRodFor(const Rod& rod, const HelixBranch& b, std::size_t segments) {
  DiscreteRod dr(rod.stiffness, rod.length, segments);
  const Eigen::Matrix3d Fr = b.base_pose.orientation.toRotationMatrix();  // x = tangent, y = normal, z = binormal
  Eigen::Matrix3d D;
  D.col(0) = Fr.col(1);
  D.col(1) = Fr.col(2);
  D.col(2) = Fr.col(0);
  dr.setClamp(b.base_pose.position, D);
  Vec3 F, M;
  branchWrench(b, &F, &M);
  dr.setLoad(F, M);
  const std::size_t n = dr.segments();
  std::vector<Vec3> x(n + 1);
  for (std::size_t j = 0; j <= n; ++j)
    x[j] = positionAt(b, j == n ? rod.length : rod.length * static_cast<double>(j) / static_cast<double>(n));
  dr.setFromNodes(x);
  return dr;
}

}  // namespace helix_rod::core

// ----------------------------------------------------------------------------------------------------------------
// Second variation of discretised equilibria (the independent check of stability/stability.h)

namespace helix_rod::core {

namespace {

constexpr double kTwoPi = 6.283185307179586476925;

/// Exponential map of the unit sphere at t along the tangent vector d.
inline Vec3 expMap(const Vec3& t, const Vec3& d) {
  const double th = d.norm();
  if (!(th > 0.0)) return t;
  return (std::cos(th) * t + (std::sin(th) / th) * d).normalized();
}

/// Bending energy of a joint between unit a and b with weight w = 2 A / l: w (1 - a.b)/(1 + a.b); adds its
/// gradient to *ga, *gb.
inline double jointEnergy(double w, const Vec3& a, const Vec3& b, Vec3* ga, Vec3* gb) {
  const double c = a.dot(b);
  const double fp = -2.0 * w / ((1.0 + c) * (1.0 + c));
  if (ga) *ga += fp * b;
  if (gb) *gb += fp * a;
  return w * (1.0 - c) / (1.0 + c);
}

/// The discrete curvature-binormal direction of a joint, k = (a x b)/(1 + a.b): the twist's variation is
/// dTheta = sum over joints k . (da + db) (holonomy of the Bishop transport with fixed end tangents).
inline Vec3 jointK(const Vec3& a, const Vec3& b) { return a.cross(b) / (1.0 + a.dot(b)); }

template <typename T>
using V3 = Eigen::Matrix<T, 3, 1>;

/// Minimal rotation taking unit a to unit b applied to v, in precision T.
template <typename T>
V3<T> transportT(const V3<T>& a, const V3<T>& b, const V3<T>& v) {
  const V3<T> k = a.cross(b);
  const T c = a.dot(b);
  return v + k.cross(v) + k.cross(k.cross(v)) / (T(1) + c);
}

/// Tip material frame of a cantilever chain (columns d1, d2, d3 = last tangent) in precision T: the base d1
/// transported along the tangents, turned about the last tangent by the twist theta.
template <typename T>
Eigen::Matrix<T, 3, 3> tipFrameT(const Vec3& tb, const Vec3& d1b, const std::vector<Vec3>& t, T theta) {
  V3<T> a = tb.cast<T>().normalized(), u = d1b.cast<T>();
  for (const Vec3& tj : t) {
    const V3<T> b = tj.cast<T>().normalized();
    u = transportT<T>(a, b, u);
    a = b;
  }
  u = (u - u.dot(a) * a).normalized();
  const T c = std::cos(theta), s = std::sin(theta);
  const V3<T> d1 = c * u + s * a.cross(u);
  Eigen::Matrix<T, 3, 3> R;
  R.col(0) = d1;
  R.col(1) = a.cross(d1);
  R.col(2) = a;
  return R;
}

/// Rotation vector of the rotation matrix R (long double; accurate for small angles).
V3<long double> logRotation(const Eigen::Matrix<long double, 3, 3>& R) {
  const V3<long double> w(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  const long double s = 0.5L * w.norm(), c = 0.5L * (R.trace() - 1.0L);
  const long double th = std::atan2(s, c);
  if (!(s > 0.0L)) return V3<long double>::Zero();
  return (th / (2.0L * s)) * w;
}

/**
 * Central differences of a chart gradient: column b = (grad(+delta e_b) - grad(-delta e_b)) / (2 delta), where
 * grad(xi) is evaluated at the configuration moved along one coordinate and expressed in bases transported there.
 */
Eigen::MatrixXd centralDifferences(int n, const std::function<Eigen::VectorXd(int, double)>& grad, double delta) {
  Eigen::MatrixXd H(n, n);
  for (int b = 0; b < n; ++b) H.col(b) = (grad(b, delta) - grad(b, -delta)) / (2.0 * delta);
  return H;
}

/// Symmetrises H, records its asymmetry, projects on Z (if given), scales and diagonalises.
DiscreteHessian finishHessian(Eigen::MatrixXd H, const Eigen::MatrixXd* Z, double scale) {
  DiscreteHessian out;
  const double mx = H.cwiseAbs().maxCoeff();
  out.asymmetry = mx > 0.0 ? (H - H.transpose()).cwiseAbs().maxCoeff() / mx : 0.0;
  H = 0.5 * (H + H.transpose());
  if (Z) H = Z->transpose() * H * (*Z);
  if (!H.allFinite()) {
    out.message = "non-finite Hessian";
    return out;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(H, Eigen::EigenvaluesOnly);
  if (es.info() != Eigen::Success) {
    out.message = "eigenvalue solver failed";
    return out;
  }
  out.eigenvalues = es.eigenvalues() * scale;
  out.dimension = static_cast<int>(H.rows());
  out.min_eigenvalue = out.dimension > 0 ? out.eigenvalues[0] : 0.0;
  for (int i = 0; i < out.dimension; ++i)
    if (out.eigenvalues[i] < 0.0) ++out.negative;
  out.ok = true;
  return out;
}

}  // namespace

DiscreteHessian DiscreteRod::cantileverHessian() const {
  const int N = static_cast<int>(N_);
  const int n = 2 * N + 1;
  const Vec3 tb = base_frame_.col(2).normalized(), d1b = base_frame_.col(0);
  const double theta_eq = twistAngle();
  std::vector<Mat32> B(N_);
  for (std::size_t j = 0; j < N_; ++j) B[j] = basisOf(t_[j]);
  // The analytic gradient of bending - F . x_N + C Theta^2/(2L) at tangents t, in the bases Bt.
  auto gradient = [&](const std::vector<Vec3>& t, const std::vector<Mat32>& Bt, double theta) {
    std::vector<Vec3> g(N_, Vec3::Zero());
    Vec3 dummy = Vec3::Zero();
    for (int i = 0; i < N; ++i) {
      const Vec3& a = i == 0 ? tb : t[i - 1];
      jointEnergy(jointWeight(static_cast<std::size_t>(i)), a, t[i], i == 0 ? &dummy : &g[i - 1], &g[i]);
    }
    Eigen::VectorXd r(n);
    for (int j = 0; j < N; ++j) r.segment<2>(2 * j) = Bt[j].transpose() * (g[j] - h_ * F_);
    r[2 * N] = C_ * theta / L_;
    return r;
  };
  auto moved = [&](int b, double d) {
    std::vector<Vec3> t = t_;
    std::vector<Mat32> Bt = B;
    double theta = theta_eq;
    if (b == 2 * N) {
      theta += d;
    } else {
      const int j = b / 2;
      Eigen::Vector2d e = Eigen::Vector2d::Zero();
      e[b % 2] = d;
      t[j] = expMap(t_[j], B[j] * e);
      for (int c = 0; c < 2; ++c) Bt[j].col(c) = transport(t_[j], t[j], B[j].col(c));
    }
    return gradient(t, Bt, theta);
  };
  Eigen::MatrixXd H = centralDifferences(n, moved, 1e-6);
  // The semi-tangential tip moment: V = -M . theta(R_tip R_eq^T), second differences in long double.
  if (M_.norm() > 0.0) {
    const Eigen::Matrix<long double, 3, 3> Req = tipFrameT<long double>(tb, d1b, t_, theta_eq);
    const V3<long double> M = M_.cast<long double>();
    auto V = [&](int a, double da, int b, double db) {
      std::vector<Vec3> t = t_;
      long double theta = theta_eq;
      for (int pass = 0; pass < 2; ++pass) {
        const int q = pass == 0 ? a : b;
        const double d = pass == 0 ? da : db;
        if (q < 0 || d == 0.0) continue;
        if (q == 2 * N) {
          theta += d;
        } else {
          Eigen::Vector2d e = Eigen::Vector2d::Zero();
          e[q % 2] = d;
          t[q / 2] = expMap(t[q / 2], basisOf(t_[q / 2]) * e);
        }
      }
      const Eigen::Matrix<long double, 3, 3> R = tipFrameT<long double>(tb, d1b, t, theta);
      return -M.dot(logRotation(R * Req.transpose()));
    };
    const double dv = 1e-4;
    for (int a = 0; a < n; ++a) {
      for (int b = a; b < n; ++b) {
        long double v;
        if (a == b) {
          v = (V(a, 2 * dv, -1, 0.0) - 2.0L * V(-1, 0.0, -1, 0.0) + V(a, -2 * dv, -1, 0.0)) / (4.0L * dv * dv);
        } else {
          v = (V(a, dv, b, dv) - V(a, dv, b, -dv) - V(a, -dv, b, dv) + V(a, -dv, b, -dv)) / (4.0L * dv * dv);
        }
        H(a, b) += static_cast<double>(v);
        if (a != b) H(b, a) += static_cast<double>(v);
      }
    }
  }
  return finishHessian(H, nullptr, L_ * L_ / (h_ * A_));
}

// ----------------------------------------------------------------------------------------------------------------

HeldDiscreteRod::HeldDiscreteRod(const Stiffness& k, double length, std::size_t segments)
    : A_(k.A), C_(k.C), L_(length), h_(0.0), N_(std::max<std::size_t>(segments, 1)) {
  h_ = L_ / static_cast<double>(N_);
  t_.assign(N_, Vec3::UnitZ());
}

void HeldDiscreteRod::setBase(const Vec3& position, const Eigen::Matrix3d& frame) {
  base_pos_ = position;
  base_frame_ = frame;
}

void HeldDiscreteRod::setTip(const Vec3& position, const Eigen::Matrix3d& frame) {
  tip_pos_ = position;
  tip_frame_ = frame;
}

void HeldDiscreteRod::setFromNodes(const std::vector<Vec3>& nodes) {
  for (std::size_t j = 0; j < N_ && j + 1 < nodes.size(); ++j) t_[j] = (nodes[j + 1] - nodes[j]).normalized();
}

void HeldDiscreteRod::setTangents(const std::vector<Vec3>& tangents) {
  for (std::size_t j = 0; j < N_ && j < tangents.size(); ++j) t_[j] = tangents[j].normalized();
}

Eigen::Matrix<double, 3, 2> HeldDiscreteRod::tangentBasis(std::size_t j) const { return basisOf(t_[j]); }

double HeldDiscreteRod::twistOf(const std::vector<Vec3>& t) const {
  Vec3 a = base_frame_.col(2).normalized(), u = base_frame_.col(0);
  for (const Vec3& tj : t) {
    u = transport(a, tj, u);
    a = tj;
  }
  const Vec3 te = tip_frame_.col(2).normalized();
  u = transport(a, te, u);
  u = (u - u.dot(te) * te).normalized();
  const Vec3 d1 = tip_frame_.col(0);
  const double ang = std::atan2(u.cross(d1).dot(te), u.dot(d1));
  return ang + kTwoPi * std::round((theta_ref_ - ang) / kTwoPi);
}

double HeldDiscreteRod::twistAngle() const { return twistOf(t_); }

Vec3 HeldDiscreteRod::tipPosition() const {
  Vec3 sum = Vec3::Zero();
  for (const Vec3& t : t_) sum += t;
  return base_pos_ + h_ * sum;
}

double HeldDiscreteRod::constraintResidual() const { return (tipPosition() - tip_pos_).norm() / L_; }

double HeldDiscreteRod::energy() const {
  const Vec3 tb = base_frame_.col(2).normalized(), te = tip_frame_.col(2).normalized();
  double e = 0.0;
  for (std::size_t i = 0; i <= N_; ++i) {
    const Vec3& a = i == 0 ? tb : t_[i - 1];
    const Vec3& b = i == N_ ? te : t_[i];
    e += jointEnergy(i == 0 || i == N_ ? 4.0 * A_ / h_ : 2.0 * A_ / h_, a, b, nullptr, nullptr);
  }
  const double th = twistAngle();
  return e + 0.5 * C_ * th * th / L_;
}

void HeldDiscreteRod::gradientR3(const std::vector<Vec3>& t, std::vector<Vec3>* g) const {
  const Vec3 tb = base_frame_.col(2).normalized(), te = tip_frame_.col(2).normalized();
  g->assign(N_, Vec3::Zero());
  const double m3 = C_ * twistOf(t) / L_;
  Vec3 dummy = Vec3::Zero();
  for (std::size_t i = 0; i <= N_; ++i) {
    const Vec3& a = i == 0 ? tb : t[i - 1];
    const Vec3& b = i == N_ ? te : t[i];
    Vec3* ga = i == 0 ? &dummy : &(*g)[i - 1];
    Vec3* gb = i == N_ ? &dummy : &(*g)[i];
    jointEnergy(i == 0 || i == N_ ? 4.0 * A_ / h_ : 2.0 * A_ / h_, a, b, ga, gb);
    const Vec3 k = m3 * jointK(a, b);
    *ga += k;
    *gb += k;
  }
}

Eigen::VectorXd HeldDiscreteRod::lagrangianGradient() const {
  std::vector<Vec3> g;
  gradientR3(t_, &g);
  Eigen::VectorXd r(2 * N_);
  for (std::size_t j = 0; j < N_; ++j) r.segment<2>(2 * j) = basisOf(t_[j]).transpose() * (g[j] - h_ * lambda_);
  return r;
}

double HeldDiscreteRod::gradientNorm() const {
  const double scale = h_ * (lambda_.norm() + A_ / (L_ * L_));
  return lagrangianGradient().lpNorm<Eigen::Infinity>() / scale;
}

void HeldDiscreteRod::retract(const Eigen::VectorXd& xi) {
  for (std::size_t j = 0; j < N_; ++j) t_[j] = expMap(t_[j], basisOf(t_[j]) * xi.segment<2>(2 * j));
}

Eigen::MatrixXd HeldDiscreteRod::constraintJacobian() const {
  Eigen::MatrixXd G(3, 2 * N_);
  for (std::size_t j = 0; j < N_; ++j) G.block<3, 2>(0, 2 * j) = h_ * basisOf(t_[j]);
  return G;
}

Eigen::MatrixXd HeldDiscreteRod::lagrangianHessian() {
  const int n = static_cast<int>(2 * N_);
  std::vector<Mat32> B(N_);
  for (std::size_t j = 0; j < N_; ++j) B[j] = basisOf(t_[j]);
  std::vector<Vec3> g;
  auto moved = [&](int b, double d) {
    std::vector<Vec3> t = t_;
    std::vector<Mat32> Bt = B;
    const int j = b / 2;
    Eigen::Vector2d e = Eigen::Vector2d::Zero();
    e[b % 2] = d;
    t[j] = expMap(t_[j], B[j] * e);
    for (int c = 0; c < 2; ++c) Bt[j].col(c) = transport(t_[j], t[j], B[j].col(c));
    gradientR3(t, &g);
    Eigen::VectorXd r(n);
    for (std::size_t i = 0; i < N_; ++i) r.segment<2>(2 * i) = Bt[i].transpose() * (g[i] - h_ * lambda_);
    return r;
  };
  return centralDifferences(n, moved, 1e-6);
}

DiscreteRodResult HeldDiscreteRod::solve(const DiscreteRodOptions& opt) {
  DiscreteRodResult res;
  const Eigen::Index n = static_cast<Eigen::Index>(2 * N_);
  for (int it = 0; it < opt.max_iterations; ++it) {
    const double gn = gradientNorm(), cn = constraintResidual();
    res.residual = std::max(gn, cn);
    if (!std::isfinite(res.residual)) {
      res.message = "residual is not finite";
      return res;
    }
    if (res.residual <= opt.tolerance) {
      res.converged = true;
      return res;
    }
    // KKT system on the range of the constraint Jacobian (rank 2 for a straight rod: the axial force is kept).
    const Eigen::MatrixXd G = constraintJacobian();
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(G, Eigen::ComputeThinU);
    const Eigen::Vector3d sv = svd.singularValues();
    int r = 0;
    for (int i = 0; i < 3; ++i)
      if (sv[i] > 1e-9 * sv[0]) ++r;
    const Eigen::MatrixXd U = svd.matrixU().leftCols(r);
    const Eigen::MatrixXd Gr = U.transpose() * G;
    const Eigen::VectorXd cr = U.transpose() * (tipPosition() - tip_pos_);
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + r, n + r);
    K.topLeftCorner(n, n) = lagrangianHessian();
    K.topRightCorner(n, r) = -Gr.transpose();
    K.bottomLeftCorner(r, n) = Gr;
    Eigen::VectorXd rhs(n + r);
    rhs.head(n) = -lagrangianGradient();
    rhs.tail(r) = -cr;
    const Eigen::VectorXd step = K.fullPivLu().solve(rhs);
    ++res.iterations;
    if (!step.allFinite()) {
      res.message = "singular KKT system";
      return res;
    }
    Eigen::VectorXd xi = step.head(n);
    double mx = 0.0;
    for (std::size_t j = 0; j < N_; ++j) mx = std::max(mx, xi.segment<2>(2 * j).norm());
    const double scale = mx > opt.max_rotation ? opt.max_rotation / mx : 1.0;
    retract(scale * xi);
    lambda_ += scale * (U * step.tail(r));
  }
  res.residual = std::max(gradientNorm(), constraintResidual());
  res.converged = res.residual <= opt.tolerance;
  if (!res.converged) res.message = "no convergence within max_iterations";
  return res;
}

DiscreteHessian HeldDiscreteRod::hessian() {
  const Eigen::MatrixXd G = constraintJacobian();
  const Eigen::Index n = G.cols();
  // Null space of G: the variations that keep the tip position (to first order).
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(G.transpose());
  qr.setThreshold(1e-9);
  const Eigen::Index r = qr.rank();
  const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(n, n);
  const Eigen::MatrixXd Z = Q.rightCols(n - r);
  return finishHessian(lagrangianHessian(), &Z, L_ * L_ / (h_ * A_));
}

HeldDiscreteRod heldDiscreteRodFrom(const Stiffness& k, double length, const std::vector<CosseratState>& states) {
  const std::size_t N = states.size() > 1 ? states.size() - 1 : 1;
  HeldDiscreteRod dr(k, length, N);
  dr.setBase(states.front().r, states.front().D);
  dr.setTip(states.back().r, states.back().D);
  std::vector<Vec3> x(states.size());
  for (std::size_t j = 0; j < states.size(); ++j) x[j] = states[j].r;
  dr.setFromNodes(x);
  dr.setForce(states.front().n);
  const CosseratState& s0 = states.front();
  dr.setTwistReference(s0.m.dot(s0.D.col(2)) * length / k.C);
  return dr;
}

}  // namespace helix_rod::core
