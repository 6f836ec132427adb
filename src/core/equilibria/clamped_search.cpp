// The search for every equilibrium of a clamped rod at one target over an atlas of the chart (clamped_search.h).
#include "helix_rod/equilibria/clamped_search.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <limits>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <thread>
#include <atomic>
#include <unordered_map>
#include <utility>
#include <vector>

#include "clamped_newton.h"
#include "near_circle.h"
#include "worker_pair.h"
#include "helix_rod/geometry/kd_tree.h"
#include "helix_rod/stability/clamped_stability.h"
#include "helix_rod/util.h"

namespace helix_rod::core {

namespace {

using clamped_internal::Vec6;
using Mat6 = Eigen::Matrix<double, 6, 6>;

// The lattices of the flood fills (slice n.z = 0, n.y >= 0; scaled units A = L = 1): held tip, coarse; dead load,
// fine (its stable set is small).
constexpr double kHeldForceStep = 12.0, kHeldMomentStep = 3.0;
constexpr double kDeadForceStep = 8.0, kDeadMomentStep = 2.0;
// Samples of the atlas.
constexpr std::size_t kHeldSamples = 100000;
constexpr std::size_t kDeadSamples = 30000;
// Dead-load key: n is divided by this (a force step of 2 A/L^2 weighs like a moment step of 1 A/L).
constexpr double kDeadForceScale = 2.0;
// Two starts (or a start and a solution) closer than this (force / 8 and moment, scaled) share a basin.
constexpr double kBasinRadius = 0.75;
constexpr double kWrenchBasinRadius = 0.3;
// The basin metric's weight of the scaled force (basinDistance, and the Newton runs' early exits).
constexpr double kBasinForceWeight = 0.125;
// Newton runs per batch of the search's two threads (Basins::tryBatched).
constexpr int kSearchBatch = 8;

using clamped_internal::illinois;
using clamped_internal::rotationVector;
using clamped_internal::circleStarts;
using clamped_internal::turnedAboutX;
using clamped_internal::valleyThrough;

/// (y, z) of v turned by angle a about x.
inline void turn(double a, double* y, double* z) {
  const double c = std::cos(a), s = std::sin(a), y0 = *y, z0 = *z;
  *y = c * y0 - s * z0;
  *z = s * y0 + c * z0;
}

/// A scaled base wrench as floats (atlas storage).
std::array<float, 6> toFloat(const Vec6& x) {
  std::array<float, 6> f;
  for (int i = 0; i < 6; ++i) f[static_cast<std::size_t>(i)] = static_cast<float>(x[i]);
  return f;
}

Vec6 fromFloat(const std::array<float, 6>& f) {
  Vec6 x;
  for (int i = 0; i < 6; ++i) x[i] = f[static_cast<std::size_t>(i)];
  return x;
}

/// Distance of two scaled base wrenches for "the same basin": force / 8 and moment.
double basinDistance(const Vec6& a, const Vec6& b) {
  Vec6 d = a - b;
  d.head<3>() *= kBasinForceWeight;
  return d.norm();
}

/**
 * The mirror image of the scaled base wrench x in the plane through x at angle beta about x (beta = 0: the xy
 * plane). With S that reflection, a solution's mirror image (positions S r, tangent S d3, d1 -> S d1, d2 -> -S d2
 * turned likewise) is an equilibrium with base wrench (S n, -S m(0)) (m is a pseudo-vector) and tip pose
 * (S r(L), S Q(L) S); the clamp (r = 0, Q = I) is its own image.
 */
Vec6 mirrored(const Vec6& x, double beta) {
  Vec6 y = turnedAboutX<6>(x, -beta);
  y[2] = -y[2];
  y[3] = -y[3];
  y[4] = -y[4];
  return turnedAboutX<6>(y, beta);
}

/// Angles of the planes through x in which the held target (r/L, Q) is (nearly, to 0.05 in pose) its own mirror.
std::vector<double> poseMirrors(const Vec3& r, const Quat& q0) {
  const Eigen::Matrix3d Q = q0.toRotationMatrix();
  std::vector<double> cand;
  for (const Vec3& v : {r, Vec3(Q.col(0)), Vec3(Q.col(1)), Vec3(Q.col(2))})
    if (std::hypot(v.y(), v.z()) > 1e-9) {
      const double b = std::atan2(v.z(), v.y());
      cand.push_back(b);
      cand.push_back(b + 0.5 * kPi);
    }
  std::vector<double> out;
  for (double b : cand) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(b, Vec3::UnitX()).toRotationMatrix();
    const Eigen::Matrix3d S = R * Eigen::Vector3d(1.0, 1.0, -1.0).asDiagonal() * R.transpose();
    const double d = (S * r - r).norm() + (S * Q * S - Q).norm();
    if (!(d < 0.05)) continue;
    bool dup = false;
    for (double o : out) dup = dup || std::fabs(std::remainder(o - b, kPi)) < 1e-6;
    if (!dup) out.push_back(b);
  }
  return out;
}

/// Angles of the planes through x in which the dead load (F, M) is (nearly) its own mirror: S F = F, -S M = M.
std::vector<double> loadMirrors(const Vec3& F, const Vec3& M) {
  std::vector<double> cand;
  for (const Vec3& v : {F, M})
    if (std::hypot(v.y(), v.z()) > 1e-12) {
      const double b = std::atan2(v.z(), v.y());
      cand.push_back(b);
      cand.push_back(b + 0.5 * kPi);
    }
  std::vector<double> out;
  const double scale = F.norm() + M.norm() + 1e-300;
  for (double b : cand) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(b, Vec3::UnitX()).toRotationMatrix();
    const Eigen::Matrix3d S = R * Eigen::Vector3d(1.0, 1.0, -1.0).asDiagonal() * R.transpose();
    if (!((S * F - F).norm() + (S * M + M).norm() < 0.05 * scale)) continue;
    bool dup = false;
    for (double o : out) dup = dup || std::fabs(std::remainder(o - b, kPi)) < 1e-6;
    if (!dup) out.push_back(b);
  }
  return out;
}

/// The starts one search has tried and the distinct solutions it has found (scaled unknowns of size N).
template <int N>
struct Basins {
  using Vec = Eigen::Matrix<double, N, 1>;
  std::vector<Vec> starts, found;
  /// Newton from @p x, the exact image of a solution under a symmetry of the target: it converges at once, so only a
  /// solution already there skips it (an earlier start nearby may have gone elsewhere).
  template <class Solve>
  void tryImage(Vec x, Solve solve) {
    if (known(x)) return;
    starts.push_back(x);
    if (solve(&x) && !known(x)) found.push_back(x);
  }
  /// @p x is one of the solutions found (1e-6, scaled).
  bool known(const Vec& x) const {
    for (const Vec& s : found) {
      const double sc = 1.0 + std::max(s.template lpNorm<Eigen::Infinity>(), x.template lpNorm<Eigen::Infinity>());
      if ((s - x).template lpNorm<Eigen::Infinity>() <= 1e-6 * sc) return true;
    }
    return false;
  }
  /// Newton from candidate starts in batches of kSearchBatch on two threads (@p workers): a batch takes the next
  /// candidates (@p next(&x), false when there are none) that lie in no basin (within @p radius, @p dist) of an
  /// earlier start or of a solution known when the batch begins (@p radius 0: every candidate runs), runs Newton from
  /// them in parallel (@p solve(&x, &evals), each run with the solutions known at the batch's start for its early
  /// exits), and keeps the distinct solutions in candidate order. At most @p budget runs in all (counted in *runs).
  /// The results are the same whatever the threads' timing, and with one thread; against one run after another, a
  /// run does not see the solutions of the runs of its own batch (measured: the same recall, 0.5 % more chart
  /// evaluations).
  template <class Dist, class Next, class Solve>
  void tryBatched(double radius, Dist dist, Next next, int budget, int* runs, long* evals, detail::WorkerPair* workers,
                  Solve solve) {
    std::vector<Vec> batch;
    std::vector<char> ok;
    std::vector<long> used;
    Vec x;
    bool more = true;
    while (more && *runs < budget) {
      batch.clear();
      while (static_cast<int>(batch.size()) < kSearchBatch && *runs + static_cast<int>(batch.size()) < budget &&
             (more = next(&x))) {
        auto near = [&](const std::vector<Vec>& v) {
          for (const Vec& s : v)
            if (dist(s, x) < radius) return true;
          return false;
        };
        if (near(starts) || near(found)) continue;
        starts.push_back(x);
        batch.push_back(x);
      }
      if (batch.empty()) break;
      ok.assign(batch.size(), 0);
      used.assign(batch.size(), 0);
      workers->run(batch.size(), [&](std::size_t i) { ok[i] = solve(&batch[i], &used[i]) ? 1 : 0; });
      for (std::size_t i = 0; i < batch.size(); ++i) {
        ++*runs;
        *evals += used[i];
        if (ok[i] && !known(batch[i])) found.push_back(batch[i]);
      }
    }
  }
};

/// The candidates of Basins::tryBatched from a list, in its order.
template <class Vec>
auto fromList(const std::vector<Vec>& list) {
  return [&list, i = std::size_t(0)](Vec* x) mutable {
    if (i >= list.size()) return false;
    *x = list[i++];
    return true;
  };
}

/// Below this (|r_yz|/L and |q_yz|; dead load: the lateral parts) a target counts as beside a symmetric one.
constexpr double kNearAxis = 0.05;

/// Below this (|r/L - x| and the end's rotation angle) a held target counts as near the straight pose.
constexpr double kNearStraight = 0.05;

/// The scaled residual of CLAMPED_POSE at x; false where the chart fails.
bool poseResidualAt(const Rod& rod, const Pose& tip, const Vec6& x, Vec6* R) {
  const double A = rod.stiffness.A, L = rod.length;
  const ClampedRod c = clampedRod(rod, x.head<3>() * (A / (L * L)), x.tail<3>() * (A / L));
  if (!c.ok) return false;
  const Pose p = clampedPose(c, L);
  R->head<3>() = (p.position - tip.position) / L;
  R->tail<3>() = rotationVector(tip.orientation.conjugate() * p.orientation);
  return R->allFinite();
}

/// The scaled residual of CLAMPED_WRENCH at x = m(0) L/A under (force, torque); false where the chart fails.
bool wrenchResidualAt(const Rod& rod, const Vec3& force, const Vec3& torque, const Vec3& x, Vec3* R) {
  const double A = rod.stiffness.A, L = rod.length;
  const Vec3 m0 = x * (A / L);
  const ClampedRod c = clampedRod(rod, force, m0);
  if (!c.ok) return false;
  *R = (m0 - clampedPose(c, L).position.cross(force) - torque) * (L / A);
  return R->allFinite();
}

/// Solutions whose keys (turned to m(0)_yz on +y) agree to this (scaled, relative) are compared by flatArcs.
constexpr double kCircleKey = 0.05;
/// Two neighbours on one flat arc have keys that agree to this (scaled, relative): on 216 poses 1e-12 to 3e-4 L off
/// the axis the linked neighbours' keys differed by at most 2.9e-5. Another circle of the symmetric target within
/// kCircleKey differs by more, and the probes alone cannot tell it (they start on the first member's circle).
constexpr double kFlatKey = 1e-3;
/// flatArcs probes the arc between two neighbours at least this often [rad] (5 deg).
constexpr double kFlatProbe = kPi / 36.0;

/**
 * Flat arcs of near-circles (a target beside a symmetric one). A held tip a distance d off the axis breaks each
 * circle of the symmetric target by ~ d^2 only (in energy and in the residual along the circle: the target's
 * symmetric part is all the first order sees), so below d ~ 1e-4 L the residual along part of a circle, or all of
 * it, stays under what Newton accepts as converged (kFloorSlack times the rounding floor). Every start there stops
 * where it lands, and the search listed 24-530 equilibria at poses 1e-12 to 3e-5 L off the axis. Here solutions on
 * one circle (their keys, turned to m(0)_yz on +y, within kCircleKey) are sorted by the angle about x; two
 * neighbours lie on one flat arc when their keys agree to kFlatKey and each probe between them (one every kFlatProbe, at least one), brought onto
 * the valley (valleyThrough), passes the same test (@p accepted(y): the largest |R|_inf Newton accepts at y). They
 * cannot be told apart at the residual's resolution: one equilibrium, listed once, by the member of least
 * @p potential (the elastic energy, minus F . r(L) for a dead load: it is resolved far below the residual, to its
 * square). Returns per solution -1 (merged into another), or the number of solutions of its arc (1: alone); *span
 * the arc's angle [rad] (2 pi: the whole circle is flat).
 */
template <int N, class Residual, class Accepted>
std::vector<int> flatArcs(const std::vector<Eigen::Matrix<double, N, 1>>& xs, const std::vector<double>& potential,
                          Residual residual, Accepted accepted, std::vector<double>* span) {
  using VecN = Eigen::Matrix<double, N, 1>;
  auto turn = [](const VecN& x, double a) { return turnedAboutX<N>(x, a); };
  const std::size_t n = xs.size();
  std::vector<int> out(n, 1);
  span->assign(n, 0.0);
  if (n < 2) return out;
  std::vector<double> phi(n);
  std::vector<VecN> key(n);
  std::vector<std::size_t> parent(n);
  for (std::size_t i = 0; i < n; ++i) {
    phi[i] = std::atan2(xs[i][N - 1], xs[i][N - 2]);
    key[i] = turn(xs[i], -phi[i]);
    parent[i] = i;
  }
  auto root = [&](std::size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  auto offAxis = [&](std::size_t i) {
    return std::hypot(xs[i][N - 2], xs[i][N - 1]) > 1e-6 * (1.0 + xs[i].template lpNorm<Eigen::Infinity>());
  };
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n && offAxis(i); ++j) {
      const double sc = 1.0 + std::max(key[i].template lpNorm<Eigen::Infinity>(),
                                       key[j].template lpNorm<Eigen::Infinity>());
      if (offAxis(j) && (key[i] - key[j]).template lpNorm<Eigen::Infinity>() <= kCircleKey * sc)
        parent[root(j)] = root(i);
    }
  std::map<std::size_t, std::vector<std::size_t>> circles;
  for (std::size_t i = 0; i < n; ++i) circles[root(i)].push_back(i);
  for (auto& [r, members] : circles) {
    const std::size_t m = members.size();
    if (m < 2) continue;
    std::sort(members.begin(), members.end(), [&](std::size_t a, std::size_t b) { return phi[a] < phi[b]; });
    // link[k]: members k and k + 1 (cyclic) are on one flat arc; gap[k] the angle from k to k + 1.
    std::vector<char> link(m, 0);
    std::vector<double> gap(m);
    for (std::size_t k = 0; k < m; ++k) {
      const std::size_t a = members[k], b = members[(k + 1) % m];
      gap[k] = phi[b] - phi[a] + (k + 1 == m ? 2.0 * kPi : 0.0);
      const int probes = std::max(1, static_cast<int>(std::ceil(gap[k] / kFlatProbe)));
      const double sc = 1.0 + std::max(key[a].template lpNorm<Eigen::Infinity>(),
                                       key[b].template lpNorm<Eigen::Infinity>());
      const double kd = (key[a] - key[b]).template lpNorm<Eigen::Infinity>() / sc;
      bool flat = kd <= kFlatKey;
      for (int j = 1; j <= probes && flat; ++j) {
        VecN y = turn(xs[a], gap[k] * j / (probes + 1)), u;
        double g, rn = 0.0;
        // (Two Gauss-Newton steps can fall short of the floor near a stiff straight rod; up to six.)
        for (int pass = 0; pass < 3 && (pass == 0 || !(rn <= accepted(y))) && flat; ++pass)
          flat = valleyThrough<N>(y, VecN::Zero(), residual, &y, &g, &u, &rn);
        flat = flat && rn <= accepted(y);
      }
      link[k] = flat ? 1 : 0;
    }
    auto keep = [&](std::size_t first, std::size_t count, double angle) {  // the arc of `count` from member `first`
      std::size_t best = members[first % m];
      for (std::size_t c = 1; c < count; ++c) {
        const std::size_t i = members[(first + c) % m];
        if (potential[i] < potential[best]) best = i;
      }
      for (std::size_t c = 0; c < count; ++c) out[members[(first + c) % m]] = -1;
      out[best] = static_cast<int>(count);
      (*span)[best] = angle;
    };
    std::size_t k0 = 0;  // an arc's first member (its link from the previous one broken)
    while (k0 < m && link[(k0 + m - 1) % m]) ++k0;
    if (k0 == m) {  // the whole circle is flat
      keep(0, m, 2.0 * kPi);
      continue;
    }
    for (std::size_t c = 0; c < m;) {
      std::size_t len = 1;
      double angle = 0.0;
      while (c + len < m && link[(k0 + c + len - 1) % m]) angle += gap[(k0 + c + len - 1) % m], ++len;
      keep(k0 + c, len, angle);
      c += len;
    }
  }
  return out;
}

/**
 * Starts m u for the planar equilibria of a dead load without tip torque (searchClampedWrench): the scalar residual
 * @p g(m, &r) (the residual along u; false where the chart fails or is not planar) sampled at spacing kPlanarStep on
 * [lo, hi], and in each interval between two samples with a value where it changes sign the root by regula falsi
 * (Illinois, at most 20 evaluations, to 1e-12; a sign change across a pole gives a start from which Newton fails).
 * Adds its chart evaluations to *evals. Measured on 240 random loads without torque (120 compressions of 1-31 Euler
 * loads with a lateral bias up to 1e-2, 120 forces up to 40 A/L^2 in any direction; probe not committed): the
 * stable equilibria found with spacing 0.05 are those found with 0.01 (0.1 and 0.2 too); without the scan 33 of
 * the 240 had no stable equilibrium listed.
 */
constexpr double kPlanarStep = 0.05;
/// Up to this tip torque (M L/A) a dead load also gets the torque-free scan's starts.
constexpr double kPlanarTorque = 1e-3;
template <class G>
std::vector<Vec3> planarStarts(G g, double lo, double hi, const Vec3& u, long* evals) {
  std::vector<Vec3> out;
  const int n = static_cast<int>(std::ceil((hi - lo) / kPlanarStep));
  double m_prev = lo, g_prev = 0.0;
  bool have_prev = false;
  for (int i = 0; i <= n; ++i) {
    const double m = lo + (hi - lo) * i / n;
    double gm;
    ++*evals;
    if (!g(m, &gm) || !std::isfinite(gm)) continue;  // (the interval runs from the last sample that has a value)
    if (have_prev && (gm == 0.0 || (g_prev > 0.0) != (gm > 0.0))) {
      double a = m_prev, b = m, ga = g_prev, gb = gm;
      int side = 0;
      for (int k = 0; k < 20 && b - a > 1e-12 && ga != gb; ++k) {
        const double c = (a * gb - b * ga) / (gb - ga);
        double gc;
        ++*evals;
        if (!g(c, &gc) || gc == 0.0) {
          a = b = c;
          break;
        }
        illinois(c, gc, &a, &b, &ga, &gb, &side);
      }
      out.push_back((std::fabs(ga) < std::fabs(gb) ? a : b) * u);
    }
    m_prev = m, g_prev = gm, have_prev = true;
  }
  return out;
}

/// flatArcs on the search's equilibria (@p xs their scaled unknowns): the merged ones removed from res, the kept
/// member of an arc of several noted.
template <int N, class Potential, class Residual, class Accepted>
void mergeFlatArcs(const std::vector<Eigen::Matrix<double, N, 1>>& xs, Potential potential, Residual residual,
                   Accepted accepted, ClampedSearchResult* res) {
  std::vector<double> pot(xs.size()), span;
  for (std::size_t i = 0; i < xs.size(); ++i) pot[i] = potential(res->equilibria[i]);
  const std::vector<int> arcs = flatArcs<N>(xs, pot, residual, accepted, &span);
  std::vector<ClampedEquilibrium> kept;
  for (std::size_t i = 0; i < arcs.size(); ++i) {
    if (arcs[i] < 0) continue;
    ClampedEquilibrium& e = res->equilibria[i];
    if (arcs[i] > 1) {
      char buf[240];
      e.unresolved_circle = span[i] >= 2.0 * kPi;
      if (e.unresolved_circle)
        std::snprintf(buf, sizeof buf,
                      "; one of %d solutions all around a near-circle of equilibria: the target's asymmetry breaks "
                      "the circle below the residual's resolution (decided as one of a circle; the member of least "
                      "potential energy)",
                      arcs[i]);
      else
        std::snprintf(buf, sizeof buf,
                      "; one of %d solutions along %.0f deg of a near-circle of equilibria on which the residual is "
                      "at its rounding floor (one equilibrium at that resolution; the member of least potential "
                      "energy)",
                      arcs[i], span[i] * 180.0 / kPi);
      e.message += buf;
    }
    kept.push_back(std::move(e));
  }
  res->equilibria = std::move(kept);
}

// --- Keys --------------------------------------------------------------------------------------------------

/// Tip quaternion with w >= 0.
Quat canonical(const Quat& q0) {
  Quat q = q0.normalized();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return q;
}

/// Gauge angle of a key made of two vectors that turn with the rotation about x: gauge 0 turns the yz part of
/// @p u onto +y, gauge 1 that of @p v (held tip: r and the quaternion's vector part; dead load: n and m(L)).
double gaugeAngle(const Vec3& u, const Vec3& v, int gauge) {
  const Vec3& w = gauge == 0 ? u : v;
  return std::atan2(w.z(), w.y());
}

/// u and v turned by -a about x.
void unturn(double a, Vec3* u, Vec3* v) {
  turn(-a, &u->y(), &u->z());
  turn(-a, &v->y(), &v->z());
}

/// Held-tip gauge: r/L and the vector part of q (w >= 0).
double poseGauge(const Vec3& r, const Quat& q, int gauge) { return gaugeAngle(r, q.vec(), gauge); }

/// Held-tip key (r/L, q) turned by -a about x; q as given (sign included).
KdTree<7>::Point poseKey(Vec3 r, const Quat& q, double a) {
  Vec3 qv = q.vec();
  unturn(a, &r, &qv);
  return {{static_cast<float>(r.x()), static_cast<float>(r.y()), static_cast<float>(r.z()), static_cast<float>(q.w()),
           static_cast<float>(qv.x()), static_cast<float>(qv.y()), static_cast<float>(qv.z())}};
}

/// Dead-load gauge: n and m(L) (scaled).
double loadGauge(const Vec3& n, const Vec3& mL, int gauge) { return gaugeAngle(n, mL, gauge); }

/// Dead-load key (n / kDeadForceScale, m(L)) turned by -a about x (scaled).
KdTree<6>::Point loadKey(Vec3 n, Vec3 mL, double a) {
  unturn(a, &n, &mL);
  n /= kDeadForceScale;
  return {{static_cast<float>(n.x()), static_cast<float>(n.y()), static_cast<float>(n.z()), static_cast<float>(mL.x()),
           static_cast<float>(mL.y()), static_cast<float>(mL.z())}};
}

// --- The atlas ---------------------------------------------------------------------------------------------

struct Sample {
  std::array<float, 6> x;      // scaled base wrench, slice gauge
  bool stable_cell = false;    // drawn from a filled (stable) cell
  std::array<float, 3> t{};    // tip tangent d3(L), slice gauge (filled with the keys)
};

struct Atlas {
  ClampedAtlasInfo info;
  std::vector<Sample> held, dead;
  KdTree<7> held_tree[2];
  KdTree<6> dead_tree[2];
  std::vector<float> held_angle[2], dead_angle[2];  // per sample, the gauge angle of its key
};

/// Lattice node: n = (i0 hn, (i1 + o) hn, 0), m = ((i2 + o) hm, ...), with o = 1/2 (no node is straight or on n.y =
/// 0) or 0.
struct Node {
  std::array<int, 5> i;
  bool operator==(const Node& o) const { return i == o.i; }
};
struct NodeHash {
  std::size_t operator()(const Node& n) const {
    std::size_t h = 0;
    for (int v : n.i) h = h * 1000003u + static_cast<std::size_t>(v + 4096);
    return h;
  }
};

struct Lattice {
  double force, moment;  // steps
  double offset;         // o (in steps)
};

Vec6 nodeWrench(const Node& n, const Lattice& lat) {
  Vec6 x;
  const double o = lat.offset;
  x << n.i[0] * lat.force, (n.i[1] + o) * lat.force, 0.0, (n.i[2] + o) * lat.moment, (n.i[3] + o) * lat.moment,
      (n.i[4] + o) * lat.moment;
  return x;
}

/// The node of @p lat nearest to x (slice gauge).
Node nearestNode(const Vec6& x, const Lattice& lat) {
  Node n;
  n.i[0] = static_cast<int>(std::lround(x[0] / lat.force));
  n.i[1] = std::max(0, static_cast<int>(std::lround(x[1] / lat.force - lat.offset)));
  for (int k = 0; k < 3; ++k) n.i[2 + k] = static_cast<int>(std::lround(x[3 + k] / lat.moment - lat.offset));
  return n;
}

bool inBox(const Vec6& x) {
  return x.head<3>().norm() <= kSearchForceBox && x.tail<3>().norm() <= kSearchMomentBox;
}

/// The verdict of the chart at x on the unit rod (stability.h, horizon 1: no margin beyond L is needed).
bool stableAt(const Rod& unit, const Vec6& x, StabilityBoundary boundary, long* evals) {
  if (!inBox(x)) return false;
  const ClampedRod c = clampedRod(unit, x.head<3>(), x.tail<3>());
  ++*evals;
  if (!c.ok) return false;
  StabilityOptions o;
  o.horizon = 1.0;
  return clampedStability(unit, clampedEquilibrium(c), boundary, o).stability == Stability::STABLE;
}

/// The image volume in pose space of a unit cell at x, in the quotient by the rotation about x: |det J(L)| (forward
/// differences of the chart) times the slice's normal component of the orbit direction (n.y) over the orbit's speed
/// in pose space (e_x x r, Q^T e_x - e_x). 0 where the chart fails.
double cellVolume(const Rod& unit, const Vec6& x, long* evals) {
  const ClampedRod c0 = clampedRod(unit, x.head<3>(), x.tail<3>());
  ++*evals;
  if (!c0.ok) return 0.0;
  const Pose p0 = clampedPose(c0, 1.0);
  Mat6 J;
  for (int j = 0; j < 6; ++j) {
    Vec6 y = x;
    const double h = 1e-6 * std::max(1.0, std::fabs(x[j]));
    y[j] += h;
    const ClampedRod c = clampedRod(unit, y.head<3>(), y.tail<3>());
    ++*evals;
    if (!c.ok) return 0.0;
    const Pose p = clampedPose(c, 1.0);
    J.block<3, 1>(0, j) = (p.position - p0.position) / h;
    J.block<3, 1>(3, j) = rotationVector(p0.orientation.conjugate() * p.orientation) / h;
  }
  Vec6 orbit;
  orbit << Vec3::UnitX().cross(p0.position),
      p0.orientation.toRotationMatrix().transpose() * Vec3::UnitX() - Vec3::UnitX();
  const double speed = orbit.norm(), v = std::fabs(J.determinant()) * std::fabs(x[1]);
  return speed > 1e-9 && std::isfinite(v) ? v / speed : 0.0;
}

/// A flood fill of the stable nodes of a lattice from seeds: the stable nodes (core) and every node looked at.
struct Flood {
  std::vector<Node> core;
  std::unordered_map<Node, bool, NodeHash> seen;  // node -> stable
};

/// f(i) for i in [0, n) on a few threads (the atlas build; the chart and the verdicts are pure functions).
template <class F>
void parallelFor(std::size_t n, F f) {
  const unsigned hw = std::thread::hardware_concurrency();
  const std::size_t threads = std::min<std::size_t>(std::max(1u, std::min(hw, 4u)), std::max<std::size_t>(1, n / 16));
  if (threads <= 1) {
    for (std::size_t i = 0; i < n; ++i) f(i);
    return;
  }
  std::atomic<std::size_t> next(0);
  auto work = [&]() {
    for (std::size_t i = next++; i < n; i = next++) f(i);
  };
  std::vector<std::thread> pool;
  for (std::size_t t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
}

/// Breadth-first, level by level (each level's verdicts computed in parallel).
Flood floodFill(const Rod& unit, const Lattice& lat, StabilityBoundary boundary, const std::vector<Node>& seeds,
                long* evals) {
  Flood f;
  std::atomic<long> count(0);
  std::vector<Node> level;
  for (const Node& s : seeds)
    if (f.seen.emplace(s, false).second) level.push_back(s);
  while (!level.empty()) {
    std::vector<char> stable(level.size(), 0);
    parallelFor(level.size(), [&](std::size_t i) {
      long e = 0;
      stable[i] = stableAt(unit, nodeWrench(level[i], lat), boundary, &e) ? 1 : 0;
      count += e;
    });
    std::vector<Node> next;
    for (std::size_t i = 0; i < level.size(); ++i) {
      f.seen[level[i]] = stable[i] != 0;
      if (!stable[i]) continue;
      f.core.push_back(level[i]);
      for (int k = 0; k < 5; ++k)
        for (int step : {-1, 1}) {
          Node m = level[i];
          m.i[static_cast<std::size_t>(k)] += step;
          if (m.i[1] < 0) continue;
          if (f.seen.emplace(m, false).second) next.push_back(m);
        }
    }
    level.swap(next);
  }
  *evals += count;
  return f;
}

/// The nodes around the unloaded rod (flood seeds).
std::vector<Node> seedsNearZero() {
  std::vector<Node> seeds;
  for (int a = 0; a <= 1; ++a)
    for (int b = -1; b <= 0; ++b)
      for (int c = -1; c <= 0; ++c)
        for (int e = -1; e <= 0; ++e) seeds.push_back(Node{{a, 0, b, c, e}});
  return seeds;
}

/// A point drawn uniformly in the cell of node n.
Vec6 drawInCell(const Node& n, const Lattice& lat, std::mt19937* rng) {
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  Vec6 x = nodeWrench(n, lat);
  x[0] += lat.force * u(*rng);
  x[1] = std::fabs(x[1] + lat.force * u(*rng));
  for (int j = 3; j < 6; ++j) x[j] += lat.moment * u(*rng);
  return x;
}

/// The cells a flood looked at (its stable nodes and their neighbours, in the box) and whether each is stable.
void cellsOf(const Flood& f, const Lattice& lat, std::vector<Node>* cells, std::vector<char>* stable) {
  for (const auto& kv : f.seen)
    if (inBox(nodeWrench(kv.first, lat))) {
      cells->push_back(kv.first);
      stable->push_back(kv.second);
    }
}

std::shared_ptr<Atlas> buildAtlas(double ratio) {
  const auto t0 = std::chrono::steady_clock::now();
  auto atlas = std::make_shared<Atlas>();
  const Rod unit{Stiffness{1.0, ratio}, 1.0};
  long evals = 0;
  std::mt19937 rng(20240615u);
  const Lattice held_lat{kHeldForceStep, kHeldMomentStep, 0.5}, dead_lat{kDeadForceStep, kDeadMomentStep, 0.0};
  // Held tip: the stable nodes, then the cells to sample, the stable ones and every node looked at beside them.
  const Flood held = floodFill(unit, held_lat, StabilityBoundary::BOTH_CLAMPED, seedsNearZero(), &evals);
  std::vector<Node> cells;
  std::vector<char> cell_stable;
  cellsOf(held, held_lat, &cells, &cell_stable);
  if (!held.core.empty()) {
    // Half uniform over the stable cells, half over all cells by image volume (capped at its 99th percentile).
    std::vector<double> w(cells.size());
    std::atomic<long> count(0);
    parallelFor(cells.size(), [&](std::size_t i) {
      long e = 0;
      w[i] = cellVolume(unit, nodeWrench(cells[i], held_lat), &e);
      count += e;
    });
    evals += count;
    std::vector<double> sorted = w;
    std::sort(sorted.begin(), sorted.end());
    const double cap = sorted[static_cast<std::size_t>(0.99 * double(sorted.size() - 1))];
    double total = 0.0;
    for (double& v : w) total += (v = std::min(v, cap));
    if (!(total > 0.0)) std::fill(w.begin(), w.end(), 1.0);
    std::discrete_distribution<std::size_t> by_volume(w.begin(), w.end());
    std::uniform_int_distribution<std::size_t> any_core(0, held.core.size() - 1);
    atlas->held.reserve(kHeldSamples + held.core.size());
    for (const Node& n : held.core) atlas->held.push_back(Sample{toFloat(nodeWrench(n, held_lat)), true});
    for (std::size_t k = 0; k < kHeldSamples; ++k) {
      if (k % 2 == 0) {
        atlas->held.push_back(Sample{toFloat(drawInCell(held.core[any_core(rng)], held_lat, &rng)), true});
      } else {
        const std::size_t c = by_volume(rng);
        atlas->held.push_back(Sample{toFloat(drawInCell(cells[c], held_lat, &rng)), cell_stable[c] != 0});
      }
    }
  }
  // Dead load: its own flood on the fine lattice, seeded at small forces with the straight rod's base moment
  // x X n (no tip moment), and at the fine nodes of the held stable cells (a cantilever stable under its dead load
  // is stable held at its tip).
  std::vector<Node> dead_seeds;
  for (int nx = -1; nx <= 2; ++nx)
    for (int ny = 0; ny <= 1; ++ny) dead_seeds.push_back(Node{{nx, ny, 0, 0, ny}});
  for (const Node& n : held.core) dead_seeds.push_back(nearestNode(nodeWrench(n, held_lat), dead_lat));
  const Flood dead = floodFill(unit, dead_lat, StabilityBoundary::CANTILEVER, dead_seeds, &evals);
  if (!dead.core.empty()) {
    std::vector<Node> dcells;
    std::vector<char> dstable;
    cellsOf(dead, dead_lat, &dcells, &dstable);
    std::uniform_int_distribution<std::size_t> any_core(0, dead.core.size() - 1), any_cell(0, dcells.size() - 1);
    atlas->dead.reserve(kDeadSamples + dead.core.size());
    for (const Node& n : dead.core) atlas->dead.push_back(Sample{toFloat(nodeWrench(n, dead_lat)), true});
    for (std::size_t k = 0; k < kDeadSamples; ++k) {
      if (k % 4 != 3) {
        atlas->dead.push_back(Sample{toFloat(drawInCell(dead.core[any_core(rng)], dead_lat, &rng)), true});
      } else {
        const std::size_t c = any_cell(rng);
        atlas->dead.push_back(Sample{toFloat(drawInCell(dcells[c], dead_lat, &rng)), dstable[c] != 0});
      }
    }
  }
  // The dead-load keys also cover every held sample (a cantilever stable under its dead load is stable held).
  atlas->dead.insert(atlas->dead.end(), atlas->held.begin(), atlas->held.end());
  // Keys.
  for (int set = 0; set < 2; ++set) {
    std::vector<Sample>& samples = set == 0 ? atlas->held : atlas->dead;
    std::vector<Sample> kept;
    kept.reserve(samples.size());
    std::vector<std::array<double, 7>> data;  // r (3), q (4) | n (3), m(L) (3)
    data.reserve(samples.size());
    std::vector<std::array<double, 7>> all(samples.size());
    std::vector<std::array<float, 3>> tangent(samples.size());
    std::vector<char> good(samples.size(), 0);
    parallelFor(samples.size(), [&](std::size_t i) {
      const Vec6 x = fromFloat(samples[i].x);
      const ClampedRod c = clampedRod(unit, x.head<3>(), x.tail<3>());
      if (!c.ok) return;
      const Pose P = clampedPose(c, 1.0);
      if (!P.position.allFinite() || !P.orientation.coeffs().allFinite()) return;
      const Vec3 t = P.orientation * Vec3::UnitX();
      tangent[i] = {{static_cast<float>(t.x()), static_cast<float>(t.y()), static_cast<float>(t.z())}};
      if (set == 0) {
        const Quat q = canonical(P.orientation);
        all[i] = {{P.position.x(), P.position.y(), P.position.z(), q.w(), q.x(), q.y(), q.z()}};
      } else {
        const Vec3 mL = x.tail<3>() - P.position.cross(x.head<3>());
        all[i] = {{x[0], x[1], x[2], mL.x(), mL.y(), mL.z(), 0.0}};
      }
      good[i] = 1;
    });
    evals += static_cast<long>(samples.size());
    for (std::size_t i = 0; i < samples.size(); ++i) {
      if (!good[i]) continue;
      kept.push_back(samples[i]);
      kept.back().t = tangent[i];
      data.push_back(all[i]);
    }
    samples.swap(kept);
    for (int g = 0; g < 2; ++g) {
      std::vector<float>& angle = set == 0 ? atlas->held_angle[g] : atlas->dead_angle[g];
      angle.resize(samples.size());
      std::vector<std::uint32_t> ids(samples.size());
      if (set == 0) {
        std::vector<KdTree<7>::Point> keys(samples.size());
        for (std::size_t i = 0; i < samples.size(); ++i) {
          const auto& d = data[i];
          const Vec3 r(d[0], d[1], d[2]);
          const Quat q(d[3], d[4], d[5], d[6]);
          const double a = poseGauge(r, q, g);
          angle[i] = static_cast<float>(a);
          keys[i] = poseKey(r, q, a);
          ids[i] = static_cast<std::uint32_t>(i);
        }
        atlas->held_tree[g].build(std::move(keys), std::move(ids));
      } else {
        std::vector<KdTree<6>::Point> keys(samples.size());
        for (std::size_t i = 0; i < samples.size(); ++i) {
          const auto& d = data[i];
          const Vec3 n(d[0], d[1], d[2]), mL(d[3], d[4], d[5]);
          const double a = loadGauge(n, mL, g);
          angle[i] = static_cast<float>(a);
          keys[i] = loadKey(n, mL, a);
          ids[i] = static_cast<std::uint32_t>(i);
        }
        atlas->dead_tree[g].build(std::move(keys), std::move(ids));
      }
    }
  }
  ClampedAtlasInfo& info = atlas->info;
  info.torsion_ratio = ratio;
  info.lattice_nodes = held.seen.size() + dead.seen.size();
  info.held_nodes = held.core.size();
  info.dead_nodes = dead.core.size();
  info.held_samples = atlas->held.size();
  info.dead_samples = atlas->dead.size();
  info.bytes = sizeof(Atlas) + (atlas->held.capacity() + atlas->dead.capacity()) * sizeof(Sample);
  for (int g = 0; g < 2; ++g)
    info.bytes += atlas->held_tree[g].bytes() + atlas->dead_tree[g].bytes() +
                  (atlas->held_angle[g].capacity() + atlas->dead_angle[g].capacity()) * sizeof(float);
  info.evaluations = evals;
  info.build_seconds = secondsSince(t0);
  return atlas;
}

/**
 * A start for the dead load (F, M) (scaled, A = L = 1) from a guessed tip tangent t, consistent with the first
 * integrals of the rod: m.n (m(0).F = M.F), m.d3 (m(0).x = M.t) and the Hamiltonian m.K^-1 m/2 + n.d3 (|m(0)|^2 =
 * |M|^2 + 2 (F.t - F.x)): m(0) = a x + b F + c (x X F), of the two signs of c the one nearer @p near. Where they do
 * not determine it (F along x) or have no real solution, @p near itself.
 */
Vec3 consistentStart(const Vec3& F, const Vec3& M, const Vec3& t, const Vec3& near) {
  const Vec3 x = Vec3::UnitX(), e = x.cross(F);
  const double e2 = e.squaredNorm(), F2 = F.squaredNorm(), Fx = F.x();
  if (!(e2 > 1e-12 * (1.0 + F2))) return near;
  const double mu3 = M.dot(t), muF = M.dot(F);
  const double a = (mu3 * F2 - muF * Fx) / e2, b = (muF - mu3 * Fx) / e2;
  const Vec3 base = a * x + b * F;
  const double c2 = (M.squaredNorm() + 2.0 * (F.dot(t) - Fx) - base.squaredNorm()) / e2;
  const double c = c2 > 0.0 ? std::sqrt(c2) : 0.0;
  const Vec3 p = base + c * e, m = base - c * e;
  return (p - near).norm() <= (m - near).norm() ? p : m;
}

/// The cache: one atlas per C/A (to 1e-9), built once; callers of a C/A being built wait for it.
std::shared_ptr<const Atlas> atlasFor(const Rod& rod) {
  static std::mutex mutex;
  static std::map<long long, std::shared_future<std::shared_ptr<const Atlas>>> cache;
  const double ratio = rod.stiffness.C / rod.stiffness.A;
  const long long key = std::llround(ratio * 1e9);
  std::shared_future<std::shared_ptr<const Atlas>> f;
  std::promise<std::shared_ptr<const Atlas>> promise;
  bool build = false;
  {
    std::lock_guard<std::mutex> lock(mutex);
    auto it = cache.find(key);
    if (it == cache.end()) {
      f = promise.get_future().share();
      cache.emplace(key, f);
      build = true;
    } else {
      f = it->second;
    }
  }
  if (build) promise.set_value(buildAtlas(ratio));
  return f.get();
}

bool validRod(const Rod& rod, std::string* why) {
  *why = rodError(rod);
  return why->empty();
}

}  // namespace

ClampedAtlasInfo clampedAtlasInfo(const Rod& rod) {
  std::string why;
  if (!validRod(rod, &why)) return ClampedAtlasInfo();
  return atlasFor(rod)->info;
}

bool axisymmetricTarget(const Pose& tip) {
  const Quat& q = tip.orientation;
  const double r = tip.position.norm(), w = q.norm();
  return std::hypot(tip.position.y(), tip.position.z()) <= kSymmetricRounding * r &&
         std::hypot(q.y(), q.z()) <= kSymmetricRounding * w;
}

bool axisymmetricLoad(const Vec3& force, const Vec3& torque) {
  return force.y() == 0.0 && force.z() == 0.0 && torque.y() == 0.0 && torque.z() == 0.0;
}

namespace {

bool anyStable(const Rod& rod, const std::vector<ClampedEquilibrium>& eqs, StabilityBoundary boundary) {
  for (const ClampedEquilibrium& e : eqs)
    if (clampedStability(rod, e, boundary).stability == Stability::STABLE) return true;
  return false;
}

/// Adds @p e to @p res unless it is already there (scaled base wrench within 1e-6).
void addDistinct(const Rod& rod, ClampedEquilibrium e, ClampedSearchResult* res) {
  const double A = rod.stiffness.A, L = rod.length;
  for (const ClampedEquilibrium& f : res->equilibria) {
    const double d = std::hypot((e.base_force - f.base_force).norm() * L * L / A,
                                (e.base_moment - f.base_moment).norm() * L / A);
    if (d <= 1e-6 * (1.0 + e.base_force.norm() * L * L / A + e.base_moment.norm() * L / A)) return;
  }
  res->equilibria.push_back(std::move(e));
}

/// What one probe of a fallback reached: the equilibria continued to the target, and its cost.
struct FallbackReach {
  std::vector<ClampedEquilibrium> equilibria;
  long evaluations = 0;
  int starts = 0;
};

/// The probes' equilibria into *res in probe order (the distinct ones), and their cost.
void mergeFallback(const Rod& rod, std::vector<FallbackReach>* reached, ClampedSearchResult* res) {
  for (FallbackReach& r : *reached) {
    res->evaluations += r.evaluations;
    res->starts += r.starts;
    for (ClampedEquilibrium& e : r.equilibria) addDistinct(rod, std::move(e), res);
  }
}

/// The continuations of a fallback (neighbourPoses, neighbourLoads): no search of their own but where one leaves a
/// circle, and that one (co.search, also the fallback's searches at the neighbouring targets) without the fallback;
/// central differences where the chart has no exact derivative (stiff rods, clamped.h).
ClampedOptions fallbackContinuation(const ClampedSearchOptions& opt) {
  ClampedOptions co;
  co.find_others = false;
  co.central_differences = true;
  // Its legs as the single-chart continuation (a stall under a high tension is left to the solver's own path: the
  // multiple shooting on every leg of every probe cost up to 12 s a target).
  co.multiple_shooting = false;
  co.search = opt;
  co.search.neighbour_fallback = false;
  // Its searches only need a stable equilibrium near each probe to continue from: the shorter Newton budget of
  // before (20) suffices there and keeps the fallback's cost (a third less at the symmetric (-0.5, 0, 0) L).
  co.search.max_iterations = std::min(opt.max_iterations, 20);
  // Likewise the Newton runs of before (160): the fallback runs up to 9 such searches.
  co.search.max_starts = std::min(opt.max_starts, 160);
  return co;
}

/// The fallback of searchClampedPose (clamped_search.h): the stable equilibria the search finds at neighbouring tip
/// poses (the target pulled towards the base by 3/4, 1/2 and 1/4, and moved by 0.2 L along +-x, +-y, +-z, kept within
/// 0.85 L), each continued to the target along the straight pose path in legs of 0.01 L; the converged ones join @p res.
/// A symmetric target (on the axis, a pure twist) has its probes off the axis: a probe on it (pulled in, moved along
/// x) moved by 0.05 L along y, and of the four beside it the one along +y (the others are its turns about x).
void neighbourPoses(const Rod& rod, const Pose& target, const ClampedSearchOptions& opt, ClampedSearchResult* res) {
  const double L = rod.length;
  const bool symmetric = axisymmetricTarget(target);
  std::vector<Vec3> probes = {0.75 * target.position, 0.5 * target.position, 0.25 * target.position};
  for (int axis = 0; axis < 3; ++axis)
    for (double sign : {1.0, -1.0})
      if (!symmetric || axis == 0 || (axis == 1 && sign > 0.0))
        probes.push_back(target.position + sign * 0.2 * L * Vec3::Unit(axis));
  // The probes are independent: two at a time (each one's searches on one thread), merged in probe order.
  ClampedOptions co = fallbackContinuation(opt);
  if (opt.threads > 1) co.search.threads = 1;
  std::vector<FallbackReach> reached(probes.size());
  detail::WorkerPair workers(opt.threads > 1);
  workers.run(probes.size(), [&](std::size_t i) {
    FallbackReach& out = reached[i];
    Vec3 p = probes[i];
    if (p.norm() > 0.85 * L) p *= 0.85 * L / p.norm();
    // Not from a symmetric pose (circles of equilibria: a continuation leaving one searches at every leg): beside it.
    if (axisymmetricTarget(Pose{p, target.orientation})) p.y() += 0.05 * L;
    const ClampedSearchResult near = searchClampedPose(rod, Pose{p, target.orientation}, co.search);
    out.evaluations += near.evaluations;
    out.starts += near.starts;
    // In legs of at most 0.01 L (one long continuation gives up where short ones get through).
    const int legs = std::min(80, std::max(1, static_cast<int>(std::ceil((target.position - p).norm() / (0.01 * L)))));
    for (const ClampedEquilibrium& e : near.equilibria) {
      if (clampedStability(rod, e, StabilityBoundary::BOTH_CLAMPED).stability != Stability::STABLE) continue;
      ClampedEquilibrium cur = e;
      bool ok = true;
      for (int k = 1; k <= legs && ok; ++k) {
        const Pose leg{p + (target.position - p) * (double(k) / legs), target.orientation};
        const ClampedSolution s = continueClampedPose(rod, cur, k == legs ? target : leg, co);
        out.evaluations += s.evaluations;
        ok = s.ok();
        if (ok) cur = s.selected;
      }
      if (ok && symmetric) {
        // A member of one of the target's circles: the gauge fixed as the search's own solutions have it.
        Vec6 x;
        x << cur.base_force * (L * L / rod.stiffness.A), cur.base_moment * (L / rod.stiffness.A);
        ok = clamped_internal::newtonPose(rod, target, true, &x, opt.max_iterations, &out.evaluations);
        if (ok) cur = clamped_internal::poseEquilibrium(rod, target, true, x, &out.evaluations);
        ok = ok && cur.ok();
      }
      if (ok) out.equilibria.push_back(std::move(cur));
    }
  });
  mergeFallback(rod, &reached, res);
}

/// The fallback of searchClampedWrench: the stable equilibria under the load scaled by 3/4, 1/2 and 1/4 (the same
/// direction, where fewer equilibria compete), each continued to the load in four legs.
void neighbourLoads(const Rod& rod, const Vec3& force, const Vec3& torque, const ClampedSearchOptions& opt,
                    ClampedSearchResult* res) {
  ClampedOptions co = fallbackContinuation(opt);
  if (opt.threads > 1) co.search.threads = 1;
  const double scales[] = {0.75, 0.5, 0.25};
  std::vector<FallbackReach> reached(3);
  detail::WorkerPair workers(opt.threads > 1);
  workers.run(3, [&](std::size_t i) {
    FallbackReach& out = reached[i];
    const double f = scales[i];
    const ClampedSearchResult near = searchClampedWrench(rod, f * force, f * torque, co.search);
    out.evaluations += near.evaluations;
    out.starts += near.starts;
    for (const ClampedEquilibrium& e : near.equilibria) {
      if (clampedStability(rod, e, StabilityBoundary::CANTILEVER).stability != Stability::STABLE) continue;
      ClampedEquilibrium cur = e;
      bool ok = true;
      for (int k = 1; k <= 4 && ok; ++k) {  // in four legs
        const double g = f + (1.0 - f) * k / 4.0;
        const ClampedSolution s = continueClampedWrench(rod, cur, g * force, g * torque, co);
        out.evaluations += s.evaluations;
        ok = s.ok();
        if (ok) cur = s.selected;
      }
      if (ok) out.equilibria.push_back(std::move(cur));
    }
  });
  mergeFallback(rod, &reached, res);
}

}  // namespace

ClampedSearchOptions scaledSearch(double budget) {
  const double b = std::isfinite(budget) ? std::clamp(budget, kMinSearchBudget, kMaxSearchBudget) : 1.0;
  const ClampedSearchOptions d;
  ClampedSearchOptions o = d;
  auto scale = [b](int n) { return std::max(1, static_cast<int>(std::lround(b * n))); };
  o.neighbours = std::max(d.neighbours, scale(d.neighbours));  // more samples help only with more runs (§7)
  o.max_starts = scale(d.max_starts);
  o.max_starts_wrench = scale(d.max_starts_wrench);
  return o;
}

ClampedSearchResult searchClampedPose(const Rod& rod, const Pose& tip, const ClampedSearchOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  ClampedSearchResult res;
  if (!validRod(rod, &res.message)) return res;
  if (!(tip.position.allFinite() && tip.orientation.coeffs().allFinite()) || !(tip.orientation.norm() > 1e-6)) {
    res.message = "tip pose not finite or not a rotation";
    return res;
  }
  const double L = rod.length;
  if (tip.position.norm() > L) {
    res.message = "the tip is farther from the base than the rod's length";
    return res;
  }
  const std::shared_ptr<const Atlas> atlas = atlasFor(rod);
  Pose target{tip.position, tip.orientation.normalized()};
  res.symmetric = axisymmetricTarget(target);
  if (res.symmetric) {  // onto the axis exactly (it was, to rounding)
    target.position.y() = target.position.z() = 0.0;
    target.orientation = Quat(target.orientation.w(), target.orientation.x(), 0.0, 0.0).normalized();
  }
  // The target's key in the gauge whose vector is the larger for it.
  const Vec3 r = target.position / L;
  const Quat q = canonical(target.orientation);
  const int g = std::hypot(r.y(), r.z()) >= std::hypot(q.y(), q.z()) ? 0 : 1;
  const double a = poseGauge(r, q, g);
  std::vector<KdTree<7>::Neighbour> nn, flipped;
  atlas->held_tree[g].knn(poseKey(r, q, a), opt.neighbours, &nn);
  if (q.w() < 0.3) {
    Quat mq = q;
    mq.coeffs() = -mq.coeffs();
    atlas->held_tree[g].knn(poseKey(r, mq, a), opt.neighbours, &flipped);
    nn.insert(nn.end(), flipped.begin(), flipped.end());
    std::sort(nn.begin(), nn.end());
    nn.erase(std::unique(nn.begin(), nn.end(), [](const auto& x, const auto& y) { return x.second == y.second; }),
             nn.end());
    if (nn.size() > static_cast<std::size_t>(opt.neighbours)) nn.resize(static_cast<std::size_t>(opt.neighbours));
  }
  // Samples of filled cells first, then the others, each by distance.
  std::stable_partition(nn.begin(), nn.end(), [&](const auto& v) { return atlas->held[v.second].stable_cell; });
  Basins<6> basins;
  // A run that contracts onto a solution found before, or stalls, stops early (clamped_newton.h).
  clamped_internal::ColdStartGuard<6> guard;
  guard.known = &basins.found;
  guard.weight.head<3>().setConstant(kBasinForceWeight);  // basinDistance
  // Newton from candidate starts (next(&x), false when none are left), at most `budget` runs, in batches on two
  // threads (Basins::tryBatched).
  detail::WorkerPair workers(opt.threads > 1);
  auto runStarts = [&](auto next, int budget, double radius) {
    basins.tryBatched(radius, basinDistance, next, budget, &res.starts, &res.evaluations, &workers,
                      [&](Vec6* y, long* used) {
                        return clamped_internal::newtonPose(rod, target, res.symmetric, y, opt.max_iterations, used,
                                                            opt.early_exits ? &guard : nullptr);
                      });
  };
  const std::vector<Vec6>& found = basins.found;
  {
    std::size_t i = 0;
    runStarts(
        [&](Vec6* x) {
          if (i >= nn.size()) return false;
          const auto& v = nn[i++];
          *x = turnedAboutX<6>(fromFloat(atlas->held[v.second].x), a - atlas->held_angle[g][v.second]);
          return true;
        },
        opt.max_starts, kBasinRadius);
  }
  // Within a few % of the straight pose the residual's tension is ill-conditioned (the end's shortening, ~ offset^2,
  // sets it), and Newton from the atlas's samples there can fail every time: at (1 - 1e-8, 3e-4, 1e-4) L with a
  // twist of 6 mRad no start converged. From the straight rod (x = 0) Newton converges at once.
  if ((r - Vec3::UnitX()).norm() < kNearStraight && 2.0 * std::hypot(q.x(), std::hypot(q.y(), q.z())) < kNearStraight)
    basins.tryImage(Vec6::Zero(), [&](Vec6* y) {
      ++res.starts;
      return clamped_internal::newtonPose(rod, target, res.symmetric, y, opt.max_iterations, &res.evaluations);
    });
  // Symmetries of the target map its solutions to solutions: mirror images (a plane through x that leaves the
  // target in place), and, for a target nearly on the axis with a nearly pure twist, quarter turns about x (the
  // neighbours of a solution on its near-circle). Near-symmetric targets: starts.
  const std::vector<double> mirrors = poseMirrors(r, target.orientation);
  const bool near_axis = !res.symmetric && std::hypot(r.y(), r.z()) < kNearAxis && std::hypot(q.y(), q.z()) < kNearAxis;
  if (near_axis) {
    // Beside a symmetric pose the solutions lie near the circles of the symmetric one (the nearest pose on the axis
    // with a pure twist), where Newton meets a nearly singular Jacobian: the circles are searched there and each is
    // sampled around x, the local minima of the residual at the target starting Newton. Those starts lie on the
    // circle's members, so each runs even inside an earlier start's basin (an atlas start nearby may have gone
    // elsewhere: at (0.9983, 1.9e-4, 1.9e-4) L that skipped the stable members of the near-circle of least energy).
    Quat qs(q.w(), q.x(), 0.0, 0.0);
    qs.normalize();
    const Pose sym{Vec3(target.position.x(), 0.0, 0.0), qs};
    const ClampedSearchResult rs = searchClampedPose(rod, sym, opt);
    res.evaluations += rs.evaluations;
    const double A = rod.stiffness.A;
    std::vector<Vec6> circle;
    for (const ClampedEquilibrium& e : rs.equilibria) {
      Vec6 xc;
      xc << e.base_force * (L * L / A), e.base_moment * (L / A);
      for (const Vec6& x : circleStarts<6>(
               xc, [&](const Vec6& y, Vec6* R) { return poseResidualAt(rod, target, y, R); }))
        circle.push_back(x);
    }
    runStarts(fromList(circle), std::numeric_limits<int>::max(), 0.0);
  }
  for (std::size_t k = 0; k < found.size() && k < 160; ++k) {
    const Vec6 x = found[k];
    for (double beta : mirrors)
      basins.tryImage(mirrored(x, beta), [&](Vec6* y) {
        ++res.starts;
        return clamped_internal::newtonPose(rod, target, res.symmetric, y, opt.max_iterations, &res.evaluations);
      });
  }
  std::vector<Vec6> xs;
  for (const Vec6& x : found) {
    ClampedEquilibrium e = clamped_internal::poseEquilibrium(rod, target, res.symmetric, x, &res.evaluations);
    if (e.ok()) res.equilibria.push_back(std::move(e)), xs.push_back(x);
  }
  if (near_axis)
    mergeFlatArcs<6>(
        xs, [&](const ClampedEquilibrium& e) { return e.energy; },
        [&](const Vec6& y, Vec6* R) { return poseResidualAt(rod, target, y, R); },
        [&](const Vec6& y) { return clamped_internal::poseAcceptance(rod, target, y); }, &res);
  // A tip closer than L always has a stable (energy-minimising) equilibrium: when the atlas's starts gave none, the
  // stable equilibria of neighbouring poses continued here.
  if (opt.neighbour_fallback && target.position.norm() < L * (1.0 - 1e-9) &&
      !anyStable(rod, res.equilibria, StabilityBoundary::BOTH_CLAMPED))
    neighbourPoses(rod, target, opt, &res);
  res.seconds = secondsSince(t0);
  return res;
}

ClampedSearchResult searchClampedWrench(const Rod& rod, const Vec3& force, const Vec3& torque,
                                        const ClampedSearchOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  ClampedSearchResult res;
  if (!validRod(rod, &res.message)) return res;
  if (!(force.allFinite() && torque.allFinite())) {
    res.message = "tip load not finite";
    return res;
  }
  const std::shared_ptr<const Atlas> atlas = atlasFor(rod);
  const double A = rod.stiffness.A, L = rod.length;
  const Vec3 F = force * (L * L / A), M = torque * (L / A);  // scaled
  res.symmetric = axisymmetricLoad(force, torque);
  const int g = std::hypot(F.y(), F.z()) / kDeadForceScale >= std::hypot(M.y(), M.z()) ? 0 : 1;
  const double a = loadGauge(F, M, g);
  std::vector<KdTree<6>::Neighbour> nn;
  atlas->dead_tree[g].knn(loadKey(F, M, a), std::max(1, opt.neighbours / 8), &nn);
  Basins<3> basins;
  clamped_internal::ColdStartGuard<3> guard;  // as the held tip's
  guard.known = &basins.found;
  detail::WorkerPair workers(opt.threads > 1);
  auto runStarts = [&](auto next, int budget, double radius) {
    basins.tryBatched(radius, [](const Vec3& p, const Vec3& q) { return (p - q).norm(); }, next, budget,
                      &res.starts, &res.evaluations, &workers, [&](Vec3* y, long* used) {
                        return clamped_internal::newtonWrench(rod, force, torque, res.symmetric, y,
                                                              opt.max_iterations, used,
                                                              opt.early_exits ? &guard : nullptr);
                      });
  };
  const std::vector<Vec3>& found = basins.found;
  {
    std::size_t i = 0;
    runStarts(
        [&](Vec3* x) {
          if (i >= nn.size()) return false;
          const std::size_t k = nn[i++].second;
          const Sample& smp = atlas->dead[k];
          const double turn_by = a - atlas->dead_angle[g][k];
          const Vec6 s6 = turnedAboutX<6>(fromFloat(smp.x), turn_by);
          Vec3 t(smp.t[0], smp.t[1], smp.t[2]);
          turn(turn_by, &t[1], &t[2]);
          *x = consistentStart(F, M, t, s6.tail<3>());
          return true;
        },
        opt.max_starts_wrench, kWrenchBasinRadius);
  }
  // No tip torque: every equilibrium is planar. m(s) = (r(L) - r(s)) x F is normal to F, so the twist (conserved on
  // an isotropic rod) is 0 and the Kirchhoff analogue, a spherical pendulum with no angular momentum about F, swings
  // in one plane, that of the base's tangent x and F: m(0) = m u, u = x x F / |x x F| (for an axial F any u normal
  // to x: z, the gauge's, m >= 0). So a scan of m over the box finds every equilibrium whose basin the atlas's starts
  // miss (the turned-back cantilever under an axial compression of 12 Euler loads: |m(0)| L/A = 10.9, a basin ~1
  // wide). Newton starts from each sign change of the residual along u, refined by regula falsi (planarStarts). A
  // tip torque below kPlanarTorque (scaled) moves the equilibria by about as much: the torque-free scan's starts,
  // Newton at the true load (complete only for no torque).
  if (M.norm() <= kPlanarTorque && F.squaredNorm() > 0.0) {
    Vec3 u = Vec3::UnitX().cross(F);
    u = u.norm() > 1e-12 * F.norm() ? Vec3(u.normalized()) : Vec3::UnitZ();
    auto along = [&](double m, double* r) {
      Vec3 R;
      if (!wrenchResidualAt(rod, force, Vec3::Zero(), m * u, &R)) return false;
      *r = R.dot(u);
      // (A planar rod's residual is along u; the chart is not planar to rounding everywhere, e.g. near k = 1 under
      // tension, and such a sample would fake a sign change.)
      return (R - *r * u).norm() <= 1e-8 * (1.0 + std::fabs(*r));
    };
    // The two halves of the interval on the two threads (each includes the middle sample), in order.
    const double lo = res.symmetric ? 0.0 : -kSearchMomentBox, mid = 0.5 * (lo + kSearchMomentBox);
    std::vector<Vec3> half[2];
    long used[2] = {0, 0};
    workers.run(2, [&](std::size_t i) {
      half[i] = planarStarts(along, i == 0 ? lo : mid, i == 0 ? mid : kSearchMomentBox, u, &used[i]);
    });
    res.evaluations += used[0] + used[1];
    half[0].insert(half[0].end(), half[1].begin(), half[1].end());
    runStarts(fromList(half[0]), std::numeric_limits<int>::max(), 0.0);
  }
  // Symmetries of the load: mirror images (a plane through x that leaves F and the pseudo-vector M in place) and,
  // for a nearly axial load, quarter turns about x (its solutions lie near circles about x).
  const std::vector<double> mirrors = loadMirrors(F, M);
  const double lateral = std::hypot(F.y(), F.z()) / (F.norm() + 1e-300) + std::hypot(M.y(), M.z()) / (M.norm() + 1.0);
  if (!res.symmetric && lateral < kNearAxis) {
    // Beside an axial load: the circles of the axial one (force and moment projected on x), sampled around x; each
    // start runs (as the held tip's).
    const Vec3 Fs(force.x(), 0.0, 0.0), Ms(torque.x(), 0.0, 0.0);
    const ClampedSearchResult rs = searchClampedWrench(rod, Fs, Ms, opt);
    res.evaluations += rs.evaluations;
    std::vector<Vec3> circle;
    for (const ClampedEquilibrium& e : rs.equilibria) {
      const Vec3 xc = e.base_moment * (L / A);
      for (const Vec3& x : circleStarts<3>(
               xc, [&](const Vec3& y, Vec3* R) { return wrenchResidualAt(rod, force, torque, y, R); }))
        circle.push_back(x);
    }
    runStarts(fromList(circle), std::numeric_limits<int>::max(), 0.0);
  }
  for (std::size_t k = 0; k < found.size() && k < 160; ++k) {
    Vec6 y;
    y << F, found[k];
    for (double beta : mirrors)
      basins.tryImage(mirrored(y, beta).tail<3>(), [&](Vec3* z) {
        ++res.starts;
        return clamped_internal::newtonWrench(rod, force, torque, res.symmetric, z, opt.max_iterations,
                                              &res.evaluations);
      });
  }
  std::vector<Vec3> xs;
  for (const Vec3& x : found) {
    ClampedEquilibrium e =
        clamped_internal::wrenchEquilibrium(rod, force, torque, res.symmetric, x, &res.evaluations);
    if (e.ok()) res.equilibria.push_back(std::move(e)), xs.push_back(x);
  }
  if (!res.symmetric && lateral < kNearAxis)
    mergeFlatArcs<3>(
        xs, [&](const ClampedEquilibrium& e) { return e.energy - force.dot(e.tip_pose.position); },
        [&](const Vec3& y, Vec3* R) { return wrenchResidualAt(rod, force, torque, y, R); },
        [&](const Vec3& y) { return clamped_internal::wrenchAcceptance(rod, force, torque, y); }, &res);
  if (opt.neighbour_fallback && !res.symmetric && !anyStable(rod, res.equilibria, StabilityBoundary::CANTILEVER))
    neighbourLoads(rod, force, torque, opt, &res);
  res.seconds = secondsSince(t0);
  return res;
}

}  // namespace helix_rod::core
