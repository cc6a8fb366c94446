# bvhtok::skeleton: BVH in and out, the joint hierarchy, rotations, forward kinematics, joint subsets.
# Depends on Eigen and yaml-cpp only; never on torch.
add_library(bvhtok_skeleton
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
add_library(bvhtok::skeleton ALIAS bvhtok_skeleton)
set_target_properties(bvhtok_skeleton PROPERTIES EXPORT_NAME skeleton OUTPUT_NAME bvhtok_skeleton)
target_include_directories(bvhtok_skeleton PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(bvhtok_skeleton PUBLIC Eigen3::Eigen PRIVATE yaml-cpp)
install(TARGETS bvhtok_skeleton EXPORT bvhtokTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
