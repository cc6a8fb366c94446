# bvhtok::video: `bvhtok video`, clips played by a shaded mannequin with their speech as an MP4. Offscreen
# OpenGL through EGL on Mesa (llvmpipe without a GPU), encoding and muxing through FFmpeg's libraries
# (libavcodec with libx264, libavformat, libswscale). Depends on interchange (the mannequin), preview
# (images, text), motion, skeleton, audio and base; never on torch.
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFMPEG REQUIRED IMPORTED_TARGET libavcodec libavformat libavutil libswscale)
bvhtok_module(video
  src/mp4_writer.cpp
  src/scene_renderer.cpp
  src/figure.cpp
  src/framing.cpp
  src/video_render.cpp
)
target_link_libraries(bvhtok_video PUBLIC bvhtok::preview bvhtok::interchange bvhtok::motion bvhtok::audio bvhtok::skeleton bvhtok::base
                      PRIVATE OpenGL::OpenGL OpenGL::EGL PkgConfig::FFMPEG Threads::Threads ${CMAKE_DL_LIBS})
