#include "helix_rod/geometry/scene.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "helix_rod/geometry/centerline.h"
#include "helix_rod/util.h"

#include <Eigen/Geometry>

namespace helix_rod::core {

double straightnessDeviation(const HelixBranch& b) { return HelixShape(b).straightnessDeviation(); }

double shapeExtent(const DrawableShape& shape) {
  thread_local std::vector<CenterlineSample> s;
  shape.sample(33, &s);
  Eigen::AlignedBox3d box;
  for (const CenterlineSample& c : s) box.extend(c.position);
  return box.diagonal().norm();
}

void levelOfDetail(const DrawableShape& shape, const SceneOptions& opt, ScenePlan* plan) {
  if (plan->cylinder || !(opt.lod_pixels > 0.0) || !(opt.radius > 0.0)) return;
  // The radius on screen when the whole rod (and its thickness) spans lod_pixels.
  const double r_px = opt.lod_pixels * opt.radius / (shapeExtent(shape) + 2.0 * opt.radius);
  plan->radius_pixels = r_px;
  if (r_px < kLinePixels) {
    plan->lines = true;
    return;
  }
  // The fewest sides whose polygon's silhouette is within kSilhouettePixels of the circle: r (1 - cos(pi/m)).
  int m = 3;
  while (m < plan->sides && r_px * (1.0 - std::cos(kPi / m)) > kSilhouettePixels) ++m;
  plan->sides = std::min(plan->sides, m);
}

ScenePlan planScene(const HelixBranch& b, const SceneOptions& opt) { return planScene(HelixShape(b), opt); }

ScenePlan planScene(const DrawableShape& shape, const SceneOptions& opt) {
  ScenePlan plan;
  plan.sides = std::max(3, opt.tube_sides);
  const std::size_t lo = std::max<std::size_t>(2, opt.min_samples);
  const std::size_t hi = std::max(lo, opt.max_samples);
  if (opt.adaptive && shape.straightnessDeviation() <= opt.chord_tolerance) {
    plan.cylinder = true;
    plan.samples = 2;
    return plan;
  }
  std::ostringstream why;
  if (opt.adaptive) {
    const std::size_t need = adaptiveSampleCount(shape.maxCurvature(), shape.length(), opt.chord_tolerance, lo,
                                                 static_cast<std::size_t>(-1) / 2);
    plan.samples = std::clamp(need, lo, hi);
    if (need > hi)
      why << "centerline capped at max_samples = " << hi << " (the chord tolerance needs " << need << ")";
  } else {
    plan.samples = std::max<std::size_t>(2, opt.fixed_samples);
  }
  // Vertex budget: fewer sides first (down to 6, then 3), then fewer samples.
  const std::size_t budget = std::max<std::size_t>(opt.max_vertices, 6 * 3);
  auto verts = [&] { return tubeVertexCount(plan.samples, plan.sides, opt.caps); };
  if (verts() > budget) {
    const int sides0 = plan.sides;
    const std::size_t samples0 = plan.samples;
    const std::size_t fit = budget / (6 * (plan.samples - 1) + (opt.caps ? 6 : 0));
    plan.sides = static_cast<int>(std::max<std::size_t>(std::min<std::size_t>(fit, plan.sides), 6));
    if (verts() > budget) plan.sides = std::max<int>(3, std::min<int>(plan.sides, static_cast<int>(fit)));
    if (verts() > budget)
      plan.samples = std::max<std::size_t>(2, (budget / plan.sides - (opt.caps ? 6 : 0)) / 6 + 1);
    if (why.tellp() > 0) why << "; ";
    why << "tube within max_tube_vertices = " << budget << ": " << sides0 << " -> " << plan.sides << " sides";
    if (plan.samples != samples0) why << ", " << samples0 << " -> " << plan.samples << " rings";
  }
  plan.warning = why.str();
  plan.caps = opt.caps;
  levelOfDetail(shape, opt, &plan);
  return plan;
}

std::size_t pathSamples(const DrawableShape& shape, const SceneOptions& opt) {
  if (!opt.adaptive) return opt.fixed_samples;
  const ScenePlan plan = planScene(shape, opt);
  return plan.cylinder ? std::max<std::size_t>(opt.min_samples, 2) : plan.samples;
}

}  // namespace helix_rod::core
