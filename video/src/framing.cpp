#include "framing.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace bvhtok {
inline namespace video {
namespace video_internal {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kVerticalFovDegrees = 30;

Eigen::Matrix4d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up) {
  const Eigen::Vector3d f = (target - eye).normalized(), s = f.cross(up).normalized(), u = s.cross(f);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<1, 3>(0, 0) = s.transpose();
  m.block<1, 3>(1, 0) = u.transpose();
  m.block<1, 3>(2, 0) = -f.transpose();
  m(0, 3) = -s.dot(eye);
  m(1, 3) = -u.dot(eye);
  m(2, 3) = f.dot(eye);
  return m;
}

Eigen::Matrix4d perspective(double vertical_fov, double aspect, double near, double far) {
  const double t = 1.0 / std::tan(vertical_fov / 2);
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  m(0, 0) = t / aspect;
  m(1, 1) = t;
  m(2, 2) = (far + near) / (near - far);
  m(2, 3) = 2 * far * near / (near - far);
  m(3, 2) = -1;
  return m;
}

}  // namespace

Camera3d frame_box(const std::vector<Eigen::Vector3d>& points, double yaw_degrees, double pitch_degrees, int width, int height,
                   double distance_scale, double margin) {
  Eigen::Vector3d low(-0.5, 0, -0.5), high(0.5, 1.8, 0.5);
  if (!points.empty()) {
    low = high = points[0];
    for (const Eigen::Vector3d& p : points) {
      low = low.cwiseMin(p);
      high = high.cwiseMax(p);
    }
  }
  const Eigen::Vector3d centre = (low + high) / 2;
  const double yaw = yaw_degrees * kPi / 180, pitch = pitch_degrees * kPi / 180;
  const Eigen::Vector3d toward_camera(std::sin(yaw) * std::cos(pitch), std::sin(pitch), std::cos(yaw) * std::cos(pitch));
  const Eigen::Vector3d up_hint = std::abs(pitch_degrees) > 89 ? Eigen::Vector3d(0, 0, -1) : Eigen::Vector3d(0, 1, 0);
  const Eigen::Vector3d right = up_hint.cross(toward_camera).normalized(), up = toward_camera.cross(right);
  const double aspect = static_cast<double>(width) / height;
  const double tan_v = std::tan(kVerticalFovDegrees * kPi / 360) * (1 - margin), tan_h = tan_v * aspect;
  double distance = 0.5;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d c((corner & 1) ? high.x() : low.x(), (corner & 2) ? high.y() : low.y(), (corner & 4) ? high.z() : low.z());
    const Eigen::Vector3d d = c - centre;
    const double depth = d.dot(toward_camera);  // positive: nearer the camera
    distance = std::max({distance, depth + std::abs(d.dot(right)) / tan_h, depth + std::abs(d.dot(up)) / tan_v});
  }
  distance *= distance_scale;
  const Eigen::Vector3d eye = centre + distance * toward_camera;
  const double extent = (high - low).norm();
  Camera3d camera;
  camera.view_projection =
      (perspective(kVerticalFovDegrees * kPi / 180, aspect, std::max(0.01, distance - extent - 1), distance + extent + 10) *
       look_at(eye, centre, up_hint))
          .cast<float>();
  camera.eye = eye.cast<float>();
  return camera;
}

}  // namespace video_internal
}  // namespace video
}  // namespace bvhtok
