/**
 * @file drawable.h
 * @brief What the scene needs of a rod's shape, whatever equilibrium it is (ROS-free, Eigen only).
 *
 * A DrawableShape is a centerline of length L with an orthonormal frame at every arc length s (x = tangent; y, z
 * the shape's own cross-section axes: the Frenet frame of a helix, the material frame of a general or clamped
 * configuration). Besides poses it tells the largest curvature (for chord-tolerance sampling) and a cheap bound
 * on how far it strays from the straight segment base-tip (a nearly straight rod is drawn as one cylinder).
 * Scene planning (scene.h), the tube mesh (centerline.h) and the node's drawing work on this interface only:
 *  - HelixShape: a helical branch (helix.h), sampled with one sincos per sample;
 *  - EllipticShape: the general configuration of the paper's constants (elliptic.h), evaluateAt at each s;
 *  - FunctionShape: any other equilibrium that can give its pose at any s and its largest curvature (e.g. the
 *    clamped rods of a boundary-value solve).
 */
#pragma once

#include <cstddef>
#include <functional>
#include <vector>

#include "helix_rod/equilibria/elliptic.h"
#include "helix_rod/equilibria/helix.h"
#include "helix_rod/geometry/centerline.h"

namespace helix_rod::core {

/// A rod shape that can be sampled and drawn (see the file comment).
class DrawableShape {
 public:
  virtual ~DrawableShape() = default;
  /// Arc length L [m] (> 0).
  virtual double length() const = 0;
  /// Largest curvature along the rod [1/m] (>= 0; an upper bound is fine).
  virtual double maxCurvature() const = 0;
  /// Pose at arc length @p s in [0, L]: position in the base frame, orientation x = tangent.
  virtual Pose poseAt(double s) const = 0;
  /**
   * @brief An upper bound on the largest distance of the centerline from the straight segment base-tip [m]
   * (0: straight). Default: kappa_max L^2 / 8 (a curve whose curvature is at most kappa deviates from its
   * chord by at most kappa s (L - s) / 2).
   */
  virtual double straightnessDeviation() const;
  /// Whether the rod is exactly straight (drawn as a cylinder whatever the tolerance).
  virtual bool straight() const { return !(maxCurvature() > 0.0); }
  /**
   * @brief @p n >= 2 samples uniform in arc length, s_0 = 0 and s_{n-1} = L exactly (fewer are raised to 2).
   * @p out is resized; its storage is reused. Default: poseAt at each s.
   */
  virtual void sample(std::size_t n, std::vector<CenterlineSample>* out) const;
  /// poseAt(0).
  Pose basePose() const { return poseAt(0.0); }
  /// poseAt(L).
  Pose tipPose() const { return poseAt(length()); }
};

/// A helical branch (a copy of it is kept).
class HelixShape final : public DrawableShape {
 public:
  explicit HelixShape(const HelixBranch& b) : b_(b) {}
  double length() const override { return b_.length; }
  double maxCurvature() const override;
  Pose poseAt(double s) const override;
  /// min(2 R, kappa L^2 / 8): the whole helix lies within R of its axis, and so does the chord.
  double straightnessDeviation() const override;
  bool straight() const override;
  void sample(std::size_t n, std::vector<CenterlineSample>* out) const override;  ///< sampleCenterline
  const HelixBranch& branch() const { return b_; }

 private:
  HelixBranch b_;
};

/// The general configuration of an ok EllipticCurve over [0, L] (elliptic frame = base frame; material frame).
class EllipticShape final : public DrawableShape {
 public:
  EllipticShape(const EllipticCurve& curve, double length);
  double length() const override { return length_; }
  double maxCurvature() const override { return kappa_max_; }
  Pose poseAt(double s) const override;
  const EllipticCurve& curve() const { return curve_; }

 private:
  EllipticCurve curve_;
  double length_;
  double kappa_max_;
};

/// Any shape given by its pose at every s and its largest curvature.
class FunctionShape final : public DrawableShape {
 public:
  /// @p pose_at must be defined on [0, @p length]; @p max_curvature [1/m] an upper bound of the curvature.
  FunctionShape(std::function<Pose(double)> pose_at, double length, double max_curvature)
      : pose_at_(std::move(pose_at)), length_(length), kappa_max_(max_curvature) {}
  double length() const override { return length_; }
  double maxCurvature() const override { return kappa_max_; }
  Pose poseAt(double s) const override { return pose_at_(s); }

 private:
  std::function<Pose(double)> pose_at_;
  double length_;
  double kappa_max_;
};

}  // namespace helix_rod::core
