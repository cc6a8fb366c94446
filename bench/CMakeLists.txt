# Benchmarks (BVHTOK_BUILD_BENCH). Not run by ctest: build and run by hand, in a Release build:
#   cmake --build build --target bench_bvh && ./build/bench/bench_bvh
#   cmake --build build --target bench_dataset && ./build/bench/bench_dataset
add_library(bvhtok_bench_support STATIC bench_support.cpp)
target_link_libraries(bvhtok_bench_support PUBLIC bvhtok::skeleton)

add_executable(bench_bvh bench_bvh.cpp)
target_link_libraries(bench_bvh PRIVATE bvhtok_bench_support bvhtok::motion bvhtok::skeleton Threads::Threads)

add_executable(bench_dataset bench_dataset.cpp)
target_link_libraries(bench_dataset PRIVATE bvhtok_bench_support bvhtok::motion bvhtok::audio bvhtok::skeleton
                      Threads::Threads)
