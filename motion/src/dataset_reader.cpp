#include "bvhtok/motion/dataset_reader.hpp"

#include <nlohmann/json.hpp>

#include "bvhtok/motion/dataset.hpp"
#include "bvhtok/motion/npy.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"

namespace bvhtok {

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

Expected<DatasetWindows> load_dataset_windows(const std::string& dir, int holdout) {
  const std::string index_path = dir + "/index.json";
  std::string text;
  if (Status s = read_file(index_path, text); !s) return s.error();
  DatasetWindows out;
  std::vector<bool> is_validation;
  try {
    const nlohmann::json index = nlohmann::json::parse(text);
    if (index.value("format", "") != "bvhtok-dataset") return Error{index_path, 0, 0, "not a bvhtok dataset index"};
    if (index.at("version").get<int>() > kDatasetFormatVersion)
      return Error{index_path, 0, 0, "dataset format version " + std::to_string(index.at("version").get<int>()) +
                                         " is newer than this bvhtok reads"};
    out.options = index.at("options").dump();
    out.joints = index.at("features").at("joints").get<std::vector<std::string>>();
    const auto& takes = index.at("takes");
    for (int take : index.at("windows").at("take"))
      is_validation.push_back(takes.at(static_cast<std::size_t>(take)).at("split").get<std::string>() == "val");
    if (!takes.empty()) {
      if (Status s = read_file(dir + "/" + takes.at(0).at("skeleton").get<std::string>(), out.skeleton_bvh); !s) return s.error();
    }
  } catch (const nlohmann::json::exception& e) {
    return Error{index_path, 0, 0, std::string("malformed index: ") + e.what()};
  }
  Expected<NpyArray> windows = read_npy(dir + "/windows.npy");
  Expected<NpyArray> mean = read_npy(dir + "/mean.npy");
  Expected<NpyArray> std = read_npy(dir + "/std.npy");
  for (const auto* a : {&windows, &mean, &std})
    if (!*a) return a->error();
  if (windows->shape.size() != 3 || windows->shape[0] != is_validation.size() || mean->data.size() != windows->shape[2] ||
      std->data.size() != windows->shape[2])
    return Error{dir, 0, 0, "windows.npy, mean.npy, std.npy and index.json disagree on the number of windows or features"};
  out.frames = static_cast<int>(windows->shape[1]);
  out.features = static_cast<int>(windows->shape[2]);
  out.mean = mean->data;
  out.std = std->data;
  hold_out_when_no_validation(is_validation, holdout);
  const std::size_t window_size = static_cast<std::size_t>(out.frames) * static_cast<std::size_t>(out.features);
  for (std::size_t i = 0; i < is_validation.size(); ++i) {
    std::vector<float>& target = is_validation[i] ? out.validation : out.train;
    target.insert(target.end(), windows->data.begin() + static_cast<std::ptrdiff_t>(i * window_size),
                  windows->data.begin() + static_cast<std::ptrdiff_t>((i + 1) * window_size));
    (is_validation[i] ? out.validation_count : out.train_count)++;
  }
  normalise_features(out.train, out.mean, out.std);
  normalise_features(out.validation, out.mean, out.std);
  return out;
}

}  // namespace bvhtok
