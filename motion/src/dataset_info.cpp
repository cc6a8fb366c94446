#include "bvhtok/motion/dataset_info.hpp"

#include "bvhtok/motion/dataset_index.hpp"
#include "bvhtok/motion/npy.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"

namespace bvhtok {
inline namespace motion {

Expected<DatasetSummary> read_dataset_summary(const std::string& dir) {
  Expected<DatasetIndex> index = read_dataset_index(dir);
  if (!index) return index.error();
  DatasetSummary out;
  out.version = index->version;
  out.options = index->options;
  for (const DatasetIndexTake& take : index->takes) {
    ++out.takes;
    ++out.takes_per_split[take.split];
    ++out.takes_per_speaker[take.speaker];
    out.motion_hours += take.duration_s / 3600.0;
    out.audio_only_takes += take.has_audio && !take.has_transcript;
  }
  out.has_speech = index->has_speech;
  out.skipped = index->skipped;
  out.skipped_takes = static_cast<int>(out.skipped.size());
  out.windows_kept = index->windows_kept;
  out.windows_dropped = index->windows_dropped;
  out.window_hours = static_cast<double>(out.windows_kept) * index->window_frames / index->fps / 3600.0;
  for (int words : index->window_word_count) ++out.words_per_window[words];
  out.feature_size = index->feature_size;
  out.joints = index->joints;
  Expected<NpyArray> mean = read_npy(dir + "/mean.npy");
  Expected<NpyArray> std = read_npy(dir + "/std.npy");
  if (!mean) return mean.error();
  if (!std) return std.error();
  out.mean = mean->data;
  out.std = std->data;
  return out;
}

}  // namespace motion
}  // namespace bvhtok
