# Benchmarks (BVHTOK_BUILD_BENCH). Not run by ctest: build and run by hand, in a Release build:
#   cmake --build build --target bench_bvh && ./build/bench/bench_bvh
add_executable(bench_bvh bench_bvh.cpp)
target_link_libraries(bench_bvh PRIVATE bvhtok::motion bvhtok::skeleton Threads::Threads)
