// Test helpers: a glTF read back with tinygltf and posed from its own animation data at one keyframe, for
// comparing with bvhtok's forward kinematics (independent of interchange/'s writer code).
#pragma once

#include <tiny_gltf.h>

#include <Eigen/Geometry>
#include <map>
#include <string>
#include <vector>

namespace bvhtok::test {

/// The model in `bytes` (GLB or glTF JSON); fails the test when tinygltf refuses it.
tinygltf::Model parse_gltf(const std::string& bytes, bool binary);

/// The values of accessor `index` (tightly packed FLOAT, or normalized SHORT decoded as glTF says), in order.
std::vector<float> accessor_floats(const tinygltf::Model& model, int index);

/// World position (scene units) of every named node at keyframe `key` of animation 0: each node's
/// translation and rotation taken from that animation's channels at that key where it has one, else
/// from the node; -1 for the nodes' own (rest) transforms.
std::map<std::string, Eigen::Vector3d> world_positions_at_key(const tinygltf::Model& model, int key);

}  // namespace bvhtok::test
