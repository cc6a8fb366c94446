#include "bvhtok/skeleton/forward_kinematics.hpp"

namespace bvhtok {
inline namespace skeleton {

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

void forward_kinematics(const std::vector<int>& parents, const LocalPoses& poses, WorldPoses& world) {
  world.frames = poses.frames;
  world.nodes = poses.nodes;
  world.rotations.resize(poses.rotations.size());
  world.positions.resize(poses.translations.size());
  for (int f = 0; f < poses.frames; ++f) {
    const std::size_t i = poses.at(f, 0);
    forward_kinematics_frame(parents, &poses.rotations[i], &poses.translations[i], &world.rotations[i],
                             &world.positions[i]);
  }
}

WorldPoses forward_kinematics(const std::vector<int>& parents, const LocalPoses& poses) {
  WorldPoses world;
  forward_kinematics(parents, poses, world);
  return world;
}

WorldPoses forward_kinematics(const Bvh& bvh) {
  const std::vector<int> parents = bvh.skeleton.parents();
  const int nodes = bvh.skeleton.size();
  WorldPoses world;
  world.frames = bvh.frames;
  world.nodes = nodes;
  world.rotations.resize(static_cast<std::size_t>(bvh.frames) * nodes);
  world.positions.resize(world.rotations.size());
  std::vector<Eigen::Quaterniond> rotations(static_cast<std::size_t>(nodes));
  std::vector<Eigen::Vector3d> translations(rotations.size());
  for (int f = 0; f < bvh.frames; ++f) {
    local_pose_from_row(bvh.skeleton, bvh.frame(f), rotations.data(), translations.data());
    forward_kinematics_frame(parents, rotations.data(), translations.data(), &world.rotations[world.at(f, 0)],
                             &world.positions[world.at(f, 0)]);
  }
  return world;
}

}  // namespace skeleton
}  // namespace bvhtok
