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

}  // namespace motion
}  // namespace bvhtok
