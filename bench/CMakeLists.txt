# Benchmarks (BVHTOK_BUILD_BENCH). Not run by ctest: build and run by hand, in a Release build:
#   cmake --build build --target bench_codec && ./build/bench/bench_codec    (needs python3-torch)
#   cmake --build build --target bench_bvh && ./build/bench/bench_bvh
#   cmake --build build --target bench_dataset && ./build/bench/bench_dataset
#   cmake --build build --target bench_render && ./build/bench/bench_render
#   cmake --build build --target bench_metrics && ./build/bench/bench_metrics
#   cmake --build build --target bench_retarget && ./build/bench/bench_retarget
#   cmake --build build --target bench_export && ./build/bench/bench_export   (glTF export speed)
#   bash bench/bench_gltf_blender.sh [CLIP.bvh]     (the exported GLB imported by Blender against bvhtok's FK)
#   cmake --build build --target bench_video && ./build/bench/bench_video     (`bvhtok video` speed: 60 s to a 720p MP4)
#   bash bench/bench_video_blender.sh [FRAMES]      (Blender 3.4 Workbench per-frame time against bench_video's)
#   cmake --build build --target bench_web_player && ./build/bench/bench_web_player  (`bvhtok view`: page size, load time in Chromium)
#   cmake --build build --target bench_prior && ./build/bench/bench_prior    (needs python3-torch)
#   cmake --build build --target bench_distributed                           (data-parallel, 1 and 2 ranks)
#   bash bench/bench_generate_codecs.sh             (`bvhtok generate` speed per built-in codec: vqvae, rvq, parts)
#   bash bench/bench_prior_streams.sh               (the prior's depth, parallel and interleaved streams on body-part tokens)
#   bash bench/bench_precision_seeds.sh [FIRST] [LAST]  (bf16 against float32 held-out error over many seeds, with its 95 % interval)
add_library(bvhtok_bench_support STATIC bench_support.cpp)
target_link_libraries(bvhtok_bench_support PUBLIC bvhtok::skeleton)

add_executable(bench_bvh bench_bvh.cpp)
target_link_libraries(bench_bvh PRIVATE bvhtok_bench_support bvhtok::motion bvhtok::skeleton Threads::Threads)

# `bvhtok info` as a process on a GENEA-sized file, against PyMO and optionally another bvhtok build:
#   cmake --build build --target bench_info_process && ./build/bench/bench_info_process --pymo /tmp/pymo
add_executable(bench_info_process bench_info_process.cpp)
target_link_libraries(bench_info_process PRIVATE bvhtok_bench_support bvhtok::skeleton)
target_compile_definitions(bench_info_process PRIVATE BVHTOK_CLI="$<TARGET_FILE:bvhtok>")
add_dependencies(bench_info_process bvhtok)

add_executable(bench_dataset bench_dataset.cpp)
target_link_libraries(bench_dataset PRIVATE bvhtok_bench_support bvhtok::motion bvhtok::audio bvhtok::skeleton
                      Threads::Threads)

add_executable(bench_render bench_render.cpp)
target_link_libraries(bench_render PRIVATE bvhtok_bench_support bvhtok::preview bvhtok::skeleton)

add_executable(bench_metrics bench_metrics.cpp)
target_link_libraries(bench_metrics PRIVATE bvhtok_bench_support bvhtok::metrics bvhtok::skeleton)

add_executable(bench_retarget bench_retarget.cpp)
target_link_libraries(bench_retarget PRIVATE bvhtok_bench_support bvhtok::skeleton)
target_compile_definitions(bench_retarget PRIVATE BVHTOK_REPO_DATA="${PROJECT_SOURCE_DIR}/data")

add_executable(bench_export bench_export.cpp)
target_link_libraries(bench_export PRIVATE bvhtok_bench_support bvhtok::interchange bvhtok::skeleton)
target_compile_definitions(bench_export PRIVATE BVHTOK_REPO_DATA="${PROJECT_SOURCE_DIR}/data")

add_executable(bench_video bench_video.cpp synthetic_speech.cpp)
target_link_libraries(bench_video PRIVATE bvhtok_bench_support bvhtok::video bvhtok::audio bvhtok::skeleton)

add_executable(bench_web_player bench_web_player.cpp synthetic_speech.cpp)
target_link_libraries(bench_web_player PRIVATE bvhtok_bench_support bvhtok::webplayer bvhtok::audio bvhtok::skeleton)

# The torch codec against its PyTorch reference (bench/codec_reference.py, python3-torch):
#   cmake --build build --target bench_codec && ./build/bench/bench_codec
if(BVHTOK_WITH_TORCH)
  add_executable(bench_codec bench_codec.cpp)
  target_link_libraries(bench_codec PRIVATE bvhtok_bench_support bvhtok_codec_core torch)
  target_include_directories(bench_codec PRIVATE ${PROJECT_SOURCE_DIR}/codec/src ${DNNL_INCLUDE_DIR})
  target_compile_definitions(bench_codec PRIVATE BVHTOK_CODEC_REFERENCE="${CMAKE_CURRENT_SOURCE_DIR}/codec_reference.py")
endif()

# Held-out reconstruction quality after a fixed training time (default 600 s per codec):
#   ./build/bench/bench_codec_quality [--seconds 600] [--codecs vqvae,fsq] CLIP.bvh ...
if(BVHTOK_WITH_TORCH)
  add_executable(bench_codec_quality bench_codec_quality.cpp)
  target_link_libraries(bench_codec_quality PRIVATE bvhtok_bench_support bvhtok_codec_core bvhtok::pipeline bvhtok::motion)
endif()

# The prior's transformer.streams modes (depth, parallel, interleaved) on body-part tokens of real clips:
#   ./build/bench/bench_prior_stream_modes [--codec-steps 600] [--prior-steps 600] CLIP.bvh ...
if(BVHTOK_WITH_TORCH)
  add_executable(bench_prior_stream_modes bench_prior_stream_modes.cpp)
  target_link_libraries(bench_prior_stream_modes PRIVATE bvhtok_bench_support bvhtok_prior_core bvhtok_codec_core bvhtok::motion)
endif()

# The torch GPT prior: training against its PyTorch reference (bench/prior_reference.py, python3-torch),
# generation speed and streaming latency, and (with a trained --codec/--prior/--audio) the seam jerk ratio:
#   cmake --build build --target bench_prior && ./build/bench/bench_prior [--codec M --prior P --audio WAV]
if(BVHTOK_WITH_TORCH)
  add_executable(bench_prior bench_prior.cpp)
  target_link_libraries(bench_prior PRIVATE bvhtok_bench_support bvhtok_prior_core bvhtok_codec_core bvhtok::pipeline
                        bvhtok::metrics bvhtok::motion bvhtok::audio torch)
  target_compile_definitions(bench_prior PRIVATE BVHTOK_PRIOR_REFERENCE="${CMAKE_CURRENT_SOURCE_DIR}/prior_reference.py")
endif()

# Data-parallel training over c10d/Gloo, 1 and 2 local ranks (bench/bench_distributed.sh):
#   cmake --build build --target bench_distributed
if(BVHTOK_WITH_TORCH)
  add_custom_target(bench_distributed
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bench_distributed.sh $<TARGET_FILE:bvhtok> 60 256
    DEPENDS bvhtok bvhtok_codecs USES_TERMINAL)
endif()
