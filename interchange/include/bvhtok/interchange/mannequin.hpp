// A mannequin for a skeleton: one spindle (an eight-sided double cone) along every bone, rigidly bound
// to the joint at the bone's start, so any skeleton has a body to watch in an engine or a viewer.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok {
inline namespace interchange {

/// A triangle mesh whose every vertex follows one joint (weight 1). Flat-shaded: each triangle has its
/// own three vertices, listed in order (no index buffer needed), counter-clockwise seen from outside.
struct RigidSkinnedMesh {
  std::vector<Eigen::Vector3f> positions;  ///< in the bind pose, scene units (metres)
  std::vector<Eigen::Vector3f> normals;    ///< unit, outward
  std::vector<std::uint16_t> joints;       ///< per vertex, the skeleton node it follows
};

/// The mannequin of `skeleton` posed at `bind_positions` (world position of every node, metres). A bone
/// runs from each node's parent to the node (End Sites included: fingertips, the top of the head);
/// bones shorter than 0.1 % of the skeleton's size are left out. A spindle's radius is 16 % of its
/// length, at least 0.4 % and at most 3 % of the skeleton's size (the largest distance between nodes).
/// Skeletons of more than 65535 nodes get no mesh (joint indices are 16-bit).
RigidSkinnedMesh build_mannequin(const Skeleton& skeleton, const std::vector<Eigen::Vector3d>& bind_positions);

}  // namespace interchange
}  // namespace bvhtok
