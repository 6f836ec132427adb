/**
 * @file centerline.h
 * @brief Centerline samples and the tube mesh swept along them (ROS-free, Eigen only).
 */
#pragma once

#include <cstddef>
#include <vector>

#include "helix_rod/equilibria/helix.h"

namespace helix_rod::core {

/// One centerline sample: arc length, position, orientation (x = tangent, y = principal normal, z = binormal).
struct CenterlineSample {
  double s = 0.0;
  Vec3 position = Vec3::Zero();
  Quat orientation = Quat::Identity();
};

/**
 * @brief @p n >= 2 samples uniform in arc length from the base (s = 0, at the origin) to the tip (s = L).
 * @p out is resized; its storage is reused between calls.
 */
void sampleCenterline(const HelixBranch& b, std::size_t n, std::vector<CenterlineSample>* out);

/// Convenience overload returning a new vector.
std::vector<CenterlineSample> sampleCenterline(const HelixBranch& b, std::size_t n);

/**
 * @brief Samples needed so that the chord deviation (sagitta) of each segment is at most @p tolerance [m],
 * clamped to [min_samples, max_samples]. A straight rod needs 2.
 */
std::size_t adaptiveSampleCount(const HelixBranch& b, double tolerance, std::size_t min_samples,
                                std::size_t max_samples);

/// The same rule for any curve of length @p length [m] whose curvature is at most @p max_curvature [1/m].
std::size_t adaptiveSampleCount(double max_curvature, double length, double tolerance, std::size_t min_samples,
                                std::size_t max_samples);

/**
 * @brief A tube of radius @p radius with @p sides sides swept along @p samples, as a triangle list
 * (3 vertices per triangle, counter-clockwise seen from outside), with per-vertex outward normals:
 * (samples - 1) * sides * 6 vertices, plus 2 * sides * 3 with @p caps.
 * The first ring uses the first sample's y/z axes; each further ring is the previous one carried along by the
 * smallest rotation that takes the previous tangent to the next (parallel transport), so the mesh does not
 * shear where the samples' own frames spin about the tangent (a material frame's twist).
 * With @p caps the two ends are closed by a fan of triangles from the end point to its ring (normal -tangent at
 * the base, +tangent at the tip), sharing the ring's vertices exactly: the mesh is watertight (every edge is
 * shared by two triangles, in opposite directions).
 */
void buildTube(const std::vector<CenterlineSample>& samples, double radius, int sides, std::vector<Vec3>* vertices,
               std::vector<Vec3>* normals = nullptr, bool caps = false);

/// Number of vertices buildTube makes for @p samples samples (>= 2) and @p sides sides.
inline std::size_t tubeVertexCount(std::size_t samples, int sides, bool caps) {
  return samples < 2 || sides < 3 ? 0
                                  : ((samples - 1) * 6 + (caps ? 6 : 0)) * static_cast<std::size_t>(sides);
}

}  // namespace helix_rod::core
