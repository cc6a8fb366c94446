// Characters from glTF files (a user's avatar: Mixamo, Ready Player Me, VRM exported as .glb): the skin's
// joints read as a BVH skeleton for retargeting, and a retargeted clip written back into a copy of the
// character file as a new animation, so the character's own mesh and materials play it. Specified in
// data-spec/gltf.md.
#pragma once

#include <string>
#include <vector>

#include "bvhtok/base/error.hpp"
#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok {
inline namespace interchange {

/// A glTF character's skeleton.
struct GltfCharacter {
  /// The skin's joints as a BVH skeleton with one frame, the pose of the file's node transforms (what a viewer
  /// shows without animation): the ROOT with `Xposition Yposition Zposition Zrotation Xrotation Yrotation`,
  /// every other joint `Zrotation Xrotation Yrotation`, OFFSETs from the world positions of the joints in
  /// scene units (metres, Y up), End Sites added past the leaf joints. Frame time 1/30 s.
  Bvh rest;
  /// The glTF node of every skeleton node (End Sites: -1).
  std::vector<int> nodes;
  std::string skin;   ///< the skin's name (or "skin <index>")
  std::vector<std::string> notes;  ///< e.g. renamed joints, a non-uniform scale above the skeleton
};

/// The skeleton of the largest skin (most joints) of the .glb or .gltf file at `path` (a .gltf's external
/// buffers are read from beside it). Joint names are kept, made unique and BVH-safe (whitespace to '_', an
/// empty name to "joint<N>"); a joint's parent is its nearest ancestor node among the skin's joints.
/// Errors: not glTF, no skin, a node hierarchy that is not a forest, more than kMaxJoints joints.
Expected<GltfCharacter> read_gltf_character(const std::string& path);

/// Writes to `output` (.glb or .gltf) the character file at `character_path` with `clip` added as its first
/// animation, named `animation_name`, its other animations kept after it. `clip` must be on
/// `character.rest`'s skeleton (as `retarget` onto it produces): every joint gets a rotation channel, the
/// ROOT a translation channel as well; other nodes are untouched. Atomic (a temporary, then rename).
Status write_gltf_onto_character(const std::string& output, const std::string& character_path, const GltfCharacter& character,
                                 const Bvh& clip, const std::string& animation_name);

}  // namespace interchange
}  // namespace bvhtok
