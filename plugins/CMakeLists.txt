# bvhtok::plugins: the codec, prior and motion-embedder plugin interface and the registry that finds them by name,
# built in or loaded from shared libraries. Nothing else: the pipeline that uses them is pipeline/.
# Depends on base only (and libdl); knows nothing of torch, motion or metrics.
bvhtok_module(plugins
  src/tensor.cpp
  src/token_streams.cpp
  src/registry.cpp
  src/library_file.cpp
  src/distributed.cpp
  src/precision.cpp
)
target_link_libraries(bvhtok_plugins PUBLIC bvhtok::base PRIVATE ${CMAKE_DL_LIBS})
file(RELATIVE_PATH _plugin_dir_from_bindir ${CMAKE_INSTALL_FULL_BINDIR}
     ${CMAKE_INSTALL_PREFIX}/${BVHTOK_BUILTIN_PLUGIN_INSTALL_DIR})
set_source_files_properties(src/registry.cpp PROPERTIES
  COMPILE_DEFINITIONS BVHTOK_PLUGIN_DIR_FROM_BINDIR="${_plugin_dir_from_bindir}")
