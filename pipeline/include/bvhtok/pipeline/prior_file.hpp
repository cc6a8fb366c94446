// The prior file: a trained prior and what it needs to be used — its name and config, its shape,
// the vocabulary its word ids index, and the fingerprint of the codec model file whose tokens it
// models (a prior is only meaningful with that codec). Layout in data-spec/prior.md; every read is
// checked (magic, version, sizes, CRC-32).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "bvhtok/plugins/prior.hpp"
#include "bvhtok/base/error.hpp"

namespace bvhtok {
inline namespace pipeline {

/// Version of the prior file layout written by write_prior_file.
constexpr std::uint32_t kPriorFileVersion = 2;  // 2 added the token streams to the header

/// Identifies a file by content: a 64-bit FNV-1a hash and the size of all its bytes. (Not CRC-32:
/// model files end with the CRC-32 of what precedes it, and the CRC-32 of such a file is the same
/// constant for every file.)
struct FileFingerprint {
  std::uint64_t hash = 0;
  std::uint64_t bytes = 0;
  bool operator==(const FileFingerprint& o) const { return hash == o.hash && bytes == o.bytes; }
  /// "fnv1a64 0123456789abcdef, 123456 bytes".
  std::string describe() const;
};

/// The fingerprint of the file at `path` (errors name it).
Expected<FileFingerprint> fingerprint_file(const std::string& path);

struct PriorFile {
  std::string prior;                   ///< registered prior name ("gpt")
  std::string prior_config;            ///< its complete YAML config
  PriorShape shape;
  double fps = 20;                     ///< frame rate of the windows (the codec's dataset)
  int audio_rate = 16000;              ///< Hz of the audio condition
  std::vector<std::string> vocabulary; ///< word id k (1..V) is vocabulary[k - 1]
  std::string codec;                   ///< the codec's name, for messages
  std::string codec_path;              ///< the codec model file as given when training (informational)
  FileFingerprint codec_file;          ///< the codec model file the prior was trained with
  long trained_steps = 0;
  std::string state;                   ///< Prior::save
  std::string training_state;          ///< empty for a finished prior; Prior::save_training_state in a checkpoint
};

/// Writes `prior` to `path` atomically (temporary file + rename).
Status write_prior_file(const std::string& path, const PriorFile& prior);

/// Reads and checks a prior file. Errors name the file: not a prior file, a newer version,
/// truncated, a checksum mismatch, a malformed header.
Expected<PriorFile> read_prior_file(const std::string& path);

/// An error unless the codec model file at `codec_path` is the one `prior` was trained with; the
/// message names both files and both fingerprints.
Status check_prior_codec(const PriorFile& prior, const std::string& prior_path, const std::string& codec_path);

}  // namespace pipeline
}  // namespace bvhtok
