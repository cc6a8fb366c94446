// Datasets: a GENEA-style folder of takes (BVH + transcript + WAV) cleaned into the training data of
// the seed paper: 64-frame windows of 6D joint features at 20 fps, their audio at 16 kHz and the word
// spoken at each frame, with the non-speech windows dropped. The directory format (numpy-readable
// .npy files and a JSON index) is specified in data-spec/dataset.md.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "bvhtok/motion/model_features.hpp"
#include "bvhtok/motion/root.hpp"
#include "bvhtok/motion/take_files.hpp"
#include "bvhtok/motion/transcript.hpp"
#include "bvhtok/motion/window.hpp"
#include "bvhtok/skeleton/joint_subset.hpp"

namespace bvhtok {
inline namespace motion {

/// Version of the dataset directory format written by build_dataset.
constexpr int kDatasetFormatVersion = 1;

struct DatasetOptions {
  WindowOptions windows;               ///< 20 fps, 64 frames, step 10, at least 2 words
  JointSubset joints;                  ///< required: the joints of the features
  RootMode root = RootMode::Keep;
  bool mirror = false;                 ///< also add every take mirrored left/right ("NAME~mirror")
  bool strict = false;                 ///< a broken take stops the build instead of being skipped
  TranscriptReadOptions transcript;
  int audio_rate = 16000;              ///< Hz of the stored audio
  double audio_tolerance = 1.0;        ///< seconds of audio/motion length difference before a warning
  unsigned threads = 0;                ///< takes cleaned in parallel; 0 = one per core
  bool overwrite = false;              ///< replace an existing output directory
  /// Windows of motion alone (for a codec): transcripts and audio are neither needed nor read, and
  /// the dataset has no audio.npy, word_ids.npy or vocab.json (its index says so). Off: a take needs
  /// audio; one without a transcript conditions on audio alone (its windows skip the word filter).
  bool motion_only = false;
  /// How the refusal of takes without speech says to build motion alone (the CLI names its flag).
  std::string motion_only_remedy = "set motion_only to build windows of motion alone";
  std::string overwrite_remedy = "set overwrite to replace it";  ///< said when the output exists (the CLI names its flag)
  /// A BVH file of one skeleton (its first frame, or its OFFSETs, the rest pose): every take on another
  /// skeleton (skeleton_difference) is retargeted onto it first (retarget.hpp, joints matched by name),
  /// so that takes of several rigs make one dataset. Empty: takes of different skeletons are refused.
  std::string retarget_to;
  std::string retarget_remedy = "set retarget_to to retarget them onto one skeleton";  ///< said when skeletons differ
};

/// What happened to one take.
struct TakeReport {
  std::string name, split, speaker;
  bool ok = false;
  std::string error;                  ///< why it was skipped (file:line: message)
  std::vector<std::string> warnings;  ///< e.g. an audio/motion length mismatch
  int frames = 0;                     ///< after resampling
  double motion_seconds = 0, audio_seconds = 0;
  int windows_kept = 0, windows_dropped = 0;
  int words = 0;
  bool has_audio = false, has_transcript = false;  ///< what the take was built with
  bool lacks_speech = false;          ///< skipped because it has no audio (not for a motion-only build)
};

struct DatasetReport {
  std::vector<TakeReport> takes;  ///< in build order (mirrored copies follow their take)
  bool motion_only = false;       ///< built from motion alone (DatasetOptions::motion_only)
  std::size_t windows_kept = 0, windows_dropped = 0;
  int feature_size = 0;           ///< P: joints x 6 + root features
};

/// Builds the dataset directory `out_dir` from `takes`: every take is cleaned (resampled, joint
/// subset, root mode, optional mirror), cut into windows and filtered, in parallel, and streamed to
/// disk in take order, so memory is bounded by a few takes. The directory is assembled under a
/// temporary name and renamed when complete. `progress` (may be empty) is called after each take.
/// Broken takes are reported and skipped (fatal with `strict`); an error also when no window is kept
/// (which, when every take lacks audio, names options.motion_only_remedy).
Expected<DatasetReport> build_dataset(const std::vector<TakeFiles>& takes, const std::string& out_dir,
                                      const DatasetOptions& options,
                                      const std::function<void(const TakeReport&)>& progress = {});

/// One take's motion cleaned as build_dataset cleans it, as the per-frame feature matrix.
struct CleanedFeatures {
  Bvh skeleton;                     ///< the cleaned skeleton (0 frames, the options' fps)
  int frames = 0, feature_size = 0; ///< rows and columns of `features`
  LargeVector<float> features;      ///< frames x P, not normalised
  std::vector<std::string> joints;  ///< feature joint order
};
Expected<CleanedFeatures> clean_features(const std::string& bvh_path, const DatasetOptions& options);

/// Refuses options no dataset can have: a frame or audio rate outside base/limits.hpp, a window or
/// step under 1 frame (or a window over kMaxClipFrames), min_words below 0.
Status check_dataset_options(const DatasetOptions& options);

/// The DatasetOptions recorded in a dataset's index.json "options" (JSON text), for repeating its
/// cleaning on new motion (tokenize); checked by check_dataset_options.
Expected<DatasetOptions> dataset_options_from_json(const std::string& options_json);

/// A clip on a cleaned skeleton (decoded from features made with root mode `root`) put back onto the
/// full skeleton of `template_bvh` (the original take, another take of that skeleton, or a 0-frame
/// skeleton file), for tools that expect every joint (the GENEA visualiser). The output has the
/// template's hierarchy and `modelled`'s frames and frame time; unfold_joints (joint_subset.hpp) says
/// what each joint gets. The joints the model lacks take the template's motion at the output frame
/// times: resampled to the clip's rate (resample_to_fps: slerp), its last frame held once it ends; a
/// template with 0 frames gives the rest pose (rotations 0, position channels at their OFFSET).
/// The root mode says where the modelled clip lies in the template's world:
///   keep      world rotations are the template's world; the decoded root position is only the model
///             skeleton's OFFSET, so the modelled root keeps the template's translation;
///   fix       rotations are relative to the template parent of the modelled root (as it moves in the
///             template), and the root keeps the template's translation;
///   velocity  the integrated trajectory (which starts at the origin, heading 0) is turned about +Y and
///             moved on the ground plane so that at frame 0 the root has the template root's heading and
///             ground position; the root follows it (through its position channels, where it has them).
/// Errors name `template_name`.
Expected<Bvh> unfold_onto_template(const Bvh& modelled, const Bvh& template_bvh, RootMode root,
                                   const std::string& template_name = "");

/// One take cleaned to BVH for people who only want clean motion: resampled, subset, root mode
/// (velocity writes the same BVH as keep); with its windows, to report kept and dropped spans.
struct CleanedTake {
  Bvh bvh;
  std::vector<Window> windows;
  Transcript transcript;
};
Expected<CleanedTake> clean_take(const std::string& bvh_path, const std::string& transcript_path,
                                 const DatasetOptions& options, std::vector<std::string>* warnings = nullptr);

/// A run of frames and what the windows did with it.
struct WindowSpan {
  enum Kind { Kept, Dropped, Uncovered } kind;  ///< in a kept window / only in dropped ones / in none (the tail)
  int first_frame = 0, end_frame = 0;           ///< [first, end)
};
/// The clip's frames [0, total_frames) as runs of kept, dropped and uncovered frames.
std::vector<WindowSpan> window_spans(const std::vector<Window>& windows, int total_frames, int window_frames);

}  // namespace motion
}  // namespace bvhtok
