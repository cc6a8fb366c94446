# codec/: the built-in codecs (vqvae, fsq, rvq on torch; parts over any of them) and the FGD feature extractor (fgd-conv). bvhtok_codec_core is the code (tests link it);
# bvhtok_codecs is the plugin library the CLI loads on demand, so commands without a model never
# load libtorch. Only this folder and prior/ include <torch/torch.h>.

add_library(bvhtok_codec_core STATIC
  src/codec_config.cpp
  src/networks.cpp
  src/channels_last_pass.cpp
  src/vqvae.cpp
  src/inference/compiled_layers.cpp
  src/inference/conv_program.cpp
  src/inference/winograd.cpp
  src/inference/winograd_bf16.cpp
  src/inference/bfloat16.cpp
  src/quantizers.cpp
  src/torch_codec.cpp
  src/codecs.cpp
  src/parts_config.cpp
  src/parts_codec.cpp
  src/parts_training.cpp
  src/fgd_embedder.cpp
)
target_include_directories(bvhtok_codec_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(bvhtok_codec_core PUBLIC bvhtok::plugins PRIVATE bvhtok::skeleton torch bvhtok_torch_support yaml-cpp ${DNNL_LIBRARY})
target_include_directories(bvhtok_codec_core PRIVATE ${DNNL_INCLUDE_DIR})
target_precompile_headers(bvhtok_codec_core PRIVATE <torch/torch.h>)
set_source_files_properties(src/codec_config.cpp src/parts_config.cpp src/parts_codec.cpp src/parts_training.cpp src/inference/winograd.cpp src/inference/winograd_bf16.cpp src/inference/bfloat16.cpp
                            PROPERTIES SKIP_PRECOMPILE_HEADERS ON)

add_library(bvhtok_codecs MODULE src/plugin.cpp)
target_link_libraries(bvhtok_codecs PRIVATE bvhtok_codec_core)
set_target_properties(bvhtok_codecs PROPERTIES
  CXX_VISIBILITY_PRESET hidden
  LIBRARY_OUTPUT_DIRECTORY ${BVHTOK_BUILTIN_PLUGIN_BUILD_DIR})
install(TARGETS bvhtok_codecs LIBRARY DESTINATION ${BVHTOK_BUILTIN_PLUGIN_INSTALL_DIR})
