// Private to video/: the perspective camera that keeps every given point in view.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "bvhtok/video/scene_renderer.hpp"

namespace bvhtok {
inline namespace video {
namespace video_internal {

/// A camera looking from yaw/pitch (degrees; yaw 0 from +Z, 90 from +X; pitch above the horizontal) at the box
/// around `points` (metres), as close as keeps every corner inside the width x height image with `margin` (a
/// fraction of each half-size) to spare, then `distance_scale` times further. Vertical field of view 30 degrees.
Camera3d frame_box(const std::vector<Eigen::Vector3d>& points, double yaw_degrees, double pitch_degrees, int width, int height,
                   double distance_scale = 1, double margin = 0.1);

}  // namespace video_internal
}  // namespace video
}  // namespace bvhtok
