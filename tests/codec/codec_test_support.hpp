// Helpers of the codec test suites: the real Trinity-skeleton windows, tiny configs, training
// shortcuts. libtorch defines a CHECK macro of its own: include this after <torch/torch.h>.
#pragma once

#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <sstream>

#include "bvhtok/codec/codecs.hpp"
#include "bvhtok/motion/clip_windows.hpp"
#include "bvhtok/pipeline/codec_model.hpp"
#include "test_support.hpp"

namespace bvhtok::test {

inline const char* kTinyConfig =
    "network: {width: 48, code_dim: 32}\n"
    "vq: {codebook_size: 32}\n"
    "fsq: {levels: [4, 4, 2]}\n"
    "training: {batch_size: 16, learning_rate: 0.002, validate_every: 25}\n";

// Windows of the three real Trinity-skeleton gesture clips, upper body at 20 fps, every 5th held out.
inline const DatasetWindows& trinity_windows() {
  static const DatasetWindows windows = [] {
    DatasetOptions options;
    options.joints = *joint_subset_preset("trinity-upper");
    Expected<DatasetWindows> w = windows_from_clips({test::shared_file("naogestures_trinity/rand_21.bvh"),
                                                     test::shared_file("naogestures_trinity/sampled_3_temp100_0k_2.bvh"),
                                                     test::shared_file("gesticulator_demo/gen_motion.bvh")},
                                                    options, 5);
    REQUIRE_MESSAGE(w.ok(), (w.ok() ? "" : w.error().to_string()));
    return std::move(w).value();
  }();
  return windows;
}

inline TensorView view_of(const std::vector<float>& values, std::size_t count, int frames, int features) {
  TensorView v;
  v.shape = {static_cast<std::int64_t>(count), frames, features};
  v.data = values.data();
  return v;
}

inline CodecTrainingData training_data(const DatasetWindows& w) {
  return {view_of(w.train, w.train_count, w.frames, w.features), view_of(w.validation, w.validation_count, w.frames, w.features)};
}

inline std::unique_ptr<Codec> make(const std::string& name, const std::string& yaml, const DatasetWindows& w) {
  Expected<std::unique_ptr<Codec>> codec = codec::create_codec(name, yaml, w.frames, w.features);
  REQUIRE_MESSAGE(codec.ok(), (codec.ok() ? "" : codec.error().to_string()));
  return std::move(codec).value();
}

inline TrainOptions steps(long count, unsigned seed = 1) {
  TrainOptions options;
  options.steps = count;
  options.seed = seed;
  options.threads = 1;
  return options;
}

inline std::string saved(const Codec& codec) {
  std::ostringstream out;
  REQUIRE(codec.save(out).ok());
  return out.str();
}

/// The model file of `codec` trained on `w` (without its state), for the evaluation.
inline ModelFile model_for(const DatasetWindows& w, const Codec& codec) { return describe_model(codec.name(), codec, w); }

inline double perplexity(const Tensor& indices, int codebook) {
  std::vector<double> counts(static_cast<std::size_t>(codebook), 0.0);
  for (std::int32_t i : indices.i32) counts[static_cast<std::size_t>(i)] += 1;
  double entropy = 0;
  for (double c : counts)
    if (c > 0) entropy -= c / static_cast<double>(indices.i32.size()) * std::log(c / static_cast<double>(indices.i32.size()));
  return std::exp(entropy);
}


/// SYNTHETIC windows built to collapse a plain VQ: 48 distinct random patterns of 64 frames x 90
/// features, small deviations from one common window, each repeated 8 times with a little noise.
/// Their latents lie close together, so a codebook drawn from N(0, 1) (plain VQ, no reset) sends them
/// all to the few nearest codes and never moves the others; a codebook drawn from the latents covers them.
inline DatasetWindows collapse_prone_windows() {
  DatasetWindows w = trinity_windows();
  std::mt19937 rng(5);
  std::normal_distribution<float> normal(0, 1);
  const std::size_t window_values = 64 * 90, patterns = 48;
  std::vector<float> common_window(window_values), bank(patterns * window_values);
  for (float& v : common_window) v = normal(rng);
  for (std::size_t i = 0; i < bank.size(); ++i) bank[i] = common_window[i % window_values] + 0.1f * normal(rng);
  w.train.assign(patterns * 8 * window_values, 0);
  for (std::size_t i = 0; i < patterns * 8; ++i)
    for (std::size_t k = 0; k < window_values; ++k) w.train[i * window_values + k] = bank[(i % patterns) * window_values + k] + 0.01f * normal(rng);
  w.train_count = patterns * 8;
  w.validation_count = 0;
  w.validation.clear();
  return w;
}

}  // namespace bvhtok::test
