// Inside build_dataset (not a public header): one take read and cleaned into memory, and the
// writer that streams finished takes to the dataset directory in take order.
#pragma once

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "bvhtok/base/json_text.hpp"
#include "bvhtok/motion/dataset.hpp"
#include "bvhtok/motion/npy.hpp"
#include "bvhtok/skeleton/joint_subset.hpp"

namespace bvhtok {
inline namespace motion {
namespace dataset_internal {

// One take, cleaned, in memory until written.
struct TakeData {
  TakeReport report;
  int feature_size = 0;
  LargeVector<float> features;  // frames x P
  std::vector<Window> windows;
  Transcript transcript;
  LargeVector<std::int16_t> audio;  // options.audio_rate, 16-bit PCM (converted once, sliced per window)
  Bvh skeleton;                 // the cleaned skeleton, 0 frames
  std::string bvh_path;         // the take's motion file, for messages
  std::vector<std::string> joint_names;
};

/// Why a take cannot be in a dataset with speech, or "" when it can: it needs its audio (a transcript
/// is optional: without one the take conditions on audio alone).
std::string missing_speech(const TakeFiles& take);

/// Resample, subset, root mode: the cleaned poses of a take (errors name `path`).
Expected<PoseSubset> clean_poses(const Bvh& bvh, const std::string& path, const DatasetOptions& options);

/// The take read and cleaned as build_dataset does (optionally mirrored, retargeted onto
/// `retarget_target` first when it is not null), with its windows, transcript and audio.
Expected<TakeData> process_take(const TakeFiles& take, bool mirrored, const DatasetOptions& options, const Bvh* retarget_target);

}  // namespace dataset_internal
}  // namespace motion
}  // namespace bvhtok
