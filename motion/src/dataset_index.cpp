#include "bvhtok/motion/dataset_index.hpp"
#include "bvhtok/base/json_text.hpp"

#include <nlohmann/json.hpp>

#include "bvhtok/base/files.hpp"
#include "bvhtok/motion/dataset.hpp"

namespace bvhtok {
inline namespace motion {

std::vector<bool> DatasetIndex::validation_windows() const {
  std::vector<bool> out;
  out.reserve(window_take.size());
  for (int take : window_take) out.push_back(takes[static_cast<std::size_t>(take)].split == "val");
  return out;
}

Expected<DatasetIndex> read_dataset_index(const std::string& dir) {
  DatasetIndex out;
  out.path = dir + "/index.json";
  std::string text;
  if (Status s = read_file(out.path, text); !s) return s.error();
  try {
    const nlohmann::json index = nlohmann::json::parse(text);
    if (index.value("format", "") != "bvhtok-dataset") return file_error(out.path, "not a bvhtok dataset index");
    out.version = whole_number<int>(index.at("version"));
    if (out.version > kDatasetFormatVersion)
      return file_error(out.path, "dataset format version " + std::to_string(out.version) + " is newer than this bvhtok reads (" +
                                      std::to_string(kDatasetFormatVersion) + ")");
    const nlohmann::json& options = index.at("options");
    out.options = json_text(options);
    out.fps = options.at("fps").get<double>();
    out.window_frames = whole_number<int>(options.at("window"));
    out.audio_rate = whole_number<int>(options.at("audio_rate"));
    if (!(out.fps > 0) || out.window_frames <= 0)
      return file_error(out.path, "malformed index: fps and window must be positive");
    out.feature_size = whole_number<int>(index.at("features").at("size"));
    out.joints = index.at("features").at("joints").get<std::vector<std::string>>();
    const nlohmann::json& files = index.at("files");
    out.has_speech = files.contains("audio") && files.contains("word_ids") && files.contains("vocabulary");
    for (const auto& take : index.at("takes"))
      out.takes.push_back({take.at("name").get<std::string>(), take.at("split").get<std::string>(), take.value("speaker", ""),
                           take.at("duration_s").get<double>(), take.at("skeleton").get<std::string>(),
                           take.value("audio", out.has_speech), take.value("transcript", out.has_speech)});
    for (const auto& s : index.at("skipped")) out.skipped.push_back(s.at("name").get<std::string>() + ": " + s.at("reason").get<std::string>());
    out.windows_kept = whole_number<std::size_t>(index.at("windows_kept"));
    out.windows_dropped = whole_number<std::size_t>(index.at("windows_dropped"));
    out.window_take = whole_numbers<int>(index.at("windows").at("take"));
    out.window_word_count = whole_numbers<int>(index.at("windows").at("word_count"));
  } catch (const nlohmann::json::exception& e) {
    return file_error(out.path, std::string("malformed index: ") + e.what());
  }
  for (int take : out.window_take)
    if (take < 0 || static_cast<std::size_t>(take) >= out.takes.size())
      return file_error(out.path, "malformed index: a window of take " + std::to_string(take) + ", which is not listed");
  return out;
}

}  // namespace motion
}  // namespace bvhtok
