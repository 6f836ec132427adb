// The clamped rod's chart: base wrench -> the whole rod in closed form (clamped.h, physics.md §10).
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "helix_rod/equilibria/clamped.h"
#include "helix_rod/util.h"

#include "clamped_impl.h"

namespace helix_rod::core {

namespace {

constexpr double kMaxForce = 1e10;   // |n| L^2/A
constexpr double kMaxMoment = 1e8;   // |m(0)| L/A

std::string vecStr(const Vec3& v) {
  std::ostringstream os;
  os.precision(17);
  os << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return os.str();
}

ClampedRod failRod(const Rod& rod, const std::string& why) {
  ClampedRod c;
  c.rod = rod;
  c.ok = false;
  c.status = Status::INVALID_INPUT;
  c.message = why;
  return c;
}

/// (x - sin x)/x^3, stable for small x.
double xMinusSinOverCube(double x) {
  const double x2 = x * x;
  if (x2 < 1e-2) return 1.0 / 6.0 - x2 / 120.0 + x2 * x2 / 5040.0 - x2 * x2 * x2 / 362880.0;
  return (x - std::sin(x)) / (x2 * x);
}

/// sin(x)/x.
double sinc(double x) { return std::fabs(x) < 1e-4 ? 1.0 - x * x / 6.0 : std::sin(x) / x; }

/// The COUPLE/STRAIGHT forms: Q(s) = exp(s [w]x) Rx(c3 s), r(s) = s x + b (w x x) + c w x (w x x).
Pose couplePose(const ClampedRod& c, double s) {
  Pose P;
  const Vec3& w = c.omega;
  const double wn = w.norm();
  const double x = wn * s;
  const Vec3 ex = Vec3::UnitX();
  const double sh = sinc(0.5 * x);
  const double b = 0.5 * s * s * sh * sh;  // (1 - cos ws)/w^2
  const double cc = s * s * s * xMinusSinOverCube(x);  // (ws - sin ws)/w^3
  const Vec3 wx = w.cross(ex);
  P.position = s * ex + b * wx + cc * w.cross(wx);
  const Quat qw = wn > 0.0 ? Quat(Eigen::AngleAxisd(x, w / wn)) : Quat::Identity();
  const Quat qt(Eigen::AngleAxisd(c.c3 * s, ex));
  P.orientation = (qw * qt).normalized();
  return P;
}

}  // namespace

namespace {

/// clampedRod's STRAIGHT and COUPLE forms (@p straight: n and m(0) along d3 exactly; else the force negligible).
ClampedRod straightOrCouple(ClampedRod c, bool straight) {
  const double A = c.rod.stiffness.A, C = c.rod.stiffness.C;
  const Vec3& m0 = c.base_moment;
  const Vec3 ex = Vec3::UnitX();
  const double mx = m0.x();
  const double mperp2 = m0.y() * m0.y() + m0.z() * m0.z();  // |m(0) x x|^2
  c.form = straight ? ClampedForm::STRAIGHT : ClampedForm::COUPLE;
  c.omega = m0 / A;
  c.c3 = (1.0 / C - 1.0 / A) * mx;
  c.status = (straight || mperp2 == 0.0) ? Status::STRAIGHT : Status::OK;
  c.axis = (straight || m0.norm() == 0.0) ? ex : Vec3(m0 / m0.norm());
  c.constants = EllipticConstants{mperp2 / (A * A), m0.norm() / A, mx / A, 0.0};
  c.ok = true;
  return c;
}

/// clampedRod's ELLIPTIC form: the base point of the orbit in the accurate forms of EllipticBasePoint.
ClampedRod ellipticRod(const Rod& rod, ClampedRod c, const Vec3& n, const Vec3& m0) {
  const double A = rod.stiffness.A, L = rod.length;
  const Vec3 ex = Vec3::UnitX();
  c.form = ClampedForm::ELLIPTIC;
  const detail::ChartBase<double> cb = detail::chartBase(n, m0, A);
  const EllipticBasePoint& b = cb.b;
  const Vec3& k = cb.k;
  c.axis = k;
  const EllipticThrough th = prepareEllipticThrough(rod.stiffness, b);
  if (!th.curve.ok) {
    c = failRod(rod, "the closed form cannot represent this base wrench: " + th.curve.message);
    c.base_force = n;
    c.base_moment = m0;
    return c;
  }
  c.curve = th.curve;
  c.u0 = th.u0;
  // The half-period integrals only when the rod's span [u0, u0 + lambda L] leaves (-K, K) (u0 itself is inside).
  {
    const double uL = c.u0 + c.curve.lambda * L;
    if (!(std::fabs(uL) < c.curve.K)) ellipticHalves(&c.curve);
  }
  c.constants = th.curve.constants;
  c.roots = th.curve.roots;
  c.k2 = th.curve.k2;
  c.base_point = evaluatePhase(c.curve, c.u0);
  if (!c.base_point.ok) {
    c = failRod(rod, "the closed form is not finite at the base (phase " + std::to_string(th.u0) + ")");
    c.base_force = n;
    c.base_moment = m0;
    return c;
  }
  // G = G_k Rz(gamma) (clamped_impl.h).
  const Quat Gk = detail::fromZ(k);
  c.to_base = detail::chartRotation(cb, m0, Gk, Vec3(c.base_point.frame * ex), ellipticMoment(c.curve, c.base_point));
  c.frame_right = (c.base_point.frame.conjugate() * c.to_base.conjugate()).normalized();
  // A base wrench is exact only to its rounding: a helix's own base wrench, rotated into a clamp frame, comes back
  // with k^2 ~ 1e-17 .. 1e-15 (theta oscillating by that much); below kHelixK2 the rod is reported as the helix (OK).
  c.status = (c.curve.is_helix || c.curve.k2 <= kHelixK2) ? Status::OK : Status::GENERAL;
  c.ok = true;
  return c;
}

}  // namespace

ClampedRod clampedRod(const Rod& rod, const Vec3& n, const Vec3& m0) {
  const std::string re = rodError(rod);
  if (!re.empty()) return failRod(rod, re);
  if (!(n.allFinite() && m0.allFinite()))
    return failRod(rod, "base wrench not finite (NaN or Inf): n = " + vecStr(n) + ", m(0) = " + vecStr(m0));
  const double A = rod.stiffness.A, L = rod.length;
  const double nh = n.norm() * L * L / A, mh = m0.norm() * L / A;
  if (!(nh <= kMaxForce && mh <= kMaxMoment))
    return failRod(rod, "base wrench beyond the supported range (|n| L^2/A <= 1e10, |m(0)| L/A <= 1e8): |n| L^2/A = " +
                            std::to_string(nh) + ", |m(0)| L/A = " + std::to_string(mh));
  ClampedRod c;
  c.rod = rod;
  c.base_force = n;
  c.base_moment = m0;
  // STRAIGHT: n and m(0) along d3 exactly; COUPLE: the force negligible (|n| L^2/A <= 1e-16).
  const bool straight = n.y() == 0.0 && n.z() == 0.0 && m0.y() == 0.0 && m0.z() == 0.0;
  if (straight || nh <= kCoupleCut) return straightOrCouple(c, straight);

  // ELLIPTIC: the base point of the orbit in the accurate forms of EllipticBasePoint.
  return ellipticRod(rod, c, n, m0);
}

ClampedRod segmentedClampedRod(const Rod& rod, const Vec3& n, const Vec3& m0, const std::vector<Pose>& starts) {
  ClampedRod c = clampedRod(rod, n, m0);
  if (!c.ok) return c;
  const int K = static_cast<int>(starts.size());
  if (K < 2) return failRod(rod, "a segmented chart needs at least 2 segments");
  Rod sub = rod;
  sub.length = rod.length / K;
  auto segs = std::make_shared<std::vector<ClampedSegment>>(static_cast<std::size_t>(K));
  for (int k = 0; k < K; ++k) {
    ClampedSegment& g = (*segs)[static_cast<std::size_t>(k)];
    g.s0 = k * sub.length;
    g.start.position = k == 0 ? Vec3::Zero() : starts[static_cast<std::size_t>(k)].position;
    g.start.orientation = k == 0 ? Quat::Identity() : starts[static_cast<std::size_t>(k)].orientation.normalized();
    const Eigen::Matrix3d R = g.start.orientation.toRotationMatrix();
    const Vec3 mk = m0 - g.start.position.cross(n);  // m(s) = m(0) - r(s) x n
    g.chart = clampedRod(sub, R.transpose() * n, R.transpose() * mk);
    if (!g.chart.ok) return failRod(rod, "segment " + std::to_string(k) + " of a segmented chart: " + g.chart.message);
  }
  c.segments = segs;
  return c;
}

namespace {

/// The segment of a segmented chart that holds arc length @p s (the first below 0, the last beyond L).
const ClampedSegment& segmentAt(const ClampedRod& c, double s) {
  const std::vector<ClampedSegment>& g = *c.segments;
  const double h = c.rod.length / static_cast<double>(g.size());
  const double k = std::floor(s / h);
  const std::size_t i = k <= 0.0 ? 0 : std::min(g.size() - 1, static_cast<std::size_t>(k));
  return g[i];
}

}  // namespace

Pose clampedPose(const ClampedRod& c, double s) {
  if (!c.ok || !std::isfinite(s)) return Pose{};
  if (c.segments) {
    const ClampedSegment& g = segmentAt(c, s);
    const Pose P = clampedPose(g.chart, s - g.s0);
    return Pose{g.start.position + g.start.orientation * P.position, (g.start.orientation * P.orientation).normalized()};
  }
  if (c.form != ClampedForm::ELLIPTIC) return couplePose(c, s);
  const EllipticPhasePoint q = evaluatePhase(c.curve, c.u0 + c.curve.lambda * s);
  if (!q.ok) return Pose{};
  Pose P;
  detail::chartPose(c.curve, c.base_point, q, c.to_base, c.frame_right, &P.position, &P.orientation);
  return P;
}

CosseratState clampedState(const ClampedRod& c, double s) {
  CosseratState st;
  const Pose P = clampedPose(c, s);
  st.r = P.position;
  const Eigen::Matrix3d Q = P.orientation.toRotationMatrix();
  st.D.col(0) = Q.col(1);
  st.D.col(1) = Q.col(2);
  st.D.col(2) = Q.col(0);
  st.n = c.base_force;
  st.m = c.base_moment - st.r.cross(c.base_force);
  return st;
}

void sampleClamped(const ClampedRod& c, std::size_t n, std::vector<CenterlineSample>* out) {
  n = std::max<std::size_t>(n, 2);
  out->resize(n);
  const double L = c.rod.length;
  for (std::size_t i = 0; i < n; ++i) {
    const double s = (i + 1 == n) ? L : L * static_cast<double>(i) / static_cast<double>(n - 1);
    const Pose P = clampedPose(c, s);
    (*out)[i].s = s;
    (*out)[i].position = P.position;
    (*out)[i].orientation = P.orientation;
  }
}

double clampedEnergy(const ClampedRod& c) {
  if (!c.ok) return 0.0;
  if (c.segments) {
    double E = 0.0;
    for (const ClampedSegment& g : *c.segments) E += clampedEnergy(g.chart);
    return E;
  }
  const double A = c.rod.stiffness.A, C = c.rod.stiffness.C, L = c.rod.length;
  const Vec3& m0 = c.base_moment;
  if (c.form != ClampedForm::ELLIPTIC) {
    const double m3 = m0.x(), mp2 = m0.y() * m0.y() + m0.z() * m0.z();
    return 0.5 * L * (mp2 / A + m3 * m3 / C);
  }
  // (A/2) integral kappa^2 + (C/2) u3^2 L, kappa^2 = (a - p g0) + (l - m)(l + m) + p (g0 - g).
  const EllipticCurve& cv = c.curve;
  const EllipticConstants& k = cv.constants;
  const EllipticPhasePoint q = evaluatePhase(cv, c.u0 + cv.lambda * L);
  const double dzeta = q.zeta - c.base_point.zeta;
  const double g0 = c.base_point.g;
  const double mu2 = c.base_point.apg;
  const double bend = (mu2 + cv.lmm * cv.lpm) * L + k.p * (g0 * L - dzeta);
  const double u3 = cv.twist_rate;
  return std::max(0.0, 0.5 * A * bend) + 0.5 * C * u3 * u3 * L;
}

double clampedMaxCurvature(const ClampedRod& c) {
  if (!c.ok) return 0.0;
  if (c.segments) {
    double k = 0.0;
    for (const ClampedSegment& g : *c.segments) k = std::max(k, clampedMaxCurvature(g.chart));
    return k;
  }
  const double A = c.rod.stiffness.A;
  if (c.form != ClampedForm::ELLIPTIC) {
    const Vec3& m0 = c.base_moment;
    return std::sqrt(m0.y() * m0.y() + m0.z() * m0.z()) / A;
  }
  const EllipticCurve& cv = c.curve;
  const double uL = c.u0 + cv.lambda * c.rod.length;
  double apg = std::max(c.base_point.apg, evaluatePhase(cv, uL).apg);
  // A turning point g1 (largest a - p g) inside [u0, uL]: u = 2 K j.
  bool g1_inside = false;
  if (std::isfinite(cv.K) && cv.K > 0.0)
    g1_inside = std::floor(uL / (2.0 * cv.K)) >= std::ceil(c.u0 / (2.0 * cv.K));
  else
    g1_inside = c.u0 <= 0.0 && uL >= 0.0;
  if (g1_inside) apg = std::max(apg, cv.apg1);
  return std::sqrt(std::max(0.0, apg + cv.lmm * cv.lpm));
}

std::size_t clampedSampleCount(const ClampedRod& c, double tolerance, std::size_t min_samples,
                               std::size_t max_samples) {
  min_samples = std::max<std::size_t>(min_samples, 2);
  max_samples = std::max(max_samples, min_samples);
  const double kappa = clampedMaxCurvature(c);
  if (!(kappa > 0.0) || !(tolerance > 0.0)) return min_samples;
  // Sagitta of an arc of curvature kappa over a chord h: kappa h^2/8 <= tol.
  const double h = std::sqrt(8.0 * tolerance / kappa);
  const double n = std::ceil(c.rod.length / h) + 1.0;
  if (!(n < static_cast<double>(max_samples))) return max_samples;
  return std::max(min_samples, static_cast<std::size_t>(n));
}

}  // namespace helix_rod::core
