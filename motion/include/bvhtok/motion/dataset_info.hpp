// Reading a dataset directory's index back for `bvhtok dataset info` and for tools.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "bvhtok/base/error.hpp"

namespace bvhtok {
inline namespace motion {

struct DatasetSummary {
  int version = 0;
  std::string options;                  ///< the options that built it, as compact JSON
  int takes = 0, skipped_takes = 0;
  bool has_speech = true;               ///< audio and word ids were stored (false: a motion-only build)
  int audio_only_takes = 0;             ///< takes with audio but no transcript (conditioned on audio alone)
  std::map<std::string, int> takes_per_split;
  std::map<std::string, int> takes_per_speaker;   ///< "" for takes without a speaker
  double motion_hours = 0;              ///< total length of the included takes
  double window_hours = 0;              ///< kept windows x window length (windows overlap)
  std::size_t windows_kept = 0, windows_dropped = 0;
  std::map<int, int> words_per_window;  ///< word count -> kept windows
  int feature_size = 0;
  std::vector<std::string> joints;
  std::vector<float> mean, std;         ///< per feature
  std::vector<std::string> skipped;     ///< "name: reason"
};

/// Reads `dir`/index.json (and mean.npy, std.npy). Errors name the file: missing, not JSON, another
/// format, a newer format version than this bvhtok reads.
Expected<DatasetSummary> read_dataset_summary(const std::string& dir);

}  // namespace motion
}  // namespace bvhtok
