#include "bvhtok/motion/clip_windows.hpp"

#include <cmath>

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

Expected<DatasetWindows> windows_from_clips(const std::vector<std::string>& bvh_paths, const DatasetOptions& options,
                                            int holdout) {
  DatasetWindows out;
  out.frames = options.windows.frames;
  const int step = options.windows.step;
  if (out.frames < 1 || step < 1) return general_error("windows need a length and a step of at least one frame");
  std::size_t counted = 0;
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
    const std::size_t window_values = static_cast<std::size_t>(out.frames) * static_cast<std::size_t>(out.features);
    for (long long start = 0; start + out.frames <= clip->frames; start += step, ++counted) {
      const float* first = clip->features.data() + static_cast<std::size_t>(start) * static_cast<std::size_t>(out.features);
      const bool held_out = holdout > 0 && counted % static_cast<std::size_t>(holdout) == static_cast<std::size_t>(holdout - 1);
      std::vector<float>& into = held_out ? out.validation : out.train;
      into.insert(into.end(), first, first + window_values);
      ++(held_out ? out.validation_count : out.train_count);
    }
  }
  if (out.train_count == 0) return general_error("the clips are too short for one training window");
  statistics(out.train, static_cast<std::size_t>(out.features), out.mean, out.std);
  normalise_features(out.train, out.mean, out.std);
  normalise_features(out.validation, out.mean, out.std);
  return out;
}

}  // namespace motion
}  // namespace bvhtok
