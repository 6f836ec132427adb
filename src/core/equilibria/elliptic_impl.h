// Internal to src/core/equilibria: the numerical core of elliptic.cpp (Carlson's integrals, Jacobi's functions, the
// curve's constants, the evaluation at a phase, the displacement), written once as templates over the scalar type:
// elliptic.cpp instantiates them in double (the closed form), clamped_jacobian.cpp in dual numbers (dual.h: the
// closed form's exact derivative). Comparisons and loop ends are on values (detail::value), so both take the same
// branches; see elliptic.h for the mathematics.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <memory>
#include <type_traits>

#include "dual.h"
#include "helix_rod/equilibria/elliptic.h"

namespace helix_rod::core {
namespace detail {

constexpr double kEllPi = 3.14159265358979323846;
constexpr double kEllEps = std::numeric_limits<double>::epsilon();
constexpr double kEllInf = std::numeric_limits<double>::infinity();
// Arguments below this (relative) are treated as exact zeros: far above GSL's Carlson lower limits
// (~1e-103 for R_J) and far below anything a double-precision rod distinguishes.
constexpr double kTiny = 1e-90;
// Beyond this |u| on a homoclinic orbit (k = 1) sn^2 = tanh^2 = 1 to double precision.
constexpr double kHomoclinicCut = 40.0;
// Largest |lambda s| evaluated: the phase u = lambda s keeps ~1 digit per period below this.
constexpr double kMaxPhase = 1e15;
// Carlson's stopping rule for a relative error below r = 2^-53.
constexpr double kCarlsonR = 1.1102230246251565e-16;

template <class T> using V3 = Eigen::Matrix<T, 3, 1>;
template <class T> using Q4 = Eigen::Quaternion<T>;

/// The paper's constants in any scalar (EllipticConstants in double).
template <class T>
struct ConstantsT {
  T a, l, m, p;
};
template <class T> struct ConstantsOf { using type = ConstantsT<T>; };
template <> struct ConstantsOf<double> { using type = EllipticConstants; };

/// EllipticRootData in any scalar (the same fields, see elliptic.h).
template <class T>
struct RootDataT {
  T g1 = 0.0, g2 = 0.0, g3 = 0.0, dg = 0.0, g31 = 0.0, g32 = 0.0, om1 = 0.0, op1 = 0.0, om2 = 0.0, op2 = 0.0;
  T apg1 = 0.0, apg2 = 0.0, w1 = 0.0, w2 = 0.0, pm_la = 0.0, lpm = 0.0, lmm = 0.0;
  bool is_helix = false;
};
template <class T> struct RootDataOf { using type = RootDataT<T>; };
template <> struct RootDataOf<double> { using type = EllipticRootData; };

/// EllipticBasePoint in any scalar.
template <class T>
struct BasePointT {
  T p = 0.0, l = 0.0, m = 0.0;
  T g0 = 1.0, om0 = 0.0, op0 = 2.0;
  T mu2 = 0.0, w0 = 0.0, gp = 0.0, lpm = 0.0, lmm = 0.0;
};
template <class T> struct BasePointOf { using type = BasePointT<T>; };
template <> struct BasePointOf<double> { using type = EllipticBasePoint; };

/// The numerical fields of EllipticCurve that the evaluation reads, in any scalar (EllipticCurve in double).
template <class T>
struct CurveT {
  bool ok = false;
  ConstantsT<T> constants{0.0, 0.0, 0.0, 0.0};
  T g1 = 0.0, g2 = 0.0, g3 = 0.0;
  bool is_helix = false;
  T k2 = 0.0, kp2 = 1.0, lambda = 0.0, K = 0.0, period = 0.0, rho_max = 0.0, rho_min = 0.0;
  T force = 0.0, axial_moment = 0.0, twist_moment = 0.0, twist_rate = 0.0;
  T om1 = 0.0, op1 = 0.0, om2 = 0.0, op2 = 0.0, dg = 0.0, apg1 = 0.0, apg2 = 0.0, w1 = 0.0, w2 = 0.0, pm_la = 0.0;
  T lpm = 0.0, lmm = 0.0, kp = 1.0, n_psi = 0.0, n_plus = 0.0, n_minus = 0.0, c_psi = 0.0, psi_rate = 0.0;
  T psi_coeff = 0.0, c_plus = 0.0, c_minus = 0.0, d_half = 0.0, t_psi_half = 0.0, pi_plus_half = 0.0;
  T pi_minus_half = 0.0;
  bool has_halves = false;
  T phi0 = 0.0;
  bool axis_crossing = false, pole_plus = false, pole_minus = false;
};
template <class T> struct CurveOf { using type = CurveT<T>; };
template <> struct CurveOf<double> { using type = EllipticCurve; };

/// EllipticPhasePoint in any scalar.
template <class T>
struct PhasePointT {
  bool ok = false;
  T u = 0.0, sigma = 0.0, cn2 = 1.0, g = 1.0, om = 0.0, op = 2.0, dcos = 0.0, apg = 0.0, rho = 0.0, psi = 0.0;
  T zeta = 0.0, sum = 0.0, diff = 0.0, ch = 1.0, sh = 0.0;
  Q4<T> frame = Q4<T>(T(1.0), T(0.0), T(0.0), T(0.0));
};
template <class T> struct PhaseOf { using type = PhasePointT<T>; };
template <> struct PhaseOf<double> { using type = EllipticPhasePoint; };

// ---------------------------------------------------------------------------------------------------------------
// The orbit through a base point (prepareEllipticThrough): the Taylor coefficients of f at the anchors, the root data
// from the anchored roots, the phase of the base. The roots themselves are found in double (elliptic.cpp); a dual
// computation gives them their derivatives by the implicit function theorem (clamped_jacobian.cpp).

/// c0 + c1 y + c2 y^2 + c3 y^3 (the Taylor form of f about an anchor).
template <class T>
struct CubicT {
  T c0, c1, c2, c3;
  T val(const T& y) const { return c0 + y * (c1 + y * (c2 + y * c3)); }
  T der(const T& y) const { return c1 + y * (2.0 * c2 + 3.0 * y * c3); }
};

/// The anchors g0, -1, +1 (index 0, 1, 2) of a base point: f's Taylor coefficients there (all from exact data), the
/// anchors' offsets from g0, 1 -+ anchor, a - p anchor, m - l anchor.
template <class B>
struct Anchors {
  using T = std::decay_t<decltype(B::p)>;
  CubicT<T> P[3];
  T off[3], omA[3], opA[3], apgA[3], wA[3];
  explicit Anchors(const B& b) : om0(b.om0), op0(b.op0) {
    const T &p = b.p, &l = b.l, &g0 = b.g0, &mu2 = b.mu2, &w0 = b.w0, &gp = b.gp;
    P[0] = {gp * gp, -p * om0 * op0 - 2.0 * g0 * mu2 + 2.0 * l * w0, 2.0 * p * g0 - mu2 - l * l, p};
    P[1] = {-b.lpm * b.lpm, 2.0 * (mu2 + p * op0) + 2.0 * l * b.lpm, -2.0 * p - p * op0 - mu2 - l * l, p};
    P[2] = {-b.lmm * b.lmm, -2.0 * (mu2 - p * om0) - 2.0 * l * b.lmm, 2.0 * p + p * om0 - mu2 - l * l, p};
    off[0] = 0.0, off[1] = -op0, off[2] = om0;  // anchor - g0
    omA[0] = om0, omA[1] = 2.0, omA[2] = 0.0;
    opA[0] = op0, opA[1] = 0.0, opA[2] = 2.0;
    apgA[0] = mu2, apgA[1] = mu2 + p * op0, apgA[2] = mu2 - p * om0;  // a - p A
    wA[0] = w0, wA[1] = b.lpm, wA[2] = -b.lmm;                           // m - l A
  }
  /// g_A - g_B without cancellation.
  T diff(int A, int B2) const {
    if (A == B2) return T(0.0);
    const T t[3][3] = {{T(0.0), op0, T(-om0)}, {T(-op0), T(0.0), T(-2.0)}, {om0, T(2.0), T(0.0)}};
    return t[A][B2];
  }
  T om0, op0;
};

/// The anchored roots of f (physics.md §7 order): root i is anchor A[i] + y[i]; helix: a double root at the base.
template <class T>
struct AnchoredRoots {
  int A[3] = {0, 0, 0};
  T y[3] = {T(0.0), T(0.0), T(0.0)};
  bool helix = false;
};

// The functions have internal linkage (one copy per translation unit, like static functions): the compiler then
// inlines and specialises them for the double closed form as it did before they were shared with the dual one.
namespace {

template <class T> inline T sqr(const T& x) { return x * x; }

// ---------------------------------------------------------------------------------------------------------------
// Carlson's symmetric integrals by duplication and the fifth-order expansion of Carlson (1995, "Numerical
// computation of real or complex elliptic integrals", Numer. Algorithms 10; DLMF 19.36.i), with his stopping rule
// for a relative error below 2^-53: faster than the older forms in GSL and as accurate. The wrappers RF, RD, RJ, RC
// check the arguments (anything GSL would refuse gives NaN, which every caller turns into ok = false with a message)
// and scale them by a power of two (exact; the forms are homogeneous) when they are far from 1.

inline bool carlsonArgsOk(std::initializer_list<double> args) {
  for (double a : args)
    if (!(a >= 0.0 && std::isfinite(a))) return false;
  return true;
}
/// Power-of-two scale 2^e with max(args) * 2^-e in [0.5, 1), or e = 0 when the arguments are moderate.
inline int carlsonScale(std::initializer_list<double> args) {
  double mx = 0.0;
  for (double a : args) mx = std::max(mx, a);
  if (!(mx > 1e-60 && mx < 1e60)) {
    int e = 0;
    std::frexp(mx, &e);
    return mx > 0.0 ? e : 0;
  }
  return 0;
}
/// v * 2^(-k e / 2), exactly up to one rounding of 1/sqrt(2).
template <class T>
T unscale(T v, int e, int k) {
  using std::ldexp;
  if (e == 0) return v;
  const int h = k * e;
  const int q = (h >= 0) ? h / 2 : -((1 - h) / 2);  // floor(h / 2)
  v = ldexp(v, -q);
  return (h - 2 * q) ? v * 0.70710678118654752440 : v;
}

/// R_C(1, 1 + t) = atan(sqrt t)/sqrt t (t > 0), atanh(sqrt -t)/sqrt -t (-1 < t < 0), series near 0.
template <class T>
T rcOnePlus(const T& t) {
  using std::atan;
  using std::atanh;
  using std::fabs;
  using std::sqrt;
  if (fabs(value(t)) < 1e-3)
    return 1.0 - t * (1.0 / 3.0 - t * (1.0 / 5.0 - t * (1.0 / 7.0 - t * (1.0 / 9.0 - t / 11.0))));
  if (t > 0.0) {
    const T s = sqrt(t);
    return atan(s) / s;
  }
  const T s = sqrt(-t);
  return atanh(s) / s;
}

template <class T>
T carlsonRF(const T& x0, const T& y0, const T& z0) {
  using std::fabs;
  using std::sqrt;
  static const double qf = 1.0 / std::pow(3.0 * kCarlsonR, 1.0 / 6.0);
  const T A0 = (x0 + y0 + z0) / 3.0;
  const double Q = qf * std::max({std::fabs(value(A0 - x0)), std::fabs(value(A0 - y0)), std::fabs(value(A0 - z0))});
  T x = x0, y = y0, z = z0, A = A0;
  double f = 1.0;  // 4^-m
  while (f * Q >= std::fabs(value(A))) {
    const T sx = sqrt(x), sy = sqrt(y), sz = sqrt(z);
    const T lam = sx * sy + sx * sz + sy * sz;
    A = 0.25 * (A + lam), x = 0.25 * (x + lam), y = 0.25 * (y + lam), z = 0.25 * (z + lam);
    f *= 0.25;
  }
  const T X = f * (A0 - x0) / A, Y = f * (A0 - y0) / A, Z = -X - Y;
  const T E2 = X * Y - Z * Z, E3 = X * Y * Z;
  return (1.0 - E2 / 10.0 + E3 / 14.0 + E2 * E2 / 24.0 - 3.0 * E2 * E3 / 44.0) / sqrt(A);
}

template <class T>
T carlsonRD(const T& x0, const T& y0, const T& z0) {
  using std::sqrt;
  static const double qf = 1.0 / std::pow(0.25 * kCarlsonR, 1.0 / 6.0);
  const T A0 = (x0 + y0 + 3.0 * z0) / 5.0;
  const double Q = qf * std::max({std::fabs(value(A0 - x0)), std::fabs(value(A0 - y0)), std::fabs(value(A0 - z0))});
  T x = x0, y = y0, z = z0, A = A0, sum = 0.0;
  double f = 1.0;
  while (f * Q >= std::fabs(value(A))) {
    const T sx = sqrt(x), sy = sqrt(y), sz = sqrt(z);
    const T lam = sx * sy + sx * sz + sy * sz;
    sum += f / (sz * (z + lam));
    A = 0.25 * (A + lam), x = 0.25 * (x + lam), y = 0.25 * (y + lam), z = 0.25 * (z + lam);
    f *= 0.25;
  }
  const T X = f * (A0 - x0) / A, Y = f * (A0 - y0) / A, Z = -(X + Y) / 3.0;
  const T XY = X * Y, Z2 = Z * Z;
  const T E2 = XY - 6.0 * Z2, E3 = (3.0 * XY - 8.0 * Z2) * Z, E4 = 3.0 * (XY - Z2) * Z2, E5 = XY * Z2 * Z;
  const T ser = 1.0 - 3.0 * E2 / 14.0 + E3 / 6.0 + 9.0 * E2 * E2 / 88.0 - 3.0 * E4 / 22.0 - 9.0 * E2 * E3 / 52.0 +
                3.0 * E5 / 26.0;
  return f * ser / (A * sqrt(A)) + 3.0 * sum;
}

template <class T>
T carlsonRJ(const T& x0, const T& y0, const T& z0, const T& p0) {
  using std::sqrt;
  static const double qf = 1.0 / std::pow(0.25 * kCarlsonR, 1.0 / 6.0);
  const T A0 = (x0 + y0 + z0 + 2.0 * p0) / 5.0;
  const T delta = (p0 - x0) * (p0 - y0) * (p0 - z0);
  const double Q = qf * std::max({std::fabs(value(A0 - x0)), std::fabs(value(A0 - y0)), std::fabs(value(A0 - z0)),
                                  std::fabs(value(A0 - p0))});
  T x = x0, y = y0, z = z0, p = p0, A = A0, sum = 0.0;
  double f = 1.0, f3 = 1.0;
  while (f * Q >= std::fabs(value(A))) {
    const T sx = sqrt(x), sy = sqrt(y), sz = sqrt(z), sp = sqrt(p);
    const T lam = sx * sy + sx * sz + sy * sz;
    const T d = (sp + sx) * (sp + sy) * (sp + sz);
    const T e = f3 * delta / (d * d);
    sum += f / d * rcOnePlus(e);
    A = 0.25 * (A + lam), x = 0.25 * (x + lam), y = 0.25 * (y + lam), z = 0.25 * (z + lam), p = 0.25 * (p + lam);
    f *= 0.25;
    f3 *= 1.0 / 64.0;
  }
  const T X = f * (A0 - x0) / A, Y = f * (A0 - y0) / A, Z = f * (A0 - z0) / A, P = -0.5 * (X + Y + Z);
  const T XYZ = X * Y * Z, P2 = P * P;
  const T E2 = X * Y + X * Z + Y * Z - 3.0 * P2, E3 = XYZ + 2.0 * E2 * P + 4.0 * P2 * P;
  const T E4 = (2.0 * XYZ + E2 * P + 3.0 * P2 * P) * P, E5 = XYZ * P2;
  const T ser = 1.0 - 3.0 * E2 / 14.0 + E3 / 6.0 + 9.0 * E2 * E2 / 88.0 - 3.0 * E4 / 22.0 - 9.0 * E2 * E3 / 52.0 +
                3.0 * E5 / 26.0;
  return f * ser / (A * sqrt(A)) + 6.0 * sum;
}

/// Carlson's arguments checked and scaled by 2^-e into the range of the series; false when they are not usable.
template <class T>
bool carlsonPrepare(T* x, T* y, T* z, int* e) {
  using std::ldexp;
  if (!carlsonArgsOk({value(*x), value(*y), value(*z)})) return false;
  *e = carlsonScale({value(*x), value(*y), value(*z)});
  if (*e != 0) *x = ldexp(*x, -*e), *y = ldexp(*y, -*e), *z = ldexp(*z, -*e);
  return true;
}

template <class T>
T rfImpl(T x, T y, T z) {
  int e = 0;
  if (!carlsonPrepare(&x, &y, &z, &e)) return T(std::nan(""));
  const double lolim = 5.0 * std::numeric_limits<double>::min();
  if (x + y < lolim || x + z < lolim || y + z < lolim) return T(std::nan(""));
  return unscale(carlsonRF(x, y, z), e, 1);  // R_F(l x) = R_F(x) / sqrt(l)
}
template <class T>
T rdImpl(T x, T y, T z) {
  int e = 0;
  if (!carlsonPrepare(&x, &y, &z, &e)) return T(std::nan(""));
  const double lolim = 2.0 / std::pow(std::numeric_limits<double>::max(), 2.0 / 3.0);
  if (x + y < lolim || z < lolim) return T(std::nan(""));
  return unscale(carlsonRD(x, y, z), e, 3);  // R_D(l x) = R_D(x) / l^1.5
}
template <class T>
T rjImpl(T x, T y, T z, T p) {
  using std::ldexp;
  if (!carlsonArgsOk({value(x), value(y), value(z), value(p)})) return T(std::nan(""));
  const int e = carlsonScale({value(x), value(y), value(z), value(p)});
  if (e != 0) x = ldexp(x, -e), y = ldexp(y, -e), z = ldexp(z, -e), p = ldexp(p, -e);
  const double lolim = std::cbrt(5.0 * std::numeric_limits<double>::min());
  if (x + y < lolim || x + z < lolim || y + z < lolim || p < lolim) return T(std::nan(""));
  return unscale(carlsonRJ(x, y, z, p), e, 3);  // R_J(l x) = R_J(x) / l^1.5
}
template <class T>
T rcImpl(T x, T y) {
  using std::ldexp;
  using std::sqrt;
  if (!carlsonArgsOk({value(x), value(y)}) || !(y > 0.0)) return T(std::nan(""));
  const int e = carlsonScale({value(x), value(y)});
  if (e != 0) x = ldexp(x, -e), y = ldexp(y, -e);
  const double lolim = 5.0 * std::numeric_limits<double>::min();
  if (x + y < lolim) return T(std::nan(""));
  // R_C(x, y) = R_C(1, 1 + t)/sqrt(x), t = (y - x)/x (elementary); R_C(0, y) = pi/(2 sqrt(y)).
  const T rc = x == 0.0 ? T(0.5 * kEllPi / sqrt(y)) : T(rcOnePlus((y - x) / x) / sqrt(x));
  return unscale(rc, e, 1);  // R_C(l x) = R_C(x) / sqrt(l)
}

/// f(a) for dual arguments a through a Dual<K> computation in the K <= M arguments that move, then the chain rule: the
/// duplication of Carlson's integrals carries K partial derivatives instead of the N of the caller.
template <int N, int M, class F>
Dual<N> viaPartials(const std::array<Dual<N>, M>& a, F f) {
  int idx[M], k = 0;
  for (int i = 0; i < M; ++i) {
    bool moves = false;
    for (int c = 0; c < N; ++c) moves = moves || a[i].d[c] != 0.0;
    if (moves) idx[k++] = i;
  }
  auto run = [&](auto width) {
    constexpr int K = decltype(width)::value;
    std::array<Dual<K>, M> b;
    for (int i = 0; i < M; ++i) b[i] = Dual<K>(a[i].v);
    for (int j = 0; j < k; ++j) b[idx[j]].d[j] = 1.0;
    const Dual<K> r = f(b);
    Dual<N> out(r.v);
    for (int j = 0; j < k; ++j)
      for (int c = 0; c < N; ++c) out.d[c] += r.d[j] * a[idx[j]].d[c];
    return out;
  };
  switch (k) {
    case 0:
    case 1:
      return run(std::integral_constant<int, 1>());
    case 2:
      return run(std::integral_constant<int, 2>());
    case 3:
      return run(std::integral_constant<int, 3>());
    default:
      return run(std::integral_constant<int, 4>());
  }
}

template <class T> T RF(T x, T y, T z) { return rfImpl(x, y, z); }
template <class T> T RD(T x, T y, T z) { return rdImpl(x, y, z); }
template <class T> T RJ(T x, T y, T z, T p) { return rjImpl(x, y, z, p); }
template <class T> T RC(T x, T y) { return rcImpl(x, y); }
template <int N, std::enable_if_t<(N > 4), int> = 0>
Dual<N> RF(Dual<N> x, Dual<N> y, Dual<N> z) {
  return viaPartials<N, 3>({x, y, z}, [](const auto& b) { return rfImpl(b[0], b[1], b[2]); });
}
template <int N, std::enable_if_t<(N > 4), int> = 0>
Dual<N> RD(Dual<N> x, Dual<N> y, Dual<N> z) {
  return viaPartials<N, 3>({x, y, z}, [](const auto& b) { return rdImpl(b[0], b[1], b[2]); });
}
template <int N, std::enable_if_t<(N > 4), int> = 0>
Dual<N> RJ(Dual<N> x, Dual<N> y, Dual<N> z, Dual<N> p) {
  return viaPartials<N, 4>({x, y, z, p}, [](const auto& b) { return rjImpl(b[0], b[1], b[2], b[3]); });
}
template <int N, std::enable_if_t<(N > 4), int> = 0>
Dual<N> RC(Dual<N> x, Dual<N> y) {
  return viaPartials<N, 2>({x, y}, [](const auto& b) { return rcImpl(b[0], b[1]); });
}

/// Carlson's R_D(x, y, 1) and R_J(x, y, 1, p) at one phase (x = cn^2, y = dn^2 there), for each p the phase needs.
/// In double, and in dual numbers unless @p Closed: the integrals themselves (duals: duplication in dual numbers).
template <class T, bool Closed = false>
struct PhaseCarlson {
  T cn2, dn2;
  double sn2 = 0.0;
  PhaseCarlson(const T& cn2_, const T& dn2_, double sn2_) : cn2(cn2_), dn2(dn2_), sn2(sn2_) {}
  T rd() const { return RD(cn2, dn2, T(1.0)); }
  T rj(const T& p) const { return RJ(cn2, dn2, T(1.0), p); }
};

/// In dual numbers with @p Closed: the values in double, the derivative from the integrals' partial derivatives in
/// closed form (the partial fractions of their integrands; the duplication in dual numbers costs 4-5 times as much):
///   d R_J(x, y, z, p)/d x_i = (R_D(.., x_i) - R_J) / (2 (x_i - p)),   x_i one of x, y, z,
///   d R_J/d p from Euler's relation  x R_J,x + y R_J,y + z R_J,z + p R_J,p = -3/2 R_J  (R_J is homogeneous),
///   d R_D(x, y, z)/d x = (R_D(y, z, x) - R_D(x, y, z)) / (2 (x - z)),  likewise in y,
/// with R_D(.., x_i) the R_D whose last argument is x_i: three per phase, shared by every p. The partials divide by
/// differences of the arguments, each of order sn^2 times (n - 1, n - k^2, n, 1 or k^2): where one is below
/// kClosedPartials sn^2 (a characteristic n near 0, 1 or k^2, a near-circular orbit) or a partial is not finite
/// (cn = 0) the duplication in dual numbers is used instead. (Elsewhere a partial's error is below
/// ~eps R / (kClosedPartials sn^2), so its share of the error in T = sn^3/3 R_J, whose arguments move by O(sn) per unit
/// phase, stays below ~eps sn^2 / kClosedPartials.)
constexpr double kClosedPartials = 1e-3;

template <int N>
struct PhaseCarlson<Dual<N>, true> {
  using D = Dual<N>;
  D cn2, dn2;
  double sn2 = 0.0;
  double x = 0.0, y = 0.0;
  mutable bool have_rd = false;
  mutable double rd_x = 0.0, rd_y = 0.0, rd_z = 0.0;  ///< R_D(y, 1, x), R_D(x, 1, y), R_D(x, y, 1)
  PhaseCarlson(const D& cn2_, const D& dn2_, double sn2_) : cn2(cn2_), dn2(dn2_), sn2(sn2_), x(cn2_.v), y(dn2_.v) {}
  bool separated(double d) const { return std::fabs(d) >= kClosedPartials * sn2; }
  bool triple() const {
    if (!have_rd) {
      rd_x = rdImpl(y, 1.0, x);
      rd_y = rdImpl(x, 1.0, y);
      rd_z = rdImpl(x, y, 1.0);
      have_rd = true;
    }
    return std::isfinite(rd_x) && std::isfinite(rd_y) && std::isfinite(rd_z);
  }
  D rd() const {
    if (!(sn2 > 0.0) || !separated(x - 1.0) || !separated(y - 1.0) || !triple()) return RD(cn2, dn2, D(1.0));
    const double gx = (rd_x - rd_z) / (2.0 * (x - 1.0)), gy = (rd_y - rd_z) / (2.0 * (y - 1.0));
    D r(rd_z);
    for (int c = 0; c < N; ++c) r.d[c] = gx * cn2.d[c] + gy * dn2.d[c];
    return r;
  }
  D rj(const D& P) const {
    const double p = P.v;
    if (!(sn2 > 0.0) || !(p > 0.0) || !separated(x - p) || !separated(y - p) || !separated(1.0 - p) || !triple())
      return RJ(cn2, dn2, D(1.0), P);
    const double v = rjImpl(x, y, 1.0, p);
    const double gx = (rd_x - v) / (2.0 * (x - p)), gy = (rd_y - v) / (2.0 * (y - p));
    const double gz = (rd_z - v) / (2.0 * (1.0 - p));
    const double gp = -(1.5 * v + x * gx + y * gy + gz) / p;
    if (!std::isfinite(v) || !std::isfinite(gx) || !std::isfinite(gy) || !std::isfinite(gp))
      return RJ(cn2, dn2, D(1.0), P);
    D r(v);
    for (int c = 0; c < N; ++c) r.d[c] = gx * cn2.d[c] + gy * dn2.d[c] + gp * P.d[c];
    return r;
  }
};

/// T(n; r) = integral_0^r sn^2/(1 - n sn^2) = (sn^3/3) R_J(cn^2, dn^2, 1, P), P = 1 - n sn^2 (> 0), r reduced.
template <class T, bool Closed>
T tReduced(const T& sn, const PhaseCarlson<T, Closed>& cj, const T& P) {
  if (sn == 0.0) return T(0.0);
  return sn * sn * sn / 3.0 * cj.rj(P);
}

/// Pi(n; r) = integral_0^r du/(1 - n sn^2) for a reduced r, P = 1 - n sn^2 given in a stable form.
/// n >= -1: r + n T(n; r). n < -1: the cancellation of r + n T as n -> -inf (the tangent near a pole) is avoided
/// with Pi(n) + Pi(k^2/n) = F + sqrt(c) R_C((c-1)(c-k^2), (c-n)(c-k^2/n)), c = 1/sn^2 (DLMF 19.7.8):
///   Pi(n; r) = sn R_C(cn^2 dn^2, P P') - (k^2/n) T(k^2/n; r),  P' = 1 - (k^2/n) sn^2.
template <class T, bool Closed>
T piReduced(const T& n, const T& k2, const T& r, const T& sn, const PhaseCarlson<T, Closed>& cj, const T& P) {
  if (n >= -1.0) return r + (n == 0.0 ? T(0.0) : T(n * tReduced(sn, cj, P)));
  if (sn == 0.0) return T(0.0);
  const T kn = k2 / n, Pp = 1.0 - kn * sn * sn;
  return sn * RC(cj.cn2 * cj.dn2, P * Pp) - (kn == 0.0 ? T(0.0) : T(kn * tReduced(sn, cj, Pp)));
}

/// Pi(n; K) (complete), one_minus_n = 1 - n in a stable form.
template <class T>
T piComplete(const T& n, const T& k2, const T& kp2, const T& K, const T& one_minus_n) {
  using std::sqrt;
  if (n >= -1.0) return K + (n == 0.0 ? T(0.0) : T(n / 3.0 * RJ(T(0.0), kp2, T(1.0), one_minus_n)));
  const T kn = k2 / n;
  return 0.5 * kEllPi / sqrt(one_minus_n * (1.0 - kn)) -
         (kn == 0.0 ? T(0.0) : T(kn / 3.0 * RJ(T(0.0), kp2, T(1.0), T(1.0 - kn))));
}

/// Jacobi sn, cn, dn of parameter m = 1 - kp^2 by the descending AGM (Bulirsch's sncndn), with the complementary
/// modulus kp = sqrt(1 - m) given directly: near k = 1 the functions at u ~ K/2 are sensitive to 1 - m by a factor
/// ~ 1/kp, so m itself (which rounds 1 - m to eps) is not an adequate input (gsl_sf_elljac_e takes m).
template <class T>
void sncndn(const T& u, const T& kp, T* sn, T* cn, T* dn) {
  using std::cos;
  using std::cosh;
  using std::hypot;
  using std::sin;
  using std::sqrt;
  using std::tanh;
  if (kp >= 1.0) {  // k = 0
    *sn = sin(u);
    *cn = cos(u);
    *dn = T(1.0);
    return;
  }
  if (kp < 1e-15) {  // k = 1 to O(kp^2) relative
    *sn = tanh(u);
    *cn = *dn = 1.0 / cosh(u);
    return;
  }
  constexpr int kN = 24;
  T a[kN], b[kN];
  int n = 0;
  a[0] = T(1.0);
  b[0] = kp;
  while (std::fabs(value(a[n] - b[n])) > 4.0 * kEllEps * std::fabs(value(a[n] + b[n])) && n < kN - 1) {
    a[n + 1] = 0.5 * (a[n] + b[n]);
    b[n + 1] = sqrt(a[n] * b[n]);
    ++n;
  }
  const T su = sin(u * a[n]), cu = cos(u * a[n]);
  // Backward recursion on c_j = a_j tan or cot of the argument, d_j the ratio of the dn-like factors.
  const bool tangent = std::fabs(value(su)) < std::fabs(value(cu));
  T c = a[n] * (tangent ? T(su / cu) : T(cu / su)), d = T(1.0);
  for (int j = n; j > 0; --j) {
    const T r = c * c / a[j];
    c = d * c;
    d = (r + b[j - 1]) / (r + a[j - 1]);
  }
  if (tangent) {
    *dn = kp / d;
    *cn = *dn * (cu < 0.0 ? -1.0 : 1.0) / hypot(T(1.0), c);
    *sn = *cn * c / kp;
  } else {
    *dn = d;
    *sn = (su < 0.0 ? -1.0 : 1.0) / hypot(T(1.0), c);
    *cn = c * *sn;
  }
}

/// r = u - 2 K j with j the nearest integer: for doubles std::remainder (exact); for duals the same value, and the
/// derivative of u - 2 K j at that fixed j.
inline double reduceArg(double u, double twoK, double* j) {
  const double r = std::remainder(u, twoK);
  *j = std::nearbyint((u - r) / twoK);
  return r;
}
template <int N>
Dual<N> reduceArg(const Dual<N>& u, const Dual<N>& twoK, double* j) {
  const double rv = reduceArg(u.v, twoK.v, j);
  Dual<N> r = u - twoK * *j;
  r.v = rv;
  return r;
}

/// Reduction of a phase u to r in [-K, K] (u = 2 K j + r) and the Jacobi functions there. Near r = +-K they come
/// from the quarter-period shift at e = K - |r| (exact by Sterbenz): sn = cd(e), cn = k' sd(e), dn = k' nd(e), so
/// cn (and 1 - g, a - p g at g2) keep their relative precision at the turning point. K = inf (k = 1): no
/// reduction; beyond kHomoclinicCut sn^2 = 1 to double precision and the rest is returned as `extra`.
template <class T>
struct Reduced {
  T r = 0.0;
  double j = 0.0;
  T extra = 0.0;
  T sn = 0.0, cn = 1.0, dn = 1.0;
};

template <class Cv, class T>
Reduced<T> reducePhase(const Cv& cv, const T& u) {
  using std::copysign;
  using std::fabs;
  Reduced<T> q;
  q.r = u;
  if (std::isfinite(value(cv.K))) {
    q.r = reduceArg(u, T(2.0 * cv.K), &q.j);
  } else if (fabs(value(u)) > kHomoclinicCut) {
    q.r = copysign(T(kHomoclinicCut), value(u));
    q.extra = u - q.r;
  }
  if (std::isfinite(value(cv.K)) && fabs(q.r) > 0.5 * cv.K) {
    const T e = cv.K - fabs(q.r);
    T se, ce, de;
    sncndn(e, T(cv.kp), &se, &ce, &de);
    q.sn = copysign(T(ce / de), value(q.r));
    q.cn = cv.kp * se / de;
    q.dn = cv.kp / de;
  } else {
    sncndn(q.r, T(cv.kp), &q.sn, &q.cn, &q.dn);
  }
  return q;
}

/// The quaternion of the material frame (x = d3, y = d1, z = d2) for the Euler combination (ch, sh, sum, diff).
template <class T>
Q4<T> frameOf(const T& ch, const T& sh, const T& sum, const T& diff) {
  using std::cos;
  using std::sin;
  static const Quat qP = [] {
    Eigen::Matrix3d P;
    P.col(0) = Vec3::UnitZ();
    P.col(1) = Vec3::UnitX();
    P.col(2) = Vec3::UnitY();
    return Quat(P);
  }();
  const Q4<T> q(ch * cos(0.5 * sum), -sh * sin(0.5 * diff), sh * cos(0.5 * diff), ch * sin(0.5 * sum));
  return (q * qP.template cast<T>()).normalized();
}

/// a - p g and m - l g at a root g = A + y, from the two exact forms a - p g = (a - p A) - p y and
/// w = (m - l A) - l y, which are tied by f(g) = 0: w^2 = (a - p g)(1 - g)(1 + g). Both values come from the one
/// with the smaller relative rounding estimate (a - p g cancels where the orbit nears the axis, w where it nears a
/// pole). apg_a = a - p A, w_a = m - l A, omg opg = (1 - g)(1 + g).
template <class T>
void apgAndW(const T& p, const T& l, const T& apg_a, const T& w_a, const T& y, const T& omg, const T& opg, T* apg,
             T* w) {
  using std::copysign;
  using std::sqrt;
  const T ad = apg_a - p * y;
  const double ead = 4.0 * kEllEps * (std::fabs(value(apg_a)) + std::fabs(value(p * y)));
  const T wd = w_a - l * y;
  const double ewd = 4.0 * kEllEps * (std::fabs(value(w_a)) + std::fabs(value(l * y)));
  const T s2 = omg * opg;
  *apg = vmax(T(0.0), ad);
  *w = wd;
  if (!(s2 > 0.0)) return;
  const double rel_d = ad > 0.0 ? ead / value(ad) : kEllInf;
  const double rel_w = wd != 0.0 ? 2.0 * ewd / std::fabs(value(wd)) : (ewd == 0.0 ? 0.0 : kEllInf);
  if (rel_w < rel_d) {
    *apg = wd * wd / s2;
  } else if (ad > 0.0) {
    *w = copysign(T(sqrt(ad * s2)), wd != 0.0 ? value(wd) : 1.0);
  }
}

/// Why curveNumbers failed (0: it did not).
enum CurveFailure { kCurveOk = 0, kDegenerateRoots, kZeroBaseRadius, kIntegralsOutOfRange, kOutOfDoubleRange };

/// The complete integrals over one half period of sn^2 (u in [0, K]) a lazy curve skipped (ellipticHalves).
template <class Cv>
void curveHalves(Cv* c) {
  using T = std::decay_t<decltype(c->lambda)>;
  Cv& cv = *c;
  cv.has_halves = true;
  if (!(cv.kp2 > 0.0)) return;  // k = 1: no periodicity, never used
  cv.d_half = RD(T(0.0), T(cv.kp2), T(1.0)) / 3.0;
  cv.t_psi_half = (cv.psi_coeff != 0.0 && cv.dg != 0.0) ? T(RJ(T(0.0), T(cv.kp2), T(1.0), T(cv.apg2 / cv.apg1)) / 3.0)
                                                         : T(0.0);
  cv.pi_plus_half =
      cv.c_plus != 0.0 ? piComplete(T(cv.n_plus), T(cv.k2), T(cv.kp2), T(cv.K), T(cv.om2 / cv.om1)) : T(0.0);
  cv.pi_minus_half =
      cv.c_minus != 0.0 ? piComplete(T(cv.n_minus), T(cv.k2), T(cv.kp2), T(cv.K), T(cv.op2 / cv.op1)) : T(0.0);
}

/// Every numerical field of the curve of constants @p c with roots @p rd (buildEllipticCurve without the messages,
/// the stiffness and the sorted roots). *cv must be default-constructed.
template <class Cv, class Ct, class Rd>
CurveFailure curveNumbers(Cv* out, const Stiffness& k, const Ct& c, const Rd& rd, bool halves) {
  using T = std::decay_t<decltype(out->lambda)>;
  using std::fabs;
  using std::sqrt;
  Cv& cv = *out;
  cv.constants = c;
  const T p = c.p, l = c.l, m = c.m;
  cv.is_helix = rd.is_helix || rd.dg == 0.0;
  const T dg = cv.is_helix ? T(0.0) : T(rd.dg);
  if (!cv.is_helix && !(p * rd.g31 > 0.0 && p * dg > 0.0)) return kDegenerateRoots;
  cv.g1 = rd.g1;
  cv.g2 = cv.is_helix ? rd.g1 : rd.g2;
  cv.g3 = rd.g3;
  if (cv.is_helix) {
    cv.k2 = 0.0;
    cv.kp2 = 1.0;
    // lambda only converts u to s when nothing oscillates; any positive value is exact.
    const T lam2 = fabs(p * rd.g31);
    cv.lambda = 0.5 * sqrt(lam2 > 0.0 ? lam2 : T(fabs(p)));
  } else {
    cv.k2 = dg / rd.g31;
    cv.kp2 = rd.g32 / rd.g31;
    cv.lambda = 0.5 * sqrt(p * rd.g31);
  }
  // k^2 and 1 - k^2 each from the roots where it is the small one (sncndn takes k' directly).
  if (cv.k2 <= 0.5) {
    cv.k2 = vmax(T(0.0), T(cv.k2));
    cv.kp2 = 1.0 - cv.k2;
  } else {
    cv.kp2 = vmax(T(0.0), T(cv.kp2));
    cv.k2 = 1.0 - cv.kp2;
  }
  cv.kp = sqrt(cv.kp2);
  cv.dg = dg;
  cv.om1 = rd.om1;
  cv.op1 = rd.op1;
  cv.om2 = cv.is_helix ? rd.om1 : rd.om2;
  cv.op2 = cv.is_helix ? rd.op1 : rd.op2;
  cv.apg2 = vmax(T(0.0), cv.is_helix ? T(rd.apg1) : T(rd.apg2));
  cv.apg1 = cv.is_helix ? T(cv.apg2) : vmax(T(rd.apg1), T(cv.apg2));
  if (!(cv.apg1 > 0.0)) return kZeroBaseRadius;
  cv.w1 = rd.w1;
  cv.w2 = cv.is_helix ? rd.w1 : rd.w2;
  cv.pm_la = rd.pm_la;
  cv.lpm = rd.lpm;
  cv.lmm = rd.lmm;
  cv.axis_crossing = !(cv.apg2 > kTiny * cv.apg1);
  if (p > 0.0) {
    cv.pole_plus = !(cv.om2 > kTiny * cv.om1);
    cv.pole_minus = !(cv.op1 > kTiny * cv.op2);
  } else {
    cv.pole_plus = !(cv.om1 > kTiny * cv.om2);
    cv.pole_minus = !(cv.op2 > kTiny * cv.op1);
  }
  if (cv.is_helix) cv.axis_crossing = cv.pole_plus = cv.pole_minus = false;
  const T lam = cv.lambda;
  cv.n_psi = p * dg / cv.apg1;
  cv.n_plus = cv.om1 > 0.0 ? T(dg / cv.om1) : T(0.0);
  cv.n_minus = cv.op1 > 0.0 ? T(-dg / cv.op1) : T(0.0);
  cv.c_psi = cv.pm_la / (2.0 * cv.apg1);
  cv.psi_rate = p * cv.w1 / (2.0 * cv.apg1);
  cv.psi_coeff = cv.axis_crossing ? T(0.0) : T(p * dg * cv.pm_la / (2.0 * lam * cv.apg1 * cv.apg1));
  cv.c_plus = (cv.pole_plus || !(cv.om1 > 0.0)) ? T(0.0) : T(cv.lmm / (lam * cv.om1));
  cv.c_minus = (cv.pole_minus || !(cv.op1 > 0.0)) ? T(0.0) : T(cv.lpm / (lam * cv.op1));
  cv.rho_max = 2.0 / fabs(p) * sqrt(cv.apg1);
  cv.rho_min = 2.0 / fabs(p) * sqrt(cv.apg2);
  cv.force = 0.5 * p * k.A;
  cv.axial_moment = l * k.A;
  cv.twist_moment = m * k.A;
  cv.twist_rate = m * k.A / k.C;
  // phi(0): the base tangent is sign(psi'(0)) sin(theta1) e_psi(0) = +-sin(theta1) e_y.
  cv.phi0 = (p * cv.w1 >= 0.0) ? 0.5 * kEllPi : -0.5 * kEllPi;

  // Complete integrals over one half period of sn^2 (u in [0, K]).
  if (cv.kp2 > 0.0) {
    cv.K = RF(T(0.0), T(cv.kp2), T(1.0));
    cv.period = 2.0 * cv.K / lam;
    if (halves) curveHalves(&cv);
  } else {
    cv.K = kEllInf;
    cv.period = kEllInf;
  }
  auto fin = [](const T& x) { return std::isfinite(value(x)); };
  if (!(fin(cv.c_plus) && fin(cv.c_minus) && fin(cv.psi_coeff) && fin(cv.lambda) && !std::isnan(value(cv.K)) &&
        !std::isnan(value(cv.d_half)) && fin(cv.t_psi_half) && fin(cv.pi_plus_half) && fin(cv.pi_minus_half)))
    return kIntegralsOutOfRange;
  // Every other field finite (K and period are +inf only at k = 1, by design): constants or stiffnesses far
  // outside double range (e.g. p ~ 1e-300, A subnormal) overflow rho, u3, ...: refuse them with a message.
  for (const T* x : {&cv.k2, &cv.kp2, &cv.lambda, &cv.rho_max, &cv.rho_min, &cv.force, &cv.axial_moment,
                     &cv.twist_moment, &cv.twist_rate, &cv.g1, &cv.g2, &cv.g3, &cv.n_psi, &cv.n_plus, &cv.n_minus,
                     &cv.c_psi, &cv.psi_rate, &cv.d_half, &cv.apg1, &cv.apg2, &cv.phi0, &cv.w1, &cv.w2, &cv.pm_la})
    if (!fin(*x)) return kOutOfDoubleRange;
  return kCurveOk;
}

template <class Q>
bool finiteQuat(const Q& q) {
  return std::isfinite(value(q.w())) && std::isfinite(value(q.x())) && std::isfinite(value(q.y())) &&
         std::isfinite(value(q.z()));
}

/// The closed form at phase @p u (evaluatePhase, elliptic.h), for a curve in any scalar; @p Closed: dual numbers take
/// the Carlson integrals' derivatives from their closed partials (PhaseCarlson).
template <bool Closed = false, class Cv, class T>
typename PhaseOf<T>::type phaseAt(const Cv& cv, const T& u) {
  using P = typename PhaseOf<T>::type;
  using std::fabs;
  using std::sqrt;
  P q;
  // Beyond ~1e15 radians of u the phase has no digits left: zeros, never NaN (solveConstants refuses such lengths
  // with a message).
  if (!cv.ok || !std::isfinite(value(u)) || !(std::fabs(value(u)) <= kMaxPhase)) return q;
  const auto& c = cv.constants;
  const T p = c.p, lam = cv.lambda, dg = cv.dg;
  const Reduced<T> z = reducePhase(cv, u);
  const T sn = z.sn, cn2 = z.cn * z.cn, dn2 = z.dn * z.dn, sn2 = sn * sn;
  const double sj = std::fmod(z.j, 2.0) != 0.0 ? -1.0 : 1.0;  // sn(u) = sj sn(r), cn(u) = sj cn(r)
  q.u = u;
  q.sigma = u / lam;
  q.cn2 = cn2;
  // cos(theta), 1 -+ cos(theta), a - p cos(theta) without cancellation.
  q.g = cv.g1 + dg * sn2;
  if (p > 0.0) {
    q.om = cv.om2 + dg * cn2;
    q.op = cv.op1 + dg * sn2;
  } else {
    q.om = cv.om1 - dg * sn2;
    q.op = cv.op2 - dg * cn2;
  }
  q.om = vmax(T(0.0), T(q.om));
  q.op = vmax(T(0.0), T(q.op));
  q.g = vmax(T(-1.0), vmin(T(1.0), T(q.g)));
  q.dcos = 2.0 * dg * lam * sn * z.cn * z.dn;
  q.apg = vmax(T(0.0), T(cv.apg2 + p * dg * cn2));
  const double j2 = 2.0 * z.j;
  // Beyond the first half period the complete integrals are needed; a lazy curve computes them here.
  std::unique_ptr<Cv> local;
  const Cv* hv = &cv;
  if (z.j != 0.0 && !cv.has_halves) {
    local.reset(new Cv(cv));
    curveHalves(local.get());
    hv = local.get();
  }
  // zeta = g1 s + (dg/lambda) D(u).
  const PhaseCarlson<T, Closed> cj(cn2, dn2, value(sn2));
  T D = 0.0;
  if (dg != 0.0) {
    D = j2 * hv->d_half + z.extra;
    if (sn != 0.0) D += sn * sn2 / 3.0 * cj.rd();
  }
  q.zeta = cv.g1 * q.sigma + dg / lam * D;
  // psi = psi_rate s + psi_coeff T(n_psi; u), 1 - n_psi sn^2 = (a - p g)/(a - p g1).
  T Tpsi = 0.0;
  if (cv.psi_coeff != 0.0) {
    Tpsi = j2 * hv->t_psi_half + tReduced(sn, cj, T(q.apg / cv.apg1));
    if (z.extra != 0.0) Tpsi += z.extra * (cv.apg1 / cv.apg2);
  }
  q.psi = cv.psi_rate * q.sigma + cv.psi_coeff * Tpsi;
  // phi +- spin from Pi(n_-+; u), 1 - n_+ sn^2 = (1 - g)/(1 - g1), 1 - n_- sn^2 = (1 + g)/(1 + g1).
  T Pp = 0.0, Pm = 0.0;
  if (cv.c_plus != 0.0) {
    Pp = j2 * hv->pi_plus_half + piReduced(T(cv.n_plus), T(cv.k2), z.r, sn, cj, T(q.om / cv.om1));
    if (z.extra != 0.0) Pp += z.extra * (cv.om1 / cv.om2);
  }
  if (cv.c_minus != 0.0) {
    Pm = j2 * hv->pi_minus_half + piReduced(T(cv.n_minus), T(cv.k2), z.r, sn, cj, T(q.op / cv.op1));
    if (z.extra != 0.0) Pm += z.extra * (cv.op1 / cv.op2);
  }
  const T tw = (cv.twist_rate - c.m) * q.sigma;
  q.sum = cv.phi0 + tw + cv.c_minus * Pm;
  q.diff = cv.phi0 - tw + cv.c_plus * Pp;
  // Signed radius and half-angles at the exact degeneracies (elliptic.h).
  q.rho = 2.0 / fabs(p) * sqrt(q.apg) * (cv.axis_crossing ? sj : 1.0);
  q.sh = sqrt(0.5 * q.om);
  q.ch = sqrt(0.5 * q.op);
  // A pole passage swings phi +- spin by 2 pi over a width that vanishes in the limit: the signed half-angle carries
  // the turn. At the turning point g1 (u = 0, the middle of the swing) half of it, pi, is already done on either
  // side; at g2 (u = K) the swing starts at the pole.
  const double ssn = sn < 0.0 ? -1.0 : 1.0;
  if (cv.pole_plus) {
    q.sh *= p > 0.0 ? sj : sj * ssn;
    if (p < 0.0) q.diff += kEllPi;
  }
  if (cv.pole_minus) {
    q.ch *= p > 0.0 ? sj * ssn : sj;
    if (p > 0.0) q.sum += kEllPi;
  }
  q.frame = frameOf(q.ch, q.sh, q.sum, q.diff);
  q.ok = std::isfinite(value(q.psi)) && std::isfinite(value(q.zeta)) && std::isfinite(value(q.sum)) &&
         std::isfinite(value(q.diff)) && finiteQuat(q.frame);
  if (!q.ok) return P{};
  return q;
}

/// r(to) - r(from) in the elliptic frame (ellipticDisplacement), in any scalar.
template <class Cv, class P>
auto displacementOf(const Cv& cv, const P& a, const P& b) -> V3<std::decay_t<decltype(a.rho)>> {
  using T = std::decay_t<decltype(a.rho)>;
  using std::copysign;
  using std::cos;
  using std::fabs;
  using std::sin;
  using std::sqrt;
  if (!a.ok || !b.ok) return V3<T>(T(0.0), T(0.0), T(0.0));
  const T p = cv.constants.p;
  const T dpsi = b.psi - a.psi;
  T drho = b.rho - a.rho;
  if ((a.rho > 0.0 && b.rho > 0.0) || (a.rho < 0.0 && b.rho < 0.0)) {
    // rho - rho_a = (2/|p|)(sqrt(apg) - sqrt(apg_a)), apg - apg_a = p dg (cn^2 - cn_a^2): no cancellation when
    // the axis is far (rho ~ 1/p), the direct difference when both are near it.
    const T sa = sqrt(a.apg), sb = sqrt(b.apg), S = sa + sb;
    if (S * S > fabs(p * cv.dg)) drho = copysign(T(2.0 / fabs(p)), value(b.rho)) * (p * cv.dg * (b.cn2 - a.cn2)) / S;
  }
  const T sh = sin(0.5 * dpsi);
  const T X = drho * cos(dpsi) - 2.0 * a.rho * sh * sh, Y = b.rho * sin(dpsi);
  const T c = cos(a.psi), s = sin(a.psi);
  return V3<T>(X * c - Y * s, X * s + Y * c, b.zeta - a.zeta);
}

/// The moment about the point @p q in the elliptic frame (ellipticMoment), in any scalar.
template <class Cv, class P>
auto momentOf(const Cv& cv, const P& q) -> V3<std::decay_t<decltype(q.rho)>> {
  using T = std::decay_t<decltype(q.rho)>;
  using std::cos;
  using std::sin;
  const T f = cv.force * q.rho;
  return V3<T>(-f * sin(q.psi), f * cos(q.psi), T(cv.axial_moment));
}

/// The root data of the anchored roots (prepareEllipticThrough's step 3).
template <class B, class T>
typename RootDataOf<T>::type rootDataOf(const B& b, const Anchors<B>& an, const AnchoredRoots<T>& ar) {
  typename RootDataOf<T>::type rd;
  const int* A = ar.A;
  const T* y = ar.y;
  const T p = b.p, l = b.l, g0 = b.g0;
  auto x = [&](int i) { return T(an.off[A[i]] + y[i]); };                       // g_i - g0
  auto gdiff = [&](int i, int j) { return T(an.diff(A[i], A[j]) + (y[i] - y[j])); };  // g_i - g_j
  rd.is_helix = ar.helix;
  rd.g1 = g0 + x(0);
  rd.g2 = g0 + x(1);
  rd.g3 = g0 + x(2);
  rd.dg = gdiff(1, 0);
  rd.g31 = gdiff(2, 0);
  rd.g32 = gdiff(2, 1);
  rd.om1 = vmax(T(0.0), T(an.omA[A[0]] - y[0]));
  rd.op1 = vmax(T(0.0), T(an.opA[A[0]] + y[0]));
  rd.om2 = vmax(T(0.0), T(an.omA[A[1]] - y[1]));
  rd.op2 = vmax(T(0.0), T(an.opA[A[1]] + y[1]));
  apgAndW(p, l, an.apgA[A[0]], an.wA[A[0]], y[0], rd.om1, rd.op1, &rd.apg1, &rd.w1);
  apgAndW(p, l, an.apgA[A[1]], an.wA[A[1]], y[1], rd.om2, rd.op2, &rd.apg2, &rd.w2);
  rd.lpm = b.lpm;
  rd.lmm = b.lmm;
  {
    // p m - l a = p w - l (a - p g) at any point of the orbit: the one with the smallest terms.
    const T cand[3][2] = {{p * b.w0, l * b.mu2}, {p * rd.w1, l * rd.apg1}, {p * rd.w2, l * rd.apg2}};
    int best = 0;
    for (int i = 1; i < 3; ++i)
      if (std::fabs(value(cand[i][0])) + std::fabs(value(cand[i][1])) <
          std::fabs(value(cand[best][0])) + std::fabs(value(cand[best][1])))
        best = i;
    rd.pm_la = cand[best][0] - cand[best][1];
  }
  return rd;
}

/// The phase of the base from root differences (prepareEllipticThrough's step 4): sn^2 = (g0 - g1)/(g2 - g1),
/// cn^2 = (g2 - g0)/(g2 - g1), dn^2 = (g3 - g0)/(g3 - g1), u0 = sn R_F(cn^2, dn^2, 1), sign(u0) = sign(g'(0)).
template <class B, class T>
T basePhase(const B& b, const Anchors<B>& an, const AnchoredRoots<T>& ar) {
  using std::copysign;
  using std::sqrt;
  auto x = [&](int i) { return T(an.off[ar.A[i]] + ar.y[i]); };
  const T xr1 = -x(0), xr2 = x(1), xr3 = x(2);  // g0 - g1 >= 0, g2 - g0 >= 0, g3 - g0 > 0
  const T den = xr1 + xr2;
  const T sn2 = den > 0.0 ? T(xr1 / den) : T(0.0), cn2 = den > 0.0 ? T(xr2 / den) : T(1.0);
  const T dn2 = xr3 / (xr3 + xr1);
  T sn = copysign(T(sqrt(sn2)), b.gp >= 0.0 ? 1.0 : -1.0);
  // For the derivative: by Vieta (f(g0) = g'(0)^2 = p (g0 - g1)(g2 - g0)(g3 - g0)), sn = g'(0)/sqrt(p xr2 xr3 den),
  // smooth where the base nears the turning point g1 (sqrt(sn^2) is not differentiable at 0).
  if (!std::is_same<T, double>::value && xr2 > 0.0 && den > 0.0) sn = b.gp / sqrt(b.p * xr2 * xr3 * den);
  return sn == 0.0 ? T(0.0) : T(sn * RF(cn2, dn2, T(1.0)));
}

}  // namespace

/// prepareEllipticThrough, also returning the anchored roots it found (when @p roots is not null). With
/// @p roots_only it stops there: curve.ok says whether the roots were found (the curve itself is not built).
EllipticThrough prepareThrough(const Stiffness& k, const EllipticBasePoint& b, AnchoredRoots<double>* roots,
                               bool roots_only = false);

}  // namespace detail
}  // namespace helix_rod::core
