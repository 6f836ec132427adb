/**
 * @file shape_change.h
 * @brief How far a rod's shape moved between two equilibria of one rod [m]: what `change_tolerance` compares (a
 *        load whose shape moves less republishes nothing). ROS-free.
 */
#pragma once

#include "helix_rod/equilibria/clamped.h"
#include "helix_rod/equilibria/helix.h"

namespace helix_rod::core {

/// Two helix branches: the largest of the tip displacement, the radius change, the tip tangent's turn times L
/// and the axis point's displacement.
double shapeChange(const HelixBranch& a, const HelixBranch& b);

/// Two clamped equilibria: the largest displacement at eight points along the rod (s = L/8 ... L) and the tip
/// frame's tangent and d1 turns times L.
double shapeChange(const ClampedEquilibrium& a, const ClampedEquilibrium& b);

}  // namespace helix_rod::core
