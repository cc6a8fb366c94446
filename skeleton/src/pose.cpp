#include "bvhtok/skeleton/pose.hpp"

namespace bvhtok {

LocalPoses::LocalPoses(int frames_, int nodes_)
    : frames(frames_),
      nodes(nodes_),
      rotations(static_cast<std::size_t>(frames_) * nodes_, Eigen::Quaterniond::Identity()),
      translations(static_cast<std::size_t>(frames_) * nodes_, Eigen::Vector3d::Zero()) {}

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

std::vector<double> channels_from_local_poses(const Skeleton& skeleton, const LocalPoses& poses,
                                              const double* first_row_hint) {
  const int channels = skeleton.channel_count();
  std::vector<double> values(static_cast<std::size_t>(poses.frames) * channels, 0.0);
  for (int n = 0; n < skeleton.size(); ++n) {
    const Joint& joint = skeleton.node(n);
    if (joint.channels.empty()) continue;
    const EulerOrder order = write_order(joint);
    const auto axes = euler_axes(order);
    // Where each axis of the write order lives in the row (-1: the joint has no channel for it).
    int column_of_axis[3] = {-1, -1, -1};
    int position_column[3] = {-1, -1, -1};
    for (std::size_t c = 0; c < joint.channels.size(); ++c) {
      const int column = joint.first_channel + static_cast<int>(c);
      (is_rotation(joint.channels[c]) ? column_of_axis : position_column)[axis_of(joint.channels[c])] = column;
    }
    Eigen::Vector3d near = Eigen::Vector3d::Zero();  // radians, in write-order positions
    if (first_row_hint)
      for (int k = 0; k < 3; ++k)
        if (column_of_axis[axes[k]] >= 0) near[k] = degrees_to_radians(first_row_hint[column_of_axis[axes[k]]]);
    for (int f = 0; f < poses.frames; ++f) {
      double* row = values.data() + static_cast<std::size_t>(f) * channels;
      const std::size_t i = poses.at(f, n);
      for (int axis = 0; axis < 3; ++axis)
        if (position_column[axis] >= 0) row[position_column[axis]] = poses.translations[i][axis];
      const Eigen::Vector3d angles = euler_from_matrix(poses.rotations[i].toRotationMatrix(), order, near);
      for (int k = 0; k < 3; ++k)
        if (column_of_axis[axes[k]] >= 0) row[column_of_axis[axes[k]]] = radians_to_degrees(angles[k]);
      near = angles;
    }
  }
  return values;
}

}  // namespace bvhtok
