// A dataset directory's index.json (data-spec/dataset.md), read and checked in one place for every
// reader: training windows, the prior's dataset, `bvhtok dataset info`.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "bvhtok/base/error.hpp"

namespace bvhtok {
inline namespace motion {

/// One included take, as the index lists it.
struct DatasetIndexTake {
  std::string name;
  std::string split;          ///< "trn", "val", ... (the folder the take came from)
  std::string speaker;        ///< "" when the take has none
  double duration_s = 0;      ///< length of its motion, seconds
  std::string skeleton;       ///< its cleaned 0-frame skeleton file, relative to the dataset directory
  bool has_audio = true;      ///< built with its audio (false in a motion-only dataset)
  bool has_transcript = true; ///< built with a transcript (false: audio alone, or motion only)
};

/// What index.json says.
struct DatasetIndex {
  std::string path;                     ///< DIR/index.json, for messages
  int version = 0;                      ///< format version (<= kDatasetFormatVersion)
  std::string options;                  ///< "options", the build options, as compact JSON text
  double fps = 0;                       ///< options.fps (> 0)
  int window_frames = 0;                ///< options.window (> 0)
  int audio_rate = 0;                   ///< options.audio_rate, samples per second
  int feature_size = 0;                 ///< features.size: P
  bool has_speech = true;               ///< audio.npy, word_ids.npy and vocab.json exist (not a motion-only build)
  std::vector<std::string> joints;      ///< features.joints: the feature joint order
  std::vector<DatasetIndexTake> takes;  ///< in build order
  std::vector<std::string> skipped;     ///< "name: reason" of each skipped take
  std::size_t windows_kept = 0, windows_dropped = 0;
  std::vector<int> window_take;         ///< per kept window (row of the .npy files): its take, an index of `takes`
  std::vector<int> window_word_count;   ///< per kept window: the words overlapping it

  /// Per kept window: whether its take is in split "val".
  std::vector<bool> validation_windows() const;
};

/// Reads `dir`/index.json. Errors name the file: missing, not JSON, another format, a newer format version
/// than this bvhtok reads, a window of a take that does not exist, fps or window length not positive.
Expected<DatasetIndex> read_dataset_index(const std::string& dir);

}  // namespace motion
}  // namespace bvhtok
