# bvhtok::skeleton: BVH in and out, the joint hierarchy, rotations, forward kinematics, joint subsets.
# Depends on base, Eigen and yaml-cpp only; never on torch.
bvhtok_module(skeleton
  src/skeleton.cpp
  src/rotation.cpp
  src/bvh_reader.cpp
  src/bvh_writer.cpp
  src/pose.cpp
  src/forward_kinematics.cpp
  src/joint_subset.cpp
  src/skeleton_compare.cpp
  src/joint_map.cpp
  src/retarget.cpp
  src/body_part.cpp
  src/body_side.cpp
)
target_link_libraries(bvhtok_skeleton PUBLIC bvhtok::base Eigen3::Eigen PRIVATE yaml-cpp)
