// Private to interchange/: a character file's joints (world rest transforms, any file order) turned into
// the 1-frame BVH skeleton that retarget takes as its target (data-spec/gltf.md, "Characters from glTF";
// the FBX/Collada reader follows the same rules).
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok {
inline namespace interchange {
namespace character_internal {

/// One joint as the file has it.
struct RestJoint {
  std::string name;       ///< as in the file (may be empty, repeated or hold whitespace)
  int parent = -1;        ///< index of the parent joint in the same list, -1 for a root
  Eigen::Affine3d world;  ///< world rest transform, file units (scale allowed; it is taken out of rotations)
};

struct RestSkeleton {
  Bvh rest;                          ///< 1 frame; root `X/Y/Zposition Zrotation Xrotation Yrotation`, others ZXY rotations
  std::vector<int> joint_of_node;    ///< per skeleton node, its index in the input list (-1: an End Site added)
  std::vector<std::string> notes;    ///< renamed joints
};

/// The skeleton of `joints` (whose parent links must form a forest): depth first from each root in list
/// order; OFFSETs R_parent^T (p - p_parent) from the world positions; the one frame holds each root's world
/// position and every joint's local rotation (Euler ZXY, degrees); leaf joints get an End Site a quarter of
/// the bone into them further on (a lone root: 0.1 up); names made unique and BVH-safe (whitespace and
/// braces to '_', empty to "joint<N>", repeats "<name>_2", ...). Frame time 1/30 s.
RestSkeleton rest_skeleton(const std::vector<RestJoint>& joints);

}  // namespace character_internal
}  // namespace interchange
}  // namespace bvhtok
