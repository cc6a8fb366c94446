cmake_minimum_required(VERSION 3.20)
project(bvhtok VERSION 0.1.0 LANGUAGES CXX)

# Release by default: the numbers in the issues are release numbers.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(BVHTOK_BUILD_TESTS "Build the doctest suites" ON)
option(BVHTOK_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(BVHTOK_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(BVHTOK_FUZZ "Build the libFuzzer harnesses (needs clang)" OFF)
option(BVHTOK_WITH_TORCH "Build the built-in torch codecs (codec/) as a plugin library" ON)

add_compile_options(-Wall -Wextra)
if(BVHTOK_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
# The built-in plugin libraries (torch codecs and priors): beside the CLI in the build tree, under
# libdir/bvhtok/plugins when installed. The registry looks in both, relative to the executable.
set(BVHTOK_BUILTIN_PLUGIN_BUILD_DIR ${CMAKE_BINARY_DIR}/cli/plugins)
set(BVHTOK_BUILTIN_PLUGIN_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/bvhtok/plugins)
include(cmake/BvhtokModule.cmake)
# The layering of ARCHITECTURE.md: a module includes only headers of the modules below it; a violation fails the build.
add_custom_target(check_layers ALL
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/check_layers.cmake
  COMMENT "Checking that each module includes only the modules below it"
  VERBATIM)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_subdirectory(base)
add_subdirectory(skeleton)
add_subdirectory(interchange)
add_subdirectory(audio)
add_subdirectory(motion)
add_subdirectory(preview)
add_subdirectory(video)
add_subdirectory(webplayer)
add_subdirectory(metrics)
add_subdirectory(plugins)
add_subdirectory(pipeline)
add_subdirectory(cli)
if(BVHTOK_WITH_TORCH)
  find_package(Torch REQUIRED)  # libtorch (Debian's libtorch-dev): only codec/, prior/ and their tests link it
  # oneDNN (Debian's libdnnl-dev, the library libtorch itself runs on): the codec's inference pass.
  find_path(DNNL_INCLUDE_DIR dnnl.hpp)
  find_library(DNNL_LIBRARY dnnl)
  if(NOT DNNL_INCLUDE_DIR OR NOT DNNL_LIBRARY)
    message(FATAL_ERROR "oneDNN not found: install Debian's libdnnl-dev (scripts/install-deps.sh does)")
  endif()
  add_subdirectory(torch_support)
  add_subdirectory(codec)
  add_subdirectory(prior)
endif()

if(BVHTOK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(BVHTOK_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# --- installation and the CMake package (find_package(bvhtok)) ---
include(CMakePackageConfigHelpers)
install(EXPORT bvhtokTargets NAMESPACE bvhtok:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/bvhtok)
configure_package_config_file(cmake/bvhtokConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/bvhtokConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/bvhtok)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/bvhtokConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/bvhtokConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/bvhtokConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/bvhtok)
