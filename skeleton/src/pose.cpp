#include "bvhtok/skeleton/pose.hpp"

#include <array>

namespace bvhtok {
inline namespace skeleton {

LocalPoses::LocalPoses(int frames_, int nodes_)
    : frames(frames_),
      nodes(nodes_),
      rotations(static_cast<std::size_t>(frames_) * nodes_),
      translations(static_cast<std::size_t>(frames_) * nodes_) {}

void local_pose_from_row(const Skeleton& skeleton, const double* row, Eigen::Quaterniond* rotations,
                         Eigen::Vector3d* translations) {
  for (int n = 0; n < skeleton.size(); ++n) {
    const Joint& joint = skeleton.node(n);
    Eigen::Vector3d t = joint.offset;
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    const double* values = row + joint.first_channel;
    for (std::size_t c = 0; c < joint.channels.size(); ++c) {
      const Channel channel = joint.channels[c];
      if (is_rotation(channel))
        q = q * axis_rotation_quaternion(axis_of(channel), degrees_to_radians(values[c]));
      else
        t[axis_of(channel)] = values[c];
    }
    rotations[n] = q;
    translations[n] = t;
  }
}

LocalPoses local_poses_from_channels(const Bvh& bvh) {
  LocalPoses poses(bvh.frames, bvh.skeleton.size());
  for (int f = 0; f < bvh.frames; ++f)
    local_pose_from_row(bvh.skeleton, bvh.frame(f), &poses.rotations[poses.at(f, 0)],
                        &poses.translations[poses.at(f, 0)]);
  return poses;
}

EulerOrder write_order(const Joint& joint) {
  int axes[3];
  int count = 0;
  bool used[3] = {false, false, false};
  for (Channel c : joint.channels)
    if (is_rotation(c)) {
      axes[count++] = axis_of(c);
      used[axis_of(c)] = true;
    }
  if (count == 0) return EulerOrder::ZXY;
  for (int axis = 0; axis < 3 && count < 3; ++axis)
    if (!used[axis]) axes[count++] = axis;
  return *euler_order_from_axes(axes[0], axes[1], axes[2]);
}

namespace {

// Where one joint's values go in a row, and how its rotation is written back.
struct ChannelLayout {
  EulerOrder order = EulerOrder::ZXY;
  std::array<int, 3> rotation_column{-1, -1, -1};  // by position in `order`; -1: no channel for that axis
  std::array<int, 3> position_column{-1, -1, -1};  // by axis
};

ChannelLayout layout_of(const Joint& joint) {
  ChannelLayout layout;
  layout.order = write_order(joint);
  const auto axes = euler_axes(layout.order);
  for (std::size_t c = 0; c < joint.channels.size(); ++c) {
    const int column = joint.first_channel + static_cast<int>(c);
    const int axis = axis_of(joint.channels[c]);
    if (!is_rotation(joint.channels[c])) {
      layout.position_column[static_cast<std::size_t>(axis)] = column;
      continue;
    }
    for (std::size_t k = 0; k < 3; ++k)
      if (axes[k] == axis) layout.rotation_column[k] = column;
  }
  return layout;
}

}  // namespace

LargeVector<double> channels_from_local_poses(const Skeleton& skeleton, const LocalPoses& poses,
                                              const double* first_row_hint) {
  const int channels = skeleton.channel_count();
  LargeVector<double> values(static_cast<std::size_t>(poses.frames) * channels);
  std::vector<int> joints;
  std::vector<ChannelLayout> layouts;
  std::vector<Eigen::Vector3d> near;  // previous frame's angles (radians, write-order positions)
  for (int n = 0; n < skeleton.size(); ++n) {
    if (skeleton.node(n).channels.empty()) continue;
    joints.push_back(n);
    layouts.push_back(layout_of(skeleton.node(n)));
    Eigen::Vector3d hint = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k)
      if (first_row_hint && layouts.back().rotation_column[static_cast<std::size_t>(k)] >= 0)
        hint[k] = degrees_to_radians(first_row_hint[layouts.back().rotation_column[static_cast<std::size_t>(k)]]);
    near.push_back(hint);
  }
  for (int f = 0; f < poses.frames; ++f) {
    double* row = values.data() + static_cast<std::size_t>(f) * channels;
    for (std::size_t j = 0; j < joints.size(); ++j) {
      const std::size_t i = poses.at(f, joints[j]);
      const ChannelLayout& layout = layouts[j];
      for (std::size_t axis = 0; axis < 3; ++axis)
        if (layout.position_column[axis] >= 0) row[layout.position_column[axis]] = poses.translations[i][static_cast<Eigen::Index>(axis)];
      near[j] = euler_from_matrix(poses.rotations[i].toRotationMatrix(), layout.order, near[j]);
      for (std::size_t k = 0; k < 3; ++k)
        if (layout.rotation_column[k] >= 0) row[layout.rotation_column[k]] = radians_to_degrees(near[j][static_cast<Eigen::Index>(k)]);
    }
  }
  return values;
}

}  // namespace skeleton
}  // namespace bvhtok
