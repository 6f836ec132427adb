// The drawable-shape abstraction (drawable.h), the tube's end caps and parallel-transported rings
// (centerline.h) and the scene's level of detail (scene.h), each against an independent computation: the
// closed forms evaluated point by point, dense resampling, and the mesh's own topology.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <vector>

#include "elliptic_designs.h"
#include "helix_rod/equilibria/elliptic.h"
#include "helix_rod/equilibria/helix.h"
#include "helix_rod/geometry/centerline.h"
#include "helix_rod/geometry/drawable.h"
#include "helix_rod/geometry/scene.h"

using namespace helix_rod::core;
namespace core = helix_rod::core;  // core::RodParameters, as the node writes it
namespace ht = helix_rod::core::testing;

namespace {

std::vector<HelixBranch> branches() {
  std::vector<HelixBranch> out;
  core::RodParameters p;
  for (double L : {0.04, 1.0}) {
    p.length = L;
    const Rod rod = Rod::fromParameters(p);
    for (const auto& [F, M] : std::vector<std::pair<Vec3, Vec3>>{{Vec3(0, 0, 20.0), Vec3(6.0, 0, 0)},
                                                               {Vec3(0, 0, 47.5), Vec3(0.2375, 0, 23.434974)},
                                                               {Vec3(0.3, -1.0, 2.0), Vec3(0.05, 0.2, -0.1)}})
      for (const HelixBranch& b : solveWrench(rod, F, M).branches) out.push_back(b);
  }
  return out;
}

std::vector<EllipticShape> ellipticShapes() {
  std::vector<EllipticShape> out;
  for (const ht::Design& d : ht::designs()) {
    const EllipticCurve c = prepareElliptic(ht::paperStiffness(), ht::constantsFromRoots(d));
    EXPECT_TRUE(c.ok) << d.name << ": " << c.message;
    if (c.ok) out.emplace_back(c, std::min(d.periods, 4.0) * ht::designPeriod(d));
  }
  return out;
}

/// Largest distance of the shape's centerline (dense poseAt) from the polyline of @p n uniform samples.
double chordDeviation(const DrawableShape& sh, std::size_t n) {
  double worst = 0.0;
  const double L = sh.length();
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double s0 = L * i / (n - 1), s1 = L * (i + 1) / (n - 1);
    const Vec3 p0 = sh.poseAt(s0).position, p1 = sh.poseAt(s1).position;
    const Vec3 d = (p1 - p0).normalized();
    for (int j = 1; j < 32; ++j) {
      const Vec3 q = sh.poseAt(s0 + (s1 - s0) * j / 32.0).position - p0;
      worst = std::max(worst, (q - q.dot(d) * d).norm());
    }
  }
  return worst;
}

using Key = std::array<double, 3>;
Key key(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

TEST(Drawable, HelixShapeIsTheClosedForm) {
  for (const HelixBranch& b : branches()) {
    const HelixShape sh(b);
    EXPECT_EQ(sh.length(), b.length);
    std::vector<CenterlineSample> s;
    sh.sample(57, &s);
    ASSERT_EQ(s.size(), 57u);
    for (const CenterlineSample& c : s) {
      EXPECT_LT((c.position - positionAt(b, c.s)).norm(), 1e-13 * b.length);
      const Pose p = sh.poseAt(c.s);
      EXPECT_LT((p.position - positionAt(b, c.s)).norm(), 1e-15 * b.length + 1e-300);
      EXPECT_LT((p.orientation.toRotationMatrix() - frameAt(b, c.s)).norm(), 1e-12);
    }
    EXPECT_LT((sh.tipPose().position - b.tip_pose.position).norm(), 1e-13 * b.length);
  }
}

TEST(Drawable, EllipticShapeIsTheSampledConfiguration) {
  for (const ht::Design& d : ht::designs()) {
    SCOPED_TRACE(d.name);
    const EllipticConstants c = ht::constantsFromRoots(d);
    const double L = d.periods * ht::designPeriod(d);
    const EllipticConfiguration cf = solveConstants(ht::paperStiffness(), L, c, 41);
    ASSERT_TRUE(cf.ok) << cf.message;
    const EllipticShape sh(cf.curve, L);
    std::vector<CenterlineSample> s;
    sh.sample(41, &s);
    for (std::size_t i = 0; i < s.size(); ++i) {
      EXPECT_DOUBLE_EQ(s[i].s, cf.s[i]);
      EXPECT_LT((s[i].position - cf.position[i]).norm(), 1e-12 * L);
      EXPECT_LT(s[i].orientation.angularDistance(cf.orientation[i]), 1e-10);
    }
  }
}

// The curvature bound and the straightness bound hold on the actual curve (finite differences of dense samples,
// distance of dense samples from the chord): the scene may trust them.
TEST(Drawable, CurvatureAndStraightnessBoundsHold) {
  std::vector<const DrawableShape*> shapes;
  std::vector<HelixShape> hs;
  for (const HelixBranch& b : branches()) hs.emplace_back(b);
  const std::vector<EllipticShape> es = ellipticShapes();
  for (const auto& h : hs) shapes.push_back(&h);
  for (const auto& e : es) shapes.push_back(&e);
  for (const DrawableShape* sh : shapes) {
    const double L = sh->length();
    const int n = 4000;
    const double h = L / n;
    const Vec3 base = sh->poseAt(0).position, tip = sh->poseAt(L).position;
    const Vec3 chord = tip - base;
    double kmax = 0.0, dev = 0.0;
    for (int i = 1; i < n; ++i) {
      const Vec3 a = sh->poseAt((i - 1) * h).position, b = sh->poseAt(i * h).position,
                 c = sh->poseAt((i + 1) * h).position;
      kmax = std::max(kmax, (a - 2.0 * b + c).norm() / (h * h));
      const double t = std::clamp((b - base).dot(chord) / chord.squaredNorm(), 0.0, 1.0);
      dev = std::max(dev, (b - base - t * chord).norm());
    }
    EXPECT_LE(kmax, sh->maxCurvature() * (1.0 + 1e-3));
    EXPECT_GE(kmax, 0.5 * sh->maxCurvature());  // a bound, but not a loose one
    EXPECT_LE(dev, sh->straightnessDeviation() * (1.0 + 1e-9));
  }
}

// The scene plans a general configuration like a helix: the adaptive count meets the chord tolerance.
TEST(Drawable, SceneMeetsChordToleranceOnGeneralConfigurations) {
  for (const EllipticShape& sh : ellipticShapes()) {
    for (double tol : {1e-4, 1e-5}) {
      SceneOptions o;
      o.chord_tolerance = tol;
      o.max_samples = 1000000;
      const ScenePlan plan = planScene(sh, o);
      ASSERT_FALSE(plan.cylinder);
      EXPECT_LE(chordDeviation(sh, plan.samples), tol) << plan.samples;
    }
  }
}

// A shape given only by poses (as the clamped equilibria will be): a straight rod whose frame spins fast
// about the tangent. The tube's rings are carried along without the spin, so its quads do not shear: every
// ring vertex sits exactly one centre-step from the same vertex of the previous ring.
TEST(Drawable, FunctionShapeTubeRingsFollowTheTangentNotTheSpin) {
  const double L = 0.5, spin = 300.0;  // [rad/m]: 0.5 turn per sample at 20 samples
  const FunctionShape sh(
      [&](double s) {
        return Pose{Vec3(0, 0, s), Quat(Eigen::AngleAxisd(spin * s, Vec3::UnitZ())) *
                                       Quat::FromTwoVectors(Vec3::UnitX(), Vec3::UnitZ())};
      },
      L, 0.0);
  EXPECT_TRUE(sh.straight());
  EXPECT_EQ(sh.straightnessDeviation(), 0.0);
  std::vector<CenterlineSample> s;
  sh.sample(20, &s);
  std::vector<Vec3> v;
  buildTube(s, 0.01, 8, &v);
  const std::size_t per_seg = 8 * 6;
  for (std::size_t i = 0; i + 1 < s.size(); ++i)
    for (std::size_t j = 0; j < 8; ++j) {
      // Triangle (a, b, c): a = ring i vertex j, c = ring i + 1 vertex j + 1, b = ring i vertex j + 1.
      const Vec3 a = v[i * per_seg + 6 * j], b = v[i * per_seg + 6 * j + 1], c = v[i * per_seg + 6 * j + 2];
      EXPECT_LT((c - b - (s[i + 1].position - s[i].position)).norm(), 1e-12) << i << " " << j;
      EXPECT_NEAR((a - s[i].position).norm(), 0.01, 1e-15);
    }
}

// Closed tube: every edge shared by exactly two triangles, in opposite directions (watertight and
// consistently oriented); cap triangles lie in the end's normal plane, face outwards, and close the end ring.
TEST(TubeCaps, ClosedTubeIsWatertightAndFacesOutwards) {
  const double r = 0.0025;
  std::vector<HelixShape> hs;
  for (const HelixBranch& b : branches()) hs.emplace_back(b);
  const std::vector<EllipticShape> es = ellipticShapes();
  std::vector<const DrawableShape*> shapes;
  for (const auto& h : hs) shapes.push_back(&h);
  for (const auto& e : es) shapes.push_back(&e);
  for (const DrawableShape* sh : shapes) {
    std::vector<CenterlineSample> s;
    sh->sample(adaptiveSampleCount(sh->maxCurvature(), sh->length(), 0.2 * r, 8, 4000), &s);
    for (int sides : {3, 7, 16}) {
      std::vector<Vec3> v, nrm;
      buildTube(s, r, sides, &v, &nrm, true);
      ASSERT_EQ(v.size(), tubeVertexCount(s.size(), sides, true));
      ASSERT_EQ(v.size(), (s.size() - 1) * sides * 6u + 2u * sides * 3u);
      ASSERT_EQ(nrm.size(), v.size());
      std::map<std::pair<Key, Key>, int> directed;
      for (std::size_t k = 0; k < v.size(); k += 3)
        for (int e = 0; e < 3; ++e) ++directed[{key(v[k + e]), key(v[k + (e + 1) % 3])}];
      int bad = 0;
      for (const auto& [edge, count] : directed) {
        const auto rev = directed.find({edge.second, edge.first});
        if (count != 1 || rev == directed.end() || rev->second != 1) ++bad;
      }
      EXPECT_EQ(bad, 0) << "edges not shared by exactly two oppositely oriented triangles, " << sides << " sides";
      // The caps: the last 2 * sides triangles.
      const std::size_t cap0 = (s.size() - 1) * sides * 6u;
      for (int end = 0; end < 2; ++end) {
        const CenterlineSample& c = end == 0 ? s.front() : s.back();
        const Vec3 t = c.orientation * Vec3::UnitX(), out = end == 0 ? Vec3(-t) : t;
        for (int j = 0; j < sides; ++j) {
          const std::size_t k = cap0 + 3u * (end * sides + j);
          EXPECT_EQ(v[k], c.position);
          for (int q = 1; q < 3; ++q) {
            EXPECT_NEAR((v[k + q] - c.position).norm(), r, 1e-12 * r);
            EXPECT_NEAR((v[k + q] - c.position).dot(t), 0.0, 1e-12 * r);
          }
          const Vec3 face = (v[k + 1] - v[k]).cross(v[k + 2] - v[k]);
          EXPECT_GT(face.dot(out), 0.0);
          for (int q = 0; q < 3; ++q) EXPECT_LT((nrm[k + q] - out).norm(), 1e-12);
        }
      }
    }
  }
  // Open tube unchanged in size.
  std::vector<CenterlineSample> s;
  HelixShape(branches().front()).sample(10, &s);
  std::vector<Vec3> v;
  buildTube(s, r, 16, &v);
  EXPECT_EQ(v.size(), 9u * 16u * 6u);
}

// Level of detail: the radius on screen when the whole rod spans lod_pixels; the fewest sides within the
// silhouette error, a line below kLinePixels, the full tube_sides for a thick rod; off with lod_pixels = 0.
TEST(Scene, LevelOfDetailFollowsTheOnScreenRadius) {
  core::RodParameters p;
  const HelixBranch b0 = solveWrench(Rod::fromParameters(p), Vec3(0, 0, -200.0), Vec3(6.0, 0, 0)).branches.at(0);
  const HelixShape sh(b0);
  const double extent = shapeExtent(sh);
  // The extent against a dense resampling's bounding box.
  std::vector<CenterlineSample> dense;
  sh.sample(20001, &dense);
  Eigen::AlignedBox3d box;
  for (const auto& c : dense) box.extend(c.position);
  EXPECT_NEAR(extent, box.diagonal().norm(), 1e-3 * box.diagonal().norm());
  SceneOptions o;
  o.chord_tolerance = 1e-5;
  o.tube_sides = 16;
  for (double radius : {1e-6, 2e-5, 1e-4, 5e-4, 2.5e-3}) {
    o.radius = radius;
    o.lod_pixels = 1000.0;
    const ScenePlan plan = planScene(sh, o);
    const double r_px = 1000.0 * radius / (extent + 2.0 * radius);
    EXPECT_NEAR(plan.radius_pixels, r_px, 1e-12 * r_px);
    if (r_px < kLinePixels) {
      EXPECT_TRUE(plan.lines) << radius;
      EXPECT_EQ(plan.vertices(), 0u);
      continue;
    }
    EXPECT_FALSE(plan.lines);
    const int m = plan.sides;
    if (m < 16) {
      EXPECT_LE(r_px * (1.0 - std::cos(M_PI / m)), kSilhouettePixels) << radius;
      if (m > 3) {
        EXPECT_GT(r_px * (1.0 - std::cos(M_PI / (m - 1))), kSilhouettePixels) << radius;
      }
    } else {
      EXPECT_GT(r_px * (1.0 - std::cos(M_PI / 15)), kSilhouettePixels) << radius;
    }
    o.lod_pixels = 0.0;
    EXPECT_EQ(planScene(sh, o).sides, 16);
    EXPECT_FALSE(planScene(sh, o).lines);
  }
  // The paper's 5 mm rod, 40 mm long, seen whole on 1000 px: thick, the full 16 sides.
  o.radius = 2.5e-3;
  o.lod_pixels = 1000.0;
  EXPECT_EQ(planScene(sh, o).sides, 16);
}
