// The scripts, built in with the assembler's .incbin (file names from webplayer/CMakeLists.txt).
#include "embedded_scripts.hpp"

#define BVHTOK_EMBED(symbol, path)                                    \
  asm(".section .rodata\n"                                            \
      ".global " #symbol "_begin\n.hidden " #symbol "_begin\n" #symbol "_begin:\n" \
      ".incbin \"" path "\"\n"                                        \
      ".global " #symbol "_end\n.hidden " #symbol "_end\n" #symbol "_end:\n" \
      ".byte 0\n"                                                     \
      ".previous\n");                                                 \
  extern "C" const char symbol##_begin[];                             \
  extern "C" const char symbol##_end[];

BVHTOK_EMBED(bvhtok_three_js, BVHTOK_THREE_JS)
BVHTOK_EMBED(bvhtok_gltf_loader_js, BVHTOK_GLTF_LOADER_JS)
BVHTOK_EMBED(bvhtok_orbit_controls_js, BVHTOK_ORBIT_CONTROLS_JS)
BVHTOK_EMBED(bvhtok_player_js, BVHTOK_PLAYER_JS)

namespace bvhtok {
inline namespace webplayer {
namespace webplayer_internal {

std::string_view three_js() { return {bvhtok_three_js_begin, static_cast<std::size_t>(bvhtok_three_js_end - bvhtok_three_js_begin)}; }
std::string_view gltf_loader_js() {
  return {bvhtok_gltf_loader_js_begin, static_cast<std::size_t>(bvhtok_gltf_loader_js_end - bvhtok_gltf_loader_js_begin)};
}
std::string_view orbit_controls_js() {
  return {bvhtok_orbit_controls_js_begin, static_cast<std::size_t>(bvhtok_orbit_controls_js_end - bvhtok_orbit_controls_js_begin)};
}
std::string_view player_js() { return {bvhtok_player_js_begin, static_cast<std::size_t>(bvhtok_player_js_end - bvhtok_player_js_begin)}; }

}  // namespace webplayer_internal
}  // namespace webplayer
}  // namespace bvhtok
