/**
 * @file util.h
 * @brief Small helpers shared by the follower, the node and (later) the rest of the core: pi, a number and a
 *        vector as text, the seconds since a time point. ROS-free.
 *
 * Include it from source files only: core files that still define their own kPi or num() in an anonymous
 * namespace would see two of each.
 */
#pragma once

#include <chrono>
#include <string>

#include "helix_rod/equilibria/helix.h"

namespace helix_rod::core {

constexpr double kPi = 3.14159265358979323846;

/// @p v with 6 significant digits (as printf's %g).
std::string num(double v);

/// "(x, y, z)", each with num().
std::string vecText(const Vec3& v);

/// "position (x, y, z) m, orientation (x, y, z, w) = (...)".
std::string poseText(const Pose& p);

/// Wall time since @p t0 [s] (steady clock).
double secondsSince(std::chrono::steady_clock::time_point t0);

}  // namespace helix_rod::core
