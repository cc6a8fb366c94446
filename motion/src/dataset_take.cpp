// One take of build_dataset: read, retargeted, mirrored, cleaned, cut into windows, with its speech.
#include "dataset_take.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "bvhtok/audio/audio.hpp"
#include "bvhtok/motion/mirror.hpp"
#include "bvhtok/motion/model_features.hpp"
#include "bvhtok/motion/resample.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/skeleton/retarget.hpp"
#include "bvhtok/skeleton/skeleton_compare.hpp"

namespace bvhtok {
inline namespace motion {
namespace dataset_internal {

namespace {

Error fail_take(const TakeFiles& take, std::string message) { return file_error(take.bvh, std::move(message)); }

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

}  // namespace

std::string missing_speech(const TakeFiles& take) {
  if (!take.audio.empty()) return "";
  if (take.transcript.empty()) return "no audio (" + take.name + ".wav) and no transcript (" + take.name + ".tsv, .TextGrid or .json) for this take";
  return "no audio (" + take.name + ".wav) for this take";
}

Expected<PoseSubset> clean_poses(const Bvh& bvh, const std::string& path, const DatasetOptions& options) {
  Expected<LocalPoses> poses = resample_to_poses(bvh, options.windows.fps);
  if (!poses) return file_error(path, poses.error().message);
  Expected<PoseSubset> subset = select_joint_poses(bvh.skeleton, *poses, options.joints, path);
  if (!subset) return subset.error();
  apply_root_mode(*subset, *poses, options.root);
  return subset;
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

}  // namespace dataset_internal
}  // namespace motion
}  // namespace bvhtok
