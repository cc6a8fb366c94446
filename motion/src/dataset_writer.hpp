// Inside build_dataset (not a public header): the writer of a dataset directory, fed finished takes
// in take order on one thread.
#pragma once

#include "dataset_take.hpp"
#include "bvhtok/skeleton/bvh_writer.hpp"
#include "bvhtok/skeleton/skeleton_compare.hpp"
#include "bvhtok/base/files.hpp"

namespace bvhtok {
inline namespace motion {
namespace dataset_internal {

namespace fs = std::filesystem;
using nlohmann::json;

// Everything that is written, in take order, on one thread.
class DatasetWriter {
 public:
  DatasetWriter(const fs::path& dir, const DatasetOptions& options) : dir_(dir), options_(options) {
    samples_per_window_ = static_cast<std::size_t>(std::llround(options.windows.frames / options.windows.fps * options.audio_rate));
  }

  Status add(const TakeData& take, bool training) {
    if (!windows_) {
      feature_size_ = take.feature_size;
      joint_names_ = take.joint_names;
      windows_.emplace((dir_ / "windows.npy").string(), "<f4",
                       std::vector<std::size_t>{static_cast<std::size_t>(options_.windows.frames), static_cast<std::size_t>(feature_size_)});
      if (!options_.motion_only) {
        audio_.emplace((dir_ / "audio.npy").string(), "<i2", std::vector<std::size_t>{samples_per_window_});
        words_.emplace((dir_ / "word_ids.npy").string(), "<i4", std::vector<std::size_t>{static_cast<std::size_t>(options_.windows.frames)});
      }
      sum_.assign(static_cast<std::size_t>(feature_size_), 0.0);
      sum_squares_ = sum_;
      first_skeleton_ = take.skeleton.skeleton;
      first_take_ = take.bvh_path;
    }
    if (Status s = check_same_skeleton(take); !s) return s;
    const std::string skeleton_file = "skeletons/" + take.report.name + ".bvh";
    if (Status s = write_bvh((dir_ / skeleton_file).string(), take.skeleton); !s) return s;
    json entry = {{"name", take.report.name}, {"split", take.report.split}, {"speaker", take.report.speaker},
                  {"frames", take.report.frames}, {"duration_s", take.report.motion_seconds},
                  {"audio_duration_s", take.report.audio_seconds}, {"words", take.report.words},
                  {"windows_kept", take.report.windows_kept}, {"windows_dropped", take.report.windows_dropped},
                  {"first_window", windows_->rows()}, {"skeleton", skeleton_file},
                  {"audio", take.report.has_audio}, {"transcript", take.report.has_transcript}};
    const int take_index = static_cast<int>(takes_.size());
    takes_.push_back(entry);
    const std::size_t frames = static_cast<std::size_t>(options_.windows.frames);
    const std::size_t p = static_cast<std::size_t>(feature_size_);
    std::vector<std::int16_t> pcm(samples_per_window_);
    for (const Window& w : take.windows) {
      if (!w.kept) continue;
      const float* rows = take.features.data() + static_cast<std::size_t>(w.start_frame) * p;
      if (Status s = windows_->append(rows, 1); !s) return s;
      if (training) accumulate(rows, frames);
      if (!options_.motion_only) {
        audio_slice(take.audio, w, pcm);
        if (Status s = audio_->append(pcm.data(), 1); !s) return s;
        const std::vector<int> ids = frame_word_ids(w, take.transcript, options_.windows, [&](int t) {
          return word_id(take.transcript.tokens[static_cast<std::size_t>(t)].word);
        });
        if (Status s = words_->append(ids.data(), 1); !s) return s;
      }
      window_take_.push_back(take_index);
      window_start_.push_back(w.start_frame);
      window_words_.push_back(w.word_count);
    }
    return {};
  }

  Status finish(const DatasetReport& report, const std::vector<std::pair<std::string, std::string>>& skipped) {
    for (auto* w : {&windows_, &audio_, &words_})
      if (w->has_value())
        if (Status s = (*w)->finish(); !s) return s;
    std::vector<float> mean(sum_.size()), std(sum_.size());
    for (std::size_t i = 0; i < sum_.size(); ++i) {
      const double n = static_cast<double>(std::max<std::size_t>(training_frames_, 1));
      const double m = sum_[i] / n;
      const double var = std::max(0.0, sum_squares_[i] / n - m * m);
      mean[i] = static_cast<float>(m);
      std[i] = std::sqrt(var) < 1e-6 ? 1.0f : static_cast<float>(std::sqrt(var));
    }
    if (Status s = write_npy((dir_ / "mean.npy").string(), {mean.size()}, mean.data()); !s) return s;
    if (Status s = write_npy((dir_ / "std.npy").string(), {std.size()}, std.data()); !s) return s;
    if (!options_.motion_only) {
      json vocab = {{"none", 0}, {"words", vocabulary_}};
      if (Status s = write_file_atomically((dir_ / "vocab.json").string(), json_text(vocab, 1) + "\n"); !s) return s;
    }
    return write_index(report, skipped);
  }

 private:
  // Every take's cleaned skeleton must be the first one's (skeleton_difference): its features mean
  // other poses otherwise, and no take is retargeted yet.
  Status check_same_skeleton(const TakeData& take) const {
    const std::string name = take.report.name.size() > 7 && take.report.name.compare(take.report.name.size() - 7, 7, "~mirror") == 0
                                 ? "its mirrored copy" : "this take";
    const std::string difference = skeleton_difference(first_skeleton_, take.skeleton.skeleton, first_take_, name);
    if (difference.empty() && take.feature_size == feature_size_) return {};
    return file_error(take.bvh_path, "its skeleton (after the joint subset) is not the one of " + first_take_ +
                                         ", the dataset's first take: " +
                                         (difference.empty() ? "its features differ in size" : difference) + "; " +
                                         (options_.retarget_to.empty() ? options_.retarget_remedy + ", or build one dataset per skeleton"
                                                                       : "build one dataset per skeleton"));
  }

  void accumulate(const float* rows, std::size_t frames) {
    const std::size_t p = sum_.size();
    for (std::size_t f = 0; f < frames; ++f)
      for (std::size_t i = 0; i < p; ++i) {
        const double v = rows[f * p + i];
        sum_[i] += v;
        sum_squares_[i] += v * v;
      }
    training_frames_ += frames;
  }

  void audio_slice(const LargeVector<std::int16_t>& audio, const Window& w, std::vector<std::int16_t>& pcm) const {
    const long long first = std::llround(w.start_time * options_.audio_rate);
    for (std::size_t i = 0; i < pcm.size(); ++i) {
      const long long s = first + static_cast<long long>(i);
      pcm[i] = s >= 0 && s < static_cast<long long>(audio.size()) ? audio[static_cast<std::size_t>(s)] : 0;
    }
  }

  int word_id(const std::string& word) {
    auto [it, inserted] = ids_.emplace(word, static_cast<int>(vocabulary_.size()) + 1);
    if (inserted) vocabulary_.push_back(word);
    return it->second;
  }

  Status write_index(const DatasetReport& report, const std::vector<std::pair<std::string, std::string>>& skipped) {
    json joints = json::array();
    for (const auto& j : options_.joints.joints) joints.push_back(j);
    json root_features = json::array();
    if (options_.root == RootMode::Velocity) root_features = {"vx", "vz", "height", "yaw_rate"};
    json skipped_json = json::array();
    for (const auto& [name, why] : skipped) skipped_json.push_back({{"name", name}, {"reason", why}});
    const json index = {
        {"format", "bvhtok-dataset"},
        {"version", kDatasetFormatVersion},
        {"options",
         {{"fps", options_.windows.fps}, {"window", options_.windows.frames}, {"step", options_.windows.step},
          {"min_words", options_.windows.min_words}, {"joint_subset", options_.joints.name}, {"joint_list", joints},
          {"root", std::string(root_mode_name(options_.root))}, {"mirror", options_.mirror},
          {"audio_rate", options_.audio_rate}, {"tsv_spaces", options_.transcript.allow_space_separated},
          {"motion_only", options_.motion_only}, {"retarget_to", options_.retarget_to}}},
        {"features",
         {{"file", "windows.npy"}, {"size", feature_size_}, {"joints", joint_names_},
          {"per_joint", "6d: R00 R10 R20 R01 R11 R21 (first two columns of the local rotation)"},
          {"root_features", root_features}}},
        {"files", files()},
        {"statistics_frames", training_frames_},
        {"windows_kept", report.windows_kept},
        {"windows_dropped", report.windows_dropped},
        {"takes", takes_},
        {"skipped", skipped_json},
        {"windows", {{"take", window_take_}, {"start_frame", window_start_}, {"word_count", window_words_}}}};
    return write_file_atomically((dir_ / "index.json").string(), json_text(index, 1) + "\n");
  }

  // The "files" of index.json: a motion-only dataset has no audio, word ids or vocabulary.
  json files() const {
    json files = {{"windows", "windows.npy"}, {"mean", "mean.npy"}, {"std", "std.npy"}};
    if (!options_.motion_only) {
      files["audio"] = "audio.npy";
      files["audio_scale"] = 1.0 / 32767.0;
      files["word_ids"] = "word_ids.npy";
      files["vocabulary"] = "vocab.json";
    }
    return files;
  }

  fs::path dir_;
  const DatasetOptions& options_;
  std::size_t samples_per_window_ = 0;
  int feature_size_ = 0;
  std::vector<std::string> joint_names_;
  Skeleton first_skeleton_;
  std::string first_take_;
  std::optional<NpyStreamWriter> windows_, audio_, words_;
  std::vector<double> sum_, sum_squares_;
  std::size_t training_frames_ = 0;
  std::map<std::string, int> ids_;
  std::vector<std::string> vocabulary_;
  json takes_ = json::array();
  std::vector<int> window_take_, window_start_, window_words_;
};

}  // namespace dataset_internal
}  // namespace motion
}  // namespace bvhtok
