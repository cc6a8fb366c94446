# bvhtok::pipeline: the application layer over the plugin registry: model, prior, token and FGD files, the
# codec and prior training drivers, gesture generation, codec evaluation. The CLI calls it; plugins never do.
bvhtok_module(pipeline
  src/section_file.cpp
  src/model_file.cpp
  src/prior_file.cpp
  src/prior_model.cpp
  src/generate.cpp
  src/codec_model.cpp
  src/training_driver.cpp
  src/tokens.cpp
  src/stream_json.cpp
  src/codec_eval.cpp
  src/fgd_model.cpp
  src/gesture_eval.cpp
)
find_package(ZLIB REQUIRED)
target_link_libraries(bvhtok_pipeline PUBLIC bvhtok::plugins bvhtok::preview bvhtok::metrics bvhtok::motion bvhtok::skeleton bvhtok::base
  PRIVATE ZLIB::ZLIB nlohmann_json::nlohmann_json)
