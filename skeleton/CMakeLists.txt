# bvhtok::skeleton: BVH in and out, the joint hierarchy, rotations, forward kinematics, joint subsets.
# Depends on Eigen and yaml-cpp only; never on torch.
bvhtok_module(skeleton
  src/error.cpp
  src/large_buffer.cpp
  src/skeleton.cpp
  src/rotation.cpp
  src/bvh_reader.cpp
  src/bvh_writer.cpp
  src/atomic_file.cpp
  src/pose.cpp
  src/forward_kinematics.cpp
  src/joint_subset.cpp
)
target_link_libraries(bvhtok_skeleton PUBLIC Eigen3::Eigen PRIVATE yaml-cpp)
