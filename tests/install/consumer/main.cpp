// Reads a BVH file with the installed library and prints its joint count: proves the headers,
// libraries and CMake package work from outside the repository.
#include <bvhtok/motion/resample.hpp>
#include <bvhtok/skeleton/bvh_reader.hpp>
#include <cstdio>

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  bvhtok::Expected<bvhtok::Bvh> bvh = bvhtok::read_bvh(argv[1]);
  if (!bvh) {
    std::fprintf(stderr, "%s\n", bvh.error().to_string().c_str());
    return 1;
  }
  bvhtok::Expected<bvhtok::Bvh> half = bvhtok::resample_to_fps(*bvh, bvh->nominal_fps() / 2);
  std::printf("joints=%d frames=%d half=%d\n", bvh->skeleton.joint_count(), bvh->frames, half ? half->frames : -1);
  return 0;
}
