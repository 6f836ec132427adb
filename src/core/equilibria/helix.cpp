// Helical equilibria: physics.md §3–6, stable forms of §8.
#include "helix_rod/equilibria/helix.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "helix_rod/util.h"

namespace helix_rod::core {

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

inline double sqr(double x) { return x * x; }

/// a b - c d to about 1 ulp (Kahan's algorithm with fma): no cancellation when the two products nearly agree.
inline double diffOfProducts(double a, double b, double c, double d) {
  const double w = c * d;
  const double e = std::fma(-c, d, w);  // exact error of w
  const double f = std::fma(a, b, -w);
  return f + e;
}

/// The cross product u x v with every component to about 1 ulp.
Vec3 accurateCross(const Vec3& u, const Vec3& v) {
  return Vec3(diffOfProducts(u.y(), v.z(), u.z(), v.y()), diffOfProducts(u.z(), v.x(), u.x(), v.z()),
              diffOfProducts(u.x(), v.y(), u.y(), v.x()));
}

/// u . v as if computed in twice the working precision (Ogita-Rump-Oishi Dot2).
double accurateDot(const Vec3& u, const Vec3& v) {
  double sum = 0.0, comp = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double p = u[i] * v[i];
    const double pe = std::fma(u[i], v[i], -p);  // exact error of the product
    const double t = sum + p;
    const double z = t - sum;
    comp += (sum - (t - z)) + (p - z) + pe;  // exact error of the sum (TwoSum) plus the product's
    sum = t;
  }
  return sum + comp;
}

/// x 2^n, rounded once as std::ldexp rounds it: one multiplication by the (normal, exact) double 2^n for
/// |n| < 1000, std::ldexp beyond.
inline double timesPow2(double x, int n) {
  if (n > -1000 && n < 1000) {
    const std::uint64_t bits = static_cast<std::uint64_t>(n + 1023) << 52;
    double p;
    std::memcpy(&p, &bits, sizeof p);
    return x * p;
  }
  return std::ldexp(x, n);
}

/// v scaled by a power of two (exact) so that its largest component is in [0.5, 1); *e receives the exponent.
Vec3 binaryScaled(const Vec3& v, int* e) {
  const double mx = v.cwiseAbs().maxCoeff();
  *e = 0;
  if (mx == 0.0 || !std::isfinite(mx)) return v;
  std::frexp(mx, e);
  return Vec3(timesPow2(v.x(), -*e), timesPow2(v.y(), -*e), timesPow2(v.z(), -*e));
}

/// Relative size of an equation's error: |sum of terms| / sum of |terms| (0 when every term is 0).
double relErr(std::initializer_list<double> terms) {
  double sum = 0.0, mag = 0.0;
  for (double t : terms) {
    sum += t;
    mag += std::fabs(t);
  }
  return mag > 0.0 ? std::fabs(sum) / mag : 0.0;
}

/// Tip-relative position r(s) - r(L) of a helix seed.
Vec3 tipRelative(const HelixSeed& h, const Vec3& e_rho, double L, double s) {
  const double ds = s - L;
  Vec3 d = ds * h.c * h.k;
  if (h.R > 0.0) {
    const double phi = h.omega * ds;
    const double half = std::sin(0.5 * phi);
    d += h.R * (-2.0 * half * half * e_rho + std::sin(phi) * h.e_psi);
  }
  return d;
}

Eigen::Matrix3d frameOf(const Vec3& k, const Vec3& e_rho, const Vec3& e_psi, double sigma, double c, double phi) {
  const double cp = std::cos(phi), sp = std::sin(phi);
  const Vec3 er = cp * e_rho + sp * e_psi;   // e_rho(s)
  const Vec3 ep = -sp * e_rho + cp * e_psi;  // e_psi(s)
  Eigen::Matrix3d D;
  D.col(0) = (sigma * ep + c * k).normalized();
  D.col(1) = -er;
  D.col(2) = D.col(0).cross(D.col(1));
  return D;
}

/// The rotation whose columns are e_rho, e_psi, k (a right-handed frame: e_psi = k x e_rho). Every branch of one
/// load shares it, so the direct solvers compute it once per load.
Quat axisFrame(const Vec3& k, const Vec3& e_rho, const Vec3& e_psi) {
  Eigen::Matrix3d B;
  B.col(0) = e_rho;
  B.col(1) = e_psi;
  B.col(2) = k;
  Quat q(B);
  q.normalize();
  return q;
}

/**
 * The tip frame (tangent, principal normal, binormal) in the axis frame (e_rho, e_psi, k): tangent (0, sin, cos),
 * normal (-1, 0, 0), binormal (0, -cos, sin), i.e. a quarter turn about z followed by the rotation about x by
 * alpha = pi/2 - beta: q = (ca, sa, -sa, ca) / sqrt(2) with ca = cos(alpha/2), sa = sin(alpha/2), formed from
 * cos(alpha) = sin(beta) and sin(alpha) = cos(beta) by the half-angle identity on the side without cancellation.
 */
Quat tipInAxisFrame(double sigma, double c) {
  double ca, sa;
  if (sigma >= 0.0) {
    ca = std::sqrt(0.5 * (1.0 + std::min(sigma, 1.0)));
    sa = 0.5 * c / ca;
  } else {
    sa = std::sqrt(0.5 * (1.0 - std::max(sigma, -1.0)));
    ca = 0.5 * c / sa;
  }
  const double r = std::sqrt(0.5);
  return Quat(r * ca, r * sa, -r * sa, r * ca);
}

/// The signed tip angle and the fields made from it.
void applyBeta(double beta, HelixBranch* b) {
  b->beta = beta;
  b->theta = std::fabs(beta);
  b->helix_angle = 0.5 * kPi - b->theta;
}

/// What a branch reports about its own accuracy: fold measure, root type and condition.
void applyQuality(double fold_measure, double condition, HelixBranch* b) {
  b->fold_measure = fold_measure;
  b->condition = std::isfinite(condition) ? std::max(1.0, condition) : 1e300;
  b->root_type = fold_measure < 1e-6 ? RootType::FOLD : RootType::SIMPLE;
}

/// Every scalar field of a branch but those of applyQuality (not the poses and the axis point): cheap, no
/// trigonometry (the caller passes beta = atan2(sigma, c), or fills it later by applyBeta).
void fillScalars(const Rod& rod, const HelixSeed& h, double beta, HelixBranch* out) {
  const double A = rod.stiffness.A, C = rod.stiffness.C, L = rod.length;
  HelixBranch& b = *out;
  b.status = h.status;
  b.length = L;
  b.sin_beta = h.sigma;
  b.cos_beta = h.c;
  applyBeta(beta, &b);
  b.radius = h.R;
  b.omega = h.omega;
  b.chi = h.omega > 0.0 ? 1 : (h.omega < 0.0 ? -1 : (h.sigma > 0.0 ? 1 : (h.sigma < 0.0 ? -1 : 0)));
  b.axial_force = h.F;
  b.axial_moment = h.M_par;
  const double FR = h.F * h.R;  // m_perp = F R e_psi
  b.twist_moment = h.has_twist_moment ? h.twist_moment : h.M_par * h.c + FR * h.sigma;  // (4)
  b.twist_rate = b.twist_moment / C;
  b.curvature = h.sigma * h.omega;  // sin^2(theta)/R >= 0
  b.torsion = h.c * h.omega;
  b.turns = L * std::fabs(h.omega) / (2.0 * kPi);
  b.pitch = (h.omega != 0.0) ? 2.0 * kPi * h.c / std::fabs(h.omega) : 0.0;
  const double hc = h.sigma * h.c;
  b.handedness = (h.R > 0.0 && hc != 0.0) ? (hc > 0.0 ? 1 : -1) : 0;
  b.tension = h.F * h.c > 0.0;
  b.axis_direction = h.k;
  b.e_psi_tip = h.e_psi;

  // Paper constants (physics.md §6), zeta axis = k.
  if (h.has_constants) {
    b.a = h.a, b.l = h.l, b.m = h.m, b.p = h.p;
  } else {
    b.p = 2.0 * h.F / A;
    b.l = h.M_par / A;
    b.m = b.twist_moment / A;
    b.a = sqr(FR / A) + b.p * h.c;
  }
  // Roots of f ascending: the double root c and, when p != 0, g3.
  double* r = b.roots.values.data();
  r[0] = r[1] = h.c;
  b.roots.count = 2;
  if (b.p != 0.0) {
    const double g3 = (b.a + b.l * b.l) / b.p - 2.0 * h.c;
    if (g3 < h.c) {
      r[2] = h.c;
      r[0] = g3;
    } else {
      r[2] = g3;
    }
    b.roots.count = 3;
  }

  b.energy = 0.5 * L * (A * sqr(b.curvature) + sqr(b.twist_moment) / C);

  // Equilibrium residual: (1), (2) in the w-form A w^2 - M_par w + F cos = 0, and (4).
  const double r1 = relErr({h.M_par, -A * h.sigma * h.sigma * h.omega, -C * b.twist_rate * h.c});
  const double r2 = h.R > 0.0 ? relErr({A * h.omega * h.omega, -h.M_par * h.omega, h.F * h.c}) : 0.0;
  const double r4 = relErr({C * b.twist_rate, -h.M_par * h.c, -FR * h.sigma});
  b.residual = std::max({r1, r2, r4});
}

/// Normalises a quaternion whose norm is 1 to a few ulps (a product of unit quaternions): one Newton step of
/// 1/sqrt(n^2) at 1, q (3 - n^2) / 2, exact to O((n^2 - 1)^2), i.e. to rounding, without a square root or division.
inline void nearUnitNormalize(Quat* q) {
  const double n2 = q->squaredNorm();
  q->coeffs() *= 1.5 - 0.5 * n2;
}

/**
 * The poses and the axis point of a branch whose scalars are filled; @p frame = axisFrame(k, e_rho, e_psi).
 * The base frame is the tip frame turned about k by phi = -omega L (physics.md §3), so one sincos(phi/2) gives the
 * base position (sin^2(phi/2) and sin(phi) = 2 sin(phi/2) cos(phi/2)) and that rotation's quaternion.
 */
void fillGeometry(const HelixSeed& h, const Vec3& e_rho, const Quat& frame, double L, HelixBranch* out) {
  HelixBranch& b = *out;
  b.e_rho_tip = e_rho;
  double sh = 0.0, ch = 1.0;  // sin, cos of phi/2
  Vec3 d0 = -L * h.c * h.k;   // r(0) - r(L)
  if (h.R > 0.0) {
    const double half = -0.5 * h.omega * L;
    sh = std::sin(half);
    ch = std::cos(half);
    d0 += h.R * (-2.0 * sh * sh * e_rho + 2.0 * sh * ch * h.e_psi);
  }
  b.tip_pose.position = -d0;
  b.base_pose.position = Vec3::Zero();
  b.axis_point = -h.R * e_rho - d0;
  b.tip_pose.orientation = frame * tipInAxisFrame(h.sigma, h.c);
  nearUnitNormalize(&b.tip_pose.orientation);
  const Quat turn(ch, sh * h.k.x(), sh * h.k.y(), sh * h.k.z());  // about k by phi
  b.base_pose.orientation = turn * b.tip_pose.orientation;
  nearUnitNormalize(&b.base_pose.orientation);
}

}  // namespace

HelixBranch buildBranch(const Rod& rod, const HelixSeed& h) {
  HelixBranch b;
  fillScalars(rod, h, std::atan2(h.sigma, h.c), &b);
  applyQuality(h.fold_measure, h.condition, &b);
  // Geometry. e_rho at the tip: e_psi = k x e_rho  =>  e_rho = e_psi x k.
  const Vec3 e_rho = h.e_psi.cross(h.k);
  fillGeometry(h, e_rho, axisFrame(h.k, e_rho, h.e_psi), rod.length, &b);
  return b;
}

namespace {

double wrapPi(double x) { return std::fabs(x) <= kPi ? x : std::remainder(x, 2.0 * kPi); }

/// 0 when every argument is finite, NaN otherwise (x - x is 0 for finite x, NaN for Inf and NaN): one pass
/// without branches over many fields.
inline double nonFinite(std::initializer_list<double> v) {
  double acc = 0.0;
  for (double x : v) acc += x - x;
  return acc;
}

/// Every scalar field of a branch is finite (loads far outside any rod's range can overflow derived quantities
/// such as the energy or the paper's constants even when the inputs are finite).
bool scalarsFinite(const HelixBranch& b) {
  const double* r = b.roots.values.data();
  return nonFinite({b.beta, b.sin_beta, b.cos_beta, b.radius, b.omega, b.twist_rate, b.axial_force, b.axial_moment,
                    b.twist_moment, b.curvature, b.torsion, b.pitch, b.turns, b.helix_angle, b.fold_measure, b.a,
                    b.l, b.m, b.p, b.energy, b.residual, b.condition, r[0], r[1], r[2]}) == 0.0;
}

/// The poses and the axis point are finite.
bool geometryFinite(const HelixBranch& b) {
  const Vec3& a = b.axis_point;
  const Vec3& t = b.tip_pose.position;
  const Quat& q = b.tip_pose.orientation;
  const Quat& g = b.base_pose.orientation;
  return nonFinite({a.x(), a.y(), a.z(), t.x(), t.y(), t.z(), q.w(), q.x(), q.y(), q.z(), g.w(), g.x(), g.y(),
                    g.z()}) == 0.0;
}

bool branchFinite(const HelixBranch& b) { return scalarsFinite(b) && geometryFinite(b); }

constexpr double kMaxResidual = 1e-10;

constexpr const char* kOverflow = "load out of range: a derived quantity (energy, curvature, the paper's constants) "
                                  "overflows double precision";
constexpr const char* kUnderflow =
    "load out of range: the twist or moment underflows double precision (residual above 1e-10)";

bool finite3(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

}  // namespace

std::string rodError(const Rod& rod) {
  const Stiffness& s = rod.stiffness;
  if (!(std::isfinite(s.A) && s.A > 0.0)) return "invalid rod: bending stiffness A must be finite and > 0";
  if (!(std::isfinite(s.C) && s.C > 0.0)) return "invalid rod: torsional stiffness C must be finite and > 0";
  if (!(std::isfinite(rod.length) && rod.length > 0.0)) return "invalid rod: length must be finite and > 0";
  return {};
}

namespace {

/// Normalised quartic in sigma = sin(beta): P(s) = s^2 ((Z s - Y)^2 + X^2) - X^2 (physics.md §4 times Z^2).
struct Quartic {
  double X, Y, Z;
  double P(double s) const { return s * s * (sqr(Z * s - Y) + X * X) - X * X; }
  double dP(double s) const { return 2.0 * s * (2.0 * Z * Z * s * s - 3.0 * Y * Z * s + Y * Y + X * X); }
  double mag(double s) const { return s * s * (sqr(Z * s - Y) + X * X) + X * X; }
  // h(beta) scaled: X cos + Z sin^2 - Y sin, and derivatives in beta.
  double h(double s, double c) const { return X * c + Z * s * s - Y * s; }
  double dh(double s, double c) const { return -X * s + 2.0 * Z * s * c - Y * c; }
};

/// The sign of cos(beta) on an interval of sin(beta) of the isolation (constant on it): cos = s (Y - Z s) / X.
double cosSignOn(const Quartic& q, double lo, double hi) {
  const double mid = 0.5 * (lo + hi);
  return mid * (q.Y - q.Z * mid) >= 0.0 ? 1.0 : -1.0;
}

/// P itself as a function for bracketedRoot (the fallback variable).
struct QuarticInSigma {
  const Quartic& q;
  static constexpr double done_step = 2.0 * kEps;  ///< a Newton step this small (relative) ends the search
  double f(double s) const { return q.P(s); }
  /// Newton step from x (f(x) = fx); NaN when the derivative vanishes.
  double step(double x, double fx) const {
    const double d = q.dP(x);
    return d != 0.0 ? x - fx / d : std::numeric_limits<double>::quiet_NaN();
  }
  double start(double lo, double hi, double, double, double* fx) const {
    *fx = std::numeric_limits<double>::quiet_NaN();
    return 0.5 * (lo + hi);
  }
};

/**
 * h on one half of the circle in the half-angle variable u = tan(beta'/2), beta' = beta (cos(beta) >= 0, e = +1)
 * or beta - pi (cos(beta) <= 0, e = -1), u in [-1, 1]: (1 + u^2)^2 h = H(u) = e X (1 - u^4) + 4 Z u^2 - 2 e Y u (1 + u^2),
 * with sin(beta) = e 2 u / (1 + u^2), cos(beta) = e (1 - u^2) / (1 + u^2).
 *
 * The quartic P in sin(beta) is the product of h on the two halves, so each pair of branches that share
 * |sin(beta)| ~ 0 (beta near 0 and pi) or sin(beta) ~ Y/Z (where cos(beta) changes sign) is a near double root of
 * P, from which Newton in sin(beta) only halves its distance per step (linear convergence, 7 to 15 steps a root on
 * the benchmark loads); in u the two are simple roots of different functions. H is a polynomial (no
 * trigonometry per step), smooth up to u = +-1 (beta = +-pi/2, where sin(beta) has a square-root singularity), and
 * its terms have the sizes of h's (X cos, Z sin^2, Y sin), so its root carries h's own conditioning.
 */
struct HalfAngleQuartic {
  double Xe, Ye, Z;  // e X, e Y, Z
  /// A Halley step this small (relative) ends the search: its error is then ~(1e-7)^3, below rounding (and the
  /// polish in the angle that follows every root corrects any remainder), so the step that would only confirm
  /// convergence is saved.
  static constexpr double done_step = 1e-7;
  double f(double u) const {
    const double u2 = u * u;
    return Xe * (1.0 - u2) * (1.0 + u2) + 4.0 * Z * u2 - 2.0 * Ye * u * (1.0 + u2);
  }
  /// Halley step from u (H(u) = fu; H is a quartic, so H' and H'' cost a few products): cubic convergence, one
  /// step fewer a root than Newton. NaN when the denominator vanishes.
  double step(double u, double fu) const {
    const double u2 = u * u;
    const double d1 = -4.0 * Xe * u2 * u + 8.0 * Z * u - 2.0 * Ye * (1.0 + 3.0 * u2);
    const double d2 = -12.0 * Xe * u2 + 8.0 * Z - 12.0 * Ye * u;
    const double den = 2.0 * d1 * d1 - fu * d2;
    return den != 0.0 ? u - 2.0 * fu * d1 / den : std::numeric_limits<double>::quiet_NaN();
  }
  /// Start of the iteration: of the bracket's secant point and the roots of the quadratic model at u = 0
  /// (4 Z u^2 - 2 e Y u + e X; good for the branches near beta = 0, pi) that lie inside, the one with the smallest
  /// |H| (the midpoint if none does; *fu receives H there, NaN if not evaluated). On the benchmark loads this
  /// takes the iteration from 7-13 steps to 3-4 a root.
  double start(double lo, double hi, double flo, double fhi, double* fu) const {
    double best = 0.5 * (lo + hi), bf = std::numeric_limits<double>::infinity();
    *fu = std::numeric_limits<double>::quiet_NaN();
    auto consider = [&](double x) {
      if (x > lo && x < hi) {
        const double fx = f(x);
        if (std::fabs(fx) < bf) {
          bf = std::fabs(fx);
          best = x;
          *fu = fx;
        }
      }
    };
    if (fhi != flo) consider(lo - flo * (hi - lo) / (fhi - flo));
    const double disc = Ye * Ye - 4.0 * Z * Xe;
    if (disc >= 0.0) {
      const double qq = Ye + std::copysign(std::sqrt(disc), Ye);
      if (qq != 0.0) {
        consider(qq / (4.0 * Z));
        consider(Xe / qq);
      }
    } else if (Ye != 0.0) {
      consider(Xe / (2.0 * Ye));
    }
    return best;
  }
};

/**
 * Root of fn.f in [lo, hi], with flo = f(lo) and fhi = f(hi) of opposite signs: fn.step (Newton, Halley)
 * safeguarded by bisection. A state machine, one iteration per advance(), so that the roots of one load can
 * advance together: their iterations are independent chains of dependent operations (divisions, square roots),
 * which the processor overlaps when they are interleaved (helixRoots).
 */
template <class Fn>
struct BracketSearch {
  Fn fn;
  double lo = 0.0, hi = 0.0, plo = 0.0, x = 0.0, width = 0.0, fstart = 0.0;
  int it = 0;
  bool done = false;
  double root = 0.0;

  BracketSearch() = default;
  BracketSearch(const Fn& f, double lo_, double hi_, double flo, double fhi)
      : fn(f), lo(lo_), hi(hi_), plo(flo), width(hi_ - lo_) {
    x = fn.start(lo, hi, flo, fhi, &fstart);
  }
  void finish(double r) {
    root = r;
    done = true;
  }
  void advance() {
    if (it >= 400) return finish(x);
    const double px = (it == 0 && fstart == fstart) ? fstart : fn.f(x);
    if (px == 0.0) return finish(x);
    if ((px < 0.0) == (plo < 0.0)) {
      lo = x;
      plo = px;
    } else {
      hi = x;
    }
    double xn = fn.step(x, px);
    if (xn != xn) xn = 0.5 * (lo + hi);
    // Bisect when Newton leaves the bracket or the bracket fails to halve every second step (Newton from far
    // off a root like s^4 = X^2, X ~ 1e-50, creeps by 3/4 per step); geometrically while it spans decades.
    // A converged Newton step ends the search (it may round onto the bracket's end x, which is no reason to
    // bisect); and Newton converging from one side leaves the far end fixed, so "the bracket fails to halve"
    // only counts as slow while the step is still a sizeable part of the bracket.
    if (xn >= lo && xn <= hi && std::fabs(xn - x) <= fn.done_step * std::fabs(x)) return finish(xn);
    const bool slow = (it % 2 == 1) && (hi - lo) > 0.5 * width && std::fabs(xn - x) > 0.125 * (hi - lo);
    if (it % 2 == 1) width = hi - lo;
    if (!(xn > lo && xn < hi) || slow) {
      const double alo = std::fabs(lo), ahi = std::fabs(hi);
      if (lo * hi > 0.0 && std::max(alo, ahi) > 4.0 * std::min(alo, ahi)) {
        xn = std::copysign(std::sqrt(alo * ahi), lo);
      } else if ((lo == 0.0 || hi == 0.0) && std::max(alo, ahi) < 1e-3) {
        xn = 0.0625 * (lo + hi);
      } else {
        xn = 0.5 * (lo + hi);
      }
    }
    if (std::fabs(xn - x) <= 2.0 * kEps * std::fabs(x) || hi - lo <= 2.0 * kEps * std::max(std::fabs(lo), std::fabs(hi)))
      return finish(xn);
    x = xn;
    ++it;
  }
};

/// Advances every search of @p v (n of them) until all are done, one iteration of each in turn.
template <class Search>
void advanceTogether(Search* v, int n) {
  for (bool any = true; any;) {
    any = false;
    for (int i = 0; i < n; ++i)
      if (!v[i].done) {
        v[i].advance();
        any = true;
      }
  }
}

/// bracketedRoot alone (one search).
template <class Fn>
double bracketedRoot(const Fn& fn, double lo, double hi, double flo, double fhi) {
  BracketSearch<Fn> s(fn, lo, hi, flo, fhi);
  advanceTogether(&s, 1);
  return s.root;
}

/**
 * The root of P in the isolating interval [lo, hi] of sin(beta) (P(lo), P(hi) of opposite signs; the sign of
 * cos(beta) is constant on it, as 0 and Y/Z are isolation points). Solved in the half-angle variable of that half
 * (HalfAngleQuartic): the interval's ends map to u = e s / (1 + sqrt(1 - s^2)), and the root gives
 * sin(beta) = e 2 u / (1 + u^2) (cos(beta) and the final digits come from the polish in the angle, as for every root:
 * taking cos(beta) from u as well and skipping the polish lost up to 1e-8 near the flat ring).
 * (The search in u is returned unfinished: helixRoots advances the load's searches together.)
 * If rounding leaves H without a sign change on the mapped interval, P itself is solved in sigma; and so it is next
 * to a near fold (@p nearFold: P at a critical point bounding the interval within 1e-4 of its terms), where the two
 * coalescing roots are only determined to ~sqrt(eps) by the rounding of whichever function is solved: there the
 * roots, and which of them the merge below joins, are those of P, as they have always been.
 */
struct IntervalRoot {
  bool half_angle = false;             ///< solved in u (else `s` holds the root of P)
  double e = 1.0;                      ///< the half: sign of cos(beta)
  BracketSearch<HalfAngleQuartic> u;   ///< the search in u
  double s = 0.0;
  double sigma() const { return half_angle ? e * 2.0 * u.root / (1.0 + u.root * u.root) : s; }
};

IntervalRoot rootInInterval(const Quartic& q, double lo, double hi, double plo, double phi, bool nearFold) {
  IntervalRoot r;
  if (!nearFold) {
    const double e = cosSignOn(q, lo, hi);
    auto toU = [e](double s) { return e * s / (1.0 + std::sqrt(std::max(0.0, (1.0 - s) * (1.0 + s)))); };
    double ulo = toU(lo), uhi = toU(hi);
    if (ulo > uhi) std::swap(ulo, uhi);
    const HalfAngleQuartic H{e * q.X, e * q.Y, q.Z};
    const double flo = H.f(ulo), fhi = H.f(uhi);
    if ((flo < 0.0 && fhi > 0.0) || (flo > 0.0 && fhi < 0.0)) {
      r.half_angle = true;
      r.e = e;
      r.u = BracketSearch<HalfAngleQuartic>(H, ulo, uhi, flo, fhi);
      return r;  // advanced by the caller, together with the load's other roots
    }
  }
  r.s = bracketedRoot(QuarticInSigma{q}, lo, hi, plo, phi);
  return r;
}

/**
 * Condition of the root (s, c) of h (docs/stability.md): the coefficients X, Y, Z carry relative errors of a few
 * eps, so h is known to delta_h = kHErr eps (|X c| + Z s^2 + |Y s|); beta is then known to
 * min(delta_h/|h'|, sqrt(2 delta_h/|h''|)) (the second at a fold, h' = 0). Returned relative to eps and to the
 * scales of sin(beta) and cos(beta) (whichever is smaller), with a floor for the rounding of everything else.
 */
double rootCondition(const Quartic& q, double s, double c) {
  constexpr double kHErr = 8.0;
  const double mag = std::fabs(q.X * c) + q.Z * s * s + std::fabs(q.Y * s);
  const double d1 = std::fabs(q.dh(s, c));
  const double d2 = std::fabs(-q.X * c + 2.0 * q.Z * (c * c - s * s) + q.Y * s);
  const double dh = kHErr * kEps * mag;
  double db = d1 > 0.0 ? dh / d1 : std::numeric_limits<double>::infinity();
  if (d2 > 0.0) db = std::min(db, std::sqrt(2.0 * dh / d2));
  if (!std::isfinite(db)) db = 1.0;
  // Relative to sin(beta) and cos(beta): delta sin / |sin| = delta beta |cot|, delta cos / |cos| = delta beta |tan|.
  const double as = std::fabs(s), ac = std::fabs(c);
  // A component within 2 delta beta of 0 has no relative accuracy at all (its sign is uncertain): 1/eps^2.
  auto relOf = [&](double mine, double other) { return mine > 2.0 * db ? other / (mine - db) : 1.0 / (kEps * kEps); };
  const double rel = std::max({1.0, relOf(as, ac), relOf(ac, as)});
  const double k = 16.0 + db * rel / kEps;
  return std::isfinite(k) ? k : 1e300;
}

/// sin(d), cos(d): the series for small |d| (error below 1e-21 relative for |d| < 1e-3), else the library's.
inline void smallSinCos(double d, double* sd, double* cd) {
  if (std::fabs(d) < 1e-3) {
    const double d2 = d * d;
    *sd = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0));
    *cd = 1.0 - 0.5 * d2 * (1.0 - d2 / 12.0);
  } else {
    *sd = std::sin(d);
    *cd = std::cos(d);
  }
}

/// Insertion sort of a short array (a handful of entries; std::sort here trips a GCC -Warray-bounds false positive).
template <class T, class Less>
void smallSort(T* v, int n, Less less) {
  for (int i = 1; i < n; ++i)
    for (int j = i; j > 0 && less(v[j], v[j - 1]); --j) std::swap(v[j], v[j - 1]);
}

/// At most this many roots come out of the isolation below (6 isolation points, 5 intervals); a quartic has 4.
constexpr int kMaxRoots = 11;

/// One root of h: sin and cos of the signed angle.
struct AngleRoot {
  double s, c;
};

/**
 * Orders (sin, cos) pairs as atan2(sin, cos) orders their angles in (-pi, pi], without computing the angles: by
 * the arc [-pi, -pi/2), [-pi/2, pi/2], (pi/2, pi] (a zero sine with its sign, as atan2 reads it: -0 with cos < 0 is
 * -pi), then by sin within it (increasing on the middle arc, decreasing on the other two).
 */
inline int angleArc(const AngleRoot& r) { return r.c >= 0.0 ? 1 : (std::signbit(r.s) ? 0 : 2); }
inline bool angleLess(const AngleRoot& a, const AngleRoot& b) {
  const int ga = angleArc(a), gb = angleArc(b);
  if (ga != gb) return ga < gb;
  return ga == 1 ? a.s < b.s : a.s > b.s;
}

/// Fold measure and condition of a root (what the branch reports about its own accuracy).
struct RootQuality {
  double fold, cond;
};

RootQuality rootQuality(const Quartic& q, const AngleRoot& r) {
  // |h'| relative to the size of its own terms: small only where two roots coalesce, not merely because the
  // root is near beta = 0 or pi (near-straight branches of small-radius helices have h' ~ R).
  const double s = r.s, c = r.c;
  const double dscale = std::fabs(q.X * s) + 2.0 * q.Z * std::fabs(s * c) + std::fabs(q.Y * c);
  return {dscale > 0.0 ? std::fabs(q.dh(s, c)) / dscale : 0.0, rootCondition(q, s, c)};
}

/// cos(beta) for sin(beta) = s on the half where cos has the sign of s (Y - Z s), and the Newton polish in the
/// angle: rotate (s, c) by the Newton step of h, which keeps both small components precise. One step per
/// advance() (the roots of a load are polished together, as their searches in helixRoots).
struct Polish {
  const Quartic* q = nullptr;
  double s = 0.0, c = 0.0, hv = 0.0;
  int it = 0;
  bool done = false;

  Polish() = default;
  Polish(const Quartic& quartic, double sigma) : q(&quartic), s(sigma) {
    const double w = s * (q->Y - q->Z * s);  // sign of cos(beta): cos = s (mu - s)/ft
    c = std::sqrt(std::max(0.0, (1.0 - s) * (1.0 + s)));
    if (w < 0.0) c = -c;
    if (w == 0.0) c = 0.0;
    hv = q->h(s, c);
  }
  void advance() {
    done = true;  // unless the step below is taken and more may follow
    if (it >= 4) return;
    const double hd = q->dh(s, c);
    if (hd == 0.0) return;
    const double d = -hv / hd;
    if (!(std::fabs(d) < 0.05)) return;
    double sd, cd;
    smallSinCos(d, &sd, &cd);
    double s2 = s * cd + c * sd, c2 = c * cd - s * sd;
    // Back onto the unit circle: s2^2 + c2^2 = 1 + delta with |delta| ~ eps, delta formed with fma, so the
    // first-order correction x (1 - delta/2) is exact to O(eps^2), applied with one rounding by fma (no sqrt).
    const double hd2 = -0.5 * std::fma(s2, s2, std::fma(c2, c2, -1.0));
    s2 = std::fma(hd2, s2, s2);
    c2 = std::fma(hd2, c2, c2);
    const double h2 = q->h(s2, c2);
    if (!(std::fabs(h2) < std::fabs(hv))) return;
    s = s2;
    c = c2;
    hv = h2;
    ++it;
    done = std::fabs(d) <= kEps * std::max(1e-300, std::fabs(s));
  }
};

/// The root isolation of h: in order of sin(beta), the isolation points that are roots themselves and the
/// intervals of sin(beta) with a sign change of P (one root each). Shared by helixRoots and wrenchBrackets.
struct Isolation {
  struct Slot {
    bool point;           ///< the root is the isolation point lo itself
    double lo, hi;        ///< the interval of sin(beta) (lo = hi for a point)
    double plo, phi;      ///< P at its ends
    bool near_fold;       ///< a critical point bounding it has P within 1e-4 of its terms (see rootInInterval)
  };
  Slot slot[kMaxRoots];
  int n = 0;
};

Isolation isolate(const Quartic& q) {
  // Isolate: P is monotone between -1, 0, 1 and the zeros of 2 Z^2 s^2 - 3 Y Z s + X^2 + Y^2.
  double pts[8];
  int np = 0;
  pts[np++] = -1.0;
  pts[np++] = 0.0;
  pts[np++] = 1.0;
  double crit[2];
  int nc = 0;
  const double D = q.Y * q.Y - 8.0 * q.X * q.X;
  if (D >= 0.0 && q.Z > 0.0) {
    const double qq = 3.0 * q.Y + std::copysign(std::sqrt(D), q.Y);
    if (qq != 0.0) {
      crit[nc++] = qq / (4.0 * q.Z);
      crit[nc++] = 2.0 * (q.X * q.X + q.Y * q.Y) / (q.Z * qq);
    }
  }
  for (int i = 0; i < nc; ++i)
    if (crit[i] > -1.0 && crit[i] < 1.0 && crit[i] != 0.0) pts[np++] = crit[i];
  // s* = Y / Z, where cos(beta) = s (Y - Z s) / X changes sign: P(s*) = X^2 (s*^2 - 1) < 0. Near-straight helices
  // (X -> 0) have a pair of roots on either side of s*, only ~X apart in s but with opposite cos(beta) (two
  // distinct branches, beta and pi - beta): s* keeps them in separate intervals.
  const double sstar = q.Z > 0.0 ? q.Y / q.Z : 2.0;  // 2: none
  if (q.Z > 0.0) {
    if (sstar > -1.0 && sstar < 1.0 && sstar != 0.0 && std::find(pts, pts + np, sstar) == pts + np) pts[np++] = sstar;
  }
  smallSort(pts, np, [](double a, double b) { return a < b; });

  double pv[8];
  bool crt[8], foldish[8];
  for (int i = 0; i < np; ++i) {
    pv[i] = q.P(pts[i]);
    crt[i] = pts[i] != -1.0 && pts[i] != 0.0 && pts[i] != 1.0 && pts[i] != sstar;
    foldish[i] = crt[i] && std::fabs(pv[i]) <= 1e-4 * q.mag(pts[i]);
  }
  Isolation iso;
  auto crosses = [](double a, double b) { return (a < 0.0 && b > 0.0) || (a > 0.0 && b < 0.0); };
  for (int i = 0; i < np; ++i) {
    // A critical point with P ~ 0 is a (near) double root only if P crosses zero on neither side of it;
    // otherwise the bracketed roots beside it are that pair and the critical point would be a spurious third.
    const bool nearDouble = crt[i] && std::fabs(pv[i]) <= 16.0 * kEps * q.mag(pts[i]) &&
                            !crosses(pv[i - 1], pv[i]) && !crosses(pv[i], pv[i + 1]);
    if (pv[i] == 0.0 || nearDouble) iso.slot[iso.n++] = {true, pts[i], pts[i], pv[i], pv[i], false};
    if (i + 1 < np && crosses(pv[i], pv[i + 1]))
      iso.slot[iso.n++] = {false, pts[i], pts[i + 1], pv[i], pv[i + 1], foldish[i] || foldish[i + 1]};
  }
  return iso;
}

/// All signed-angle roots of h, ascending in sigma (before sorting by beta); returns their number.
int helixRoots(const Quartic& q, AngleRoot* out) {
  const Isolation iso = isolate(q);
  // The roots in order of s: isolation points that are roots themselves, and one root per interval with a sign
  // change (whose searches in u then advance together).
  IntervalRoot ivs[kMaxRoots];
  int niv = 0;
  double sig[kMaxRoots];
  int from[kMaxRoots];  // -1: sig is an isolation point; else the interval root it comes from
  const int ns = iso.n;
  for (int k = 0; k < ns; ++k) {
    const Isolation::Slot& sl = iso.slot[k];
    if (sl.point) {
      from[k] = -1;
      sig[k] = sl.lo;
    } else {
      ivs[niv] = rootInInterval(q, sl.lo, sl.hi, sl.plo, sl.phi, sl.near_fold);
      from[k] = niv++;
    }
  }
  for (bool any = true; any;) {
    any = false;
    for (int j = 0; j < niv; ++j)
      if (ivs[j].half_angle && !ivs[j].u.done) {
        ivs[j].u.advance();
        any = true;
      }
  }
  for (int k = 0; k < ns; ++k)
    if (from[k] >= 0) sig[k] = ivs[from[k]].sigma();
  smallSort(sig, ns, [](double a, double b) { return a < b; });
  // Merge roots that coincide to the precision a double root allows (a fold).
  // Only roots on the same side of s* (the same sign of cos(beta)) can be one fold.
  double merged[kMaxRoots];
  int nm = 0;
  auto cosSign = [&](double s) { const double w = s * (q.Y - q.Z * s); return w > 0.0 ? 1 : (w < 0.0 ? -1 : 0); };
  // Compared in the angle, not in s: near s = +-1 roots 1e-8 apart in s are 1e-4 apart in beta.
  auto angleOf = [&](double s) { return std::atan2(s, cosSign(s) * std::sqrt(std::max(0.0, (1.0 - s) * (1.0 + s)))); };
  // Relative to the angle's distance from the straight directions 0, +-pi (as the earlier |s| scale was).
  auto offStraight = [](double b) { return std::min(std::fabs(b), kPi - std::fabs(b)); };
  for (int i = 0; i < ns; ++i) {
    const double s = sig[i];
    // |delta beta| >= |delta s| on one half of the circle, and the merge needs |delta beta| <= 1e-8 pi/2: roots
    // further apart than 2e-8 in s are never merged (no atan2 needed to know it).
    if (nm > 0 && std::fabs(s - merged[nm - 1]) <= 2e-8 && cosSign(s) == cosSign(merged[nm - 1])) {
      const double b1 = angleOf(s), b0 = angleOf(merged[nm - 1]);
      if (std::fabs(b1 - b0) <= 1e-8 * std::max(offStraight(b1), offStraight(b0))) continue;
    }
    merged[nm++] = s;
  }
  Polish pol[kMaxRoots];
  for (int i = 0; i < nm; ++i) pol[i] = Polish(q, merged[i]);
  advanceTogether(pol, nm);
  for (int i = 0; i < nm; ++i) out[i] = {pol[i].s, pol[i].c};
  return nm;
}

Solution invalid(const std::string& why) {
  Solution s;
  s.status = Status::INVALID_INPUT;
  s.message = why;
  return s;
}

/**
 * A tip wrench reduced to its branches' seeds: the common axis frame, the loads along it, and per branch the
 * angle. Shared by solveWrench (which builds every branch) and solveWrenchSelected (which builds one), so both
 * see the same branches in the same order.
 */
struct WrenchSeeds {
  std::string error;              ///< non-empty: the load is INVALID_INPUT, for this reason
  Status status = Status::OK;     ///< OK (helices), STRAIGHT or PURE_COUPLE
  Vec3 k = Vec3::UnitZ(), e_psi = Vec3::UnitX(), e_rho = -Vec3::UnitY();
  Quat frame = Quat::Identity();  ///< axisFrame(k, e_rho, e_psi)
  double F = 0.0, M_par = 0.0, R = 0.0;
  Quartic q{0.0, 0.0, 1.0};        ///< the normalised quartic of the helices (status OK)
  int n = 0;                      ///< number of branches
  AngleRoot root[kMaxRoots];      ///< their angles; helices in ascending beta, straight rods t = -k then +k
  double beta(int i) const { return std::atan2(root[i].s, root[i].c); }
  /// Fold measure and condition of branch i (straight rods: 1, 1).
  RootQuality quality(int i) const { return status == Status::OK ? rootQuality(q, root[i]) : RootQuality{1.0, 1.0}; }
  HelixSeed seed(int i) const {
    return HelixSeed{k, e_psi, F, M_par, R, root[i].s, root[i].c, R > 0.0 ? root[i].s / R : 0.0, status};
  }
};

void setFrame(const Vec3& k, const Vec3& e_psi, WrenchSeeds* w) {
  w->k = k;
  w->e_psi = e_psi;
  w->e_rho = e_psi.cross(k);
  w->frame = axisFrame(k, w->e_rho, e_psi);
}

/// The two straight branches t = -k and t = +k along axis k (in that order).
void straightSeeds(const Vec3& k, double F, double M_par, Status st, WrenchSeeds* w) {
  setFrame(k, k.unitOrthogonal(), w);
  w->status = st;
  w->F = F;
  w->M_par = M_par;
  w->R = 0.0;
  w->n = 2;
  w->root[0] = {0.0, -1.0};
  w->root[1] = {0.0, 1.0};
}

/// physics.md §4 up to the roots: the axis frame, the loads along it and the quartic (w->n = 0) for a helical load;
/// the straight rods' seeds for STRAIGHT and PURE_COUPLE; or w->error.
void wrenchFrame(const Rod& rod, const Vec3& force, const Vec3& torque, WrenchSeeds* w) {
  if (!finite3(force)) return void(w->error = "force is not finite (NaN or Inf)");
  if (!finite3(torque)) return void(w->error = "torque is not finite (NaN or Inf)");
  w->error = rodError(rod);
  if (!w->error.empty()) return;

  const double F = force.norm();
  const double Mn = torque.norm();
  if (F == 0.0 && Mn == 0.0) return void(w->error = "zero force and torque: an unloaded rod has no helix axis");
  if (!std::isfinite(F) || !std::isfinite(Mn)) return void(w->error = "load too large: |F| or |M| overflows");

  if (F * rod.length <= 1e-15 * Mn) {
    // Pure couple (physics.md §4): the limit F -> 0 at fixed M is the straight rod along +-M.
    const Vec3 k = torque / Mn;
    return straightSeeds(k, force.dot(k), Mn, Status::PURE_COUPLE, w);
  }

  const Vec3 k = force / F;
  // M_par and M_perp from the inputs themselves, not through the rounded k: M - (M.k) k cancels as M_perp -> 0
  // (a relative error eps |M|/|M_perp| in R), and M.k cancels as M_par -> 0. The cross product F x M and the
  // dot product F . M are formed to about 1 ulp (fma) on power-of-two scaled copies (no overflow, no rounding).
  int ef = 0, em = 0;
  const Vec3 Fs = binaryScaled(force, &ef), Ms = binaryScaled(torque, &em);
  const double Fsn = Fs.norm();
  const double M_par = timesPow2(accurateDot(Fs, Ms) / Fsn, em);
  const Vec3 nrm = accurateCross(Fs, Ms);  // |F x M| = |F| |M_perp|
  const double mp = timesPow2(nrm.norm() / Fsn, em);
  if (mp <= 4.0 * kEps * Mn || mp == 0.0) return straightSeeds(k, F, M_par, Status::STRAIGHT, w);

  // e_psi = M_perp/|M_perp| = (F x M) x F / |..|: the two factors are orthogonal, so no cancellation.
  const Vec3 e_psi = nrm.cross(Fs).normalized();
  const double R = mp / F;
  // X : Y : Z = ft : mu : 1 with ft = F R^2 / A, mu = R M_par / A; scaled to O(1).
  const double x = mp / Mn, y = M_par / Mn, z = (F / Mn) * (rod.stiffness.A / Mn);
  if (!(std::isfinite(z) && z > 0.0 && std::isfinite(R) && R > 0.0))
    return void(w->error = "load out of range: F A / |M|^2 or |M_perp| / F is not representable in double precision");
  Quartic q{x * x, x * y, z};
  const double sc = std::max({q.X, std::fabs(q.Y), q.Z});
  q.X /= sc;
  q.Y /= sc;
  q.Z /= sc;

  setFrame(k, e_psi, w);
  w->status = Status::OK;
  w->F = F;
  w->M_par = M_par;
  w->R = R;
  w->q = q;
  w->n = 0;
}

/// The seeds of every branch of the tip wrench (force, torque), or w->error.
void wrenchSeeds(const Rod& rod, const Vec3& force, const Vec3& torque, WrenchSeeds* w) {
  wrenchFrame(rod, force, torque, w);
  if (!w->error.empty() || w->status != Status::OK) return;
  w->n = helixRoots(w->q, w->root);
  smallSort(w->root, w->n, angleLess);  // ascending beta
}

/**
 * The checks every returned branch passes, on the scalars of candidate i (the branches' scalars are cheap; the
 * poses are built only for what is returned). Straight rods (PURE_COUPLE, STRAIGHT): a non-finite or inaccurate
 * branch makes the load INVALID_INPUT; helices: non-finite makes it INVALID_INPUT, and a branch that does not meet
 * the equations to 1e-10 is dropped (safety net, docs/stability.md).
 * Geometry (poses, axis point) is finite whenever the scalars are, except through the radius and the length that
 * every branch of the load shares (|r(0) - r(L)| <= L + 2R), so one built branch tells for all.
 */
struct BranchChecks {
  std::string error;  ///< the load is INVALID_INPUT
  bool keep[kMaxRoots];
  int kept = 0;
};

template <class At>
BranchChecks checkBranches(const WrenchSeeds& w, At at) {
  BranchChecks c;
  const bool straight = w.status != Status::OK;
  for (int i = 0; i < w.n && c.error.empty(); ++i) {
    const HelixBranch& b = at(i);
    c.keep[i] = b.residual <= kMaxResidual;
    if (!scalarsFinite(b)) c.error = kOverflow;
    else if (straight && !c.keep[i]) c.error = kUnderflow;
    c.kept += c.keep[i] ? 1 : 0;
  }
  return c;
}

/// When no branch is kept, the poses are not built; this tells whether they would overflow (they are shared by
/// every branch of the load, see BranchChecks), so that the load is INVALID_INPUT exactly when solveWrench says so.
bool droppedGeometryFinite(const Rod& rod, const WrenchSeeds& w, const BranchChecks& c, const HelixBranch& first) {
  if (c.kept > 0 || w.n == 0) return true;
  HelixBranch probe = first;
  fillGeometry(w.seed(0), w.e_rho, w.frame, rod.length, &probe);
  return geometryFinite(probe);
}

/// Status and message of a load whose checks passed, from the seeds' status and the number of branches kept.
void finishStatus(const WrenchSeeds& w, const BranchChecks& c, Status* status, std::string* message) {
  if (w.status == Status::PURE_COUPLE) {
    *status = Status::PURE_COUPLE;
    *message = "pure couple (F = 0): straight twisted rod along the torque";
  } else if (w.status == Status::STRAIGHT) {
    *status = Status::STRAIGHT;
    *message = "torque parallel to force (M_perp = 0): straight twisted rod";
  } else if (c.kept == 0) {
    *status = Status::NO_EQUILIBRIUM;
    *message = "no helical branch found";
  } else {
    *status = Status::OK;
    if (c.kept != w.n) *message = std::to_string(w.n - c.kept) + " branch(es) dropped: residual above 1e-10";
  }
}

/**
 * The branch rule over n branches given by at(i) (see selectBranch). With a previous branch: the nearest by
 * branchDistance = |delta beta| + 1e-3 * tangent angle; the tangent term is at most 1e-3 pi, so it is computed only
 * for branches whose |delta beta| is within that of the smallest (the others cannot be nearest). Without: the
 * tension branch of lowest energy, else the branch of lowest energy. (A per-branch preference, e.g. stability, would
 * enter here as a first key of the default rule.)
 */
template <class At>
int selectAmong(int n, At at, const HelixBranch* previous) {
  if (n <= 0) return -1;
  int best = -1;
  if (previous) {
    double dbs[kMaxRoots + 1];
    const bool small = n <= kMaxRoots + 1;
    double dmin = std::numeric_limits<double>::infinity();
    for (int i = 0; i < n && small; ++i) {
      dbs[i] = std::fabs(wrapPi(at(i).beta - previous->beta));
      dmin = std::min(dmin, dbs[i]);
    }
    double bd = std::numeric_limits<double>::infinity();
    for (int i = 0; i < n; ++i) {
      if (small && !(dbs[i] <= dmin + 3.2e-3)) continue;
      const double d = branchDistance(at(i), *previous);
      if (d < bd) {
        bd = d;
        best = i;
      }
    }
    return best;
  }
  double be = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i)
    if (at(i).tension && at(i).energy < be) {
      be = at(i).energy;
      best = i;
    }
  if (best >= 0) return best;
  for (int i = 0; i < n; ++i)
    if (at(i).energy < be) {
      be = at(i).energy;
      best = i;
    }
  return best;
}

}  // namespace

const char* toString(Status s) {
  switch (s) {
    case Status::OK: return "OK";
    case Status::STRAIGHT: return "STRAIGHT";
    case Status::NO_EQUILIBRIUM: return "NO_EQUILIBRIUM";
    case Status::INVALID_INPUT: return "INVALID_INPUT";
    case Status::PURE_COUPLE: return "PURE_COUPLE";
    case Status::GENERAL: return "GENERAL";
  }
  return "UNKNOWN";
}

Solution solveWrench(const Rod& rod, const Vec3& force, const Vec3& torque) {
  const auto t0 = std::chrono::steady_clock::now();
  WrenchSeeds w;
  wrenchSeeds(rod, force, torque, &w);
  if (!w.error.empty()) return invalid(w.error);
  Solution sol;
  sol.branches.resize(static_cast<std::size_t>(w.n));
  for (int i = 0; i < w.n; ++i) {
    fillScalars(rod, w.seed(i), w.beta(i), &sol.branches[i]);
    const RootQuality rq = w.quality(i);
    applyQuality(rq.fold, rq.cond, &sol.branches[i]);
  }
  const BranchChecks c = checkBranches(w, [&](int i) -> const HelixBranch& { return sol.branches[i]; });
  if (!c.error.empty()) return invalid(c.error);
  if (w.n > 0 && !droppedGeometryFinite(rod, w, c, sol.branches[0])) return invalid(kOverflow);
  int j = 0;
  for (int i = 0; i < w.n; ++i) {
    if (!c.keep[i]) continue;
    if (j != i) sol.branches[j] = sol.branches[i];
    fillGeometry(w.seed(i), w.e_rho, w.frame, rod.length, &sol.branches[j]);
    if (!geometryFinite(sol.branches[j])) return invalid(kOverflow);
    ++j;
  }
  sol.branches.resize(static_cast<std::size_t>(j));
  finishStatus(w, c, &sol.status, &sol.message);
  sol.solve_time = secondsSince(t0);
  return sol;
}

SelectedBranch solveWrenchSelected(const Rod& rod, const Vec3& force, const Vec3& torque,
                                   const HelixBranch* previous) {
  const auto t0 = std::chrono::steady_clock::now();
  SelectedBranch out;
  WrenchSeeds w;
  wrenchSeeds(rod, force, torque, &w);
  auto fail = [&](const std::string& why) {  // (sets out; every path returns out itself, so it is built in place)
    out.status = Status::INVALID_INPUT;
    out.message = why;
    out.index = -1;
    out.branch_count = 0;
    out.solve_time = secondsSince(t0);
  };
  if (!w.error.empty()) {
    fail(w.error);
    return out;
  }
  // The candidates' scalars only (in place for the usual <= 4 branches).
  HelixBranch local[4];
  std::vector<HelixBranch> more;
  HelixBranch* cand = local;
  if (w.n > 4) {
    more.resize(static_cast<std::size_t>(w.n));
    cand = more.data();
  }
  // The angle (an atan2) only where the rule needs it: for the distance to a previous branch.
  for (int i = 0; i < w.n; ++i) fillScalars(rod, w.seed(i), previous ? w.beta(i) : 0.0, &cand[i]);
  const BranchChecks c = checkBranches(w, [&](int i) -> const HelixBranch& { return cand[i]; });
  if (!c.error.empty() || (w.n > 0 && !droppedGeometryFinite(rod, w, c, cand[0]))) {
    fail(c.error.empty() ? kOverflow : c.error);
    return out;
  }
  int kept[kMaxRoots];
  int nk = 0;
  for (int i = 0; i < w.n; ++i)
    if (c.keep[i]) kept[nk++] = i;
  finishStatus(w, c, &out.status, &out.message);
  out.branch_count = nk;
  const int sel = selectAmong(nk, [&](int i) -> const HelixBranch& { return cand[kept[i]]; }, previous);
  if (sel >= 0) {
    out.branch = cand[kept[sel]];
    if (!previous) applyBeta(w.beta(kept[sel]), &out.branch);
    const RootQuality rq = w.quality(kept[sel]);
    applyQuality(rq.fold, rq.cond, &out.branch);
    fillGeometry(w.seed(kept[sel]), w.e_rho, w.frame, rod.length, &out.branch);
    if (!geometryFinite(out.branch)) {
      fail(kOverflow);
      return out;
    }
    out.index = sel;
  }
  out.solve_time = secondsSince(t0);
  return out;
}

std::vector<BetaBracket> wrenchBrackets(const Rod& rod, const Vec3& force, const Vec3& torque) {
  WrenchSeeds w;
  wrenchFrame(rod, force, torque, &w);
  std::vector<BetaBracket> out;
  if (!w.error.empty() || w.status != Status::OK) return out;
  const Isolation iso = isolate(w.q);
  out.reserve(static_cast<std::size_t>(iso.n));
  for (int k = 0; k < iso.n; ++k) {
    const Isolation::Slot& sl = iso.slot[k];
    // The half of the circle: cos(beta) > 0 gives beta = asin(s); cos(beta) < 0 gives pi - asin(s) for s >= 0 and
    // -pi - asin(s) for s < 0 (0 is an isolation point, so an interval never straddles it).
    const double e = sl.point ? (sl.lo * (w.q.Y - w.q.Z * sl.lo) >= 0.0 ? 1.0 : -1.0) : cosSignOn(w.q, sl.lo, sl.hi);
    const double a0 = std::asin(sl.lo), a1 = std::asin(sl.hi);
    BetaBracket b;
    if (e > 0.0) {
      b.lo = a0;
      b.hi = a1;
    } else {
      const double base = (sl.lo + sl.hi >= 0.0) ? kPi : -kPi;
      b.lo = base - a1;
      b.hi = base - a0;
    }
    b.tension = e > 0.0;  // F > 0 along k: n . t = F cos(beta)
    out.push_back(b);
  }
  std::sort(out.begin(), out.end(), [](const BetaBracket& x, const BetaBracket& y) { return x.lo < y.lo; });
  return out;
}

Solution solveAxial(const Rod& rod, double F, double M_par, double M3) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!std::isfinite(F) || !std::isfinite(M_par) || !std::isfinite(M3))
    return invalid("axial_force, axial_moment and twist_moment must be finite");
  const std::string rodErr = rodError(rod);
  if (!rodErr.empty()) return invalid(rodErr);
  if (F == 0.0 && M_par == 0.0 && M3 == 0.0) return invalid("zero force and torque: an unloaded rod has no helix axis");
  const double A = rod.stiffness.A;
  const Vec3 k = Vec3::UnitZ();
  const Vec3 e_psi = Vec3::UnitX();
  Solution sol;

  // Q(g) = F A (1 - g^2)^2 - (M_par - M3 g)(M3 - M_par g), g = cos(theta); Q(-1) = -(M_par + M3)^2 <= 0 <=
  // Q(1) = (M_par - M3)^2, Q increasing (physics.md §5). Near g = +-1 (theta -> 0, pi) g itself cannot carry
  // sin(theta): the root is found in u = 1 - g on the side g >= 0 and in v = 1 + g on the side g < 0 (half-angle
  // forms, physics.md §8), where 1 - g^2 = u (2 - u), M_par - M3 g = D + M3 u, M3 - M_par g = M_par u - D with
  // D = M_par - M3 (and with S = M_par + M3: S - M3 v, S - M_par v). All terms are scaled by the largest moment.
  const double Mm = std::max(std::fabs(M_par), std::fabs(M3));
  const double fa = Mm > 0.0 ? (F / Mm) * (A / Mm) : (F > 0.0 ? 1.0 : -1.0);  // F A / Mm^2
  if (!std::isfinite(fa)) return invalid("load out of range: F A / M^2 is not representable in double precision");
  const double mp = Mm > 0.0 ? M_par / Mm : 0.0, m3 = Mm > 0.0 ? M3 / Mm : 0.0;
  if ((M_par != 0.0 && mp == 0.0) || (M3 != 0.0 && m3 == 0.0) || (F != 0.0 && Mm > 0.0 && fa == 0.0))
    return invalid("load out of range: the ratios of F A, M_par^2 and M3^2 underflow double precision");
  // D and S from the inputs (exact subtraction when M_par ~ M3), not from the rounded ratios mp, m3.
  const double D = Mm > 0.0 ? (0.5 * M_par - 0.5 * M3) / (0.5 * Mm) : 0.0;
  const double S = Mm > 0.0 ? (0.5 * M_par + 0.5 * M3) / (0.5 * Mm) : 0.0;
  // The variable: g itself for |g| <= 1/2, u = 1 - g above, v = 1 + g below (Q is increasing in g and v,
  // decreasing in u). x is the variable's value, with 1 - g^2, the two factors p1 = M_par - M3 g, p2 = M3 - M_par g
  // (over Mm) and their derivatives in x formed without cancellation.
  enum class Var { G, U, V };
  struct QV {
    double q, dq, mag, s2, p1, p2, g;
  };
  auto Qx = [&](Var var, double x) -> QV {
    double g, s2, ds2, p1, p2, dg, c0;
    switch (var) {
      case Var::G:
        g = x, s2 = (1.0 - x) * (1.0 + x), ds2 = -2.0 * x, p1 = mp - m3 * x, p2 = m3 - mp * x, dg = 1.0;
        c0 = std::fabs(mp) + std::fabs(m3);
        break;
      case Var::U:
        g = 1.0 - x, s2 = x * (2.0 - x), ds2 = 2.0 - 2.0 * x, p1 = D + m3 * x, p2 = mp * x - D, dg = -1.0;
        c0 = std::fabs(D);
        break;
      default:
        g = x - 1.0, s2 = x * (2.0 - x), ds2 = 2.0 - 2.0 * x, p1 = S - m3 * x, p2 = S - mp * x, dg = 1.0;
        c0 = std::fabs(S);
        break;
    }
    const double q = fa * s2 * s2 - p1 * p2;
    const double dq = 2.0 * fa * s2 * ds2 + dg * (m3 * p2 + p1 * mp);
    const double mag = std::fabs(fa) * s2 * s2 + (c0 + std::fabs(m3 * x)) * (c0 + std::fabs(mp * x));
    return {q, dq, mag, s2, p1, p2, g};
  };
  Var var;
  double lo, hi;
  if (Qx(Var::U, 0.5).q <= 0.0) {
    var = Var::U, lo = 0.0, hi = 0.5;  // g in [1/2, 1]
  } else if (Qx(Var::V, 0.5).q >= 0.0) {
    var = Var::V, lo = 0.0, hi = 0.5;  // g in [-1, -1/2]
  } else {
    var = Var::G, lo = -0.5, hi = 0.5;
  }
  const bool increasing = var != Var::U;
  double x;
  // At x = 0 of u (v), Q = D^2 (-S^2) vanishes only for M_par = +-M3, where g = +-1 is a double root of Q and
  // the helix, if any, is the interior root: so only the g variable takes an endpoint root at once.
  // With M_par = +-M3 (Q(x = 0) = 0) Q = x^2 [(2 - x)^2 fa - m3 mp]: the interior root exists iff Q just above 0
  // has the sign opposite to Q(hi), else the root is g = +-1 itself, the straight rod.
  const bool endpointRoot = var != Var::G && Qx(var, 0.0).q == 0.0 &&
                            ((var == Var::U) ? 4.0 * fa - m3 * mp <= 0.0 : 4.0 * fa - m3 * mp >= 0.0);
  if (endpointRoot) {
    x = 0.0;
  } else if (var == Var::G && Qx(var, lo).q == 0.0) {
    x = lo;
  } else {
    // Safeguarded Newton; bisection is geometric while the bracket [0, hi] spans decades (theta near 0 or pi).
    x = 0.5 * (lo + hi);
    for (int it = 0; it < 400; ++it) {
      const QV v = Qx(var, x);
      if (v.q == 0.0) break;
      if ((v.q < 0.0) == increasing) lo = x; else hi = x;
      double xn = v.dq != 0.0 ? x - v.q / v.dq : 0.5 * (lo + hi);
      if (!(xn > lo && xn < hi)) {
        xn = (lo > 0.0 && hi / lo > 4.0) ? std::sqrt(lo * hi) : (lo == 0.0 && hi < 1e-3 ? 0.0625 * hi : 0.5 * (lo + hi));
      }
      const bool done = std::fabs(xn - x) <= 2.0 * kEps * std::fabs(x) ||
                        hi - lo <= 2.0 * kEps * std::max(std::fabs(lo), std::fabs(hi));
      x = xn;
      if (done) break;
    }
  }
  const QV qv = Qx(var, x);
  const double s2 = qv.s2;
  const double sinT = std::sqrt(std::max(0.0, s2));
  const double g = qv.g;
  // lead = M_par - M3 g = chi A sin^3/R. Of the two factors p1 = lead / Mm and p2 of Q's second term, the larger
  // is formed directly and the smaller from the root's own identity p1 p2 = fa s2^2 (no cancellation when F -> 0
  // pushes a factor to 0, e.g. M_par ~ -M3 with theta near pi).
  const double p1d = qv.p1, p2d = qv.p2;
  const double dxq = qv.dq != 0.0 ? 8.0 * kEps * qv.mag / std::fabs(qv.dq) : 1.0;  // error of x
  const double c0 = var == Var::G ? std::fabs(mp) + std::fabs(m3) : (var == Var::U ? std::fabs(D) : std::fabs(S));
  const double xs2 = var == Var::G ? 1.0 : x;  // s2 ~ xs2: its relative error is dxq / xs2
  double p1 = p1d, relp1;
  auto relDirect = [&](double pd, double mx) {
    return pd != 0.0 ? (4.0 * kEps * (c0 + std::fabs(mx * x)) + std::fabs(mx) * dxq) / std::fabs(pd) : 1.0;
  };
  if (std::fabs(p1d) < std::fabs(p2d) && p2d != 0.0) {
    p1 = fa * s2 * s2 / p2d;
    relp1 = (xs2 > 0.0 ? 2.0 * dxq / xs2 : 1.0) + relDirect(p2d, mp) + 4.0 * kEps;
  } else {
    relp1 = relDirect(p1d, m3);
  }
  const double lead = Mm * p1;
  HelixSeed h{k, e_psi, F, M_par, 0.0, 0.0, g, 0.0, Status::OK, 1.0};
  if (sinT == 0.0 || lead == 0.0) {
    h.status = Status::STRAIGHT;
    h.c = g >= 0.0 ? 1.0 : -1.0;
    sol.message = "straight twisted rod";
  } else {
    const int chi = lead > 0.0 ? 1 : -1;
    h.R = A * sinT * s2 / std::fabs(lead);
    h.sigma = chi * sinT;
    h.omega = lead / (A * s2);  // chi sin/R
    if (!(std::isfinite(h.R) && h.R > 0.0 && std::isfinite(h.omega)))
      return invalid("load out of range: the helix radius is not representable in double precision");
    if (F == 0.0) h.status = Status::PURE_COUPLE;
    // Condition (docs/stability.md): relative error of x from Q's rounding, then of sin, cos, R.
    const double relx = xs2 > 0.0 ? dxq / xs2 : 1.0;
    // cos(theta) within 2 delta of 0 has no relative accuracy (sign uncertain).
    const double relc = std::fabs(g) > 2.0 * dxq ? 2.0 * dxq / (std::fabs(g) - dxq) : 1.0 / kEps;
    const double cond = 16.0 + (2.0 * relx + relc + 2.0 * relp1) / kEps;
    h.condition = std::isfinite(cond) ? cond : 1e300;
  }
  HelixBranch b = buildBranch(rod, h);
  if (!branchFinite(b)) return invalid(kOverflow);
  if (!(b.residual <= kMaxResidual)) {
    sol.status = Status::NO_EQUILIBRIUM;
    sol.message = "no helix meets the equations to 1e-10 in double precision (load far outside the range)";
    sol.solve_time = secondsSince(t0);
    return sol;
  }
  // In the axial problem M3 is given: report it as given (u3 = M3 / C), and the residual of (4) follows.
  sol.branches.push_back(b);
  sol.status = b.status;
  sol.solve_time = secondsSince(t0);
  return sol;
}


double branchDistance(const HelixBranch& a, const HelixBranch& b) {
  const double db = std::fabs(wrapPi(a.beta - b.beta));
  // Tip tangents t = sin(beta) e_psi + cos(beta) k (the x axis of tip_pose.orientation).
  const Vec3 ta = a.sin_beta * a.e_psi_tip + a.cos_beta * a.axis_direction;
  const Vec3 tb = b.sin_beta * b.e_psi_tip + b.cos_beta * b.axis_direction;
  const double dt = std::atan2(ta.cross(tb).norm(), ta.dot(tb));
  return db + 1e-3 * dt;
}

int selectBranch(const Solution& sol, const HelixBranch* previous) {
  return selectAmong(static_cast<int>(sol.branches.size()),
                     [&](int i) -> const HelixBranch& { return sol.branches[static_cast<std::size_t>(i)]; }, previous);
}

void branchWrench(const HelixBranch& b, Vec3* force, Vec3* torque) {
  *force = b.axial_force * b.axis_direction;
  *torque = b.axial_moment * b.axis_direction + b.axial_force * b.radius * b.e_psi_tip;
}

namespace {
HelixSeed seedOf(const HelixBranch& b) {
  return HelixSeed{b.axis_direction, b.e_psi_tip, b.axial_force, b.axial_moment, b.radius,
                   b.sin_beta,       b.cos_beta,  b.omega,       b.status,       b.fold_measure};
}
}  // namespace

Vec3 positionAt(const HelixBranch& b, double s) {
  const HelixSeed h = seedOf(b);
  return tipRelative(h, b.e_rho_tip, b.length, s) + b.tip_pose.position;
}

Eigen::Matrix3d frameAt(const HelixBranch& b, double s) {
  return frameOf(b.axis_direction, b.e_rho_tip, b.e_psi_tip, b.sin_beta, b.cos_beta, b.omega * (s - b.length));
}

}  // namespace helix_rod::core
