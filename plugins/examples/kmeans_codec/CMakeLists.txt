# An external bvhtok codec, built on its own against the installed bvhtok package:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/usr/local && cmake --build build
#   bvhtok plugins --plugin build/libbvhtok_kmeans_codec.so
cmake_minimum_required(VERSION 3.20)
project(bvhtok_kmeans_codec LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(bvhtok 0.1 REQUIRED)
add_library(bvhtok_kmeans_codec MODULE kmeans_codec.cpp)
target_link_libraries(bvhtok_kmeans_codec PRIVATE bvhtok::plugins)
set_target_properties(bvhtok_kmeans_codec PROPERTIES CXX_VISIBILITY_PRESET hidden PREFIX "lib")
