// The model file: one self-contained file holding a trained codec and everything needed to use it —
// its name and config, the normalisation statistics, the cleaned skeleton and joint list, the
// options of the dataset it was trained on, and the codec's learned state. Layout in
// data-spec/model.md; every read is checked (magic, version, sizes, CRC-32), so a truncated,
// corrupted or foreign file is refused with a message, never a crash.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "bvhtok/base/error.hpp"
#include "bvhtok/plugins/token_streams.hpp"

namespace bvhtok {
inline namespace pipeline {

/// Version of the model file layout written by write_model_file.
constexpr std::uint32_t kModelFileVersion = 3;  // 2 added the training state section, 3 the token streams

struct ModelFile {
  std::string codec;              ///< registered codec name ("kmeans", "vqvae", ...)
  std::string codec_config;       ///< the codec's complete YAML config
  int window_frames = 0;          ///< T
  int feature_size = 0;           ///< P
  int tokens_per_window = 0;      ///< every stream's together
  int codebook_size = 0;          ///< the largest stream's
  TokenStreams streams;           ///< the codec's token streams (one in files before version 3)
  std::string dataset_options;    ///< JSON: the "options" of the training dataset's index.json
  std::vector<std::string> joints;///< feature joint order
  std::string skeleton_bvh;       ///< the cleaned skeleton as BVH text (0 frames)
  std::vector<float> mean, std;   ///< per feature (P each)
  std::string state;              ///< the codec's learned state (Codec::save)
  long trained_steps = 0;         ///< optimisation steps behind `state`
  /// Empty for a finished model; in a checkpoint, what Codec::save_training_state wrote (enough
  /// for `codec train --resume` to continue the run).
  std::string training_state;
};

/// Writes `model` to `path` atomically (temporary file + rename).
Status write_model_file(const std::string& path, const ModelFile& model);

/// Reads and checks a model file. Errors name the file: not a bvhtok model file, a newer version,
/// truncated (and where), a checksum mismatch, a malformed header, inconsistent sizes.
Expected<ModelFile> read_model_file(const std::string& path);

}  // namespace pipeline
}  // namespace bvhtok
