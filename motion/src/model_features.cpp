// The model's per-frame feature layout: 6D of every joint in file order, then the root features.
#include "bvhtok/motion/model_features.hpp"

#include <optional>

#include "bvhtok/skeleton/pose.hpp"
#include "bvhtok/skeleton/rotation.hpp"

namespace bvhtok {
inline namespace motion {

LargeVector<float> model_features(const PoseSubset& subset, RootMode mode, double fps, int& feature_size,
                                  std::vector<std::string>& joint_names) {
  std::optional<LocalPoses> heading_free;  // velocity mode changes the root's rotations: work on a copy
  std::vector<float> root;
  if (mode == RootMode::Velocity) {
    heading_free = subset.poses;
    root = extract_root_velocity(*heading_free, fps);
  }
  const LocalPoses& poses = heading_free ? *heading_free : subset.poses;
  std::vector<int> joints;
  for (int n = 0; n < subset.skeleton.size(); ++n)
    if (!subset.skeleton.node(n).end_site) {
      joints.push_back(n);
      joint_names.push_back(subset.skeleton.node(n).name);
    }
  const int extra = root_feature_count(mode);
  feature_size = static_cast<int>(joints.size()) * 6 + extra;
  LargeVector<float> out(static_cast<std::size_t>(poses.frames) * static_cast<std::size_t>(feature_size));
  float* dst = out.data();
  for (int f = 0; f < poses.frames; ++f) {
    for (int n : joints) {
      const Vector6d v = sixd_from_matrix(poses.rotations[poses.at(f, n)].toRotationMatrix());
      for (int k = 0; k < 6; ++k) *dst++ = static_cast<float>(v[k]);
    }
    for (int k = 0; k < extra; ++k) *dst++ = root[static_cast<std::size_t>(f) * 4 + static_cast<std::size_t>(k)];
  }
  return out;
}

Expected<Bvh> bvh_from_feature_matrix(const Skeleton& skeleton, const float* features, int frames, int feature_size,
                                      RootMode mode, double fps) {
  std::vector<int> joints;
  for (int n = 0; n < skeleton.size(); ++n)
    if (!skeleton.node(n).end_site) joints.push_back(n);
  const int extra = root_feature_count(mode);
  if (feature_size != static_cast<int>(joints.size()) * 6 + extra)
    return general_error(std::to_string(feature_size) + " features do not fit a skeleton of " +
                               std::to_string(joints.size()) + " joints (6 each, + " + std::to_string(extra) + ")");
  LocalPoses poses(frames, skeleton.size());
  std::vector<float> trajectory(static_cast<std::size_t>(frames) * 4, 0.0f);
  for (int f = 0; f < frames; ++f) {
    const float* row = features + static_cast<std::size_t>(f) * static_cast<std::size_t>(feature_size);
    for (int n = 0; n < skeleton.size(); ++n) {
      poses.rotations[poses.at(f, n)] = Eigen::Quaterniond::Identity();
      poses.translations[poses.at(f, n)] = skeleton.node(n).offset;
    }
    for (std::size_t j = 0; j < joints.size(); ++j) {
      Vector6d v;
      for (int k = 0; k < 6; ++k) v[k] = row[j * 6 + static_cast<std::size_t>(k)];
      poses.rotations[poses.at(f, joints[j])] = Eigen::Quaterniond(matrix_from_sixd(v));
    }
    for (int k = 0; k < extra; ++k) trajectory[static_cast<std::size_t>(f) * 4 + static_cast<std::size_t>(k)] = row[joints.size() * 6 + static_cast<std::size_t>(k)];
  }
  if (mode == RootMode::Velocity) integrate_root_velocity(poses, trajectory.data(), fps);
  Bvh out;
  out.skeleton = skeleton;
  out.frames = frames;
  out.set_frame_time(1.0 / fps);
  out.values = channels_from_local_poses(skeleton, poses);
  return out;
}

}  // namespace motion
}  // namespace bvhtok
