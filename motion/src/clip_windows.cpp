#include "bvhtok/motion/clip_windows.hpp"

#include <cmath>
#include <functional>

#include "bvhtok/skeleton/bvh_writer.hpp"

namespace bvhtok {
inline namespace motion {

namespace {
// Per-feature mean and std over rows of `p` values.
void statistics(const std::vector<float>& rows, std::size_t p, std::vector<float>& mean, std::vector<float>& std) {
  std::vector<double> sum(p, 0.0), square(p, 0.0);
  const std::size_t n = rows.size() / p;
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t k = 0; k < p; ++k) {
      const double v = rows[r * p + k];
      sum[k] += v;
      square[k] += v * v;
    }
  mean.resize(p);
  std.resize(p);
  for (std::size_t k = 0; k < p; ++k) {
    const double m = n ? sum[k] / static_cast<double>(n) : 0.0;
    const double deviation = n ? std::sqrt(std::max(0.0, square[k] / static_cast<double>(n) - m * m)) : 0.0;
    mean[k] = static_cast<float>(m);
    std[k] = deviation < 1e-6 ? 1.0f : static_cast<float>(deviation);
  }
}
}  // namespace

namespace {

// Every clip cleaned, its windows added by `cut(clip, out)`; then the statistics of the training
// windows normalise both sets.
Expected<DatasetWindows> collect_windows(const std::vector<std::string>& bvh_paths, const DatasetOptions& options,
                                         const std::function<void(const CleanedFeatures&, DatasetWindows&)>& cut) {
  DatasetWindows out;
  out.frames = options.windows.frames;
  if (out.frames < 1) return general_error("windows need a length of at least one frame");
  for (const std::string& path : bvh_paths) {
    Expected<CleanedFeatures> clip = clean_features(path, options);
    if (!clip) return clip.error();
    if (out.joints.empty()) {
      out.features = clip->feature_size;
      out.joints = clip->joints;
      out.skeleton_bvh = format_bvh(clip->skeleton);
    } else if (clip->joints != out.joints || clip->feature_size != out.features) {
      return file_error(path, "this clip's cleaned joints differ from those of " + bvh_paths.front());
    }
    cut(*clip, out);
  }
  if (out.train_count == 0) return general_error("the clips are too short for one training window");
  statistics(out.train, static_cast<std::size_t>(out.features), out.mean, out.std);
  normalise_features(out.train, out.mean, out.std);
  normalise_features(out.validation, out.mean, out.std);
  return out;
}

// The window of `clip` starting at frame `start`, appended to the training or the held-out set.
void add_window(const CleanedFeatures& clip, long long start, bool held_out, DatasetWindows& out) {
  const std::size_t window_values = static_cast<std::size_t>(out.frames) * static_cast<std::size_t>(out.features);
  const float* first = clip.features.data() + static_cast<std::size_t>(start) * static_cast<std::size_t>(out.features);
  std::vector<float>& into = held_out ? out.validation : out.train;
  into.insert(into.end(), first, first + window_values);
  ++(held_out ? out.validation_count : out.train_count);
}

}  // namespace

Expected<DatasetWindows> windows_from_clips(const std::vector<std::string>& bvh_paths, const DatasetOptions& options,
                                            int holdout) {
  const int step = options.windows.step;
  if (step < 1) return general_error("windows need a step of at least one frame");
  std::size_t counted = 0;
  return collect_windows(bvh_paths, options, [&](const CleanedFeatures& clip, DatasetWindows& out) {
    for (long long start = 0; start + out.frames <= clip.frames; start += step, ++counted)
      add_window(clip, start, holdout > 0 && counted % static_cast<std::size_t>(holdout) == static_cast<std::size_t>(holdout - 1), out);
  });
}

Expected<DatasetWindows> windows_from_clips(const std::vector<std::string>& bvh_paths, const DatasetOptions& options,
                                            const TimeSplit& split) {
  if (!(split.held_out_fraction >= 0 && split.held_out_fraction < 1))
    return general_error("the held-out fraction must be in [0, 1)");
  if (split.train_step < 1 || split.held_out_step < 1) return general_error("window steps must be at least one frame");
  return collect_windows(bvh_paths, options, [&](const CleanedFeatures& clip, DatasetWindows& out) {
    const long long boundary = clip.frames - static_cast<long long>(std::llround(split.held_out_fraction * clip.frames));
    for (long long start = 0; start + out.frames <= boundary; start += split.train_step) add_window(clip, start, false, out);
    for (long long start = boundary; start + out.frames <= clip.frames; start += split.held_out_step) add_window(clip, start, true, out);
  });
}

}  // namespace motion
}  // namespace bvhtok
