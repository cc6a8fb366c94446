// A character to retarget onto, from whichever file the user has: BVH, glTF, FBX or Collada.
#pragma once

#include <string>
#include <vector>

#include "bvhtok/base/error.hpp"
#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok {
inline namespace interchange {

/// The character at `path` as retarget's target, chosen by extension: .glb/.gltf (read_gltf_character's
/// `rest`, metres), .fbx/.dae (read_assimp_character, file units), anything else BVH (its first frame, or
/// its OFFSETs with 0 frames). Notes about renamed joints are added to `notes` when given.
Expected<Bvh> read_character_skeleton(const std::string& path, std::vector<std::string>* notes = nullptr);

}  // namespace interchange
}  // namespace bvhtok
