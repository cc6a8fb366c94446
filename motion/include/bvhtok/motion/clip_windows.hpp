// Training windows straight from BVH clips, without transcripts or audio: for codec experiments
// and benchmarks on motion that has no speech (every window is kept, none is filtered by words).
#pragma once

#include <string>
#include <vector>

#include "bvhtok/motion/dataset.hpp"
#include "bvhtok/motion/dataset_reader.hpp"

namespace bvhtok {
inline namespace motion {

/// Cleans each clip as build_dataset would (options.windows.fps, options.joints, options.root),
/// cuts windows of options.windows.frames frames every options.windows.step frames, holds out every
/// `holdout`-th window (counting over all clips; 0: none) as validation, and normalises both sets
/// with the mean and std of the training windows (std below 1e-6 stored as 1). `options` of the
/// result is empty: these windows come from no dataset directory.
Expected<DatasetWindows> windows_from_clips(const std::vector<std::string>& bvh_paths, const DatasetOptions& options,
                                            int holdout = 5);

/// How each clip is split in time for a held-out measurement (the protocol of the tokenizer
/// comparisons): the last `held_out_fraction` of each clip's cleaned frames is held out; training
/// windows are cut every `train_step` frames from the frames before it, held-out windows every
/// `held_out_step` frames from the held-out part. No window crosses the boundary.
struct TimeSplit {
  double held_out_fraction = 0.2;
  int train_step = 4;       ///< frames
  int held_out_step = 10;   ///< frames
};

/// windows_from_clips with each clip's tail held out (TimeSplit) instead of every n-th window;
/// options.windows.step is not used. Errors: a fraction outside [0, 1), a step below 1, clips too
/// short for one training window.
Expected<DatasetWindows> windows_from_clips(const std::vector<std::string>& bvh_paths, const DatasetOptions& options,
                                            const TimeSplit& split);

}  // namespace motion
}  // namespace bvhtok
