// Forward kinematics: world (model-space) rotation and position of every joint and End Site.
//
// Computes, in node order (parents before children):
//   world_rotation[n] = world_rotation[parent] * local_rotation[n]
//   world_position[n] = world_position[parent] + world_rotation[parent] * local_translation[n]
// and for a ROOT the local transform itself. Positions are in file units. The parents array is
// Skeleton::parents(); a parent index must be smaller than its child's (Skeleton guarantees it).
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "bvhtok/skeleton/pose.hpp"

namespace bvhtok {
inline namespace skeleton {

/// frames x nodes world transforms, frame-major, same indexing as LocalPoses.
struct WorldPoses {
  int frames = 0;
  int nodes = 0;
  LargeVector<Eigen::Quaterniond> rotations;
  LargeVector<Eigen::Vector3d> positions;
  std::size_t at(int frame, int node) const { return static_cast<std::size_t>(frame) * nodes + node; }
};

/// World transforms of one frame: `local_*` and `world_*` point at `parents.size()` entries.
void forward_kinematics_frame(const std::vector<int>& parents, const Eigen::Quaterniond* local_rotations,
                              const Eigen::Vector3d* local_translations, Eigen::Quaterniond* world_rotations,
                              Eigen::Vector3d* world_positions);

/// World transforms of every frame of `poses`.
WorldPoses forward_kinematics(const std::vector<int>& parents, const LocalPoses& poses);
/// The same into `world`, reusing its storage when it is large enough (for repeated calls).
void forward_kinematics(const std::vector<int>& parents, const LocalPoses& poses, WorldPoses& world);

/// Shortcut: world transforms of every frame of a BVH clip (converted frame by frame, no full
/// LocalPoses is built).
WorldPoses forward_kinematics(const Bvh& bvh);

}  // namespace skeleton
}  // namespace bvhtok
