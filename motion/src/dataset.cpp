// build_dataset: clean takes in parallel, stream their windows to .npy files in take order.
#include "bvhtok/motion/dataset.hpp"
#include "bvhtok/base/json_text.hpp"

#include <nlohmann/json.hpp>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <cstdio>
#include <optional>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "bvhtok/audio/audio.hpp"
#include "bvhtok/motion/mirror.hpp"
#include "bvhtok/motion/model_features.hpp"
#include "bvhtok/motion/npy.hpp"
#include "bvhtok/motion/resample.hpp"
#include "bvhtok/base/files.hpp"
#include "bvhtok/base/limits.hpp"
#include "bvhtok/base/notice.hpp"
#include "bvhtok/base/temporary_files.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/skeleton/bvh_writer.hpp"
#include "bvhtok/skeleton/forward_kinematics.hpp"
#include "bvhtok/skeleton/retarget.hpp"
#include "bvhtok/skeleton/skeleton_compare.hpp"

namespace bvhtok {
inline namespace motion {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// One take, cleaned, in memory until written.
struct TakeData {
  TakeReport report;
  int feature_size = 0;
  LargeVector<float> features;  // frames x P
  std::vector<Window> windows;
  Transcript transcript;
  LargeVector<std::int16_t> audio;  // options.audio_rate, 16-bit PCM (converted once, sliced per window)
  Bvh skeleton;                 // the cleaned skeleton, 0 frames
  std::string bvh_path;         // the take's motion file, for messages
  std::vector<std::string> joint_names;
};

Error fail_take(const TakeFiles& take, std::string message) { return file_error(take.bvh, std::move(message)); }

// Why a take cannot be in a dataset with speech, or "" when it can: it needs its audio (a transcript
// is optional: without one the take conditions on audio alone).
std::string missing_speech(const TakeFiles& take) {
  if (!take.audio.empty()) return "";
  if (take.transcript.empty()) return "no audio (" + take.name + ".wav) and no transcript (" + take.name + ".tsv, .TextGrid or .json) for this take";
  return "no audio (" + take.name + ".wav) for this take";
}

// Reads the take's transcript and its audio (16-bit PCM at options.audio_rate) into `data`.
Status read_speech(const TakeFiles& take, const DatasetOptions& options, TakeData& data) {
  if (!take.transcript.empty()) {
    Expected<Transcript> transcript = read_transcript(take.transcript, options.transcript);
    if (!transcript) return transcript.error();
    data.transcript = std::move(transcript).value();
    data.report.has_transcript = true;
  } else {
    data.report.warnings.push_back(take.bvh + ": note: no transcript (" + take.name +
                                   ".tsv, .TextGrid or .json): its windows skip the word filter and condition on audio alone");
  }
  Expected<Audio> audio = read_audio_at(take.audio, options.audio_rate);
  if (!audio) return audio.error();
  data.audio.resize(audio->samples.size());
  std::transform(audio->samples.begin(), audio->samples.end(), data.audio.begin(), [](float v) {
    return static_cast<std::int16_t>(std::lround(std::clamp(std::isnan(v) ? 0.0f : v, -1.0f, 1.0f) * 32767.0f));
  });
  data.report.has_audio = true;
  data.report.audio_seconds = static_cast<double>(data.audio.size()) / options.audio_rate;
  data.report.words = data.transcript.word_count();
  return {};
}

// Warns (or, with options.strict, fails) when the audio and the motion differ in length by more than
// options.audio_tolerance seconds.
Status check_audio_length(const TakeFiles& take, const DatasetOptions& options, TakeReport& report) {
  const double mismatch = report.audio_seconds - report.motion_seconds;
  if (std::abs(mismatch) <= options.audio_tolerance) return {};
  char text[200];
  std::snprintf(text, sizeof text, "%s: warning: audio is %.2f s, motion %.2f s (%+.2f s); windows use the motion's "
                "length, missing audio is silence", take.audio.c_str(), report.audio_seconds, report.motion_seconds, mismatch);
  report.warnings.push_back(text);
  if (options.strict) return file_error(take.audio, text);
  return {};
}

// Resample, subset, root mode: the cleaned poses of a take.
Expected<PoseSubset> clean_poses(const Bvh& bvh, const std::string& path, const DatasetOptions& options) {
  Expected<LocalPoses> poses = resample_to_poses(bvh, options.windows.fps);
  if (!poses) return file_error(path, poses.error().message);
  Expected<PoseSubset> subset = select_joint_poses(bvh.skeleton, *poses, options.joints, path);
  if (!subset) return subset.error();
  apply_root_mode(*subset, *poses, options.root);
  return subset;
}

// `bvh` retargeted onto `target` (the take's file named in errors), unless it is already on that skeleton.
Status retarget_onto(Bvh& bvh, const Bvh& target, const TakeFiles& take, const std::string& target_name, TakeReport& report) {
  if (skeleton_difference(target.skeleton, bvh.skeleton, target_name, take.bvh).empty()) return {};
  Expected<JointMap> map = match_joints(bvh.skeleton, target.skeleton);
  if (!map) return fail_take(take, "cannot be retargeted onto " + target_name + ": " + map.error().message);
  RetargetReport retargeted;
  Expected<Bvh> moved = retarget(bvh, target, *map, &retargeted);
  if (!moved) return fail_take(take, "cannot be retargeted onto " + target_name + ": " + moved.error().message);
  bvh = std::move(moved).value();
  char text[160];
  std::snprintf(text, sizeof text, ": note: retargeted onto %s (%zu of %d joints mapped, root path x %.4g)", target_name.c_str(),
                retargeted.map.pairs.size(), target.skeleton.joint_count(), retargeted.scale);
  report.warnings.push_back(take.bvh + text);
  return {};
}

Expected<TakeData> process_take(const TakeFiles& take, bool mirrored, const DatasetOptions& options, const Bvh* retarget_target) {
  TakeData data;
  data.report.name = mirrored ? take.name + "~mirror" : take.name;
  data.report.split = take.split;
  data.report.speaker = take.speaker;
  data.bvh_path = take.bvh;
  if (!options.motion_only)
    if (const std::string why = missing_speech(take); !why.empty()) return fail_take(take, why);
  BvhReadOptions read;
  read.on_warning = [&](const Error& w) { data.report.warnings.push_back(w.to_string("warning")); };
  Expected<Bvh> bvh = read_bvh(take.bvh, read);
  if (!bvh) return bvh.error();
  if (retarget_target)
    if (Status s = retarget_onto(*bvh, *retarget_target, take, options.retarget_to, data.report); !s) return s.error();
  if (mirrored) {
    Expected<Bvh> m = mirror_left_right(*bvh);
    if (!m) return fail_take(take, m.error().message);
    bvh = std::move(m).value();
  }
  Expected<PoseSubset> subset = clean_poses(*bvh, take.bvh, options);
  if (!subset) return subset.error();
  data.features = model_features(*subset, options.root, options.windows.fps, data.feature_size, data.joint_names);
  data.skeleton.skeleton = subset->skeleton;
  data.skeleton.set_frame_time(1.0 / options.windows.fps);
  const int frames = subset->poses.frames;
  data.report.frames = frames;
  data.report.motion_seconds = frames / options.windows.fps;
  WindowOptions windows = options.windows;
  if (!options.motion_only) {
    if (Status s = read_speech(take, options, data); !s) return s.error();
    if (Status s = check_audio_length(take, options, data.report); !s) return s.error();
  }
  if (!data.report.has_transcript) windows.min_words = 0;  // no words to count: every window is kept
  data.windows = cut_windows(frames, data.transcript, windows);
  for (const Window& w : data.windows) (w.kept ? data.report.windows_kept : data.report.windows_dropped)++;
  data.report.ok = true;
  return data;
}

// A directory removed (with everything in it) on destruction and on a terminating signal.
struct TempDirectory {
  fs::path path;
  TemporaryRegistration registration;
  explicit TempDirectory(const std::string& p) : path(p), registration(p, true) {}
  ~TempDirectory() {
    std::error_code ec;
    if (!path.empty()) fs::remove_all(path, ec);
  }
};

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
                                         (difference.empty() ? "its features differ in size" : difference) + ". " +
                                         (options_.retarget_to.empty() ? options_.retarget_remedy + ", or build one dataset per skeleton"
                                                                       : "Build one dataset per skeleton"));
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

// Cleans takes on `threads` workers while the caller writes finished ones in order: at most
// `threads` takes are cleaned or waiting ahead of the one being written, so memory stays bounded.
class TakePipeline {
 public:
  using Job = std::function<Expected<TakeData>(std::size_t)>;
  TakePipeline(std::size_t count, unsigned threads, Job job) : slots_(count), ahead_(threads), job_(std::move(job)) {
    for (unsigned t = 0; t < std::min<std::size_t>(threads, count); ++t) workers_.emplace_back([this] { work(); });
  }
  ~TakePipeline() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    changed_.notify_all();
    for (auto& w : workers_) w.join();
  }
  /// Waits for take `i` (taken in order 0, 1, 2, ...) and hands it over.
  Expected<TakeData> take(std::size_t i) {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [&] { return slots_[i].has_value(); });
    Expected<TakeData> result = std::move(*slots_[i]);
    slots_[i].reset();
    taken_ = i + 1;
    lock.unlock();
    changed_.notify_all();
    return result;
  }

 private:
  void work() {
    for (;;) {
      std::size_t i;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        changed_.wait(lock, [&] { return stop_ || next_ >= slots_.size() || next_ < taken_ + ahead_; });
        if (stop_ || next_ >= slots_.size()) return;
        i = next_++;
      }
      Expected<TakeData> result = job_(i);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        slots_[i].emplace(std::move(result));
      }
      changed_.notify_all();
    }
  }
  std::vector<std::optional<Expected<TakeData>>> slots_;
  std::size_t ahead_, next_ = 0, taken_ = 0;
  Job job_;
  bool stop_ = false;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<std::thread> workers_;
};

// Why `target` may not be replaced by a dataset built from `takes` (empty when it may): it holds or is
// one of the takes, it is not a folder, or it is a folder that is not a bvhtok dataset (no index.json).
std::string why_not_replaceable(const fs::path& target, const std::vector<TakeFiles>& takes) {
  std::error_code ec;
  const fs::path canonical_target = fs::weakly_canonical(target, ec);
  for (const TakeFiles& take : takes)
    for (const std::string& file : {take.bvh, take.transcript, take.audio}) {
      if (file.empty()) continue;
      const fs::path input = fs::weakly_canonical(file, ec);
      const auto mismatch = std::mismatch(canonical_target.begin(), canonical_target.end(), input.begin(), input.end());
      if (mismatch.first == canonical_target.end()) return "holds the input " + file + ": refusing to replace it";
    }
  if (!fs::exists(target, ec)) return {};
  if (!fs::is_directory(target, ec)) return "is not a folder: refusing to replace it with a dataset";
  if (!fs::is_regular_file(target / "index.json", ec))
    return "is a folder but not a bvhtok dataset (it has no index.json): refusing to replace it";
  return {};
}

// Moves the finished temporary directory onto `target`, replacing an old dataset only when asked.
Status move_into_place(const fs::path& temp, const fs::path& target, bool overwrite, const std::string& remedy) {
  std::error_code ec;
  fs::path old;
  if (fs::exists(target, ec)) {
    if (!overwrite) return file_error(target.string(), "already exists (" + remedy + ")");
    old = target;
    old += ".old-" + temporary_tag() + "0";
    fs::rename(target, old, ec);
    if (ec) return file_error(target.string(), "cannot move the old dataset aside: " + ec.message());
  }
  TemporaryRegistration old_registration;
  if (!old.empty()) old_registration = TemporaryRegistration(old.string(), true);  // removed on a signal from here on
  fs::rename(temp, target, ec);
  if (ec) {
    const std::string why = ec.message();
    if (!old.empty()) fs::rename(old, target, ec);  // put the old one back
    return file_error(target.string(), "cannot rename the finished dataset into place: " + why);
  }
  if (!old.empty()) fs::remove_all(old, ec);
  return {};
}

// Removes what killed builds of `target` left beside it (TARGET.tmp-PID-*, TARGET.old-PID-*), with a note.
void remove_stale_builds(const fs::path& target) {
  for (const char* kind : {".tmp-", ".old-"})
    for (const std::string& stale : remove_stale_temporaries(target.parent_path().string(), target.filename().string() + kind))
      notice("removed " + stale + ", left by an interrupted earlier dataset build");
}

}  // namespace

Expected<DatasetReport> build_dataset(const std::vector<TakeFiles>& takes, const std::string& out_dir,
                                      const DatasetOptions& options,
                                      const std::function<void(const TakeReport&)>& progress) {
  fs::path target = fs::absolute(out_dir).lexically_normal();
  if (!target.has_filename()) target = target.parent_path();  // "out/" -> "out"
  std::error_code ec;
  if (fs::exists(target, ec) && !options.overwrite)
    return file_error(out_dir, "already exists (" + options.overwrite_remedy + ")");
  std::vector<TakeFiles> inputs = takes;
  if (!options.retarget_to.empty()) inputs.push_back({"", "", options.retarget_to, "", "", ""});  // the skeleton is an input too
  if (const std::string why = why_not_replaceable(target, inputs); !why.empty()) return file_error(out_dir, why);
  if (options.joints.joints.empty()) return file_error(out_dir, "no joint subset given");
  if (Status s = check_dataset_options(options); !s) return s.error();
  fs::create_directories(target.parent_path(), ec);
  remove_stale_builds(target);
  std::string pattern = target.string() + ".tmp-" + temporary_tag() + "XXXXXX";
  if (!mkdtemp(pattern.data())) return file_error(out_dir, std::string("cannot create a temporary directory beside it: ") + std::strerror(errno));
  TempDirectory temp{pattern};
  fs::create_directory(temp.path / "skeletons", ec);

  struct Task {
    const TakeFiles* take;
    bool mirrored;
  };
  std::vector<Task> tasks;
  for (const TakeFiles& t : takes) {
    tasks.push_back({&t, false});
    if (options.mirror) tasks.push_back({&t, true});
  }
  bool has_trn = false;
  for (const TakeFiles& t : takes) has_trn |= t.split == "trn";

  std::optional<Bvh> retarget_target;
  if (!options.retarget_to.empty()) {
    Expected<Bvh> target = read_bvh(options.retarget_to);
    if (!target) return target.error();
    retarget_target = std::move(target).value();
  }
  DatasetReport report;
  std::vector<std::pair<std::string, std::string>> skipped;
  DatasetWriter writer(temp.path, options);
  const unsigned threads = std::max(1u, options.threads > 0 ? options.threads : std::thread::hardware_concurrency());
  TakePipeline pipeline(tasks.size(), threads, [&](std::size_t i) {
    return process_take(*tasks[i].take, tasks[i].mirrored, options, retarget_target ? &*retarget_target : nullptr);
  });
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    Expected<TakeData> result = pipeline.take(i);  // cleaned by the workers, written here in take order
    TakeReport take_report;
    if (!result) {
      take_report.name = tasks[i].mirrored ? tasks[i].take->name + "~mirror" : tasks[i].take->name;
      take_report.split = tasks[i].take->split;
      take_report.error = result.error().to_string();
      take_report.lacks_speech = !options.motion_only && !missing_speech(*tasks[i].take).empty();
      if (options.strict) return result.error();
      skipped.emplace_back(take_report.name, take_report.error);
    } else {
      if (Status s = writer.add(*result, !has_trn || result->report.split == "trn"); !s) return s.error();
      take_report = result->report;
      report.windows_kept += static_cast<std::size_t>(take_report.windows_kept);
      report.windows_dropped += static_cast<std::size_t>(take_report.windows_dropped);
      report.feature_size = result->feature_size;
    }
    report.takes.push_back(take_report);
    if (progress) progress(take_report);
  }
  report.motion_only = options.motion_only;
  if (report.windows_kept == 0) {
    const bool none_has_speech = std::all_of(report.takes.begin(), report.takes.end(), [](const TakeReport& t) { return t.lacks_speech; });
    if (none_has_speech && !report.takes.empty())
      return general_error("no take has audio, so no window has speech to learn from: " + options.motion_only_remedy);
    return general_error("no window was kept (" + std::to_string(report.windows_dropped) + " dropped, " +
                                    std::to_string(skipped.size()) + " takes skipped): nothing to write");
  }
  if (Status s = writer.finish(report, skipped); !s) return s.error();
  if (Status s = move_into_place(temp.path, target, options.overwrite, options.overwrite_remedy); !s) return s.error();
  temp.path.clear();
  return report;
}

Expected<CleanedTake> clean_take(const std::string& bvh_path, const std::string& transcript_path,
                                 const DatasetOptions& options, std::vector<std::string>* warnings) {
  BvhReadOptions read;
  read.on_warning = [&](const Error& w) { if (warnings) warnings->push_back(w.to_string("warning")); };
  Expected<Bvh> bvh = read_bvh(bvh_path, read);
  if (!bvh) return bvh.error();
  Expected<PoseSubset> subset = clean_poses(*bvh, bvh_path, options);
  if (!subset) return subset.error();
  CleanedTake out;
  if (!transcript_path.empty()) {
    Expected<Transcript> transcript = read_transcript(transcript_path, options.transcript);
    if (!transcript) return transcript.error();
    out.transcript = std::move(transcript).value();
  }
  out.bvh.set_frame_time(1.0 / options.windows.fps);
  if (same_rate(*bvh, options.windows.fps)) {
    out.bvh.frame_time = bvh->frame_time;
    out.bvh.frame_time_text = bvh->frame_time_text;
  }
  out.bvh.frames = subset->poses.frames;
  out.bvh.values = subset_channels(*subset, bvh->skeleton, bvh->frames > 0 ? bvh->frame(0) : nullptr);
  out.bvh.skeleton = std::move(subset->skeleton);
  out.windows = cut_windows(out.bvh.frames, out.transcript, options.windows);
  return out;
}

Expected<CleanedFeatures> clean_features(const std::string& bvh_path, const DatasetOptions& options) {
  Expected<Bvh> bvh = read_bvh(bvh_path);
  if (!bvh) return bvh.error();
  Expected<PoseSubset> subset = clean_poses(*bvh, bvh_path, options);
  if (!subset) return subset.error();
  CleanedFeatures out;
  out.features = model_features(*subset, options.root, options.windows.fps, out.feature_size, out.joints);
  out.frames = subset->poses.frames;
  out.skeleton.skeleton = subset->skeleton;
  out.skeleton.set_frame_time(1.0 / options.windows.fps);
  return out;
}

Status check_dataset_options(const DatasetOptions& options) {
  if (Status s = check_frame_rate(options.windows.fps, "the dataset's frame rate"); !s) return s;
  if (options.windows.frames < 1 || options.windows.frames > kMaxClipFrames || options.windows.step < 1 ||
      options.windows.min_words < 0)
    return general_error("the dataset options hold a window of " + std::to_string(options.windows.frames) + " frames, step " +
                         std::to_string(options.windows.step) + " and min_words " + std::to_string(options.windows.min_words) +
                         ": window and step must be at least 1, min_words at least 0");
  if (options.audio_rate < kMinAudioRate || options.audio_rate > kMaxAudioRate)
    return general_error("the dataset's audio rate " + std::to_string(options.audio_rate) + " Hz is outside the supported " +
                         std::to_string(kMinAudioRate) + " .. " + std::to_string(kMaxAudioRate) + " Hz");
  return {};
}

Expected<DatasetOptions> dataset_options_from_json(const std::string& options_json) {
  try {
    const json o = json::parse(options_json);
    DatasetOptions options;
    options.windows.fps = o.at("fps").get<double>();
    options.windows.frames = whole_number<int>(o.at("window"));
    options.windows.step = whole_number<int>(o.at("step"));
    options.windows.min_words = whole_number<int>(o.at("min_words"));
    options.joints.name = o.at("joint_subset").get<std::string>();
    options.joints.joints = o.at("joint_list").get<std::vector<std::string>>();
    const std::optional<RootMode> root = parse_root_mode(o.at("root").get<std::string>());
    if (!root) return general_error("unknown root mode in the dataset options");
    options.root = *root;
    options.audio_rate = whole_number<int>(o.at("audio_rate"));
    if (o.contains("motion_only")) options.motion_only = o.at("motion_only").get<bool>();  // absent before motion-only builds
    // Values from a file are checked where they are read (a model file with a valid checksum may still hold them).
    if (Status s = check_dataset_options(options); !s) return s.error();
    return options;
  } catch (const json::exception& e) {
    return general_error(std::string("malformed dataset options: ") + e.what());
  }
}

Expected<Bvh> unfold_onto_template(const Bvh& modelled, const Bvh& template_bvh, RootMode root,
                                   const std::string& template_name) {
  if (!(modelled.frame_time > 0)) return general_error("the clip to unfold has no positive frame time");
  // The template at the clip's frame times, frame for frame.
  Bvh sampled;
  if (template_bvh.frames == 0) {
    sampled = template_bvh;
    sampled.frames = 1;
    sampled.values.assign(static_cast<std::size_t>(sampled.skeleton.channel_count()), 0.0);
    for (const Joint& joint : sampled.skeleton.nodes())
      for (std::size_t c = 0; c < joint.channels.size(); ++c)
        if (!is_rotation(joint.channels[c])) sampled.values[static_cast<std::size_t>(joint.first_channel) + c] = joint.offset[axis_of(joint.channels[c])];
  } else {
    Expected<Bvh> resampled = resample_to_fps(template_bvh, modelled.nominal_fps());
    if (!resampled) return file_error(template_name, resampled.error().message);
    sampled = std::move(resampled).value();
  }
  const std::size_t row = static_cast<std::size_t>(sampled.skeleton.channel_count());
  const int available = sampled.frames;
  sampled.values.resize(static_cast<std::size_t>(modelled.frames) * row);
  for (int f = available; f < modelled.frames; ++f)  // hold the last frame
    std::copy_n(sampled.values.data() + static_cast<std::size_t>(available - 1) * row, row,
                sampled.values.data() + static_cast<std::size_t>(f) * row);
  sampled.frames = modelled.frames;

  UnfoldOptions options;
  options.template_name = template_name;
  options.relative_to_root_parent = root == RootMode::Fix;
  options.root_position = root == RootMode::Velocity;
  const int template_root = modelled.skeleton.size() > 0 ? sampled.skeleton.find(modelled.skeleton.node(0).name) : -1;
  if (root == RootMode::Velocity && modelled.frames > 0 && template_root >= 0) {
    // Frame 0 of both: the modelled root (a ROOT: local = world) and its node in the template.
    const int nodes = sampled.skeleton.size();
    std::vector<Eigen::Quaterniond> local_rotation(static_cast<std::size_t>(nodes)), world_rotation(local_rotation);
    std::vector<Eigen::Vector3d> local_translation(static_cast<std::size_t>(nodes)), world_position(local_translation);
    local_pose_from_row(sampled.skeleton, sampled.frame(0), local_rotation.data(), local_translation.data());
    forward_kinematics_frame(sampled.skeleton.parents(), local_rotation.data(), local_translation.data(), world_rotation.data(),
                             world_position.data());
    std::vector<Eigen::Quaterniond> model_rotation(static_cast<std::size_t>(modelled.skeleton.size()));
    std::vector<Eigen::Vector3d> model_translation(model_rotation.size());
    local_pose_from_row(modelled.skeleton, modelled.frame(0), model_rotation.data(), model_translation.data());
    const std::size_t t = static_cast<std::size_t>(template_root);
    options.placement_rotation = axis_rotation_quaternion(1, heading_of(world_rotation[t]) - heading_of(model_rotation[0]));
    options.placement_translation = world_position[t] - options.placement_rotation * model_translation[0];
    options.placement_translation.y() = 0;
  }
  return unfold_joints(modelled, sampled, options);
}

std::vector<WindowSpan> window_spans(const std::vector<Window>& windows, int total_frames, int window_frames) {
  std::vector<WindowSpan::Kind> state(static_cast<std::size_t>(std::max(total_frames, 0)), WindowSpan::Uncovered);
  for (const Window& w : windows)
    for (int f = w.start_frame; f < std::min<long long>(total_frames, static_cast<long long>(w.start_frame) + window_frames); ++f) {
      auto& s = state[static_cast<std::size_t>(f)];
      if (w.kept) s = WindowSpan::Kept;
      else if (s == WindowSpan::Uncovered) s = WindowSpan::Dropped;
    }
  std::vector<WindowSpan> spans;
  for (int f = 0; f < total_frames; ++f) {
    const WindowSpan::Kind kind = state[static_cast<std::size_t>(f)];
    if (spans.empty() || spans.back().kind != kind) spans.push_back({kind, f, f});
    spans.back().end_frame = f + 1;
  }
  return spans;
}

}  // namespace motion
}  // namespace bvhtok
