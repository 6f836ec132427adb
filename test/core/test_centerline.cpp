// The centerline sampler and the tube mesh (centerline.h) against the closed form evaluated point by point
// (positionAt, frameAt: no recurrence) and against the geometry a tube must have.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "helix_rod/geometry/centerline.h"
#include "helix_rod/equilibria/helix.h"

using namespace helix_rod::core;
namespace core = helix_rod::core;  // core::RodParameters, as the node writes it

namespace {

std::vector<HelixBranch> someBranches() {
  std::vector<HelixBranch> out;
  core::RodParameters p;
  for (double L : {0.04, 2.0}) {  // 2 m: many turns, the sampler's phase must not drift
    p.length = L;
    const Rod rod = Rod::fromParameters(p);
    for (const auto& [F, M] : std::vector<std::pair<Vec3, Vec3>>{{Vec3(0, 0, 20.0), Vec3(6.0, 0, 0)},
                                                               {Vec3(0, 0, 47.5), Vec3(0.2375, 0, 23.434974)},
                                                               {Vec3(0.3, -1.0, 2.0), Vec3(0.05, 0.2, -0.1)},
                                                               {Vec3(0, 0, 10.0), Vec3(0, 0, 0.1)}})
      for (const HelixBranch& b : solveWrench(rod, F, M).branches) out.push_back(b);
  }
  return out;
}

}  // namespace

TEST(Centerline, SamplesMatchPointwiseClosedForm) {
  for (const HelixBranch& b : someBranches())
    for (std::size_t n : {2u, 3u, 17u, 200u, 5000u}) {
      const std::vector<CenterlineSample> s = sampleCenterline(b, n);
      ASSERT_EQ(s.size(), n);
      EXPECT_EQ(s.front().s, 0.0);
      EXPECT_EQ(s.back().s, b.length);
      double worst_p = 0.0, worst_t = 0.0;
      for (const CenterlineSample& c : s) {
        worst_p = std::max(worst_p, (c.position - positionAt(b, c.s)).norm() / b.length);
        const Eigen::Matrix3d D = c.orientation.toRotationMatrix(), E = frameAt(b, c.s);
        worst_t = std::max(worst_t, (D.col(0) - E.col(0)).norm());  // x = tangent
        EXPECT_NEAR(D.determinant(), 1.0, 1e-12);
      }
      EXPECT_LT(worst_p, 1e-13) << "n " << n << " turns " << b.turns;
      EXPECT_LT(worst_t, 1e-12) << "n " << n << " turns " << b.turns;
      EXPECT_LT((s.front().position - b.base_pose.position).norm(), 1e-13 * b.length);
      EXPECT_LT((s.back().position - b.tip_pose.position).norm(), 1e-13 * b.length);
    }
}

TEST(Centerline, TubeIsARingOfTheDiameterAroundEverySampleFacingOutwards) {
  const double r = 0.0025;
  for (const HelixBranch& b : someBranches()) {
    // Enough samples that consecutive rings are close (the mesh of a grossly undersampled coil may fold).
    const std::vector<CenterlineSample> s = sampleCenterline(b, adaptiveSampleCount(b, 0.1 * r, 40, 200000));
    for (int sides : {3, 8, 16}) {
      std::vector<Vec3> v, nrm;
      buildTube(s, r, sides, &v, &nrm);
      ASSERT_EQ(v.size(), (s.size() - 1) * sides * 6u);
      ASSERT_EQ(nrm.size(), v.size());
      for (std::size_t k = 0; k < v.size(); k += 3) {
        // Each corner lies on the ring of one of the two samples of its segment, perpendicular to the tangent.
        const std::size_t seg = k / (sides * 6u);
        for (int c = 0; c < 3; ++c) {
          const Vec3& p = v[k + c];
          bool on = false;
          for (std::size_t i : {seg, seg + 1}) {
            const Vec3 d = p - s[i].position, t = s[i].orientation * Vec3::UnitX();
            if (std::fabs(d.norm() - r) < 1e-12 * r && std::fabs(d.dot(t)) < 1e-12 * r &&
                (nrm[k + c] - d / r).norm() < 1e-12)
              on = true;
          }
          EXPECT_TRUE(on) << "vertex " << k + c;
        }
        // Counter-clockwise seen from outside: the face normal points along the vertex normals.
        const Vec3 face = (v[k + 1] - v[k]).cross(v[k + 2] - v[k]);
        EXPECT_GT(face.dot(nrm[k] + nrm[k + 1] + nrm[k + 2]), 0.0)
            << "triangle " << k / 3 << " of " << s.size() << " samples, turns " << b.turns;
      }
    }
  }
  std::vector<Vec3> v;
  buildTube(std::vector<CenterlineSample>(1), r, 16, &v);
  EXPECT_TRUE(v.empty());
}
