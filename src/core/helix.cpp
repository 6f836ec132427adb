// Helical equilibria: physics.md §3–6, stable forms of §8.
#include "helix_rod/helix.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

namespace helix_rod {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kEps = std::numeric_limits<double>::epsilon();

/// Everything that fixes one helix: frame at the tip, loads along k, and the tip angle as (sin, cos).
struct HelixSeed {
  Vec3 k;          // unit axis
  Vec3 e_psi;      // unit, perpendicular to k, at the tip
  double F;        // signed along k
  double M_par;    // m . k
  double R;        // radius >= 0
  double sigma;    // sin(beta)
  double c;        // cos(beta)
  double omega;    // sigma / R (or its limit)
  Status status;
  double fold_measure;
};

inline double sqr(double x) { return x * x; }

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

HelixBranch buildBranch(const Rod& rod, const HelixSeed& h) {
  const double A = rod.stiffness.A, C = rod.stiffness.C, L = rod.length;
  HelixBranch b;
  b.status = h.status;
  b.length = L;
  b.sin_beta = h.sigma;
  b.cos_beta = h.c;
  b.beta = std::atan2(h.sigma, h.c);
  b.theta = std::fabs(b.beta);
  b.radius = h.R;
  b.omega = h.omega;
  b.chi = h.omega > 0.0 ? 1 : (h.omega < 0.0 ? -1 : (h.sigma > 0.0 ? 1 : (h.sigma < 0.0 ? -1 : 0)));
  b.axial_force = h.F;
  b.axial_moment = h.M_par;
  const double FR = h.F * h.R;  // m_perp = F R e_psi
  b.twist_moment = h.M_par * h.c + FR * h.sigma;  // (4)
  b.twist_rate = b.twist_moment / C;
  b.curvature = h.sigma * h.omega;  // sin^2(theta)/R >= 0
  b.torsion = h.c * h.omega;
  b.turns = L * std::fabs(h.omega) / (2.0 * kPi);
  b.pitch = (h.omega != 0.0) ? 2.0 * kPi * h.c / std::fabs(h.omega) : 0.0;
  b.helix_angle = 0.5 * kPi - b.theta;
  const double hc = h.sigma * h.c;
  b.handedness = (h.R > 0.0 && hc != 0.0) ? (hc > 0.0 ? 1 : -1) : 0;
  b.tension = h.F * h.c > 0.0;
  b.fold_measure = h.fold_measure;
  b.root_type = h.fold_measure < 1e-6 ? RootType::FOLD : RootType::SIMPLE;

  // Geometry. e_rho at the tip: e_psi = k x e_rho  =>  e_rho = e_psi x k.
  const Vec3 e_rho = h.e_psi.cross(h.k);
  b.axis_direction = h.k;
  b.e_psi_tip = h.e_psi;
  b.e_rho_tip = e_rho;
  const Vec3 d0 = tipRelative(h, e_rho, L, 0.0);  // r(0) - r(L)
  b.tip_pose.position = -d0;
  b.base_pose.position = Vec3::Zero();
  b.axis_point = -h.R * e_rho - d0;
  b.tip_pose.orientation = Quat(frameOf(h.k, e_rho, h.e_psi, h.sigma, h.c, 0.0));
  b.base_pose.orientation = Quat(frameOf(h.k, e_rho, h.e_psi, h.sigma, h.c, -h.omega * L));
  b.tip_pose.orientation.normalize();
  b.base_pose.orientation.normalize();

  // Paper constants (physics.md §6), zeta axis = k.
  b.p = 2.0 * h.F / A;
  b.l = h.M_par / A;
  b.m = b.twist_moment / A;
  b.a = sqr(FR / A) + b.p * h.c;
  if (b.p != 0.0) {
    const double g3 = (b.a + b.l * b.l) / b.p - 2.0 * h.c;
    b.roots = {h.c, h.c, g3};
  } else {
    b.roots = {h.c, h.c};
  }
  std::sort(b.roots.begin(), b.roots.end());

  b.energy = 0.5 * L * (A * sqr(b.curvature) + sqr(b.twist_moment) / C);

  // Equilibrium residual: (1), (2) in the w-form A w^2 - M_par w + F cos = 0, and (4).
  const double r1 = relErr({h.M_par, -A * h.sigma * h.sigma * h.omega, -C * b.twist_rate * h.c});
  const double r2 = h.R > 0.0 ? relErr({A * h.omega * h.omega, -h.M_par * h.omega, h.F * h.c}) : 0.0;
  const double r4 = relErr({C * b.twist_rate, -h.M_par * h.c, -FR * h.sigma});
  b.residual = std::max({r1, r2, r4});
  return b;
}

double wrapPi(double x) { return std::remainder(x, 2.0 * kPi); }

bool finite3(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

std::string checkRod(const Rod& rod) {
  const Stiffness& s = rod.stiffness;
  if (!(std::isfinite(s.A) && s.A > 0.0)) return "invalid rod: bending stiffness A must be finite and > 0";
  if (!(std::isfinite(s.C) && s.C > 0.0)) return "invalid rod: torsional stiffness C must be finite and > 0";
  if (!(std::isfinite(rod.length) && rod.length > 0.0)) return "invalid rod: length must be finite and > 0";
  return {};
}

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

/// Root of q.P in [lo, hi] with P(lo), P(hi) of opposite signs: Newton safeguarded by bisection.
double bracketedRoot(const Quartic& q, double lo, double hi) {
  double plo = q.P(lo);
  double x = 0.5 * (lo + hi);
  for (int it = 0; it < 200; ++it) {
    const double px = q.P(x);
    if (px == 0.0) return x;
    if ((px < 0.0) == (plo < 0.0)) {
      lo = x;
      plo = px;
    } else {
      hi = x;
    }
    const double d = q.dP(x);
    double xn = (d != 0.0) ? x - px / d : 0.5 * (lo + hi);
    if (!(xn > lo && xn < hi)) xn = 0.5 * (lo + hi);
    if (std::fabs(xn - x) <= 2.0 * kEps * std::fabs(x) || hi - lo <= 2.0 * kEps * std::max(std::fabs(lo), std::fabs(hi))) {
      return xn;
    }
    x = xn;
  }
  return x;
}

/// All signed-angle roots of h as (sigma, cos, fold measure), ascending in sigma before sorting by beta.
void helixRoots(const Quartic& q, std::vector<std::array<double, 3>>* out) {
  // Isolate: P is monotone between -1, 0, 1 and the zeros of 2 Z^2 s^2 - 3 Y Z s + X^2 + Y^2.
  double pts[6];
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
  std::sort(pts, pts + np);

  std::vector<double> sig;
  sig.reserve(6);
  auto crosses = [](double a, double b) { return (a < 0.0 && b > 0.0) || (a > 0.0 && b < 0.0); };
  for (int i = 0; i < np; ++i) {
    const double pv = q.P(pts[i]);
    const bool isCrit = pts[i] != -1.0 && pts[i] != 0.0 && pts[i] != 1.0;
    // A critical point with P ~ 0 is a (near) double root only if P crosses zero on neither side of it;
    // otherwise the bracketed roots beside it are that pair and the critical point would be a spurious third.
    const bool nearDouble = isCrit && std::fabs(pv) <= 16.0 * kEps * q.mag(pts[i]) &&
                            !crosses(q.P(pts[i - 1]), pv) && !crosses(pv, q.P(pts[i + 1]));
    if (pv == 0.0 || nearDouble) sig.push_back(pts[i]);
    if (i + 1 < np) {
      const double pn = q.P(pts[i + 1]);
      if (crosses(pv, pn)) sig.push_back(bracketedRoot(q, pts[i], pts[i + 1]));
    }
  }
  std::sort(sig.begin(), sig.end());
  // Merge roots that coincide to the precision a double root allows (a fold).
  std::vector<double> merged;
  for (double s : sig) {
    if (!merged.empty() && std::fabs(s - merged.back()) <= 1e-8 * std::max(std::fabs(s), std::fabs(merged.back())))
      continue;
    merged.push_back(s);
  }
  for (double s : merged) {
    const double w = s * (q.Y - q.Z * s);  // sign of cos(beta): cos = s (mu - s)/ft
    double c = std::sqrt(std::max(0.0, (1.0 - s) * (1.0 + s)));
    if (w < 0.0) c = -c;
    if (w == 0.0) c = 0.0;
    // Polish in the angle: rotate (s, c) by the Newton step, which keeps both small components precise.
    double hv = q.h(s, c);
    for (int it = 0; it < 4; ++it) {
      const double hd = q.dh(s, c);
      if (hd == 0.0) break;
      const double d = -hv / hd;
      if (!(std::fabs(d) < 0.05)) break;
      const double cd = std::cos(d), sd = std::sin(d);
      double s2 = s * cd + c * sd, c2 = c * cd - s * sd;
      const double nrm = std::hypot(s2, c2);
      s2 /= nrm;
      c2 /= nrm;
      const double h2 = q.h(s2, c2);
      if (!(std::fabs(h2) < std::fabs(hv))) break;
      s = s2;
      c = c2;
      hv = h2;
      if (std::fabs(d) <= kEps * std::max(1e-300, std::fabs(s))) break;
    }
    // |h'| relative to the size of its own terms: small only where two roots coalesce, not merely because the
    // root is near beta = 0 or pi (near-straight branches of small-radius helices have h' ~ R).
    const double dscale = std::fabs(q.X * s) + 2.0 * q.Z * std::fabs(s * c) + std::fabs(q.Y * c);
    out->push_back({s, c, dscale > 0.0 ? std::fabs(q.dh(s, c)) / dscale : 0.0});
  }
}

Solution invalid(const std::string& why) {
  Solution s;
  s.status = Status::INVALID_INPUT;
  s.message = why;
  return s;
}

Vec3 somePerpendicular(const Vec3& k) { return k.unitOrthogonal(); }

void sortByBeta(std::vector<HelixBranch>* br) {
  std::sort(br->begin(), br->end(), [](const HelixBranch& x, const HelixBranch& y) { return x.beta < y.beta; });
}

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// The two straight branches t = +k and t = -k along axis k.
void straightBranches(const Rod& rod, const Vec3& k, const Vec3& e_psi, double F, double M_par, Status st,
                      std::vector<HelixBranch>* out) {
  for (double c : {-1.0, 1.0}) {
    HelixSeed h{k, e_psi, F, M_par, 0.0, 0.0, c, 0.0, st, 1.0};
    out->push_back(buildBranch(rod, h));
  }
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
  if (!finite3(force)) return invalid("force is not finite (NaN or Inf)");
  if (!finite3(torque)) return invalid("torque is not finite (NaN or Inf)");
  const std::string rodErr = checkRod(rod);
  if (!rodErr.empty()) return invalid(rodErr);

  const double F = force.norm();
  const double Mn = torque.norm();
  if (F == 0.0 && Mn == 0.0) return invalid("zero force and torque: an unloaded rod has no helix axis");
  if (!std::isfinite(F) || !std::isfinite(Mn)) return invalid("load too large: |F| or |M| overflows");

  Solution sol;
  if (F * rod.length <= 1e-15 * Mn) {
    // Pure couple (physics.md §4): the limit F -> 0 at fixed M is the straight rod along +-M.
    const Vec3 k = torque / Mn;
    straightBranches(rod, k, somePerpendicular(k), force.dot(k), Mn, Status::PURE_COUPLE, &sol.branches);
    sol.status = Status::PURE_COUPLE;
    sol.message = "pure couple (F = 0): straight twisted rod along the torque";
    sol.solve_time = secondsSince(t0);
    return sol;
  }

  const Vec3 k = force / F;
  const double M_par = torque.dot(k);
  const Vec3 Mperp = torque - M_par * k;
  const double mp = Mperp.norm();
  if (mp <= 4.0 * kEps * Mn || mp == 0.0) {
    straightBranches(rod, k, somePerpendicular(k), F, M_par, Status::STRAIGHT, &sol.branches);
    sol.status = Status::STRAIGHT;
    sol.message = "torque parallel to force (M_perp = 0): straight twisted rod";
    sol.solve_time = secondsSince(t0);
    return sol;
  }

  const Vec3 e_psi = Mperp / mp;
  const double R = mp / F;
  // X : Y : Z = ft : mu : 1 with ft = F R^2 / A, mu = R M_par / A; scaled to O(1).
  const double x = mp / Mn, y = M_par / Mn, z = F * rod.stiffness.A / (Mn * Mn);
  Quartic q{x * x, x * y, z};
  const double sc = std::max({q.X, std::fabs(q.Y), q.Z});
  q.X /= sc;
  q.Y /= sc;
  q.Z /= sc;

  std::vector<std::array<double, 3>> roots;
  roots.reserve(4);
  helixRoots(q, &roots);
  sol.branches.reserve(roots.size());
  for (const auto& r : roots) {
    HelixSeed h{k, e_psi, F, M_par, R, r[0], r[1], r[0] / R, Status::OK, r[2]};
    sol.branches.push_back(buildBranch(rod, h));
  }
  sortByBeta(&sol.branches);
  if (sol.branches.empty()) {
    sol.status = Status::NO_EQUILIBRIUM;
    sol.message = "no helical branch found";
  } else {
    sol.status = Status::OK;
  }
  sol.solve_time = secondsSince(t0);
  return sol;
}

Solution solveAxial(const Rod& rod, double F, double M_par, double M3) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!std::isfinite(F) || !std::isfinite(M_par) || !std::isfinite(M3))
    return invalid("axial_force, axial_moment and twist_moment must be finite");
  const std::string rodErr = checkRod(rod);
  if (!rodErr.empty()) return invalid(rodErr);
  if (F == 0.0 && M_par == 0.0 && M3 == 0.0) return invalid("zero force and torque: an unloaded rod has no helix axis");
  const double A = rod.stiffness.A;
  const Vec3 k = Vec3::UnitZ();
  const Vec3 e_psi = Vec3::UnitX();
  Solution sol;

  // Q(g) = F A (1 - g^2)^2 - (M_par - M3 g)(M3 - M_par g), g = cos(theta); Q(-1) <= 0 <= Q(1).
  auto Q = [&](double g) {
    const double s2 = (1.0 - g) * (1.0 + g);
    return F * A * s2 * s2 - (M_par - M3 * g) * (M3 - M_par * g);
  };
  auto dQ = [&](double g) {
    const double s2 = (1.0 - g) * (1.0 + g);
    return -4.0 * F * A * g * s2 + M3 * (M3 - M_par * g) + M_par * (M_par - M3 * g);
  };
  double lo = -1.0, hi = 1.0;
  const double qlo = Q(lo), qhi = Q(hi);  // -(M_par + M3)^2 and (M_par - M3)^2
  double g;
  if (qlo == 0.0 && qhi == 0.0) {
    // M_par = M3 = 0: the straight rod along the force.
    g = (F >= 0.0) ? 1.0 : -1.0;
  } else if (qhi == 0.0) {
    // M3 = M_par: Q = (1 - g)^2 [F A (1 + g)^2 - M^2]; a helix iff 0 < |M| < 2 sqrt(F A), else straight g = 1.
    g = (F > 0.0) ? std::fabs(M_par) / std::sqrt(F * A) - 1.0 : 1.0;
    if (!(g > -1.0 && g < 1.0)) g = 1.0;
  } else if (qlo == 0.0) {
    // M3 = -M_par: Q = (1 + g)^2 [F A (1 - g)^2 + M^2]; a helix iff F < 0 and |M| < 2 sqrt(-F A).
    g = (F < 0.0) ? 1.0 - std::fabs(M_par) / std::sqrt(-F * A) : -1.0;
    if (!(g > -1.0 && g < 1.0)) g = -1.0;
  } else {
    double flo = qlo;
    g = 0.0;
    for (int it = 0; it < 300; ++it) {
      const double qv = Q(g);
      if (qv == 0.0) break;
      if ((qv < 0.0) == (flo < 0.0)) {
        lo = g;
        flo = qv;
      } else {
        hi = g;
      }
      const double d = dQ(g);
      double gn = d != 0.0 ? g - qv / d : 0.5 * (lo + hi);
      if (!(gn > lo && gn < hi)) gn = 0.5 * (lo + hi);
      if (std::fabs(gn - g) <= 2.0 * kEps || hi - lo <= 4.0 * kEps) {
        g = gn;
        break;
      }
      g = gn;
    }
  }
  const double s2 = (1.0 - g) * (1.0 + g);
  const double sinT = std::sqrt(std::max(0.0, s2));
  const double lead = M_par - M3 * g;  // chi A sin^3/R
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
    if (F == 0.0) h.status = Status::PURE_COUPLE;
  }
  HelixBranch b = buildBranch(rod, h);
  // In the axial problem M3 is given: report it as given (u3 = M3 / C), and the residual of (4) follows.
  sol.branches.push_back(b);
  sol.status = b.status;
  sol.solve_time = secondsSince(t0);
  return sol;
}

double branchDistance(const HelixBranch& a, const HelixBranch& b) {
  const double db = std::fabs(wrapPi(a.beta - b.beta));
  const Vec3 ta = a.tip_pose.orientation * Vec3::UnitX();
  const Vec3 tb = b.tip_pose.orientation * Vec3::UnitX();
  const double dt = std::atan2(ta.cross(tb).norm(), ta.dot(tb));
  return db + 1e-3 * dt;
}

int selectBranch(const Solution& sol, const HelixBranch* previous) {
  const auto& br = sol.branches;
  if (br.empty()) return -1;
  int best = -1;
  if (previous) {
    double bd = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < br.size(); ++i) {
      const double d = branchDistance(br[i], *previous);
      if (d < bd) {
        bd = d;
        best = static_cast<int>(i);
      }
    }
    return best;
  }
  double be = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < br.size(); ++i)
    if (br[i].tension && br[i].energy < be) {
      be = br[i].energy;
      best = static_cast<int>(i);
    }
  if (best >= 0) return best;
  for (std::size_t i = 0; i < br.size(); ++i)
    if (br[i].energy < be) {
      be = br[i].energy;
      best = static_cast<int>(i);
    }
  return best;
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

}  // namespace helix_rod
