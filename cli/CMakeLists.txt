# The bvhtok command-line program: parses arguments and calls the library, nothing more.
find_package(CLI11 REQUIRED)
add_executable(bvhtok
  main.cpp
  info_command.cpp
  convert_command.cpp
  features_command.cpp
  subsets_command.cpp
  retarget_command.cpp
  export_command.cpp
  video_command.cpp
  view_command.cpp
  clip_inputs.cpp
  clean_command.cpp
  dataset_command.cpp
  plugins_command.cpp
  codec_command.cpp
  prior_command.cpp
  generate_command.cpp
  render_command.cpp
  eval_command.cpp
  fgd_command.cpp
  progress.cpp
  training_command.cpp
  launch.cpp
  flag_checks.cpp
  transcript_flags.cpp
)
target_link_libraries(bvhtok PRIVATE bvhtok::pipeline bvhtok::plugins bvhtok::preview bvhtok::video bvhtok::webplayer bvhtok::metrics nlohmann_json::nlohmann_json bvhtok::motion bvhtok::interchange bvhtok::skeleton CLI11::CLI11 Threads::Threads)
install(TARGETS bvhtok EXPORT bvhtokTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
