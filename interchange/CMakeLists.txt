# bvhtok::interchange: glTF 2.0 export (skin, animation, the mannequin) and characters read from glTF
# files, through Debian's tinygltf (header-only, compiled once in src/tinygltf_implementation.cpp); FBX and
# Collada characters through assimp's importer.
# Depends on bvhtok::skeleton and bvhtok::base; never on torch.
find_path(BVHTOK_TINYGLTF_INCLUDE_DIR tiny_gltf.h REQUIRED)
find_package(assimp REQUIRED)  # Debian's libassimp-dev: FBX and Collada characters (import only)
bvhtok_module(interchange
  src/scene_units.cpp
  src/mannequin.cpp
  src/gltf_export.cpp
  src/gltf_character.cpp
  src/rest_skeleton.cpp
  src/assimp_character.cpp
  src/isolated_call.cpp
  src/character_file.cpp
  src/tinygltf_implementation.cpp
)
target_include_directories(bvhtok_interchange SYSTEM PRIVATE ${BVHTOK_TINYGLTF_INCLUDE_DIR})
# No image decoding or encoding: bvhtok writes and reads no textures.
target_compile_definitions(bvhtok_interchange PRIVATE TINYGLTF_NO_STB_IMAGE TINYGLTF_NO_STB_IMAGE_WRITE TINYGLTF_NO_EXTERNAL_IMAGE)
target_link_libraries(bvhtok_interchange PUBLIC bvhtok::skeleton bvhtok::base PRIVATE nlohmann_json::nlohmann_json assimp::assimp)
