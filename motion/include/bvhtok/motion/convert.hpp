// The `convert` pipeline as a library call: read a BVH clip, resample it, restrict it to a joint
// subset, and write the BVH and (optionally) its feature file. The CLI only maps flags onto
// ConvertOptions.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "bvhtok/motion/features.hpp"
#include "bvhtok/motion/resample.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/skeleton/joint_subset.hpp"

namespace bvhtok {
inline namespace motion {

struct ConvertOptions {
  std::optional<double> fps;                 ///< target frame rate; none keeps the clip's rate
  ResampleMethod method = ResampleMethod::Interpolate;
  std::optional<JointSubset> joints;         ///< none keeps every joint
  bool root_positions = false;               ///< also write the root position feature file
  BvhReadOptions read;                       ///< strictness and warnings of the reader
};

/// The clip after resampling (first) and joint selection (second). Works on local poses in between,
/// so only the kept joints are converted back to Euler channels.
Expected<Bvh> convert_clip(Bvh bvh, const ConvertOptions& options, const std::string& file_name = "");

/// Reads `input`, converts it, writes `output_bvh` (if not empty) and `output_features` (if not
/// empty) atomically. Every error names the file it concerns.
Status convert_file(const std::string& input, const std::string& output_bvh, const std::string& output_features,
                    const ConvertOptions& options);

/// One file of a conversion: its input and where its BVH and features go ("" for none).
struct ConvertJob {
  std::string input, output, features;
  /// Whether `error` (of convert_file on this job) is about one of its outputs, not its input.
  bool is_output_error(const Error& error) const;
};

/// Every .bvh file under `input_dir` (recursively, any case of the extension, sorted by path), each to the
/// same relative path under `output_dir` and, when `features_dir` is not empty, as .npy under it.
std::vector<ConvertJob> convert_jobs_for_directory(const std::string& input_dir, const std::string& output_dir,
                                                   const std::string& features_dir);

/// Runs convert_file on every job on `threads` threads (at least one); `done(job, status)` is called after
/// each, from the converting threads, one call at a time.
void convert_files(const std::vector<ConvertJob>& jobs, const ConvertOptions& options, unsigned threads,
                   const std::function<void(std::size_t, const Status&)>& done);

}  // namespace motion
}  // namespace bvhtok
