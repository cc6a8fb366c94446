# bvhtok::base: what every other module stands on: errors with their file, line and column (Error, Expected,
# Status), reading whole files and writing them atomically, large arrays on huge pages, YAML config helpers,
# the processor's features and bfloat16 rounding.
# Depends on yaml-cpp only.
bvhtok_module(base
  src/error.cpp
  src/files.cpp
  src/notice.cpp
  src/temporary_files.cpp
  src/large_buffer.cpp
  src/limits.cpp
  src/utf8.cpp
  src/base64.cpp
  src/cpu_features.cpp
  src/bfloat16.cpp
  src/yaml_config.cpp
)
target_link_libraries(bvhtok_base PUBLIC yaml-cpp)
