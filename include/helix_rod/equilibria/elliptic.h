/**
 * @file elliptic.h
 * @brief The general (non-helical) Kirchhoff configuration from the paper's elliptic-function solution
 *        (physics.md §6, §7, §8). ROS-free: Eigen + GSL only.
 *
 * Input: the paper's integral constants (a, l, m, p) of a rod with stiffnesses A, C (physics.md §6):
 *   p = 2F/A, l = M_par/A, m = M3/A, a = |m_perp|^2/A^2 + p cos(theta)  (m_perp: moment about r(s), part
 *   perpendicular to the zeta axis), f(g) = (a - p g)(1 - g^2) - (m - l g)^2 = (d cos(theta)/ds)^2.
 *
 * Frame of every output (the "elliptic frame"): the zeta axis (the force direction, the wrench's central
 * axis) is +z. The base s = 0 is at the origin, at a turning point cos(theta(0)) = g1 of largest radius, with
 * the axis passing through (-rho(0), 0, z): psi(0) = 0 (so the base lies on the +x side of the axis), zeta(0) = 0.
 *
 * Closed form (physics.md §7), roots ordered so that p (g3 - g1) > 0 (ascending for p > 0, descending for
 * p < 0); theta oscillates between acos(g1) and acos(g2):
 *   cos(theta) = g1 + (g2 - g1) sn^2(u, k), u = lambda s, lambda = sqrt(p (g3 - g1))/2, k^2 = (g2-g1)/(g3-g1)
 *   zeta = g1 s + ((g2 - g1)/lambda) D(u),                D(u)   = integral_0^u sn^2
 *   psi  = (p w1/(2 (a - p g1))) s + (p (g2 - g1)(p m - l a)/(2 lambda (a - p g1)^2)) T(N; u),
 *          T(N; u) = integral_0^u sn^2/(1 - N sn^2),  N = p (g2 - g1)/(a - p g1) in [0, 1],  w1 = m - l g1
 *          (the same as the paper's (l/2) s + ... Pi form, without the cancellation of l/2 against the Pi
 *          coefficient that loses all digits as p -> 0)
 *   rho  = (2/|p|) sqrt(a - p cos(theta))
 * The Euler angles of the tangent, t = (sin(theta) cos(phi), sin(theta) sin(phi), cos(theta)), follow from
 *   phi' = (l - m g)/(1 - g^2) = ((l - m)/(1 - g) + (l + m)/(1 + g))/2,   spin' = u3 - phi' g,  u3 = M3/C;
 * the frame is built from the two combinations that stay regular at the poles,
 *   phi + spin = phi0 + (u3 - m) s + (l + m) J-,   phi - spin = phi0 - (u3 - m) s + (l - m) J+,
 *   J-+ = integral ds/(1 -+ g) (an elliptic integral of the third kind, Pi(n; u), n = -+(g2 - g1)/(1 -+ g1)),
 * as q = (cos(theta/2) cos((phi+spin)/2), -sin(theta/2) sin((phi-spin)/2), sin(theta/2) cos((phi-spin)/2),
 * cos(theta/2) sin((phi+spin)/2)): near theta = pi only phi - spin matters, near 0 only phi + spin.
 * D, T and Pi use R_D, R_J (and R_C for a characteristic n < -1, via Pi(n) + Pi(k^2/n) = F + R_C(...), which
 * avoids the cancellation of u + n T(n; u) as the tangent nears a pole) with the argument reduced to a half
 * period [-K, K] of sn^2 (so any length works), K = R_F(0, 1 - k^2, 1), and 1 - k^2 = (g3 - g2)/(g3 - g1) taken
 * from the roots (no cancellation as k -> 1). Near r = +-K the Jacobi functions are evaluated at K - |r| by the
 * quarter-period shift (sn = cd, cn = k' sd, dn = k' nd), so cn, 1 - g and a - p g keep their relative precision
 * at the turning point g2 (needed near the homoclinic orbit and near the poles).
 *
 * Exact degeneracies, as limits: the orbit passing through the axis (a - p g2 = 0: the inflectional planar
 * elastica, l = m = 0) is evaluated with a signed radius rho ~ cn(u) and a continuous psi (psi jumps by pi in
 * the unsigned description); a turning point at a pole (g = +-1 a root: l = +-m) with a signed half-angle
 * (sin(theta/2) ~ cn(u) or sn(u), cos(theta/2) likewise) instead of the azimuth jump. Nearby constants use the
 * ordinary forms, whose integrals converge to these limits.
 *
 * Position: relative to a reference point b of the same curve, in the frame turned by psi_b,
 *   (rho - rho_b) cos(dpsi) - 2 rho_b sin^2(dpsi/2),  rho sin(dpsi),  zeta - zeta_b,
 * with rho - rho_b = 4 (cos(theta_b) - cos(theta))/(p (rho + rho_b)): exact to rounding even when the axis is
 * far away (rho ~ 1/p as p -> 0), where rho cos(psi) - rho_b cancels (ellipticDisplacement).
 *
 * Orientation of a sample: the material frame R = Rz(phi) Ry(theta) Rz(spin) (it twists at the rate u3, as a
 * Cosserat rod's directors do). The quaternion's axes are x = d3 = tangent, y = d1 = R e_x, z = d2 = R e_y.
 * At the base spin = 0, so there y = d(tangent)/d(theta) (in the plane of the tangent and the axis, y.z <= 0)
 * and z = (e_z x t)/|e_z x t| (horizontal). phi(0) = +pi/2 if psi'(0) > 0 else -pi/2 (the base tangent is
 * along +-e_psi, since rho'(0) = 0).
 *
 * The load: n(s) = F e_z with F = p A/2; the moment about r(s) is m(s) = M_par e_z + F rho(s) e_psi(s)
 * (M_par = l A), which satisfies m' + t x n = 0 and m . t = M3 = m A. The tip wrench (tip_force, tip_torque)
 * is (n(L), m(L)) in the elliptic frame: a Cosserat integration (cosserat.h) from (r(L), D(L) = [y z x],
 * tip_force, tip_torque) reproduces the curve.
 *
 * Degenerate cases:
 *  - helix: when the maximum of f in (-1, 1) is within its rounding noise of 0, the constants are a helix
 *    (double root g1 = g2 = g0, k = 0): the critical point g0 of f is well conditioned while a split of the
 *    double root is not (only to sqrt(eps)), so the helix is returned (is_helix = true).
 *  - k = 1 exactly (g2 = g3, homoclinic): infinite period (period = +inf); evaluated without reduction.
 *  - rho -> 0 at g2 (n = 1): the curve meets the axis; EllipticPoint reports rho >= 0 and psi with its jump
 *    by pi there (psi is ill-conditioned near it by geometry), the Cartesian position and the frame are not.
 *  - roots from (a, l, m, p) alone: a near-double root is only known to sqrt(eps). When a point of the orbit
 *    and its slope are known (the clamped rod's base, clamped.h), prepareEllipticThrough finds every root
 *    relative to the nearest of that point, -1 and +1 to full relative precision instead.
 *  - invalid constants (NaN/Inf, p == 0, f < 0 everywhere in (-1, 1), invalid stiffness or length): ok = false
 *    with a message; all numbers stay finite (zeros).
 */
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "helix_rod/equilibria/helix.h"
#include "helix_rod/material.h"

namespace helix_rod::core {

// The ROS message helix_rod::EllipticConstants has the same name; this struct is helix_rod::core::EllipticConstants.
/// The paper's integral constants (physics.md §6): a [1/m^2], l [1/m], m [1/m], p [1/m^2].
struct EllipticConstants {
  double a = 0.0;
  double l = 0.0;
  double m = 0.0;
  double p = 0.0;
};

/// f(g) = (a - p g)(1 - g^2) - (m - l g)^2 [1/m^2], evaluated in the structured form.
double ellipticF(const core::EllipticConstants& c, double g);

/**
 * @brief Everything precomputed from (A, C, a, l, m, p) for cheap evaluation at any s (see evaluateAt).
 * Fields are 0 (never NaN) when ok is false.
 */
struct EllipticCurve {
  bool ok = false;
  std::string message;        ///< empty when ok, else why not
  Stiffness stiffness;
  core::EllipticConstants constants;
  std::array<double, 3> roots{{0.0, 0.0, 0.0}};  ///< roots of f, ascending
  double g1 = 0.0, g2 = 0.0, g3 = 0.0;           ///< the same roots in physics.md §7 order (p (g3 - g1) > 0)
  bool is_helix = false;   ///< double root g1 = g2 (k = 0)
  double k2 = 0.0;         ///< k^2 = (g2 - g1)/(g3 - g1)
  double kp2 = 1.0;        ///< 1 - k^2 = (g3 - g2)/(g3 - g1), from the roots
  double lambda = 0.0;     ///< sqrt(p (g3 - g1))/2 [1/m]
  double K = 0.0;          ///< complete elliptic integral K(k) (+inf when k = 1)
  double period = 0.0;     ///< arc length of one theta oscillation, 2K/lambda [m] (+inf when k = 1)
  double rho_max = 0.0;    ///< rho at g1 (the base) [m]
  double rho_min = 0.0;    ///< rho at g2 [m]
  double force = 0.0;         ///< F = p A/2, signed along +z [N]
  double axial_moment = 0.0;  ///< M_par = l A [N m]
  double twist_moment = 0.0;  ///< M3 = m A [N m]
  double twist_rate = 0.0;    ///< u3 = M3/C [rad/m]
  // Internal: root data in stable forms, characteristics and complete integrals over one half period.
  double om1 = 0.0, op1 = 0.0, om2 = 0.0, op2 = 0.0;   ///< 1 - g1, 1 + g1, 1 - g2, 1 + g2 (stable forms)
  double dg = 0.0;                                     ///< g2 - g1 (0 for a helix)
  double apg1 = 0.0, apg2 = 0.0;                       ///< a - p g1, a - p g2 (>= 0) [1/m^2]
  double w1 = 0.0, w2 = 0.0;                           ///< m - l g1, m - l g2 [1/m]
  double pm_la = 0.0;                                  ///< p m - l a [1/m^3]
  double lpm = 0.0, lmm = 0.0;                         ///< l + m, l - m [1/m]
  double kp = 1.0;                                     ///< sqrt(1 - k^2)
  double n_psi = 0.0, n_plus = 0.0, n_minus = 0.0;     ///< characteristics for psi, 1/(1-g), 1/(1+g)
  double c_psi = 0.0;          ///< (m p - l a)/(2 (a - p g1)) (the paper's Pi coefficient, for reference)
  double psi_rate = 0.0;       ///< p w1/(2 (a - p g1)): linear part of psi per unit s [1/m]
  double psi_coeff = 0.0;      ///< coefficient of T(n_psi; u) in psi [rad]
  double c_plus = 0.0, c_minus = 0.0;  ///< (l -+ m)/(lambda (1 -+ g1)): coefficients of Pi(n_-+; u)
  double d_half = 0.0, t_psi_half = 0.0, pi_plus_half = 0.0, pi_minus_half = 0.0;  ///< integrals over [0, K]
  bool has_halves = false;  ///< the four above are computed (ellipticHalves)
  double phi0 = 0.0;       ///< phi(0) (+-pi/2)
  bool axis_crossing = false;  ///< a - p g2 = 0: the curve passes through the axis at g2 (signed rho)
  bool pole_plus = false;      ///< a turning point at g = +1 (l = m): signed sin(theta/2)
  bool pole_minus = false;     ///< a turning point at g = -1 (l = -m): signed cos(theta/2)
};

/// The closed form at one arc length s (elliptic frame, see the file comment).
struct EllipticPoint {
  double s = 0.0;
  Vec3 position = Vec3::Zero();   ///< r(s) - r(0) [m]
  Quat orientation = Quat::Identity();  ///< x = tangent, y = d1, z = d2 (material frame)
  Vec3 tangent = Vec3::UnitZ();
  double cos_theta = 1.0, sin_theta = 0.0, theta = 0.0;  ///< tangent-axis angle [rad]
  double dcos_theta = 0.0;  ///< d cos(theta)/ds [1/m]
  double rho = 0.0, psi = 0.0, zeta = 0.0;  ///< cylindrical coordinates about the axis [m, rad, m]
  double phi = 0.0;   ///< azimuth of the tangent [rad]
  double spin = 0.0;  ///< third Euler angle [rad]
  Vec3 moment = Vec3::Zero();  ///< m(s) about r(s) [N m]; the force is F e_z everywhere
};

/// Precomputes the curve of constants @p c for a rod with stiffnesses @p k.
EllipticCurve prepareElliptic(const Stiffness& k, const core::EllipticConstants& c);

/// The closed form at arc length @p s (any real s; s = 0 is the base). @p curve must be ok.
EllipticPoint evaluateAt(const EllipticCurve& curve, double s);

/// A sampled configuration of length L.
struct EllipticConfiguration {
  bool ok = false;
  std::string message;
  EllipticCurve curve;  ///< for evaluateAt at further s
  std::array<double, 3> roots{{0.0, 0.0, 0.0}};  ///< ascending (copy of curve.roots)
  double k2 = 0.0, lambda = 0.0, period = 0.0;    ///< copies of curve.k2, curve.lambda, curve.period
  double length = 0.0;  ///< L [m]
  // Samples uniform in arc length, s_i = L i/(n - 1).
  std::vector<double> s;
  std::vector<Vec3> position;
  std::vector<Quat> orientation;
  std::vector<double> theta, rho, psi, zeta;
  Vec3 axis_point = Vec3::Zero();  ///< a point of the zeta axis: (-rho(0), 0, 0)
  Vec3 tip_force = Vec3::Zero();   ///< n(L) = F e_z [N]
  Vec3 tip_torque = Vec3::Zero();  ///< m(L) about r(L) [N m]
  /// Consistency of the closed form over the samples (dimensionless, ~1e-15 when all is well): the max of
  /// |(dg/ds)^2 - f(g)| / (|f| scale) and |tangent from phi - tangent from (rho', rho psi', zeta')|.
  double residual = 0.0;
};

/**
 * @brief The configuration of constants @p c for a rod (stiffness @p k, length @p L > 0) sampled at
 * @p samples >= 2 points uniform in arc length (fewer are raised to 2).
 */
EllipticConfiguration solveConstants(const Stiffness& k, double L, const core::EllipticConstants& c,
                                     std::size_t samples);

/**
 * @brief The roots of f and the quantities derived from them, each in a form that keeps its relative
 * precision (differences of roots, distances to the poles, a - p g and m - l g at the turning points). What
 * prepareElliptic computes from (a, l, m, p), or prepareEllipticThrough from a point of the orbit; consumed by
 * buildEllipticCurve. physics.md §7 order: p (g3 - g1) > 0.
 */
struct EllipticRootData {
  double g1 = 0.0, g2 = 0.0, g3 = 0.0;
  double dg = 0.0, g31 = 0.0, g32 = 0.0;  ///< g2 - g1, g3 - g1, g3 - g2
  double om1 = 0.0, op1 = 0.0, om2 = 0.0, op2 = 0.0;  ///< 1 - g1, 1 + g1, 1 - g2, 1 + g2
  double apg1 = 0.0, apg2 = 0.0;  ///< a - p g1, a - p g2 (>= 0)
  double w1 = 0.0, w2 = 0.0;      ///< m - l g1, m - l g2
  double pm_la = 0.0;             ///< p m - l a
  double lpm = 0.0, lmm = 0.0;    ///< l + m, l - m
  bool is_helix = false;          ///< g1 = g2 (dg = 0)
};

/**
 * @brief The curve of constants @p c whose roots are @p r (checked for consistency of signs, not recomputed).
 * @p halves = false skips the complete integrals over a half period (three R_J and an R_D): evaluations within
 * the first half period around the turning point (|u| < K) do not need them, later ones compute them on demand
 * (slower); ellipticHalves adds them.
 */
EllipticCurve buildEllipticCurve(const Stiffness& k, const core::EllipticConstants& c, const EllipticRootData& r,
                                 bool halves = true);

/// Computes the half-period integrals a lazy buildEllipticCurve skipped.
void ellipticHalves(EllipticCurve* curve);

/**
 * @brief A point of an orbit with p > 0, in the accurate forms a clamped rod's base gives directly
 * (clamped.h): with k the axis and t the tangent there, g0 = t . k, mu2 = |m_perp|^2/A^2 = a - p g0,
 * w0 = m - l g0 = (m . (t - g0 k))/A, gp = dcos(theta)/ds = (m . (t x k))/A, lpm = l + m = m . (k + t)/A,
 * lmm = l - m = m . (k - t)/A. Then f(g0) = gp^2 and f'(g0), f(+-1), f'(+-1), f''/2 are all exact to rounding.
 */
struct EllipticBasePoint {
  double p = 0.0, l = 0.0, m = 0.0;          ///< constants [1/m^2, 1/m, 1/m]
  double g0 = 1.0, om0 = 0.0, op0 = 2.0;     ///< cos(theta), 1 - cos(theta), 1 + cos(theta) at the point
  double mu2 = 0.0;                          ///< a - p g0 >= 0 [1/m^2]
  double w0 = 0.0;                           ///< m - l g0 [1/m]
  double gp = 0.0;                           ///< d cos(theta)/ds at the point [1/m]
  double lpm = 0.0, lmm = 0.0;               ///< l + m, l - m [1/m]
};

/// The curve through a base point and the phase u0 of that point on it (s = u0/lambda from the turning point g1).
struct EllipticThrough {
  EllipticCurve curve;
  double u0 = 0.0;  ///< phase of the point: cos(theta(u0)) = g0, sign of the slope = sign(gp)
};

/**
 * @brief The orbit through @p b (p > 0): each root of f is found relative to the nearest of g0, -1 and +1
 * from the Taylor coefficients of f there (all exact data), so 1 -+ g_i, g_i - g_j and a - p g_i keep their
 * relative precision near the poles, near a double root and near the homoclinic orbit; l + m = 0 (or l - m =
 * 0) gives the pole root exactly. A base at a double root (f(g0) = f'(g0) = 0) is the helix. The phase is
 * u0 = sn0 R_F(cn0^2, dn0^2, 1) with sn0^2 = (g0 - g1)/(g2 - g1), cn0^2 = (g2 - g0)/(g2 - g1),
 * dn0^2 = (g3 - g0)/(g3 - g1), from root differences. The curve is built without the half-period integrals
 * (ellipticHalves adds them when the span of interest leaves |u| < K).
 */
EllipticThrough prepareEllipticThrough(const Stiffness& k, const EllipticBasePoint& b);

/// The closed form at a phase u (u = lambda s from the turning point g1), with what relative evaluations need.
struct EllipticPhasePoint {
  bool ok = false;
  double u = 0.0;
  double sigma = 0.0;     ///< u / lambda [m]
  double cn2 = 1.0;       ///< cn^2(u)
  double g = 1.0, om = 0.0, op = 2.0;  ///< cos(theta), 1 - cos(theta), 1 + cos(theta)
  double dcos = 0.0;      ///< d cos(theta)/ds [1/m]
  double apg = 0.0;       ///< a - p cos(theta) >= 0 [1/m^2]
  double rho = 0.0;       ///< signed radius: negative past an axis crossing (axis_crossing) [m]
  double psi = 0.0;       ///< azimuth, continuous with the signed radius [rad]
  double zeta = 0.0;      ///< height along the axis from the turning point [m]
  double sum = 0.0, diff = 0.0;  ///< phi + spin, phi - spin [rad]
  double ch = 1.0, sh = 0.0;     ///< cos(theta/2), sin(theta/2) (signed at a pole turning point)
  Quat frame = Quat::Identity();  ///< material frame in the elliptic frame (x = d3, y = d1, z = d2)
};

/// The closed form at phase @p u (any real; zeros and ok = false for a non-finite u or beyond 1e15 rad).
EllipticPhasePoint evaluatePhase(const EllipticCurve& curve, double u);

/// r(to) - r(from) in the elliptic frame, in the stable form of the file comment.
Vec3 ellipticDisplacement(const EllipticCurve& curve, const EllipticPhasePoint& from, const EllipticPhasePoint& to);

/// The moment m about the point @p q in the elliptic frame: M_par e_z + F rho e_psi [N m].
Vec3 ellipticMoment(const EllipticCurve& curve, const EllipticPhasePoint& q);

/// The paper's constants of a helix branch (its a, l, m, p fields).
inline core::EllipticConstants constantsOf(const HelixBranch& b) { return core::EllipticConstants{b.a, b.l, b.m, b.p}; }

}  // namespace helix_rod::core
