#include "bvhtok/motion/root.hpp"

#include <cmath>

#include "bvhtok/skeleton/rotation.hpp"

namespace bvhtok {
inline namespace motion {

namespace {
double wrap_angle(double a) { return std::remainder(a, 2 * kPi); }
Eigen::Quaterniond yaw_rotation(double yaw) { return axis_rotation_quaternion(1, yaw); }
}  // namespace

std::optional<RootMode> parse_root_mode(std::string_view name) {
  if (name == "keep") return RootMode::Keep;
  if (name == "fix") return RootMode::Fix;
  if (name == "velocity") return RootMode::Velocity;
  return std::nullopt;
}

std::string_view root_mode_name(RootMode mode) {
  switch (mode) {
    case RootMode::Keep: return "keep";
    case RootMode::Fix: return "fix";
    case RootMode::Velocity: return "velocity";
  }
  return "?";
}

int root_feature_count(RootMode mode) { return mode == RootMode::Velocity ? 4 : 0; }

void apply_root_mode(PoseSubset& subset, const LocalPoses& source, RootMode mode) {
  if (mode != RootMode::Fix || subset.poses.frames == 0 || subset.source_of.empty()) return;
  const int root = subset.source_of[0];
  const Eigen::Vector3d held = source.translations[source.at(0, root)];
  for (int f = 0; f < subset.poses.frames; ++f) {
    subset.poses.rotations[subset.poses.at(f, 0)] = source.rotations[source.at(f, root)];
    subset.poses.translations[subset.poses.at(f, 0)] = held;
  }
}

double heading_of(const Eigen::Quaterniond& rotation) {
  const Eigen::Vector3d forward = rotation * Eigen::Vector3d::UnitZ();
  if (std::hypot(forward.x(), forward.z()) < 1e-9) return 0.0;  // facing straight up or down
  return std::atan2(forward.x(), forward.z());
}

std::vector<float> extract_root_velocity(LocalPoses& poses, double fps) {
  std::vector<float> out(static_cast<std::size_t>(poses.frames) * 4, 0.0f);
  double previous_yaw = 0;
  Eigen::Vector3d previous_position = Eigen::Vector3d::Zero();
  for (int f = 0; f < poses.frames; ++f) {
    Eigen::Quaterniond& rotation = poses.rotations[poses.at(f, 0)];
    const Eigen::Vector3d position = poses.translations[poses.at(f, 0)];
    const double yaw = heading_of(rotation);
    float* row = &out[static_cast<std::size_t>(f) * 4];
    if (f > 0) {
      const Eigen::Vector3d local = yaw_rotation(yaw).conjugate() * ((position - previous_position) * fps);
      row[0] = static_cast<float>(local.x());
      row[1] = static_cast<float>(local.z());
      row[3] = static_cast<float>(wrap_angle(yaw - previous_yaw) * fps);
    }
    row[2] = static_cast<float>(position.y());
    rotation = yaw_rotation(yaw).conjugate() * rotation;
    previous_yaw = yaw;
    previous_position = position;
  }
  return out;
}

void integrate_root_velocity(LocalPoses& poses, const float* trajectory, double fps) {
  double yaw = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  for (int f = 0; f < poses.frames; ++f) {
    const float* row = trajectory + static_cast<std::size_t>(f) * 4;
    if (f > 0) {
      yaw += row[3] / fps;
      position += yaw_rotation(yaw) * (Eigen::Vector3d(row[0], 0, row[1]) / fps);
    }
    position.y() = row[2];
    poses.rotations[poses.at(f, 0)] = yaw_rotation(yaw) * poses.rotations[poses.at(f, 0)];
    poses.translations[poses.at(f, 0)] = position;
  }
}

}  // namespace motion
}  // namespace bvhtok
