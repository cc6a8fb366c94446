// Loading a dataset directory's windows for training and evaluation.
#pragma once

#include <string>
#include <vector>

#include "bvhtok/base/error.hpp"

namespace bvhtok {
inline namespace motion {

/// Windows of a dataset, normalised with its statistics: (x - mean) / std, feature by feature.
struct DatasetWindows {
  int frames = 0, features = 0;        ///< T and P
  std::vector<float> train;            ///< train_count x T x P
  std::vector<float> validation;       ///< validation_count x T x P
  std::size_t train_count = 0, validation_count = 0;  ///< windows held (this shard's)
  std::size_t train_total = 0, validation_total = 0;  ///< windows of the whole dataset
  std::vector<float> mean, std;        ///< P each
  std::string options;                 ///< index.json "options", as JSON text
  std::vector<std::string> joints;     ///< feature joint order
  std::string skeleton_bvh;            ///< BVH text of the first take's cleaned skeleton
};

/// One of `count` disjoint parts of a dataset (a rank's share in data-parallel training): training
/// window t (counting the training windows only) belongs to part t % count, as row t / count; the
/// same for validation windows.
struct DatasetShard {
  int index = 0, count = 1;
};

/// Which windows (rows of the dataset's .npy files) belong to `shard`, given which are validation
/// windows; also counts the training and validation windows of the whole dataset.
std::vector<bool> shard_rows(const std::vector<bool>& is_validation, DatasetShard shard, std::size_t& train_total,
                             std::size_t& validation_total);

/// Reads `dir` (data-spec/dataset.md). Validation windows are those of takes in split `val`; when
/// there are none, every `holdout`-th window (counting from the last) is held out instead (0: none).
/// With a shard, only that shard's windows are read from windows.npy.
Expected<DatasetWindows> load_dataset_windows(const std::string& dir, int holdout = 10, DatasetShard shard = {});

/// The validation rule of load_dataset_windows: `is_validation` (per window, true for split `val`)
/// is left as it is when any window is marked; otherwise every `holdout`-th window counting from
/// the last is marked (holdout <= 0: none).
void hold_out_when_no_validation(std::vector<bool>& is_validation, int holdout);

/// (x - mean) / std and its inverse, in place, over rows of mean.size() features.
void normalise_features(std::vector<float>& values, const std::vector<float>& mean, const std::vector<float>& std);
void denormalise_features(std::vector<float>& values, const std::vector<float>& mean, const std::vector<float>& std);

}  // namespace motion
}  // namespace bvhtok
