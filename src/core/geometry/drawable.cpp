#include "helix_rod/geometry/drawable.h"

#include <algorithm>
#include <cmath>

#include "helix_rod/equilibria/general.h"

namespace helix_rod::core {

double DrawableShape::straightnessDeviation() const {
  if (straight()) return 0.0;
  const double L = length();
  return maxCurvature() * L * L / 8.0;
}

void DrawableShape::sample(std::size_t n, std::vector<CenterlineSample>* out) const {
  n = std::max<std::size_t>(n, 2);
  out->resize(n);
  const double L = length();
  for (std::size_t i = 0; i < n; ++i) {
    const double s = (i + 1 == n) ? L : L * static_cast<double>(i) / static_cast<double>(n - 1);
    const Pose p = poseAt(s);
    (*out)[i] = CenterlineSample{s, p.position, p.orientation};
  }
}

double HelixShape::maxCurvature() const { return straight() ? 0.0 : std::fabs(b_.curvature); }

bool HelixShape::straight() const {
  return b_.status == Status::STRAIGHT || b_.status == Status::PURE_COUPLE || !(b_.radius > 0.0);
}

Pose HelixShape::poseAt(double s) const {
  Quat q(frameAt(b_, s));
  q.normalize();
  return Pose{positionAt(b_, s), q};
}

double HelixShape::straightnessDeviation() const {
  if (straight()) return 0.0;
  // The whole helix lies within R of its axis, and so does the chord: deviation <= 2 R. An arc of curvature
  // kappa and length L deviates from its chord by at most kappa L^2 / 8 (small-angle sagitta).
  return std::min(2.0 * b_.radius, b_.curvature * b_.length * b_.length / 8.0);
}

void HelixShape::sample(std::size_t n, std::vector<CenterlineSample>* out) const { sampleCenterline(b_, n, out); }

EllipticShape::EllipticShape(const EllipticCurve& curve, double length)
    : curve_(curve), length_(length), kappa_max_(curve.ok ? core::maxCurvature(curve) : 0.0) {}

Pose EllipticShape::poseAt(double s) const {
  const EllipticPoint p = evaluateAt(curve_, s);
  return Pose{p.position, p.orientation};
}

}  // namespace helix_rod::core
