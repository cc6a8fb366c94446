#include "bvhtok/motion/features.hpp"

#include "bvhtok/motion/npy.hpp"
#include "bvhtok/skeleton/pose.hpp"

namespace bvhtok {
inline namespace motion {

namespace {
std::vector<int> joint_nodes(const Skeleton& skeleton) {
  std::vector<int> out;
  for (int n = 0; n < skeleton.size(); ++n)
    if (!skeleton.node(n).end_site) out.push_back(n);
  return out;
}
}  // namespace

Features features_from_bvh(const Bvh& bvh, bool root_positions) {
  const std::vector<int> joints = joint_nodes(bvh.skeleton);
  Features out;
  out.frames = bvh.frames;
  out.joints = static_cast<int>(joints.size());
  for (int n : joints) out.joint_names.push_back(bvh.skeleton.node(n).name);
  out.rotations_6d.resize(static_cast<std::size_t>(out.frames) * out.joints * 6);
  if (root_positions) out.root_positions.resize(static_cast<std::size_t>(out.frames) * 3);
  std::vector<Eigen::Quaterniond> q(static_cast<std::size_t>(bvh.skeleton.size()));
  std::vector<Eigen::Vector3d> t(q.size());
  float* dst = out.rotations_6d.data();
  for (int f = 0; f < bvh.frames; ++f) {
    local_pose_from_row(bvh.skeleton, bvh.frame(f), q.data(), t.data());
    for (int n : joints) {
      const Vector6d v = sixd_from_matrix(q[static_cast<std::size_t>(n)].toRotationMatrix());
      for (int k = 0; k < 6; ++k) *dst++ = static_cast<float>(v[k]);
    }
    if (root_positions)
      for (int k = 0; k < 3; ++k) out.root_positions[static_cast<std::size_t>(f) * 3 + k] = static_cast<float>(t[0][k]);
  }
  return out;
}

Expected<Bvh> bvh_from_features(const Skeleton& skeleton, const Features& features, double frame_time) {
  const std::vector<int> joints = joint_nodes(skeleton);
  if (static_cast<int>(joints.size()) != features.joints)
    return general_error("the features have " + std::to_string(features.joints) + " joints but the skeleton has " +
                               std::to_string(joints.size()));
  if (features.rotations_6d.size() != static_cast<std::size_t>(features.frames) * features.joints * 6)
    return general_error("feature array size does not match frames x joints x 6");
  if (!features.root_positions.empty() && features.root_positions.size() != static_cast<std::size_t>(features.frames) * 3)
    return general_error("root position array size does not match frames x 3");
  if (!(frame_time > 0)) return general_error("frame time must be greater than 0");
  LocalPoses poses(features.frames, skeleton.size());
  const float* src = features.rotations_6d.data();
  for (int f = 0; f < features.frames; ++f) {
    for (int n = 0; n < skeleton.size(); ++n) {
      poses.translations[poses.at(f, n)] = skeleton.node(n).offset;
      poses.rotations[poses.at(f, n)] = Eigen::Quaterniond::Identity();  // End Sites; joints are set below
    }
    for (int n : joints) {
      Vector6d v;
      for (int k = 0; k < 6; ++k) v[k] = *src++;
      poses.rotations[poses.at(f, n)] = Eigen::Quaterniond(matrix_from_sixd(v));
    }
    if (!features.root_positions.empty())
      for (int k = 0; k < 3; ++k)
        poses.translations[poses.at(f, 0)][k] = features.root_positions[static_cast<std::size_t>(f) * 3 + k];
  }
  Bvh out;
  out.skeleton = skeleton;
  out.frames = features.frames;
  out.set_frame_time(frame_time);
  out.values = channels_from_local_poses(skeleton, poses);
  return out;
}

std::string root_positions_path(const std::string& path) {
  const std::string stem = path.size() > 4 && path.compare(path.size() - 4, 4, ".npy") == 0 ? path.substr(0, path.size() - 4) : path;
  return stem + ".root.npy";
}

Status write_features(const std::string& path, const Features& features) {
  const std::vector<std::size_t> shape = {static_cast<std::size_t>(features.frames),
                                          static_cast<std::size_t>(features.joints), 6};
  if (Status s = write_npy(path, shape, features.rotations_6d.data()); !s) return s;
  if (features.root_positions.empty()) return {};
  return write_npy(root_positions_path(path), {static_cast<std::size_t>(features.frames), 3},
                   features.root_positions.data());
}

}  // namespace motion
}  // namespace bvhtok
