#include "bvhtok/interchange/character_file.hpp"

#include "bvhtok/interchange/assimp_character.hpp"
#include "bvhtok/interchange/gltf_character.hpp"
#include "bvhtok/interchange/gltf_export.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"

namespace bvhtok {
inline namespace interchange {

Expected<Bvh> read_character_skeleton(const std::string& path, std::vector<std::string>* notes) {
  if (is_assimp_character_path(path)) return read_assimp_character(path, notes);
  if (!is_gltf_path(path)) return read_bvh(path);
  Expected<GltfCharacter> character = read_gltf_character(path);
  if (!character) return character.error();
  if (notes) notes->insert(notes->end(), character->notes.begin(), character->notes.end());
  return std::move(character->rest);
}

}  // namespace interchange
}  // namespace bvhtok
