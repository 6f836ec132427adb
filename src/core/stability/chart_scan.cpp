// The conjugate-point scans on the chart's derivative (chart_scan.h). Scaled variables as everywhere in the test
// (length L, force A/L^2, moment A/L; jacobi.h).
#include "chart_scan.h"

#include <Eigen/LU>
#include <Eigen/SVD>

#include <cmath>

#include "integrated.h"

namespace helix_rod::core {
namespace stability_detail {

namespace {

using M6 = Eigen::Matrix<double, 6, 6>;
using M3 = Eigen::Matrix3d;

/// The chart's derivative and state at s, scaled: J = d(r/L, phi)/d(n L^2/A, m(0) L/A), r/L, the tangent, m L/A.
struct ChartPoint {
  M6 J;
  Vec3 r, d3, m;
};

struct Scales {
  double L, A, c;
  Vec3 n, m0;  // scaled
  explicit Scales(const ClampedRod& ch)
      : L(ch.rod.length), A(ch.rod.stiffness.A), c(ch.rod.stiffness.C / ch.rod.stiffness.A),
        n(ch.base_force * (L * L / A)), m0(ch.base_moment * (L / A)) {}
};

bool chartPoint(const ClampedJacobian& CJ, const Scales& sc, double x, ChartPoint* p) {
  Pose P;
  bool ok = false;
  M6 J = CJ.at(x * sc.L, &P, &ok);
  if (!ok) return false;
  J.topRows<3>() /= sc.L;
  J.leftCols<3>() *= sc.A / (sc.L * sc.L);
  J.rightCols<3>() *= sc.A / sc.L;
  p->J = J;
  p->r = P.position / sc.L;
  p->d3 = P.orientation * Vec3::UnitX();
  p->m = sc.m0 - p->r.cross(sc.n);
  return J.allFinite() && p->r.allFinite();
}

/// Modified Gram-Schmidt with a positive diagonal (keeps the sign of the pose block's determinant); false if the
/// columns are dependent.
template <typename Mat>
bool orthonormal(Mat* Z) {
  for (int j = 0; j < Z->cols(); ++j) {
    for (int i = 0; i < j; ++i) Z->col(j) -= Z->col(i).dot(Z->col(j)) * Z->col(i);
    const double nrm = Z->col(j).norm();
    if (!(nrm > 0.0) || !std::isfinite(nrm)) return false;
    Z->col(j) /= nrm;
  }
  return true;
}

/// g = det(X) / sqrt(det(Z^T Z)) of a frame Z whose first NX rows are the pose block X.
template <int NX, typename Mat>
double normalisedDet(const Mat& Z) {
  const double gram = (Z.transpose() * Z).determinant();
  return gram > 0.0 ? Z.template topRows<NX>().determinant() / std::sqrt(gram) : 0.0;
}

/// g and g' at an orthonormal frame Q with Qd = dQ/dx: g = det X, g' = g (tr(X^-1 X') - tr(Q^T Q')).
template <int NX, typename Mat>
double sampleOf(const Mat& Q, const Mat& Qd, double* dg) {
  using Xm = Eigen::Matrix<double, NX, NX>;
  double det, tr;
  detAndTrace<Xm>(Xm(Q.template topRows<NX>()), Xm(Qd.template topRows<NX>()), &det, &tr);
  *dg = det * (tr - Q.cwiseProduct(Qd).sum());
  return det;
}

// ---------------------------------------------------------------------------------------------------------------
// Both ends: the fields (dr, dphi, dn, dm) of the unit base-wrench variations, dm(s) = dm(0) - dr x n - r x dn.

using Z12 = Eigen::Matrix<double, 12, 6>;

Z12 bothFields(const ChartPoint& p, const Scales& sc) {
  Z12 Z;
  for (int j = 0; j < 6; ++j) {
    const Vec3 dr = p.J.col(j).head<3>(), dphi = p.J.col(j).tail<3>();
    const Vec3 dn = j < 3 ? Vec3(Vec3::Unit(j)) : Vec3::Zero(), dm0 = j < 3 ? Vec3::Zero() : Vec3(Vec3::Unit(j - 3));
    Z.col(j) << dr, dphi, dn, dm0 - dr.cross(sc.n) - p.r.cross(dn);
  }
  return Z;
}

Coefficients coefficients(const ChartPoint& p, const Scales& sc) {
  Coefficients q;
  q.d3 = p.d3;
  q.m = p.m;
  q.n = sc.n;
  return q;
}

// ---------------------------------------------------------------------------------------------------------------
// Cantilever: a field with dn = 0 is a combination of the chart's dm(0) columns (a), of the rigid rotation omega
// about the base with its force change undone by the chart's dn columns (-(omega x n)), and of translations (which
// move neither phi nor m): dphi = J_phi,m a + (I + J_phi,n [n]x) omega, dr = J_r,m a + (-[r]x + J_r,n [n]x) omega,
// dm = a + omega x m(0) - dr x n. The tip condition (dphi(L) = w, dm(L) = (1/2) w x m(L) or 0) fixes (a, omega) for
// each w: P (6 x 3) = M^-1 [I; T].

struct CantileverSetup {
  Eigen::Matrix<double, 6, 3> P;  // (a; omega) per unit w
};

void cantileverParts(const ChartPoint& p, const Scales& sc, const Eigen::Matrix<double, 6, 3>& P,
                     Eigen::Matrix<double, 3, 3>* Fphi, Eigen::Matrix<double, 3, 3>* Fr, Eigen::Matrix<double, 3, 3>* Fm) {
  const M3 N = hat(sc.n);
  const M3 Jrn = p.J.block<3, 3>(0, 0), Jrm = p.J.block<3, 3>(0, 3), Jpn = p.J.block<3, 3>(3, 0),
           Jpm = p.J.block<3, 3>(3, 3);
  const Eigen::Matrix<double, 3, 3> Pa = P.topRows<3>(), Pw = P.bottomRows<3>();
  *Fphi = Jpm * Pa + (M3::Identity() + Jpn * N) * Pw;
  *Fr = Jrm * Pa + (-hat(p.r) + Jrn * N) * Pw;
  *Fm = Pa - hat(sc.m0) * Pw + N * *Fr;
}

bool cantileverSetup(const ChartPoint& tip, const Scales& sc, bool semi, CantileverSetup* cs) {
  const M3 N = hat(sc.n), I = M3::Identity();
  const M3 Jrn = tip.J.block<3, 3>(0, 0), Jrm = tip.J.block<3, 3>(0, 3), Jpn = tip.J.block<3, 3>(3, 0),
           Jpm = tip.J.block<3, 3>(3, 3);
  M6 M;
  M.block<3, 3>(0, 0) = Jpm;
  M.block<3, 3>(0, 3) = I + Jpn * N;
  M.block<3, 3>(3, 0) = I + N * Jrm;
  M.block<3, 3>(3, 3) = -hat(sc.m0) + N * (-hat(tip.r) + Jrn * N);
  Eigen::Matrix<double, 6, 3> rhs;
  rhs.topRows<3>() = I;
  rhs.bottomRows<3>() = semi ? M3(-0.5 * hat(tip.m)) : M3::Zero();
  const Eigen::PartialPivLU<M6> lu(M);
  if (!(lu.rcond() > 1e-13)) return false;
  cs->P = lu.solve(rhs);
  return cs->P.allFinite();
}

using Z6 = Eigen::Matrix<double, 6, 3>;

Z6 cantileverFields(const ChartPoint& p, const Scales& sc, const CantileverSetup& cs) {
  M3 Fphi, Fr, Fm;
  cantileverParts(p, sc, cs.P, &Fphi, &Fr, &Fm);
  Z6 Z;
  Z.topRows<3>() = Fphi;
  Z.bottomRows<3>() = Fm;
  return Z;
}

/// Sample spacing: twice the integrated path's largest step (stepCap). Every sample's g and g' are exact (no
/// integration error) and the path has no step control to refine the grid; measured over 23000 random charts (3 rods,
/// |n| L^2/A and |m(0)| L/A log-uniform in [0.05, 40], both boundary kinds) against the integrated path: the same
/// verdicts and first conjugate points (to 2e-10 L); four times the step missed 5 of 3000.
constexpr double kChartSpacing = 2.0;

/// The scan over x = 0 .. horizon in uniform samples of at most h0: fields(x, &Z) gives the frame, slope(x, Q, &Qd)
/// dQ/dx at an orthonormal Q.
template <int NX, typename Zm, typename Fields, typename Slope>
ScanOutcome chartScan(double h0, double horizon, const Fields& fields, const Slope& slope, Zm* Zroot) {
  ScanOutcome out;
  bool failed = false;
  // Both ends (NX = 6): g(0) = 0 and g grows like x^12 from the clamp (RootScanner).
  RootScanner scanner(
      [&](double x) {
        Zm Z;
        if (!fields(x, &Z)) {
          failed = true;
          return 0.0;
        }
        return normalisedDet<NX>(Z);
      },
      NX == 6 ? kBothEndsLeadingPower : 0);
  const int n = std::max(1, static_cast<int>(std::ceil(horizon / h0 - 1e-9)));
  const double h = horizon / n;
  bool found = false;
  for (int k = 0; k <= n && !found; ++k) {
    const double x = k == n ? horizon : k * h;
    // Both ends: J(0) = 0, so g(0) = g'(0) = 0 exactly, not what J(0) rounds to (a sign there would put a sign change
    // in the first interval, at the clamp); the caller has checked the chart's derivative at s = 0.
    double g = 0.0, dg = 0.0;
    if (!(NX == 6 && k == 0)) {
      Zm Q;
      if (!fields(x, &Q)) {
        out.message = "the chart's derivative is not available at s/L = " + std::to_string(x);
        return out;
      }
      if (orthonormal(&Q)) {
        Zm Qd;
        slope(x, Q, &Qd);
        g = sampleOf<NX>(Q, Qd, &dg);
      }
    }
    out.steps = k;
    found = scanner.add(x, g, dg);
    if (failed) {
      out.message = "the chart's derivative failed while locating the conjugate point";
      return out;
    }
  }
  if (!completeScan(&out, scanner, found)) return out;
  if (!fields(out.x_root, Zroot)) {
    out.ok = false;
    out.message = "the chart's derivative is not available at the conjugate point";
  }
  return out;
}

}  // namespace

namespace {

/// The scan of one problem: x = 0 .. horizon, the chart at s = L (s0 + dir x); @p build(point) the fields, @p generator
/// (point) the matrix of their d/dx; the combination is the null vector of the pose block at the root.
template <int NX, typename Zm, typename Build, typename Generator>
ScanOutcome scanOnChart(const ClampedJacobian& J, const Scales& sc, double s0, double dir, double h0, double horizon,
                        const Build& build, const Generator& generator) {
  ChartPoint cur;
  double cur_x = std::nan("");
  auto point = [&](double x) {
    if (!(x == cur_x)) {
      if (!chartPoint(J, sc, s0 + dir * x, &cur)) return false;
      cur_x = x;
    }
    return true;
  };
  auto fields = [&](double x, Zm* Z) {
    if (!point(x)) return false;
    *Z = build(cur);
    return true;
  };
  auto slope = [&](double x, const Zm& Q, Zm* Qd) {
    point(x);
    // Fixed-size 12 x 12 times 12 x 6: Eigen would take its blocked GEMM path (packing, ~5x the arithmetic).
    *Qd = generator(cur).lazyProduct(Q);
  };
  Zm Zr = Zm::Zero();
  ScanOutcome out = chartScan<NX>(h0, horizon, fields, slope, &Zr);
  if (out.ok && out.found) {
    using Xm = Eigen::Matrix<double, NX, NX>;
    Eigen::JacobiSVD<Xm> svd(Xm(Zr.template topRows<NX>()), Eigen::ComputeFullV);
    out.combination = Eigen::VectorXd(svd.matrixV().col(NX - 1).normalized());
  }
  return out;
}

}  // namespace

ScanOutcome scanChartBothClamped(const ClampedJacobian& J, const ClampedRod& c, double horizon, double spacing) {
  const Scales sc(c);
  ChartPoint p0;
  if (!chartPoint(J, sc, 0.0, &p0)) {
    ScanOutcome o;
    o.message = "the chart's derivative is not available";
    return o;
  }
  const double h0 = kChartSpacing * stepCap(coefficients(p0, sc), sc.c, spacing);
  return scanOnChart<6, Z12>(
      J, sc, 0.0, 1.0, h0, horizon, [&](const ChartPoint& p) { return bothFields(p, sc); },
      [&](const ChartPoint& p) { return jacobiMatrix(coefficients(p, sc), sc.c, Vec3::Zero()); });
}

ScanOutcome scanChartCantilever(const ClampedJacobian& J, const ClampedRod& c, bool semi_tangential, double horizon,
                                double spacing) {
  const Scales sc(c);
  ChartPoint tip;
  CantileverSetup cs;
  if (!chartPoint(J, sc, 1.0, &tip) || !cantileverSetup(tip, sc, semi_tangential, &cs)) {
    ScanOutcome o;
    o.message = "the chart's derivative gives no tip fields";
    return o;
  }
  const double h0 = kChartSpacing * stepCap(coefficients(tip, sc), sc.c, spacing);
  // From the tip towards the base: s = L (1 - x), d/dx = -d/ds.
  return scanOnChart<3, Z6>(
      J, sc, 1.0, -1.0, h0, horizon, [&](const ChartPoint& p) { return cantileverFields(p, sc, cs); },
      [&](const ChartPoint& p) { return Eigen::Matrix<double, 6, 6>(-cantileverJacobiMatrix(coefficients(p, sc), sc.c,
                                                                                             Vec3::Zero())); });
}

bool sampleChartMode(const ClampedJacobian& J, const ClampedRod& c, bool cantilever, bool semi_tangential,
                     const Eigen::VectorXd& combination, double x_root, std::size_t n_samples, std::vector<double>* s,
                     std::vector<Vec3>* dr, std::vector<Vec3>* dphi) {
  const Scales sc(c);
  const std::size_t n = n_samples;
  s->assign(n, 0.0);
  dr->assign(n, Vec3::Zero());
  dphi->assign(n, Vec3::Zero());
  CantileverSetup cs;
  ChartPoint p;
  if (cantilever && (!chartPoint(J, sc, 1.0, &p) || !cantileverSetup(p, sc, semi_tangential, &cs))) return false;
  const Vec3 w = combination.head<3>();
  auto field = [&](double x, Vec3* r, Vec3* phi) {  // x: scaled arc length from the base
    if (!chartPoint(J, sc, x, &p)) return false;
    if (!cantilever) {
      const Eigen::Matrix<double, 6, 1> z = p.J * combination.head<6>();
      *r = z.head<3>();
      *phi = z.tail<3>();
      return true;
    }
    M3 Fphi, Fr, Fm;
    cantileverParts(p, sc, cs.P, &Fphi, &Fr, &Fm);
    *r = Fr * w;
    *phi = Fphi * w;
    return true;
  };
  Vec3 r_root = Vec3::Zero(), phi_root;
  if (cantilever && !field(1.0 - x_root, &r_root, &phi_root)) return false;  // the free translation: dr(sigma*) = 0
  for (std::size_t i = 0; i < n; ++i) {
    const double t = n > 1 ? static_cast<double>(i) / static_cast<double>(n - 1) : 0.0;
    (*s)[i] = t;
    if (cantilever ? t < 1.0 - x_root : t > x_root) continue;
    Vec3 r, phi;
    if (!field(t, &r, &phi)) return false;
    (*dr)[i] = r - r_root;
    (*dphi)[i] = phi;
  }
  return true;
}

}  // namespace stability_detail
}  // namespace helix_rod::core
