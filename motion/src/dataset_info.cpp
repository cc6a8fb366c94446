#include "bvhtok/motion/dataset_info.hpp"

#include <nlohmann/json.hpp>

#include "bvhtok/motion/dataset.hpp"
#include "bvhtok/motion/npy.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"

namespace bvhtok {

Expected<DatasetSummary> read_dataset_summary(const std::string& dir) {
  const std::string path = dir + "/index.json";
  std::string text;
  if (Status s = read_file(path, text); !s) return s.error();
  try {
    const nlohmann::json index = nlohmann::json::parse(text);
    if (index.value("format", "") != "bvhtok-dataset") return Error{path, 0, 0, "not a bvhtok dataset index"};
    DatasetSummary out;
    out.version = index.at("version").get<int>();
    if (out.version > kDatasetFormatVersion)
      return Error{path, 0, 0, "dataset format version " + std::to_string(out.version) + " is newer than this bvhtok reads (" +
                                   std::to_string(kDatasetFormatVersion) + ")"};
    out.options = index.at("options").dump();
    const double fps = index.at("options").at("fps").get<double>();
    const int window = index.at("options").at("window").get<int>();
    for (const auto& take : index.at("takes")) {
      ++out.takes;
      ++out.takes_per_split[take.at("split").get<std::string>()];
      ++out.takes_per_speaker[take.value("speaker", "")];
      out.motion_hours += take.at("duration_s").get<double>() / 3600.0;
    }
    for (const auto& s : index.at("skipped")) out.skipped.push_back(s.at("name").get<std::string>() + ": " + s.at("reason").get<std::string>());
    out.skipped_takes = static_cast<int>(out.skipped.size());
    out.windows_kept = index.at("windows_kept").get<std::size_t>();
    out.windows_dropped = index.at("windows_dropped").get<std::size_t>();
    out.window_hours = static_cast<double>(out.windows_kept) * window / fps / 3600.0;
    for (int words : index.at("windows").at("word_count")) ++out.words_per_window[words];
    out.feature_size = index.at("features").at("size").get<int>();
    out.joints = index.at("features").at("joints").get<std::vector<std::string>>();
    Expected<NpyArray> mean = read_npy(dir + "/mean.npy");
    Expected<NpyArray> std = read_npy(dir + "/std.npy");
    if (!mean) return mean.error();
    if (!std) return std.error();
    out.mean = mean->data;
    out.std = std->data;
    return out;
  } catch (const nlohmann::json::exception& e) {
    return Error{path, 0, 0, std::string("malformed index: ") + e.what()};
  }
}

}  // namespace bvhtok
