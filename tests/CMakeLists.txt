# doctest suites, one binary per module, one ctest entry per binary (cheap start-up).
find_package(doctest REQUIRED)

# Real public motion files for tests live beside the repository (../shared/data, see its SOURCES.md).
# Tests that use them fail (never skip) when the folder is missing.
set(BVHTOK_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Folder of the shared test motion files")

add_library(bvhtok_test_main OBJECT test_main.cpp test_support.cpp)
target_link_libraries(bvhtok_test_main PUBLIC doctest::doctest bvhtok::skeleton)
target_compile_definitions(bvhtok_test_main PRIVATE BVHTOK_SHARED_DATA="${BVHTOK_SHARED_DATA}"
  BVHTOK_CLI="$<TARGET_FILE:bvhtok>")

function(bvhtok_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE bvhtok_test_main bvhtok::motion bvhtok::audio bvhtok::skeleton doctest::doctest)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    BVHTOK_SHARED_DATA="${BVHTOK_SHARED_DATA}"
    BVHTOK_TEST_CORPUS="${CMAKE_CURRENT_SOURCE_DIR}/corpus"
    BVHTOK_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
    BVHTOK_REPO_DATA="${PROJECT_SOURCE_DIR}/data"
    BVHTOK_CLI="$<TARGET_FILE:bvhtok>")
  add_test(NAME ${name} COMMAND ${name})
endfunction()

bvhtok_test(base_tests
  base/files_test.cpp
  base/input_reader_test.cpp
  base/text_and_limits_test.cpp
  base/huge_pages_test.cpp
  base/decimal_test.cpp
  base/bfloat16_test.cpp)
target_link_libraries(base_tests PRIVATE nlohmann_json::nlohmann_json)

bvhtok_test(skeleton_tests
  skeleton/rotation_test.cpp
  skeleton/bvh_reader_test.cpp
  skeleton/bvh_writer_test.cpp
  skeleton/forward_kinematics_test.cpp
  skeleton/joint_subset_test.cpp
  skeleton/retarget_test.cpp
  skeleton/body_part_test.cpp)
# glTF export, checked by tinygltf, the Khronos glTF-Validator (npm, test-only: scripts/install-deps.sh
# installs it into BVHTOK_NODE_TOOLS) and three.js in headless Chromium.
set(BVHTOK_NODE_TOOLS "/opt/bvhtok-test-tools/node_modules" CACHE PATH "Folder holding the test-only npm packages (gltf-validator)")
bvhtok_test(interchange_tests interchange/gltf_export_test.cpp interchange/mannequin_test.cpp interchange/gltf_character_test.cpp interchange/assimp_character_test.cpp interchange/isolated_call_test.cpp
  interchange/gltf_read_back.cpp)
target_link_libraries(interchange_tests PRIVATE bvhtok::interchange nlohmann_json::nlohmann_json)
target_include_directories(interchange_tests SYSTEM PRIVATE ${BVHTOK_TINYGLTF_INCLUDE_DIR})
target_include_directories(interchange_tests PRIVATE ${PROJECT_SOURCE_DIR}/interchange/src)  # the private isolated_call.hpp
target_compile_definitions(interchange_tests PRIVATE TINYGLTF_NO_STB_IMAGE TINYGLTF_NO_STB_IMAGE_WRITE TINYGLTF_NO_EXTERNAL_IMAGE
  BVHTOK_NODE_TOOLS="${BVHTOK_NODE_TOOLS}" BVHTOK_TEST_SOURCE="${CMAKE_CURRENT_SOURCE_DIR}")
bvhtok_test(motion_tests
  motion/resample_test.cpp
  motion/convert_test.cpp
  motion/features_test.cpp
  motion/transcript_test.cpp
  motion/captions_test.cpp
  motion/textgrid_test.cpp
  motion/window_test.cpp
  motion/clip_windows_test.cpp
  motion/root_test.cpp
  motion/mirror_test.cpp
  motion/dataset_test.cpp
  motion/beat_layout_test.cpp
  motion/word_vectors_test.cpp)
bvhtok_test(audio_tests
  audio/audio_test.cpp)
bvhtok_test(cli_tests
  cli/cli_test.cpp
  cli/compat_test.cpp)
target_link_libraries(cli_tests PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(cli_tests bvhtok)
find_package(GIF REQUIRED)
# bvhtok view's web player, played in headless Chromium (Debian's chromium, test-only).
bvhtok_test(webplayer_tests webplayer/web_player_test.cpp)
target_link_libraries(webplayer_tests PRIVATE bvhtok::webplayer nlohmann_json::nlohmann_json)
target_compile_definitions(webplayer_tests PRIVATE BVHTOK_TEST_SOURCE="${CMAKE_CURRENT_SOURCE_DIR}")  # drive_page.js (Node)
add_dependencies(webplayer_tests bvhtok)
bvhtok_test(preview_tests preview/preview_test.cpp)
target_link_libraries(preview_tests PRIVATE bvhtok::preview GIF::GIF)
add_dependencies(preview_tests bvhtok)
# bvhtok video, checked with ffprobe/ffmpeg (Debian's ffmpeg, test-only) and pixel tests.
bvhtok_test(video_tests video/video_test.cpp)
target_link_libraries(video_tests PRIVATE bvhtok::video nlohmann_json::nlohmann_json)
add_dependencies(video_tests bvhtok)
bvhtok_test(metrics_tests metrics/metrics_test.cpp metrics/frechet_test.cpp)
target_link_libraries(metrics_tests PRIVATE bvhtok::metrics nlohmann_json::nlohmann_json)
add_dependencies(metrics_tests bvhtok)

# cmake --install + find_package(bvhtok) from a project outside the repository.
set(_consumer_flags "")
if(BVHTOK_SANITIZE)
  set(_consumer_flags "-fsanitize=address,undefined")
endif()
add_test(NAME install_package
  COMMAND ${CMAKE_COMMAND} -E env CONSUMER_CXX_FLAGS=${_consumer_flags}
          bash ${CMAKE_CURRENT_SOURCE_DIR}/install/check_install.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
          ${PROJECT_SOURCE_DIR}/data/takes/trn/bvh/demo_000.bvh)

# Plugins: the example codec built in-tree as a module, a wrong-version plugin, a foreign library.
add_library(test_kmeans_plugin MODULE ${PROJECT_SOURCE_DIR}/plugins/examples/kmeans_codec/kmeans_codec.cpp)
add_library(test_wrong_version_plugin MODULE plugins/wrong_version_plugin.cpp)
add_library(test_not_a_plugin MODULE plugins/not_a_plugin.cpp)
foreach(plugin test_kmeans_plugin test_wrong_version_plugin)
  target_link_libraries(${plugin} PRIVATE bvhtok::plugins)
  set_target_properties(${plugin} PROPERTIES CXX_VISIBILITY_PRESET hidden)
endforeach()
bvhtok_test(plugins_tests plugins/registry_test.cpp plugins/token_streams_test.cpp)
target_link_libraries(plugins_tests PRIVATE bvhtok::plugins)
target_compile_definitions(plugins_tests PRIVATE
  BVHTOK_KMEANS_PLUGIN="$<TARGET_FILE:test_kmeans_plugin>"
  BVHTOK_WRONG_VERSION_PLUGIN="$<TARGET_FILE:test_wrong_version_plugin>"
  BVHTOK_NOT_A_PLUGIN="$<TARGET_FILE:test_not_a_plugin>")
add_dependencies(plugins_tests test_kmeans_plugin test_wrong_version_plugin test_not_a_plugin)
# The pipeline over the registry: model files, training, tokenize/decode and evaluation with the example codec.
bvhtok_test(pipeline_tests pipeline/model_file_test.cpp pipeline/codec_pipeline_test.cpp pipeline/gesture_eval_test.cpp)
target_link_libraries(pipeline_tests PRIVATE bvhtok::pipeline nlohmann_json::nlohmann_json)
target_compile_definitions(pipeline_tests PRIVATE BVHTOK_KMEANS_PLUGIN="$<TARGET_FILE:test_kmeans_plugin>")
add_dependencies(pipeline_tests test_kmeans_plugin)
target_compile_definitions(cli_tests PRIVATE BVHTOK_KMEANS_PLUGIN="$<TARGET_FILE:test_kmeans_plugin>")
add_dependencies(cli_tests test_kmeans_plugin)

# The built-in torch codecs, linked directly (the CLI loads them as a plugin library).
if(BVHTOK_WITH_TORCH)
  bvhtok_test(codec_tests codec/codec_test.cpp codec/rvq_test.cpp codec/parts_test.cpp codec/conv_program_test.cpp codec/onednn_conv_test.cpp codec/winograd_training_test.cpp codec/stochastic_rounding_test.cpp codec/fused_adamw_test.cpp codec/fgd_test.cpp codec/distributed_test.cpp codec/thread_ranks_test.cpp
              codec/precision_test.cpp codec/sharded_step_test.cpp codec/column_sums_test.cpp)
  add_dependencies(codec_tests bvhtok bvhtok_codecs)
  target_link_libraries(codec_tests PRIVATE bvhtok_codec_core bvhtok::pipeline torch bvhtok_torch_support)
  target_include_directories(codec_tests PRIVATE ${PROJECT_SOURCE_DIR}/codec/src ${PROJECT_SOURCE_DIR}/torch_support/src ${DNNL_INCLUDE_DIR})
  set_tests_properties(codec_tests PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE;OPENBLAS_THREAD_TIMEOUT=4")
  bvhtok_test(prior_tests prior/prior_test.cpp prior/dropout_test.cpp prior/multi_stream_prior_test.cpp prior/onednn_linear_test.cpp prior/audio_encoder_test.cpp)
  target_link_libraries(prior_tests PRIVATE bvhtok_prior_core bvhtok_codec_core bvhtok::pipeline torch bvhtok_torch_support)
  add_dependencies(prior_tests bvhtok bvhtok_codecs bvhtok_priors)
  target_include_directories(prior_tests PRIVATE ${PROJECT_SOURCE_DIR}/prior/src)
  set_tests_properties(prior_tests PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE;OPENBLAS_THREAD_TIMEOUT=4")
  target_compile_definitions(cli_tests PRIVATE BVHTOK_WITH_TORCH)
  add_dependencies(cli_tests bvhtok_priors)
  add_dependencies(cli_tests bvhtok_codecs)
endif()

# The module layering check (cmake/check_layers.cmake) on small trees that break and keep it.
add_test(NAME check_layers COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_layers_test.sh ${PROJECT_SOURCE_DIR})

# Hostile values, careless paths and interrupted runs on every command (tests/hostile/): exit codes, one
# clear message, no signal death, no temporary left, inputs byte-identical. Without torch the cases that
# need a model are left out (the scripts say how many).
set(_hostile_args $<TARGET_FILE:bvhtok> ${PROJECT_SOURCE_DIR})
if(NOT BVHTOK_WITH_TORCH)
  list(APPEND _hostile_args --no-torch)
endif()
add_test(NAME hostile_values COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/hostile/hostile_test.sh ${_hostile_args})
add_test(NAME interrupted_runs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/hostile/interrupt_test.sh ${_hostile_args})
