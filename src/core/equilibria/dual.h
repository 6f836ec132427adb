// Internal to src/core: a forward-mode dual number with N derivative components (value + gradient), for the
// derivative of the clamped chart (clamped_jacobian.cpp). Every operation's value part is the double operation
// itself, so a computation in Dual<N> takes the same branches and gives the same values as in double; the
// derivative part is the exact derivative of that computation (chain rule, no step size). Usable as an Eigen scalar
// (Eigen::Matrix<Dual<N>, 3, 1>, Eigen::Quaternion<Dual<N>>).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>

namespace helix_rod::core {
namespace detail {

template <int N>
struct Dual {
  double v = 0.0;     ///< value
  double d[N] = {};   ///< derivatives with respect to the N seeded inputs
  Dual() = default;
  Dual(double x) : v(x) {}  // NOLINT: constants convert implicitly
  /// The seeded input number i with value x.
  static Dual variable(double x, int i) {
    Dual r(x);
    r.d[i] = 1.0;
    return r;
  }
  Dual& operator+=(const Dual& b) {
    v += b.v;
    for (int i = 0; i < N; ++i) d[i] += b.d[i];
    return *this;
  }
  Dual& operator-=(const Dual& b) {
    v -= b.v;
    for (int i = 0; i < N; ++i) d[i] -= b.d[i];
    return *this;
  }
  Dual& operator*=(const Dual& b) {
    for (int i = 0; i < N; ++i) d[i] = d[i] * b.v + v * b.d[i];
    v *= b.v;
    return *this;
  }
  Dual& operator/=(const Dual& b) {
    const double q = v / b.v;
    for (int i = 0; i < N; ++i) d[i] = (d[i] - q * b.d[i]) / b.v;
    v = q;
    return *this;
  }
  Dual& operator+=(double b) {
    v += b;
    return *this;
  }
  Dual& operator-=(double b) {
    v -= b;
    return *this;
  }
  Dual& operator*=(double b) {
    v *= b;
    for (int i = 0; i < N; ++i) d[i] *= b;
    return *this;
  }
  Dual& operator/=(double b) {
    v /= b;
    for (int i = 0; i < N; ++i) d[i] /= b;
    return *this;
  }
};

/// f(x) with f(x.v) = fv and f'(x.v) = dfdx.
template <int N>
inline Dual<N> chain(const Dual<N>& x, double fv, double dfdx) {
  Dual<N> r(fv);
  for (int i = 0; i < N; ++i) r.d[i] = dfdx * x.d[i];
  return r;
}

template <int N> inline Dual<N> operator-(const Dual<N>& a) { return chain(a, -a.v, -1.0); }
template <int N> inline Dual<N> operator+(Dual<N> a, const Dual<N>& b) { return a += b; }
template <int N> inline Dual<N> operator-(Dual<N> a, const Dual<N>& b) { return a -= b; }
template <int N> inline Dual<N> operator*(Dual<N> a, const Dual<N>& b) { return a *= b; }
template <int N> inline Dual<N> operator/(Dual<N> a, const Dual<N>& b) { return a /= b; }
template <int N> inline Dual<N> operator+(Dual<N> a, double b) { return a += b; }
template <int N> inline Dual<N> operator-(Dual<N> a, double b) { return a -= b; }
template <int N> inline Dual<N> operator*(Dual<N> a, double b) { return a *= b; }
template <int N> inline Dual<N> operator/(Dual<N> a, double b) { return a /= b; }
template <int N> inline Dual<N> operator+(double a, Dual<N> b) { return b += a; }
template <int N> inline Dual<N> operator-(double a, const Dual<N>& b) { return chain(b, a - b.v, -1.0); }
template <int N> inline Dual<N> operator*(double a, Dual<N> b) { return b *= a; }
template <int N> inline Dual<N> operator/(double a, const Dual<N>& b) {
  const double q = a / b.v;
  return chain(b, q, -q / b.v);
}

// Comparisons are on the value (the branch a double computation would take).
template <int N> inline bool operator<(const Dual<N>& a, const Dual<N>& b) { return a.v < b.v; }
template <int N> inline bool operator>(const Dual<N>& a, const Dual<N>& b) { return a.v > b.v; }
template <int N> inline bool operator<=(const Dual<N>& a, const Dual<N>& b) { return a.v <= b.v; }
template <int N> inline bool operator>=(const Dual<N>& a, const Dual<N>& b) { return a.v >= b.v; }
template <int N> inline bool operator==(const Dual<N>& a, const Dual<N>& b) { return a.v == b.v; }
template <int N> inline bool operator!=(const Dual<N>& a, const Dual<N>& b) { return a.v != b.v; }
template <int N> inline bool operator<(const Dual<N>& a, double b) { return a.v < b; }
template <int N> inline bool operator>(const Dual<N>& a, double b) { return a.v > b; }
template <int N> inline bool operator<=(const Dual<N>& a, double b) { return a.v <= b; }
template <int N> inline bool operator>=(const Dual<N>& a, double b) { return a.v >= b; }
template <int N> inline bool operator==(const Dual<N>& a, double b) { return a.v == b; }
template <int N> inline bool operator!=(const Dual<N>& a, double b) { return a.v != b; }
template <int N> inline bool operator<(double a, const Dual<N>& b) { return a < b.v; }
template <int N> inline bool operator>(double a, const Dual<N>& b) { return a > b.v; }
template <int N> inline bool operator<=(double a, const Dual<N>& b) { return a <= b.v; }
template <int N> inline bool operator>=(double a, const Dual<N>& b) { return a >= b.v; }

template <int N> inline Dual<N> sqrt(const Dual<N>& x) {
  const double s = std::sqrt(x.v);
  if (s > 0.0) return chain(x, s, 0.5 / s);
  // At 0 (e.g. the constant 0 of a complete elliptic integral's first argument): no derivative where the input
  // has none, an infinite one where it moves.
  Dual<N> r(s);
  for (int i = 0; i < N; ++i) r.d[i] = x.d[i] == 0.0 ? 0.0 : std::copysign(HUGE_VAL, x.d[i]);
  return r;
}
template <int N> inline Dual<N> sin(const Dual<N>& x) { return chain(x, std::sin(x.v), std::cos(x.v)); }
template <int N> inline Dual<N> cos(const Dual<N>& x) { return chain(x, std::cos(x.v), -std::sin(x.v)); }
template <int N> inline Dual<N> exp(const Dual<N>& x) {
  const double e = std::exp(x.v);
  return chain(x, e, e);
}
template <int N> inline Dual<N> log(const Dual<N>& x) { return chain(x, std::log(x.v), 1.0 / x.v); }
template <int N> inline Dual<N> atan(const Dual<N>& x) { return chain(x, std::atan(x.v), 1.0 / (1.0 + x.v * x.v)); }
template <int N> inline Dual<N> atanh(const Dual<N>& x) {
  return chain(x, std::atanh(x.v), 1.0 / ((1.0 - x.v) * (1.0 + x.v)));
}
template <int N> inline Dual<N> tanh(const Dual<N>& x) {
  const double t = std::tanh(x.v);
  return chain(x, t, (1.0 - t) * (1.0 + t));
}
template <int N> inline Dual<N> cosh(const Dual<N>& x) { return chain(x, std::cosh(x.v), std::sinh(x.v)); }
template <int N> inline Dual<N> fabs(const Dual<N>& x) { return x.v < 0.0 ? -x : x; }
template <int N> inline Dual<N> abs(const Dual<N>& x) { return fabs(x); }
/// |x| with the sign of y (the value's sign decides, as for doubles).
template <int N> inline Dual<N> copysign(const Dual<N>& x, double y) {
  return std::signbit(x.v) == std::signbit(y) ? x : -x;
}
template <int N> inline Dual<N> copysign(const Dual<N>& x, const Dual<N>& y) { return copysign(x, y.v); }
template <int N> inline Dual<N> atan2(const Dual<N>& y, const Dual<N>& x) {
  const double r2 = x.v * x.v + y.v * y.v;
  Dual<N> r(std::atan2(y.v, x.v));
  if (r2 > 0.0)
    for (int i = 0; i < N; ++i) r.d[i] = (x.v * y.d[i] - y.v * x.d[i]) / r2;
  return r;
}
template <int N> inline Dual<N> hypot(const Dual<N>& a, const Dual<N>& b) {
  const double h = std::hypot(a.v, b.v);
  Dual<N> r(h);
  if (h > 0.0)
    for (int i = 0; i < N; ++i) r.d[i] = (a.v * a.d[i] + b.v * b.d[i]) / h;
  return r;
}
/// x 2^e (exact, like std::ldexp).
template <int N> inline Dual<N> ldexp(const Dual<N>& x, int e) {
  Dual<N> r(std::ldexp(x.v, e));
  for (int i = 0; i < N; ++i) r.d[i] = std::ldexp(x.d[i], e);
  return r;
}
template <int N> inline bool isfinite(const Dual<N>& x) {
  if (!std::isfinite(x.v)) return false;
  for (int i = 0; i < N; ++i)
    if (!std::isfinite(x.d[i])) return false;
  return true;
}

/// The value of a double or a Dual.
inline double value(double x) { return x; }
template <int N> inline double value(const Dual<N>& x) { return x.v; }

/// max and min that pick one argument by value (as std::max, std::min do), for doubles and duals alike.
template <class T> inline T vmax(const T& a, const T& b) { return a < b ? b : a; }
template <class T> inline T vmin(const T& a, const T& b) { return b < a ? b : a; }

}  // namespace detail
}  // namespace helix_rod::core

namespace Eigen {
template <int N>
struct NumTraits<helix_rod::core::detail::Dual<N>> : NumTraits<double> {
  using Real = helix_rod::core::detail::Dual<N>;
  using NonInteger = helix_rod::core::detail::Dual<N>;
  using Nested = helix_rod::core::detail::Dual<N>;
  using Literal = helix_rod::core::detail::Dual<N>;
  enum { IsComplex = 0, IsInteger = 0, IsSigned = 1, RequireInitialization = 1, ReadCost = 1, AddCost = N + 1,
         MulCost = 2 * N + 1 };
};
template <int N, typename BinOp>
struct ScalarBinaryOpTraits<helix_rod::core::detail::Dual<N>, double, BinOp> {
  using ReturnType = helix_rod::core::detail::Dual<N>;
};
template <int N, typename BinOp>
struct ScalarBinaryOpTraits<double, helix_rod::core::detail::Dual<N>, BinOp> {
  using ReturnType = helix_rod::core::detail::Dual<N>;
};
}  // namespace Eigen
