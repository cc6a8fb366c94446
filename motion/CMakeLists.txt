# bvhtok::motion: resampling, features and .npy files, transcripts, windows, datasets.
# Depends on bvhtok::skeleton and bvhtok::audio; never on torch.
add_library(bvhtok_motion
  src/resample.cpp
  src/features.cpp
  src/npy.cpp
  src/convert.cpp
  src/transcript.cpp
  src/window.cpp
  src/root.cpp
  src/mirror.cpp
  src/dataset.cpp
  src/dataset_info.cpp
)
add_library(bvhtok::motion ALIAS bvhtok_motion)
set_target_properties(bvhtok_motion PROPERTIES EXPORT_NAME motion OUTPUT_NAME bvhtok_motion)
target_include_directories(bvhtok_motion PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(bvhtok_motion PUBLIC bvhtok::skeleton bvhtok::audio PRIVATE nlohmann_json::nlohmann_json)
install(TARGETS bvhtok_motion EXPORT bvhtokTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
