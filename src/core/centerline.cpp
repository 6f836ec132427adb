#include "helix_rod/centerline.h"

#include <algorithm>
#include <cmath>

namespace helix_rod {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

void sampleCenterline(const HelixBranch& b, std::size_t n, std::vector<CenterlineSample>* out) {
  n = std::max<std::size_t>(n, 2);
  out->resize(n);
  const double L = b.length;
  for (std::size_t i = 0; i < n; ++i) {
    // Exact endpoints: s = 0 and s = L.
    const double s = (i + 1 == n) ? L : L * static_cast<double>(i) / static_cast<double>(n - 1);
    CenterlineSample& c = (*out)[i];
    c.s = s;
    c.position = (i == 0) ? Vec3::Zero() : positionAt(b, s);
    c.orientation = Quat(frameAt(b, s));
  }
}

std::vector<CenterlineSample> sampleCenterline(const HelixBranch& b, std::size_t n) {
  std::vector<CenterlineSample> v;
  sampleCenterline(b, n, &v);
  return v;
}

std::size_t adaptiveSampleCount(const HelixBranch& b, double tolerance, std::size_t min_samples,
                                std::size_t max_samples) {
  min_samples = std::max<std::size_t>(min_samples, 2);
  max_samples = std::max(max_samples, min_samples);
  const double kappa = std::fabs(b.curvature);
  if (!(kappa > 0.0) || !(tolerance > 0.0)) return min_samples;
  // A circular arc of curvature kappa and chord length h has sagitta ~ kappa h^2 / 8.
  const double h = std::sqrt(8.0 * tolerance / kappa);
  const double segs = std::ceil(b.length / h);
  if (!(segs < static_cast<double>(max_samples))) return max_samples;
  return std::clamp<std::size_t>(static_cast<std::size_t>(segs) + 1, min_samples, max_samples);
}

void buildTube(const std::vector<CenterlineSample>& samples, double radius, int sides, std::vector<Vec3>* vertices,
               std::vector<Vec3>* normals) {
  vertices->clear();
  if (normals) normals->clear();
  if (samples.size() < 2 || sides < 3) return;
  std::vector<double> ca(sides + 1), sa(sides + 1);
  for (int j = 0; j <= sides; ++j) {
    const double a = 2.0 * kPi * j / sides;
    ca[j] = std::cos(a);
    sa[j] = std::sin(a);
  }
  const std::size_t n = samples.size();
  // Ring directions of every sample.
  std::vector<Vec3> ringDir((n) * (sides + 1));
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Matrix3d D = samples[i].orientation.toRotationMatrix();
    for (int j = 0; j <= sides; ++j) ringDir[i * (sides + 1) + j] = ca[j] * D.col(1) + sa[j] * D.col(2);
  }
  vertices->reserve((n - 1) * sides * 6);
  if (normals) normals->reserve((n - 1) * sides * 6);
  auto put = [&](std::size_t i, int j) {
    const Vec3& d = ringDir[i * (sides + 1) + j];
    vertices->push_back(samples[i].position + radius * d);
    if (normals) normals->push_back(d);
  };
  for (std::size_t i = 0; i + 1 < n; ++i) {
    for (int j = 0; j < sides; ++j) {
      // Quad (i,j) (i,j+1) (i+1,j+1) (i+1,j): counter-clockwise seen from outside for a right-handed (t, y, z) frame.
      put(i, j);
      put(i, j + 1);
      put(i + 1, j + 1);
      put(i, j);
      put(i + 1, j + 1);
      put(i + 1, j);
    }
  }
}

}  // namespace helix_rod
