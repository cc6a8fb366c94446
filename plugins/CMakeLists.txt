# bvhtok::plugins: the codec, prior and motion-embedder plugin interface and the registry that finds them by name,
# built in or loaded from shared libraries. Knows nothing of torch.
bvhtok_module(plugins
  src/tensor.cpp
  src/registry.cpp
  src/yaml_config.cpp
  src/section_file.cpp
  src/model_file.cpp
  src/prior_file.cpp
  src/prior_model.cpp
  src/generate.cpp
  src/codec_model.cpp
  src/tokens.cpp
  src/codec_eval.cpp
  src/fgd_model.cpp
  src/distributed.cpp
)
find_package(ZLIB REQUIRED)
target_link_libraries(bvhtok_plugins PUBLIC bvhtok::metrics bvhtok::motion bvhtok::skeleton yaml-cpp PRIVATE ${CMAKE_DL_LIBS} ZLIB::ZLIB nlohmann_json::nlohmann_json)
file(RELATIVE_PATH _plugin_dir_from_bindir ${CMAKE_INSTALL_FULL_BINDIR}
     ${CMAKE_INSTALL_PREFIX}/${BVHTOK_BUILTIN_PLUGIN_INSTALL_DIR})
set_source_files_properties(src/registry.cpp PROPERTIES
  COMPILE_DEFINITIONS BVHTOK_PLUGIN_DIR_FROM_BINDIR="${_plugin_dir_from_bindir}")
