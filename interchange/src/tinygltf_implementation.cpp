// The one translation unit that compiles tinygltf (a header-only library): no image decoding or
// encoding (bvhtok writes no textures and reads none), nlohmann-json from Debian.
#define TINYGLTF_IMPLEMENTATION

#include <tiny_gltf.h>
