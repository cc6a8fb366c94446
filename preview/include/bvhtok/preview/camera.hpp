// The camera of the stick-figure renderer: an orthographic view of the clip from a yaw and a pitch,
// framed automatically on the bounding box of every joint over every frame. World coordinates are
// BVH's: Y up, file units (centimetres for GENEA); the character usually faces +Z.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string_view>
#include <vector>

namespace bvhtok::preview {

/// A named view direction.
enum class View {
  Front,  ///< from +Z towards -Z (yaw 0, pitch 0): the character's left is on the image's right
  Side,   ///< from +X towards -X (yaw 90, pitch 0)
  Top,    ///< from above (yaw 0, pitch 90): the character's front (+Z) at the bottom of the image
};

/// "front", "side" or "top"; nullopt otherwise.
std::optional<View> parse_view(std::string_view name);

/// Where the camera looks from, in degrees: yaw about +Y (0: from +Z, 90: from +X), pitch above the
/// horizontal (90: straight down).
struct ViewAngles {
  double yaw_degrees = 0;
  double pitch_degrees = 0;
};

/// The angles of a named view.
ViewAngles view_angles(View view);

/// An orthographic camera mapping world points (file units) to pixels of a width x height area.
struct Camera {
  Eigen::Matrix4d view_projection = Eigen::Matrix4d::Identity();  ///< world -> normalised device coordinates
  int width = 0;                 ///< pixels of the drawing area
  int height = 0;                ///< pixels of the drawing area
  double pixels_per_unit = 1;    ///< scale: pixels per file unit (the same along both image axes)

  /// The pixel (x right, y down; pixel centres at .5) of a world point.
  Eigen::Vector2d project(const Eigen::Vector3d& world) const;
};

/// A camera looking from `angles` whose orthographic box holds every point of `points` (world
/// coordinates, file units) with `margin` (a fraction of the larger extent, 0.08 = 8 %) on every
/// side, keeping the aspect ratio (one scale for both axes) and centred in width x height pixels.
/// An empty `points` frames the unit cube.
Camera frame_points(const std::vector<Eigen::Vector3d>& points, ViewAngles angles, int width, int height,
                    double margin = 0.08);

}  // namespace bvhtok::preview
