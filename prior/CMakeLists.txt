# prior/: the built-in torch prior (gpt). bvhtok_prior_core is the code (tests link it);
# bvhtok_priors is the plugin library the CLI loads on demand, like bvhtok_codecs.

add_library(bvhtok_prior_core STATIC
  src/prior_config.cpp
  src/networks.cpp
  src/torch_prior.cpp
  src/priors.cpp
)
target_include_directories(bvhtok_prior_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(bvhtok_prior_core PUBLIC bvhtok::plugins PRIVATE torch bvhtok_torch_support)
target_precompile_headers(bvhtok_prior_core PRIVATE <torch/torch.h>)
set_source_files_properties(src/prior_config.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)

add_library(bvhtok_priors MODULE src/plugin.cpp)
target_link_libraries(bvhtok_priors PRIVATE bvhtok_prior_core)
set_target_properties(bvhtok_priors PROPERTIES
  CXX_VISIBILITY_PRESET hidden
  LIBRARY_OUTPUT_DIRECTORY ${BVHTOK_BUILTIN_PLUGIN_BUILD_DIR})
install(TARGETS bvhtok_priors LIBRARY DESTINATION ${BVHTOK_BUILTIN_PLUGIN_INSTALL_DIR})
