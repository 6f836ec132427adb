/**
 * @file state.h
 * @brief The state of a rod at one arc length (position, material frame, internal force and moment): what the
 *        equilibria evaluate, the stability test consumes and the reference integrator (reference/cosserat.h)
 *        integrates. ROS-free: Eigen only.
 */
#pragma once

#include <Eigen/Core>

#include "helix_rod/equilibria/helix.h"

namespace helix_rod::core {

/// Rod state at one arc length: position, material frame (columns d1, d2, d3 = tangent), internal n and m.
struct CosseratState {
  Vec3 r = Vec3::Zero();
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  Vec3 n = Vec3::Zero();
  Vec3 m = Vec3::Zero();
};

}  // namespace helix_rod::core
