// The validity of held equilibria for a gripper motion (chart_validity.h, docs/manipulation.md §2-§3).
#include "helix_rod/manipulation/chart_validity.h"

#include <Eigen/LU>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <utility>

#include "helix_rod/stability/clamped_stability.h"
#include "helix_rod/util.h"

namespace helix_rod::core {
namespace {

using Clock = std::chrono::steady_clock;

/// The scaled difference of two tip poses: ((r_a - r_b)/L, spatial rotation vector of q_a q_b^-1).
Eigen::Matrix<double, 6, 1> poseDifference(const Pose& a, const Pose& b, double L) {
  Eigen::Matrix<double, 6, 1> d;
  d.head<3>() = (a.position - b.position) / L;
  const Eigen::AngleAxisd aa(a.orientation * b.orientation.conjugate());
  d.tail<3>() = aa.angle() * aa.axis();
  return d;
}

/// The points t in [0, 1] of a + t (b - a) inside the ball |x| <= r: [t_in, t_out] (t_in > t_out: none).
std::pair<double, double> ballInterval(const ChartPoint& a, const ChartPoint& b, double r) {
  const ChartPoint d = b - a;
  const double qa = d.squaredNorm(), qb = 2.0 * a.dot(d), qc = a.squaredNorm() - r * r;
  const double disc = qb * qb - 4.0 * qa * qc;
  if (!(qa > 0.0) || disc <= 0.0) return {1.0, 0.0};
  const double sq = std::sqrt(disc);
  return {std::max(0.0, (-qb - sq) / (2.0 * qa)), std::min(1.0, (-qb + sq) / (2.0 * qa))};
}

}  // namespace

ChartPoint chartPoint(const Rod& rod, const Vec3& base_force, const Vec3& base_moment) {
  const double A = rod.stiffness.A, L = rod.length;
  ChartPoint x;
  x.head<3>() = base_force * (L * L / A);
  x.tail<3>() = base_moment * (L / A);
  return x;
}

ChartPoint chartPoint(const Rod& rod, const ClampedEquilibrium& e) {
  return chartPoint(rod, e.base_force, e.base_moment);
}

ClampedRod chartRod(const Rod& rod, const ChartPoint& x) {
  const double A = rod.stiffness.A, L = rod.length;
  return clampedRod(rod, Vec3(x.head<3>()) * (A / (L * L)), Vec3(x.tail<3>()) * (A / L));
}

double poseRotationAngle(const Quat& a, const Quat& b) {
  const Quat d = a.conjugate() * b;
  return 2.0 * std::atan2(d.vec().norm(), std::fabs(d.w()));
}

double poseStepRatio(const Pose& a, const Pose& b, double length, const PoseStep& step) {
  return std::max((b.position - a.position).norm() / (step.position * length),
                  poseRotationAngle(a.orientation, b.orientation) / step.rotation);
}

SelfContact heldSelfContact(const ClampedRod& c, double diameter) {
  SelfContact out;
  const double L = c.rod.length, d = diameter;
  const double kappa = clampedMaxCurvature(c);
  out.contact = kappa * d > 2.0;  // folded on itself
  if (out.contact || kappa * L <= 0.6) return out;
  // Fine spacing h <= d/2 (the conservative threshold d + h), chunks of arc length H around coarse samples.
  const std::size_t nf = static_cast<std::size_t>(std::min(4000.0, std::ceil(2.0 * L / d)));
  const double h = L / static_cast<double>(nf);
  const std::size_t nc = std::min<std::size_t>(32, nf);
  const double H = L / static_cast<double>(nc);
  const double sep = 0.5 * kPi * d;  // parts closer than this along the rod are not "other parts"
  const double threshold = d + h;
  // Chunk k covers [k H, (k + 1) H], every point within H/2 of its centre.
  std::vector<Vec3> centre(nc);
  for (std::size_t k = 0; k < nc; ++k) centre[k] = clampedPose(c, (k + 0.5) * H).position;
  std::vector<std::vector<Vec3>> fine(nc);
  const std::size_t per = static_cast<std::size_t>(std::ceil(H / h));
  auto fineOf = [&](std::size_t k) -> const std::vector<Vec3>& {
    if (fine[k].empty())
      for (std::size_t i = 0; i <= per; ++i) fine[k].push_back(clampedPose(c, k * H + H * i / per).position);
    return fine[k];
  };
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < nc; ++i) {
    for (std::size_t j = i; j < nc; ++j) {
      const double lo = std::max(sep, (j - i - 1.0) * H), hi = (j - i + 1.0) * H;
      if (hi < sep) continue;
      // Schur: a curve of curvature <= kappa has chord >= (2/kappa) sin(kappa D/2) over an arc D <= pi/kappa.
      if (hi * kappa <= kPi && 2.0 / kappa * std::sin(0.5 * kappa * lo) >= threshold) continue;
      const double coarse = (centre[j] - centre[i]).norm();
      if (coarse - H >= threshold) {
        best = std::min(best, coarse);
        continue;
      }
      const std::vector<Vec3>& a = fineOf(i);
      const std::vector<Vec3>& b = fineOf(j);
      for (std::size_t p = 0; p < a.size(); ++p)
        for (std::size_t q = 0; q < b.size(); ++q)
          if ((j * H + H * q / per) - (i * H + H * p / per) >= sep) best = std::min(best, (b[q] - a[p]).norm());
    }
  }
  out.applies = std::isfinite(best);
  out.distance = out.applies ? best : 0.0;
  out.contact = out.applies && best < threshold;
  return out;
}

StabilityVerdict bothEndsVerdict(const Rod& rod, const ClampedEquilibrium& e) {
  return clampedStability(rod, e, StabilityBoundary::BOTH_CLAMPED);
}

bool tipJacobian(const Rod& rod, const ChartPoint& x, ChartJacobian* J) {
  const double L = rod.length;
  const double h = 1e-5 * std::max(1.0, x.norm());
  for (int k = 0; k < 6; ++k) {
    ChartPoint xp = x, xm = x;
    xp[k] += h;
    xm[k] -= h;
    const ClampedRod cp = chartRod(rod, xp), cm = chartRod(rod, xm);
    if (!cp.ok || !cm.ok) return false;
    J->col(k) = poseDifference(clampedPose(cp, L), clampedPose(cm, L), L) / (2.0 * h);
  }
  return J->allFinite();
}

const char* toString(ChartFailure f) {
  switch (f) {
    case ChartFailure::NONE: return "NONE";
    case ChartFailure::INVALID_CHART: return "INVALID_CHART";
    case ChartFailure::OUTSIDE_BOX: return "OUTSIDE_BOX";
    case ChartFailure::STRAIN: return "STRAIN";
    case ChartFailure::SELF_CONTACT: return "SELF_CONTACT";
    case ChartFailure::UNSTABLE: return "UNSTABLE";
    case ChartFailure::LOW_MARGIN: return "LOW_MARGIN";
    case ChartFailure::NO_VERDICT: return "NO_VERDICT";
    case ChartFailure::CONJUGATE_POINT: return "CONJUGATE_POINT";
  }
  return "?";
}

std::string ChartCheck::describe(const HeldRodLimits& limits) const {
  switch (failure) {
    case ChartFailure::NONE: return "valid, margin " + num(verdict.margin, 4) + ", strain " + num(strain, 4);
    case ChartFailure::INVALID_CHART: return "the chart cannot evaluate this base wrench: " + equilibrium.message;
    case ChartFailure::OUTSIDE_BOX: return "the tip is outside the box";
    case ChartFailure::STRAIN:
      return "bending strain " + num(strain, 4) + " above the limit " + num(limits.max_strain, 4);
    case ChartFailure::SELF_CONTACT:
      return "the rod touches itself (sampled distance " + num(contact.distance, 4) + " m)";
    case ChartFailure::UNSTABLE:
      return "unstable (conjugate point at s/L = " + num(verdict.conjugate_point, 4) + ", margin " +
             num(verdict.margin, 4) + ")";
    case ChartFailure::LOW_MARGIN:
      return "stable, but margin " + num(verdict.margin, 4) + " below the limit " + num(limits.min_margin, 4);
    case ChartFailure::NO_VERDICT: return "no stability verdict: " + verdict.note;
    case ChartFailure::CONJUGATE_POINT: return "a conjugate point reaches the tip";
  }
  return "?";
}

HeldRodChecker::HeldRodChecker(const core::RodParameters& rod, const HeldRodLimits& limits, VerdictFunction verdict,
                               TipJacobianFunction jacobian, const SegmentOptions& segment)
    : params_(rod),
      rod_(Rod::fromParameters(rod)),
      limits_(limits),
      verdict_(verdict ? std::move(verdict) : VerdictFunction(bothEndsVerdict)),
      jacobian_(jacobian ? std::move(jacobian) : TipJacobianFunction(tipJacobian)),
      seg_(segment) {}

bool HeldRodChecker::cheapChecks(const ClampedRod& c, Pose* tip, double* strain, ChartFailure* failure) const {
  if (!c.ok) {
    *failure = ChartFailure::INVALID_CHART;
    return false;
  }
  *tip = clampedPose(c, rod_.length);
  if (limits_.use_box && ((tip->position - limits_.box_min).minCoeff() < 0.0 ||
                          (limits_.box_max - tip->position).minCoeff() < 0.0)) {
    *failure = ChartFailure::OUTSIDE_BOX;
    return false;
  }
  *strain = 0.5 * clampedMaxCurvature(c) * params_.diameter;
  if (!(*strain <= limits_.max_strain)) {
    *failure = ChartFailure::STRAIN;
    return false;
  }
  *failure = ChartFailure::NONE;
  return true;
}

ChartCheck HeldRodChecker::check(const ChartPoint& x) const {
  const std::array<double, 6> key{x[0], x[1], x[2], x[3], x[4], x[5]};
  if (caching_) {
    const auto it = cache_.find(key);
    if (it != cache_.end()) {
      ++counters_.cache_hits;
      return it->second;
    }
  }
  const Clock::time_point t0 = Clock::now();
  ++counters_.states;
  ChartCheck out;
  out.x = x;
  const ClampedRod c = chartRod(rod_, x);
  out.equilibrium = clampedEquilibrium(c);
  Pose tip;
  if (cheapChecks(c, &tip, &out.strain, &out.failure)) {
    out.contact = heldSelfContact(c, params_.diameter);
    if (out.contact.contact && !limits_.allow_self_contact) {
      out.failure = ChartFailure::SELF_CONTACT;
    } else {
      const Clock::time_point tv = Clock::now();
      out.verdict = verdict_(rod_, out.equilibrium);
      ++counters_.verdicts;
      counters_.verdict_seconds += secondsSince(tv);
      if (out.verdict.stability == Stability::UNKNOWN)
        out.failure = ChartFailure::NO_VERDICT;
      else if (out.verdict.stability == Stability::UNSTABLE)
        out.failure = ChartFailure::UNSTABLE;
      else if (!(out.verdict.margin >= limits_.min_margin))
        out.failure = ChartFailure::LOW_MARGIN;
    }
  }
  out.valid = out.failure == ChartFailure::NONE;
  counters_.state_seconds += secondsSince(t0);
  if (caching_) cache_.emplace(key, out);
  return out;
}

bool HeldRodChecker::detAt(const ChartPoint& x, double* det) const {
  const Clock::time_point t0 = Clock::now();
  ++counters_.jacobians;
  ChartJacobian J;
  const bool ok = jacobian_(rod_, x, &J);
  if (ok) *det = J.partialPivLu().determinant();
  counters_.jacobian_seconds += secondsSince(t0);
  return ok && std::isfinite(*det);
}

SegmentCheck HeldRodChecker::checkSegment(const ChartPoint& a, const ChartPoint& b,
                                          const SegmentRequest& request) const {
  const Clock::time_point t0 = Clock::now();
  ++counters_.segments;
  SegmentCheck out;
  const double L = rod_.length;
  const double D = (b - a).norm();
  auto done = [&]() {
    counters_.segment_seconds += secondsSince(t0);
    return out;
  };
  auto fail = [&](ChartFailure f, const std::string& why) {
    out.valid = false;
    out.failure = f;
    out.message = why;
    return done();
  };
  // 0. The end point first (a random tree extension is usually where a motion fails).
  ChartCheck end_check;
  if (!request.end_known_valid) {
    end_check = check(b);
    if (!end_check.valid && !request.need_last_valid)
      return fail(end_check.failure, "the end of the segment: " + end_check.describe(limits_));
  }
  const ClampedRod ca = chartRod(rod_, a);
  if (!ca.ok) return fail(ChartFailure::INVALID_CHART, "the start of the segment is not a valid chart point");

  // 1. The gripper's samples: the tip moves at most half a pose step between them; box and strain at each.
  struct Sample {
    double t;
    Pose tip;
  };
  std::vector<Sample> samples{{0.0, clampedPose(ca, L)}};
  double t_fail = 2.0;  // the earliest failure found so far (> 1: none)
  ChartFailure f_fail = ChartFailure::NONE;
  std::string why;
  {
    double t = 0.0, dt = 1.0, rate = 0.0;
    while (t < 1.0) {
      dt = std::min(dt, 1.0 - t);
      if (rate > 0.0) dt = std::min(dt, 0.45 / rate);
      const double t1 = dt >= 1.0 - t ? 1.0 : t + dt;
      Pose tip1;
      double strain1 = 0.0;
      ChartFailure f = ChartFailure::NONE;
      if (!cheapChecks(chartRod(rod_, t1 >= 1.0 ? b : ChartPoint(a + t1 * (b - a))), &tip1, &strain1, &f)) {
        t_fail = t1;
        f_fail = f;
        why = std::string(toString(f)) + " at fraction " + num(t1, 4) + " of the segment";
        break;
      }
      const double ratio = poseStepRatio(samples.back().tip, tip1, L, seg_.pose_step);
      if (ratio > 0.5 && t1 - t > 1e-12) {
        dt = (t1 - t) * std::max(0.1, 0.45 / ratio);
        continue;
      }
      rate = ratio / (t1 - t);
      dt = 2.0 * (t1 - t);
      t = t1;
      samples.push_back({t, tip1});
    }
  }
  // 2. det dT/dx from a to the first failure (docs/manipulation.md §3).
  const double t_det = detWalk(a, b, D, std::min(1.0, t_fail), &out);
  if (t_det < std::min(1.0, t_fail) || (t_det >= 1.0 && out.failure == ChartFailure::CONJUGATE_POINT)) {
    if (t_det <= t_fail) {
      t_fail = t_det;
      f_fail = ChartFailure::CONJUGATE_POINT;
      why = out.message;
    }
  }
  // 3. The full check at the checkpoints (at most one pose step apart) up to the first failure, in order.
  std::size_t last_cp = 0;
  for (std::size_t k = 1; k < samples.size(); ++k) {
    const bool end = samples[k].t >= 1.0;
    if (samples[k].t > t_fail) break;
    if (!end && poseStepRatio(samples[last_cp].tip, samples[k].tip, L, seg_.pose_step) < 0.5) continue;
    last_cp = k;
    if (end && request.end_known_valid) {
      out.fraction = 1.0;
      break;
    }
    ChartCheck cc = end ? std::move(end_check) : check(ChartPoint(a + samples[k].t * (b - a)));
    if (!cc.valid) {
      if (samples[k].t <= t_fail) {
        t_fail = samples[k].t;
        f_fail = cc.failure;
        why = "checkpoint at fraction " + num(samples[k].t, 4) + " of the segment: " + cc.describe(limits_);
      }
      break;
    }
    out.fraction = samples[k].t;
    if (request.keep_checkpoints) out.checkpoints.push_back(std::move(cc));
  }
  if (t_fail <= 1.0) return fail(f_fail, why);
  out.valid = true;
  out.failure = ChartFailure::NONE;
  out.message.clear();
  out.fraction = 1.0;
  return done();
}

double HeldRodChecker::detWalk(const ChartPoint& a, const ChartPoint& b, double D, double t_end,
                               SegmentCheck* out) const {
  // The part of the segment inside the safe ball, [ball.first, ball.second): det dT/dx is not tracked there.
  const std::pair<double, double> ball = ballInterval(a, b, seg_.safe_radius);
  const bool has_ball = ball.first < ball.second;
  auto inside = [&](double t) { return has_ball && t >= ball.first && t < ball.second; };
  auto stop = [&](double t, const std::string& why) {
    out->failure = ChartFailure::CONJUGATE_POINT;
    out->message = why;
    return t;
  };
  const double max_dt = D > 0.0 ? std::min(1.0, seg_.max_chart_step / D) : 1.0;
  const double min_dt = D > 0.0 ? seg_.min_chart_step / D : 1.0;
  double t = 0.0, dt = max_dt, h0 = 0.0;
  bool tracking = !inside(0.0);
  if (tracking && !detAt(a, &h0)) return stop(0.0, "the tip Jacobian cannot be evaluated at the start");
  while (t < t_end) {
    // The next sub-step ends at most at the end, at the ball's entry (tracking) or its exit (not tracking).
    double limit = t_end;
    if (tracking && has_ball && ball.first > t) limit = std::min(limit, ball.first);
    if (!tracking) limit = std::min(limit, ball.second);
    dt = std::min(dt, max_dt);
    if (dt < min_dt)
      return stop(t, "det dT/dx cannot be followed past fraction " + num(t, 4) + " (sub-step below " +
                         num(seg_.min_chart_step, 4) + " chart units): a conjugate point at or near the tip");
    const bool cut = t + dt >= limit;  // a step cut short by the limit does not shrink the next one
    const double t1 = cut ? limit : t + dt;
    const ChartPoint x1 = t1 >= 1.0 ? b : ChartPoint(a + t1 * (b - a));
    double h1 = 0.0;
    if (tracking) {
      // The quadratic model of det through the ends and the midpoint keeps its sign and stays at least
      // (1 - theta) min |det| away from zero; otherwise the sub-step is halved.
      double hm = 0.0;
      if (!detAt(a + 0.5 * (t + t1) * (b - a), &hm) || !detAt(x1, &h1))
        return stop(t, "the tip Jacobian cannot be evaluated at fraction " + num(t1, 4));
      const double lo = std::min(std::fabs(h0), std::fabs(h1));
      const double bump = std::fabs(hm - 0.5 * (h0 + h1));
      const bool same_sign = h0 != 0.0 && (h0 > 0.0) == (h1 > 0.0) && (h0 > 0.0) == (hm > 0.0);
      if (!same_sign || !(bump <= seg_.theta * lo)) {
        dt = 0.5 * (t1 - t);
        ++out->rejected;
        continue;
      }
      if (!cut) dt *= bump > 0.0 ? std::min(2.0, std::max(0.5, 0.9 * std::sqrt(seg_.theta * lo / bump))) : 2.0;
    } else if (!cut) {
      dt *= 2.0;
    }
    ++out->substeps;
    t = t1;
    const bool was_tracking = tracking;
    tracking = !inside(t);
    if (tracking && !was_tracking && !detAt(x1, &h1))  // leaving the ball: tracking starts at a stable point
      return stop(t, "the tip Jacobian cannot be evaluated at fraction " + num(t1, 4));
    h0 = h1;
  }
  return 2.0;
}

}  // namespace helix_rod::core
