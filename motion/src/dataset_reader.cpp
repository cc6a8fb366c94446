#include "bvhtok/base/files.hpp"
#include "bvhtok/motion/dataset_reader.hpp"

#include <nlohmann/json.hpp>

#include "bvhtok/motion/dataset.hpp"
#include "bvhtok/motion/dataset_index.hpp"
#include "bvhtok/motion/npy.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"

namespace bvhtok {
inline namespace motion {

void normalise_features(std::vector<float>& values, const std::vector<float>& mean, const std::vector<float>& std) {
  const std::size_t p = mean.size();
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = (values[i] - mean[i % p]) / std[i % p];
}

void denormalise_features(std::vector<float>& values, const std::vector<float>& mean, const std::vector<float>& std) {
  const std::size_t p = mean.size();
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = values[i] * std[i % p] + mean[i % p];
}

void hold_out_when_no_validation(std::vector<bool>& is_validation, int holdout) {
  for (bool v : is_validation)
    if (v) return;
  if (holdout <= 0) return;
  for (std::size_t i = 0; i < is_validation.size(); ++i)
    is_validation[i] = (is_validation.size() - 1 - i) % static_cast<std::size_t>(holdout) == 0;
}

std::vector<bool> shard_rows(const std::vector<bool>& is_validation, DatasetShard shard, std::size_t& train_total,
                             std::size_t& validation_total) {
  // A window is kept when its position among the windows of its split falls to this shard.
  std::vector<bool> keep(is_validation.size());
  train_total = validation_total = 0;
  for (std::size_t i = 0; i < is_validation.size(); ++i) {
    std::size_t& position = is_validation[i] ? validation_total : train_total;
    keep[i] = position % static_cast<std::size_t>(shard.count) == static_cast<std::size_t>(shard.index);
    ++position;
  }
  return keep;
}

Expected<DatasetWindows> load_dataset_windows(const std::string& dir, int holdout, DatasetShard shard) {
  if (shard.count < 1 || shard.index < 0 || shard.index >= shard.count)
    return file_error(dir, "shard " + std::to_string(shard.index) + " of " + std::to_string(shard.count) + " does not exist");
  Expected<DatasetIndex> index = read_dataset_index(dir);
  if (!index) return index.error();
  DatasetWindows out;
  out.options = index->options;
  out.joints = index->joints;
  std::vector<bool> is_validation = index->validation_windows();
  if (!index->takes.empty())
    if (Status s = read_file(dir + "/" + index->takes.front().skeleton, out.skeleton_bvh); !s) return s.error();
  hold_out_when_no_validation(is_validation, holdout);
  const std::vector<bool> keep = shard_rows(is_validation, shard, out.train_total, out.validation_total);
  std::size_t rows = 0;
  Expected<NpyArray> windows =
      read_npy_rows(dir + "/windows.npy", [&](std::size_t row) { return row < keep.size() && keep[row]; }, &rows);
  Expected<NpyArray> mean = read_npy(dir + "/mean.npy");
  Expected<NpyArray> std = read_npy(dir + "/std.npy");
  for (const auto* a : {&windows, &mean, &std})
    if (!*a) return a->error();
  std::size_t kept = 0;
  for (bool k : keep) kept += k;
  if (windows->shape.size() != 3 || rows != keep.size() || windows->shape[0] != kept || mean->data.size() != windows->shape[2] ||
      std->data.size() != windows->shape[2])
    return file_error(dir, "windows.npy, mean.npy, std.npy and index.json disagree on the number of windows or features");
  out.frames = static_cast<int>(windows->shape[1]);
  out.features = static_cast<int>(windows->shape[2]);
  out.mean = mean->data;
  out.std = std->data;
  const std::size_t window_size = static_cast<std::size_t>(out.frames) * static_cast<std::size_t>(out.features);
  std::size_t row = 0;
  for (std::size_t i = 0; i < is_validation.size(); ++i) {
    if (!keep[i]) continue;
    std::vector<float>& target = is_validation[i] ? out.validation : out.train;
    target.insert(target.end(), windows->data.begin() + static_cast<std::ptrdiff_t>(row * window_size),
                  windows->data.begin() + static_cast<std::ptrdiff_t>((row + 1) * window_size));
    (is_validation[i] ? out.validation_count : out.train_count)++;
    ++row;
  }
  normalise_features(out.train, out.mean, out.std);
  normalise_features(out.validation, out.mean, out.std);
  return out;
}

}  // namespace motion
}  // namespace bvhtok
