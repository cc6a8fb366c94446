# bvhtok::motion: resampling, feature arrays and their .npy files. Depends on bvhtok::skeleton; never on torch.
add_library(bvhtok_motion
  src/resample.cpp
  src/features.cpp
  src/npy.cpp
  src/convert.cpp
)
add_library(bvhtok::motion ALIAS bvhtok_motion)
set_target_properties(bvhtok_motion PROPERTIES EXPORT_NAME motion OUTPUT_NAME bvhtok_motion)
target_include_directories(bvhtok_motion PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(bvhtok_motion PUBLIC bvhtok::skeleton)
install(TARGETS bvhtok_motion EXPORT bvhtokTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
