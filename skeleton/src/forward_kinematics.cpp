#include "bvhtok/skeleton/forward_kinematics.hpp"

namespace bvhtok {

void forward_kinematics_frame(const std::vector<int>& parents, const Eigen::Quaterniond* local_rotations,
                              const Eigen::Vector3d* local_translations, Eigen::Quaterniond* world_rotations,
                              Eigen::Vector3d* world_positions) {
  const int count = static_cast<int>(parents.size());
  for (int n = 0; n < count; ++n) {
    const int p = parents[static_cast<std::size_t>(n)];
    if (p < 0) {
      world_rotations[n] = local_rotations[n];
      world_positions[n] = local_translations[n];
    } else {
      world_rotations[n] = world_rotations[p] * local_rotations[n];
      world_positions[n] = world_positions[p] + world_rotations[p] * local_translations[n];
    }
  }
}

WorldPoses forward_kinematics(const std::vector<int>& parents, const LocalPoses& poses) {
  WorldPoses world;
  world.frames = poses.frames;
  world.nodes = poses.nodes;
  world.rotations.resize(poses.rotations.size());
  world.positions.resize(poses.translations.size());
  for (int f = 0; f < poses.frames; ++f) {
    const std::size_t i = poses.at(f, 0);
    forward_kinematics_frame(parents, &poses.rotations[i], &poses.translations[i], &world.rotations[i],
                             &world.positions[i]);
  }
  return world;
}

WorldPoses forward_kinematics(const Bvh& bvh) {
  return forward_kinematics(bvh.skeleton.parents(), local_poses_from_channels(bvh));
}

}  // namespace bvhtok
