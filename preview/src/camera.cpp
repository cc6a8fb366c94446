#include "bvhtok/preview/camera.hpp"

#include <algorithm>
#include <cmath>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>
#include <limits>

namespace bvhtok::preview {

std::optional<View> parse_view(std::string_view name) {
  if (name == "front") return View::Front;
  if (name == "side") return View::Side;
  if (name == "top") return View::Top;
  return std::nullopt;
}

ViewAngles view_angles(View view) {
  switch (view) {
    case View::Side: return {90, 0};
    case View::Top: return {0, 90};
    case View::Front: break;
  }
  return {0, 0};
}

Eigen::Vector2d Camera::project(const Eigen::Vector3d& world) const {
  const Eigen::Vector4d ndc = view_projection * Eigen::Vector4d(world.x(), world.y(), world.z(), 1.0);
  return {(ndc.x() + 1.0) * 0.5 * width, (1.0 - ndc.y()) * 0.5 * height};
}

Camera frame_points(const std::vector<Eigen::Vector3d>& points, ViewAngles angles, int width, int height,
                    double margin) {
  const double yaw = angles.yaw_degrees * M_PI / 180.0;
  const double pitch = angles.pitch_degrees * M_PI / 180.0;
  // From the target towards the eye, and the image's up: both orthogonal for every pitch.
  const glm::dvec3 towards_eye(std::sin(yaw) * std::cos(pitch), std::sin(pitch), std::cos(yaw) * std::cos(pitch));
  const glm::dvec3 up(-std::sin(yaw) * std::sin(pitch), std::cos(pitch), -std::cos(yaw) * std::sin(pitch));
  const glm::dmat4 view = glm::lookAt(towards_eye, glm::dvec3(0.0), up);

  double lo[3] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
                  std::numeric_limits<double>::infinity()};
  double hi[3] = {-lo[0], -lo[1], -lo[2]};
  for (const Eigen::Vector3d& p : points) {
    const glm::dvec4 v = view * glm::dvec4(p.x(), p.y(), p.z(), 1.0);
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], v[k]);
      hi[k] = std::max(hi[k], v[k]);
    }
  }
  if (points.empty())
    for (int k = 0; k < 3; ++k) lo[k] = -1, hi[k] = 1;
  const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], 1e-6});
  const double pad = margin * extent;
  double half_w = (hi[0] - lo[0]) * 0.5 + pad, half_h = (hi[1] - lo[1]) * 0.5 + pad;
  const double aspect = static_cast<double>(std::max(width, 1)) / std::max(height, 1);
  if (half_w / half_h < aspect) half_w = half_h * aspect;
  else half_h = half_w / aspect;
  const double cx = (lo[0] + hi[0]) * 0.5, cy = (lo[1] + hi[1]) * 0.5;
  // The view looks down -z: the points lie between z = -hi[2] and -lo[2] in front of the eye.
  const double near_z = -hi[2] - 1.0, far_z = -lo[2] + 1.0;
  const glm::dmat4 projection = glm::ortho(cx - half_w, cx + half_w, cy - half_h, cy + half_h, near_z, far_z);
  const glm::dmat4 vp = projection * view;

  Camera camera;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) camera.view_projection(r, c) = vp[c][r];  // glm is column-major: vp[column][row]
  camera.width = width;
  camera.height = height;
  camera.pixels_per_unit = width / (2.0 * half_w);
  return camera;
}

}  // namespace bvhtok::preview
