# bvhtok::motion: resampling, features and .npy files, transcripts, windows, datasets, word vectors.
# Depends on bvhtok::skeleton and bvhtok::audio; never on torch.
bvhtok_module(motion
  src/resample.cpp
  src/features.cpp
  src/model_features.cpp
  src/npy.cpp
  src/convert.cpp
  src/textgrid.cpp
  src/transcript.cpp
  src/captions.cpp
  src/window.cpp
  src/root.cpp
  src/mirror.cpp
  src/take_files.cpp
  src/dataset_take.cpp
  src/dataset.cpp
  src/dataset_index.cpp
  src/dataset_info.cpp
  src/dataset_reader.cpp
  src/clip_windows.cpp
  src/word_vectors.cpp
)
target_link_libraries(bvhtok_motion PUBLIC bvhtok::skeleton bvhtok::audio bvhtok::base PRIVATE nlohmann_json::nlohmann_json)
