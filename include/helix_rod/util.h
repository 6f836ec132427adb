/**
 * @file util.h
 * @brief Small helpers shared by the whole core, the node, the tests and the benchmarks: pi, a number and a vector
 *        as text, the seconds since a time point. Their one home: nothing else defines its own. ROS-free.
 */
#pragma once

#include <chrono>
#include <string>

#include "helix_rod/equilibria/helix.h"

namespace helix_rod::core {

constexpr double kPi = 3.14159265358979323846;

/// @p v with @p digits significant digits (as printf's %.<digits>g; %g by default).
std::string num(double v, int digits = 6);

/// "(x, y, z)", each with num().
std::string vecText(const Vec3& v);

/// "position (x, y, z) m, orientation (x, y, z, w) = (...)".
std::string poseText(const Pose& p);

/// Wall time since @p t0 [s] (steady clock).
double secondsSince(std::chrono::steady_clock::time_point t0);

}  // namespace helix_rod::core
