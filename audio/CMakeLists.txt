# bvhtok::audio: reading speech audio (libsndfile) and resampling it (libsoxr). Depends on
# bvhtok::base only (errors, files); never on torch.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
pkg_check_modules(SOXR REQUIRED IMPORTED_TARGET soxr)
bvhtok_module(audio
  src/audio.cpp
)
target_link_libraries(bvhtok_audio PUBLIC bvhtok::base PRIVATE PkgConfig::SNDFILE PkgConfig::SOXR)
