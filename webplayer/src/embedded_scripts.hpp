// Private to webplayer/: the scripts built into the library (embedded_scripts.cpp), as text.
#pragma once

#include <string_view>

namespace bvhtok {
inline namespace webplayer {
namespace webplayer_internal {

std::string_view three_js();         ///< three.js r111, minified (Debian's libjs-three)
std::string_view gltf_loader_js();   ///< THREE.GLTFLoader (libjs-three's examples/js)
std::string_view orbit_controls_js();///< THREE.OrbitControls (libjs-three's examples/js)
std::string_view player_js();        ///< the page's own script (webplayer/src/player.js)

}  // namespace webplayer_internal
}  // namespace webplayer
}  // namespace bvhtok
