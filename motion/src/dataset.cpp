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

#include "bvhtok/motion/model_features.hpp"
#include "bvhtok/motion/npy.hpp"
#include "bvhtok/motion/resample.hpp"
#include "bvhtok/base/files.hpp"
#include "bvhtok/base/limits.hpp"
#include "bvhtok/base/notice.hpp"
#include "bvhtok/base/temporary_files.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/skeleton/forward_kinematics.hpp"
#include "dataset_writer.hpp"

namespace bvhtok {
inline namespace motion {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using dataset_internal::clean_poses;
using dataset_internal::DatasetWriter;
using dataset_internal::missing_speech;
using dataset_internal::process_take;
using dataset_internal::TakeData;

// A directory removed (with everything in it) on destruction, unless moved into place, and on a
// terminating signal.
struct TempDirectory {
  CreatedTemporary created;  // its path is empty until created and once moved into place
  fs::path path() const { return created.path; }
  ~TempDirectory() {
    std::error_code ec;
    if (!created.path.empty()) fs::remove_all(created.path, ec);
  }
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
  TempDirectory temp;
  if (!create_temporary(target.string() + ".tmp-", true, temp.created))
    return file_error(out_dir, std::string("cannot create a temporary directory beside it: ") + std::strerror(errno));
  fs::create_directory(temp.path() / "skeletons", ec);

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
  DatasetWriter writer(temp.path(), options);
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
  if (Status s = move_into_place(temp.path(), target, options.overwrite, options.overwrite_remedy); !s) return s.error();
  temp.created.path.clear();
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
