// Characters from FBX and Collada files (a Mixamo character is the common case), read through assimp's
// importer as a skeleton for retargeting. Specified in data-spec/gltf.md ("Characters from FBX and
// Collada"). bvhtok writes neither format: assimp 5.2's exporters were checked and found not faithful.
#pragma once

#include <string>
#include <vector>

#include "bvhtok/base/error.hpp"
#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok {
inline namespace interchange {

/// True for a path ending in .fbx or .dae (any case).
bool is_assimp_character_path(const std::string& path);

/// The skeleton of the FBX or Collada character at `path` as the 1-frame BVH skeleton of read_gltf_character
/// (the same rules; file units: centimetres for Mixamo). The joints are the bones of the file's skinned meshes
/// and every node below the topmost bones that holds no mesh (leaf bones such as Mixamo's HeadTop_End); a joint's
/// parent is its nearest joint ancestor. Renamed joints are added to `notes` when given. Errors: assimp cannot
/// read it, no skinned mesh, more than 10000 joints, a joint transform that is not finite or not invertible.
Expected<Bvh> read_assimp_character(const std::string& path, std::vector<std::string>* notes = nullptr);

}  // namespace interchange
}  // namespace bvhtok
