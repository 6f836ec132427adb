#include "helix_rod/geometry/centerline.h"

#include <algorithm>
#include <cmath>

#include "helix_rod/util.h"

namespace helix_rod::core {

void sampleCenterline(const HelixBranch& b, std::size_t n, std::vector<CenterlineSample>* out) {
  n = std::max<std::size_t>(n, 2);
  out->resize(n);
  const double L = b.length;
  // The frame at s is the tip frame turned about the axis k by phi = omega (s - L) (frameAt: e_rho, e_psi and the
  // tangent all rotate about k), so one sincos of phi/2 per sample gives both the quaternion
  // (cos(phi/2), sin(phi/2) k) * q_tip and the position, r(s) - r(L) = ds c k + R ((cos phi - 1) e_rho + sin phi e_psi)
  // with cos phi - 1 = -2 sin^2(phi/2) (as positionAt) and sin phi = 2 sin(phi/2) cos(phi/2).
  const Vec3& k = b.axis_direction;
  const Vec3 e_rho = b.e_rho_tip, e_psi = b.e_psi_tip;
  const Vec3 ck = b.cos_beta * k;
  const double R = b.radius;
  const bool curved = R > 0.0 && b.omega != 0.0;
  Quat q_tip(frameAt(b, L));
  q_tip.normalize();
  const Vec3 tip = b.tip_pose.position;
  for (std::size_t i = 0; i < n; ++i) {
    // Exact endpoints: s = 0 and s = L.
    const double s = (i + 1 == n) ? L : L * static_cast<double>(i) / static_cast<double>(n - 1);
    const double ds = s - L;
    CenterlineSample& c = (*out)[i];
    c.s = s;
    if (!curved) {
      c.position = (i == 0) ? Vec3::Zero() : Vec3(ds * ck + tip);
      c.orientation = q_tip;
      continue;
    }
    const double half = 0.5 * b.omega * ds;
    const double sh = std::sin(half), ch = std::cos(half);
    if (i == 0) {
      c.position = Vec3::Zero();
    } else {
      c.position = ds * ck + R * ((-2.0 * sh * sh) * e_rho + (2.0 * sh * ch) * e_psi) + tip;
    }
    const Quat qk(ch, sh * k.x(), sh * k.y(), sh * k.z());
    c.orientation = qk * q_tip;
  }
}

std::vector<CenterlineSample> sampleCenterline(const HelixBranch& b, std::size_t n) {
  std::vector<CenterlineSample> v;
  sampleCenterline(b, n, &v);
  return v;
}

std::size_t adaptiveSampleCount(const HelixBranch& b, double tolerance, std::size_t min_samples,
                                std::size_t max_samples) {
  return adaptiveSampleCount(std::fabs(b.curvature), b.length, tolerance, min_samples, max_samples);
}

std::size_t adaptiveSampleCount(double max_curvature, double length, double tolerance, std::size_t min_samples,
                                std::size_t max_samples) {
  min_samples = std::max<std::size_t>(min_samples, 2);
  max_samples = std::max(max_samples, min_samples);
  const double kappa = std::fabs(max_curvature);
  if (!(kappa > 0.0) || !(tolerance > 0.0)) return min_samples;
  // A circular arc of curvature kappa and chord length h has sagitta ~ kappa h^2 / 8.
  const double h = std::sqrt(8.0 * tolerance / kappa);
  const double segs = std::ceil(length / h);
  if (!(segs < static_cast<double>(max_samples))) return max_samples;
  return std::clamp<std::size_t>(static_cast<std::size_t>(segs) + 1, min_samples, max_samples);
}

void buildTube(const std::vector<CenterlineSample>& samples, double radius, int sides, std::vector<Vec3>* vertices,
               std::vector<Vec3>* normals, bool caps) {
  vertices->clear();
  if (normals) normals->clear();
  if (samples.size() < 2 || sides < 3) return;
  const std::size_t m = static_cast<std::size_t>(sides);
  // Scratch reused between calls (per thread): allocating it afresh each call can make the heap shrink and grow
  // again, page faults included, and it is only a sixth of the size of the output the caller keeps anyway.
  thread_local std::vector<double> ca, sa;
  ca.resize(m);
  sa.resize(m);
  for (std::size_t j = 0; j < m; ++j) {
    const double a = 2.0 * kPi * static_cast<double>(j) / sides;
    ca[j] = std::cos(a);
    sa[j] = std::sin(a);
  }
  const std::size_t n = samples.size();
  // Ring directions and ring points of every sample, computed once (each is used by six triangle corners).
  thread_local std::vector<Vec3> ringDir, ringPos;
  ringDir.resize(n * m);
  ringPos.resize(n * m);
  const Eigen::Matrix3d D0 = samples[0].orientation.toRotationMatrix();
  Vec3 t = D0.col(0).normalized(), y = D0.col(1), z;
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) {
      // Parallel transport: the smallest rotation taking the previous tangent to this one, then y made exactly
      // perpendicular to the new tangent again (no drift over many rings).
      const Vec3 t1 = (samples[i].orientation * Vec3::UnitX()).normalized();
      y = Quat::FromTwoVectors(t, t1) * y;
      t = t1;
    }
    y = (y - y.dot(t) * t).normalized();
    z = t.cross(y);
    const Vec3 p = samples[i].position;
    for (std::size_t j = 0; j < m; ++j) {
      const Vec3 d = ca[j] * y + sa[j] * z;
      ringDir[i * m + j] = d;
      ringPos[i * m + j] = p + radius * d;
    }
  }
  const std::size_t total = tubeVertexCount(n, sides, caps);
  vertices->resize(total);
  if (normals) normals->resize(total);
  Vec3* v = vertices->data();
  Vec3* nv = normals ? normals->data() : nullptr;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    for (std::size_t j = 0; j < m; ++j) {
      // Quad (i,j) (i,j+1) (i+1,j+1) (i+1,j): counter-clockwise seen from outside for a right-handed (t, y, z) frame.
      const std::size_t j1 = (j + 1 == m) ? 0 : j + 1;
      const std::size_t a = i * m + j, b = i * m + j1, c = (i + 1) * m + j1, d = (i + 1) * m + j;
      const std::size_t corners[6] = {a, b, c, a, c, d};  // two triangles
      for (int k = 0; k < 6; ++k) v[k] = ringPos[corners[k]];
      v += 6;
      if (nv) {
        for (int k = 0; k < 6; ++k) nv[k] = ringDir[corners[k]];
        nv += 6;
      }
    }
  }
  if (!caps) return;
  // End caps: fans from the end point. The ring runs counter-clockwise about the tangent, so seen from outside
  // (against the tangent at the base, along it at the tip) the base fan goes (centre, j+1, j) and the tip fan
  // (centre, j, j+1).
  const Vec3 t0 = (samples.front().orientation * Vec3::UnitX()).normalized();
  const Vec3 tn = (samples.back().orientation * Vec3::UnitX()).normalized();
  for (int end = 0; end < 2; ++end) {
    const std::size_t ring = end == 0 ? 0 : (n - 1) * m;
    const Vec3 centre = end == 0 ? samples.front().position : samples.back().position;
    const Vec3 normal = end == 0 ? Vec3(-t0) : tn;
    for (std::size_t j = 0; j < m; ++j) {
      const std::size_t j1 = (j + 1 == m) ? 0 : j + 1;
      v[0] = centre;
      v[1] = ringPos[ring + (end == 0 ? j1 : j)];
      v[2] = ringPos[ring + (end == 0 ? j : j1)];
      v += 3;
      if (nv) {
        nv[0] = nv[1] = nv[2] = normal;
        nv += 3;
      }
    }
  }
}

}  // namespace helix_rod::core
