# bvhtok::webplayer: `bvhtok view`, a three.js motion player with the speech in one self-contained HTML file.
# three.js (Debian's libjs-three: three.min.js, GLTFLoader, OrbitControls) and the page's own script
# (src/player.js) are built into the library (src/embedded_scripts.cpp, .incbin), so the pages need nothing
# installed and no network. Depends on interchange (the mannequin as GLB), motion (captions), audio
# (WAV), skeleton and base; never on torch.
find_path(BVHTOK_THREE_JS_DIR three.min.js PATHS /usr/share/javascript/three REQUIRED NO_DEFAULT_PATH
          DOC "Debian's libjs-three (three.min.js and examples/js/)")
set(_scripts
  ${BVHTOK_THREE_JS_DIR}/three.min.js
  ${BVHTOK_THREE_JS_DIR}/examples/js/loaders/GLTFLoader.js
  ${BVHTOK_THREE_JS_DIR}/examples/js/controls/OrbitControls.js
  ${CMAKE_CURRENT_SOURCE_DIR}/src/player.js)
foreach(_script IN LISTS _scripts)
  if(NOT EXISTS "${_script}")
    message(FATAL_ERROR "webplayer: ${_script} is missing (apt-get install libjs-three)")
  endif()
endforeach()
bvhtok_module(webplayer
  src/web_player.cpp
  src/embedded_scripts.cpp
)
set_source_files_properties(src/embedded_scripts.cpp PROPERTIES OBJECT_DEPENDS "${_scripts}")
target_compile_definitions(bvhtok_webplayer PRIVATE
  BVHTOK_THREE_JS="${BVHTOK_THREE_JS_DIR}/three.min.js"
  BVHTOK_GLTF_LOADER_JS="${BVHTOK_THREE_JS_DIR}/examples/js/loaders/GLTFLoader.js"
  BVHTOK_ORBIT_CONTROLS_JS="${BVHTOK_THREE_JS_DIR}/examples/js/controls/OrbitControls.js"
  BVHTOK_PLAYER_JS="${CMAKE_CURRENT_SOURCE_DIR}/src/player.js")
target_link_libraries(bvhtok_webplayer PUBLIC bvhtok::interchange bvhtok::motion bvhtok::audio bvhtok::skeleton bvhtok::base
                      PRIVATE nlohmann_json::nlohmann_json)
