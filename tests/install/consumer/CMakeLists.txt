# A project outside the repository that uses the installed bvhtok package.
cmake_minimum_required(VERSION 3.20)
project(bvhtok_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(bvhtok 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE bvhtok::motion)
