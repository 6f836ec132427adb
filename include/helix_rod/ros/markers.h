/**
 * @file markers.h
 * @brief What ~markers shows: DELETEALL, the tube (one closed TRIANGLE_LIST, a LINE_STRIP for a rod thinner than a
 *        pixel, or one CYLINDER for a straight rod; scene.h plans which), the label, the ghosts of publish_branches.
 */
#pragma once

#include <std_msgs/Header.h>
#include <visualization_msgs/MarkerArray.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "helix_rod/RodConfiguration.h"
#include "helix_rod/follow/rod_follower.h"
#include "helix_rod/geometry/centerline.h"
#include "helix_rod/geometry/drawable.h"
#include "helix_rod/params/node_parameters.h"

namespace helix_rod {

/// Storage reused from one drawing to the next, and the last simplification said.
struct MarkerBuffers {
  std::vector<core::CenterlineSample> samples;
  std::vector<core::Vec3> vertices;
  std::string last_warning;
};

/**
 * @brief DELETEALL (the set of markers may shrink), the tube of @p shape (publish_tube; ns "tube", id 0) and the
 * label @p label above @p label_at (publish_labels; ns "label") into @p arr. A simplification made to stay within the
 * vertex budget is logged (as @p name) when it differs from the last one.
 */
void addRodMarkers(const core::DrawableShape& shape, const core::NodeParameters& p, const std_msgs::Header& h,
                   const std::string& label, const core::Vec3& label_at, const std::string& name,
                   MarkerBuffers* buffers, visualization_msgs::MarkerArray* arr);

/// The ghosts (ns "branches"): thin translucent tubes, 0.4 of the diameter, green stable, red unstable.
void addGhostMarkers(const std::vector<core::Ghost>& ghosts, const core::NodeParameters& p, const std_msgs::Header& h,
                     visualization_msgs::MarkerArray* arr);

/// The colours of ghosts and previews (translucent): green stable (within the limits), orange stable but outside a
/// limit (margin, strain, self-contact), red unstable or snapping.
enum class Tint : std::uint8_t { STABLE, LIMIT, UNSTABLE };
const std::vector<double>& tintColour(Tint t);

/// A shape drawn as a ghost, with its tint.
struct TintedShape {
  std::shared_ptr<const core::DrawableShape> shape;
  Tint tint = Tint::STABLE;
};

/// Ghost tubes (@p width [m] across, 0: 0.4 of the diameter; 8 sides; a line below a pixel) of @p shapes in
/// namespace @p ns, ids from 0.
void addTintedTubes(const std::vector<TintedShape>& shapes, const core::NodeParameters& p, const std_msgs::Header& h,
                    const std::string& ns, visualization_msgs::MarkerArray* arr, double width = 0.0);

/// The width of the previewed and planned rods: 0.4 of the diameter, at least 0.003 L (seen at the scale of L).
double previewGhostWidth(const core::NodeParameters& p);

/// A gripper path: one LINE_STRIP through @p points, @p width [m] wide, vertex i in the colour of @p tints[i]; and
/// one SPHERE_LIST (ns + "_marks", 4 widths across) at the points whose @p marked flag is set, in red.
void addTipPathMarkers(const std::vector<core::Vec3>& points, const std::vector<Tint>& tints,
                       const std::vector<bool>& marked, double width, const std_msgs::Header& h, const std::string& ns,
                       visualization_msgs::MarkerArray* arr);

/// The label's text: radius, turns and load (helix), the range of rho (general), |n| and |m(0)| (clamped).
std::string labelText(const RodConfiguration& c);

}  // namespace helix_rod
