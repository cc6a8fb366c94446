# bvhtok::audio: reading speech audio (libsndfile) and resampling it (libsoxr). Depends on
# bvhtok::skeleton only for the Error type; never on torch.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
pkg_check_modules(SOXR REQUIRED IMPORTED_TARGET soxr)
add_library(bvhtok_audio
  src/audio.cpp
)
add_library(bvhtok::audio ALIAS bvhtok_audio)
set_target_properties(bvhtok_audio PROPERTIES EXPORT_NAME audio OUTPUT_NAME bvhtok_audio)
target_include_directories(bvhtok_audio PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(bvhtok_audio PUBLIC bvhtok::skeleton PRIVATE PkgConfig::SNDFILE PkgConfig::SOXR)
install(TARGETS bvhtok_audio EXPORT bvhtokTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
