// Internal to src/core/equilibria: the parts of the clamped chart (clamped.h) that depend on the base wrench, written
// once over the scalar type: clamped_chart.cpp uses them in double (the chart), clamped_jacobian.cpp in dual numbers
// (its derivative). See clamped.h for the mathematics.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>

#include "elliptic_impl.h"

namespace helix_rod::core {
namespace detail {

/// The base of an ELLIPTIC chart: the orbit's base point in its accurate forms, the axis k = n/|n|, the base tangent's
/// part perpendicular to k (x - (x.k) k) and m(0) x k.
template <class T>
struct ChartBase {
  typename BasePointOf<T>::type b;
  V3<T> k, tperp, mxk;
};

namespace {

/// The base point of the orbit of base wrench (@p n, @p m0), n != 0, on a rod of bending stiffness @p A.
template <class T>
ChartBase<T> chartBase(const V3<T>& n, const V3<T>& m0, double A) {
  ChartBase<T> cb;
  auto& b = cb.b;
  const T nn = n.norm();
  const V3<T> k = n / nn;
  const T ryz2 = n.y() * n.y() + n.z() * n.z();
  // 1 -+ k.x without cancellation.
  const T om0 = n.x() > 0.0 ? T(ryz2 / (nn * (nn + n.x()))) : T(1.0 - n.x() / nn);
  const T op0 = n.x() < 0.0 ? T(ryz2 / (nn * (nn - n.x()))) : T(1.0 + n.x() / nn);
  b.p = 2.0 * nn / A;
  b.l = m0.dot(k) / A;
  b.m = m0.x() / A;
  b.g0 = k.x();
  b.om0 = om0;
  b.op0 = op0;
  const V3<T> mxk = m0.cross(k);
  b.mu2 = mxk.squaredNorm() / (A * A);
  const V3<T> tperp(om0 * op0, -k.x() * k.y(), -k.x() * k.z());  // x - (x.k) k
  b.w0 = m0.dot(tperp) / A;
  b.gp = m0.dot(V3<T>(T(0.0), -k.z(), k.y())) / A;  // m . (x X k)/A
  b.lpm = m0.dot(V3<T>(op0, k.y(), k.z())) / A;     // m . (k + x)/A
  b.lmm = m0.dot(V3<T>(-om0, k.y(), k.z())) / A;    // m . (k - x)/A
  cb.k = k;
  cb.tperp = tperp;
  cb.mxk = mxk;
  return cb;
}

/// The rotation e_z -> k (unit k): for k.z > -1/2 the smallest one, as Quat::FromTwoVectors computes it (the same
/// floating-point operations); else the smallest one from -e_z after a half turn about x, so that it stays accurate as
/// k -> -e_z (FromTwoVectors divides by sqrt(2 (1 + k.z)) there: a chart whose force is within 1e-8 rad of -z was
/// wrong by 5e-9 L).
template <class T>
Q4<T> fromZ(const V3<T>& k) {
  using std::sqrt;
  const V3<T> v1 = k.normalized();
  if (v1.z() > -0.5) {
    const T s = sqrt((1.0 + v1.z()) * 2.0), invs = 1.0 / s;
    return Q4<T>(s * 0.5, -v1.y() * invs, v1.x() * invs, T(0.0));
  }
  const T s = sqrt((1.0 - v1.z()) * 2.0), invs = 1.0 / s;
  const Q4<T> q1(s * 0.5, v1.y() * invs, -v1.x() * invs, T(0.0));  // -e_z -> k
  return q1 * Q4<T>(T(0.0), T(1.0), T(0.0), T(0.0));              // after e_z -> -e_z (a half turn about x)
}

/// G = G_k Rz(gamma): e_z -> k (@p Gk), then the angle about k that best carries the elliptic frame's horizontal
/// tangent @p te and perpendicular moment @p me at the base onto x_perp and m(0)_perp (each weighted by its size: the
/// tangent's direction is lost as theta(0) -> 0, the moment's as the base nears the axis).
template <class T>
Q4<T> chartRotation(const ChartBase<T>& cb, const V3<T>& m0, const Q4<T>& Gk, const V3<T>& te, const V3<T>& me) {
  using std::atan2;
  const V3<T> tb = Gk.conjugate() * cb.tperp;
  const V3<T> mb = Gk.conjugate() * cb.k.cross(cb.mxk);  // k x (m x k) = m_perp
  const T wm = 1.0 / vmax(T(m0.squaredNorm()), T(std::numeric_limits<double>::min()));
  // z = sum b conj(e) in the plane (complex numbers x + i y).
  const T zr = (tb.x() * te.x() + tb.y() * te.y()) + wm * (mb.x() * me.x() + mb.y() * me.y());
  const T zi = (tb.y() * te.x() - tb.x() * te.y()) + wm * (mb.y() * me.x() - mb.x() * me.y());
  const T gamma = (zr == 0.0 && zi == 0.0) ? T(0.0) : T(atan2(zi, zr));
  return (Gk * Q4<T>(Eigen::AngleAxis<T>(gamma, V3<T>::UnitZ()))).normalized();
}

/// The pose at phase point @p q of a chart with curve @p cv, base point @p base and rotations @p to_base (G),
/// @p frame_right (Q_e(u0)^-1 G^-1): r = G (r_e(u) - r_e(u0)), Q = G Q_e(u) Q_e(u0)^-1 G^-1.
template <class Cv, class P, class T>
void chartPose(const Cv& cv, const P& base, const P& q, const Q4<T>& to_base, const Q4<T>& frame_right, V3<T>* r,
               Q4<T>* Q) {
  *r = to_base * displacementOf(cv, base, q);
  *Q = (to_base * q.frame * frame_right).normalized();
}

}  // namespace
}  // namespace detail
}  // namespace helix_rod::core
