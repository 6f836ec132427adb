/**
 * @file scene.h
 * @brief What to draw for a branch: how many centerline samples, how many tube sides, tube or cylinder.
 *
 * ROS-free. Works on any DrawableShape (drawable.h). Leaves out what the shape does not need: a nearly straight
 * rod is one cylinder, a gentle curve gets few samples, a tight coil enough for the chord tolerance, and a huge
 * coil stays within a vertex budget.
 *
 * Level of detail (lod_pixels > 0): the tube is drawn for a view in which the whole rod spans lod_pixels on
 * screen. Its radius there is r_px = lod_pixels r / (extent + 2 r) (extent: the centerline's bounding-box
 * diagonal); the tube gets the fewest sides m (at most tube_sides) whose polygon stays within
 * kSilhouettePixels of the circle, r_px (1 - cos(pi/m)) <= kSilhouettePixels, and below kLinePixels it is a
 * line (a LINE_STRIP of the rod's width: rviz draws it as a camera-facing band, which is what a tube that thin
 * looks like). A closer view of a thin rod then shows its facets: raise lod_pixels, or 0 for tube_sides always.
 */
#pragma once

#include <cstddef>
#include <string>

#include "helix_rod/equilibria/helix.h"
#include "helix_rod/geometry/drawable.h"

namespace helix_rod::core {

struct SceneOptions {
  bool adaptive = true;            ///< sample count from the chord tolerance (else fixed_samples)
  std::size_t fixed_samples = 100; ///< samples when !adaptive
  double chord_tolerance = 5e-5;   ///< [m] largest allowed deviation of a chord from the arc (sagitta)
  std::size_t min_samples = 8;     ///< adaptive lower bound
  std::size_t max_samples = 5000;  ///< adaptive upper bound
  int tube_sides = 16;             ///< sides of the tube cross-section
  std::size_t max_vertices = 300000;  ///< tube vertex budget (3 per triangle)
  bool caps = true;                ///< close the tube's ends (buildTube caps)
  double radius = 0.0;             ///< [m] tube radius, for the level of detail
  double lod_pixels = 0.0;         ///< on-screen size of the whole rod assumed by the level of detail; 0: off
};

constexpr double kSilhouettePixels = 0.25;  ///< largest silhouette error of the tube's polygon [px]
constexpr double kLinePixels = 1.0;         ///< below this on-screen radius the tube is drawn as a line [px]

struct ScenePlan {
  std::size_t samples = 2;  ///< centerline samples
  int sides = 16;           ///< tube sides
  bool cylinder = false;    ///< draw one cylinder from base to tip instead of a tube
  bool lines = false;       ///< level of detail: draw a line of the rod's width through the samples
  bool caps = true;         ///< the tube's ends are closed
  double radius_pixels = 0.0;  ///< the tube's radius on screen assumed by the level of detail (0: off)
  std::string warning;      ///< non-empty when something was simplified to stay in budget (says what)
  /// Tube vertices (0 for a cylinder or a line).
  std::size_t vertices() const { return cylinder || lines ? 0 : tubeVertexCount(samples, sides, caps); }
};

/// Largest distance of the centerline from the straight segment base-tip, bounded from above cheaply:
/// min(2 R, kappa L^2 / 8) (0 for a straight rod).
double straightnessDeviation(const HelixBranch& b);

/// The plan for drawing @p shape with the given options.
ScenePlan planScene(const DrawableShape& shape, const SceneOptions& opt);

/// The plan for drawing the helix branch @p b (planScene(HelixShape(b), opt)).
ScenePlan planScene(const HelixBranch& b, const SceneOptions& opt);

/// The centerline's bounding-box diagonal [m], from 33 samples.
double shapeExtent(const DrawableShape& shape);

/// Applies the level of detail (see the file comment) to @p plan: fewer sides, or a line.
void levelOfDetail(const DrawableShape& shape, const SceneOptions& opt, ScenePlan* plan);

/// Samples of the centerline as a Path (and where a sampled configuration's self-contact and tension are checked):
/// opt.fixed_samples without adaptive sampling, else the plan's, but never the cylinder's 2 (at least min_samples).
std::size_t pathSamples(const DrawableShape& shape, const SceneOptions& opt);

}  // namespace helix_rod::core
