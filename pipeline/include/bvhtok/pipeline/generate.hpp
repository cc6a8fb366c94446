// Gestures from speech: a prior samples each window's tokens from its audio and words, the codec
// decodes them, and the windows are stitched into one motion as long as the audio. Works on a whole
// utterance (generate_gestures) or as a stream fed audio as it arrives (GestureStream), emitting
// each window's frames as soon as they are final. Times in seconds, lengths in frames of the codec's
// dataset (20 fps by default), audio at the prior's rate (16 kHz).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "bvhtok/audio/audio.hpp"
#include "bvhtok/motion/root.hpp"
#include "bvhtok/motion/transcript.hpp"
#include "bvhtok/plugins/codec.hpp"
#include "bvhtok/pipeline/model_file.hpp"
#include "bvhtok/plugins/prior.hpp"
#include "bvhtok/pipeline/prior_file.hpp"
#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok {
inline namespace pipeline {

/// How consecutive windows are joined.
enum class StitchMode {
  /// The seed paper: windows overlap by `paper_overlap` frames and the next window's overlapping
  /// frames are discarded, with no blending (velocity and acceleration jump at every seam).
  Paper,
  /// Each window's first `blend_tokens` tokens are the previous window's last ones (the prior
  /// continues the motion rather than starting afresh) and the frames they span are cross-faded
  /// with a smootherstep ramp (zero velocity and curvature at both ends). With several token
  /// streams (RVQ layers, body parts), the first `blend_tokens` positions of every stream.
  Blend,
};

struct GenerateOptions {
  StitchMode stitch = StitchMode::Blend;
  int paper_overlap = 10;     ///< frames (Paper)
  /// Tokens carried over (Blend), per stream; the frames they span (24 at 4 frames a token:
  /// window frames / tokens per stream) are cross-faded.
  /// Fewer make seams jerkier (the measured seam jerk ratio was 1.1 to 1.4 with 4), more make
  /// generation slower (each window adds T - 4 blend_tokens frames).
  int blend_tokens = 6;
  int top_k = 10;             ///< the paper's k
  double temperature = 1.0;
  std::uint64_t seed = 0;     ///< the same seed and inputs give the same takes
  int samples = 1;            ///< takes generated at once for the same speech
  unsigned threads = 1;       ///< compute threads (PriorSampleOptions::threads): one is fastest for a few takes
};

/// A codec and a prior that belong together (check_gesture_models).
struct GestureModels {
  const ModelFile* codec_model = nullptr;
  const Codec* codec = nullptr;
  const PriorFile* prior_file = nullptr;
  const Prior* prior = nullptr;
};

/// An error unless the prior's shape fits the codec (window, tokens, codebook, token streams: the
/// same, aligned) and the options are valid for it (overlaps shorter than a window, blend tokens at
/// most half of a stream's, samples >= 1, top-k >= 1, temperature > 0).
Status check_gesture_models(const GestureModels& models, const GenerateOptions& options);

/// Emits frames of take `sample` starting at frame `first_frame`: `frames` rows of P denormalised
/// features (the codec model's feature layout).
using GestureFramesCallback = std::function<Status(int sample, int first_frame, const float* features, int frames)>;

/// Generation as audio arrives: push_audio() generates every window whose audio is complete and
/// emits its final frames; finish() generates the rest (the last window's audio padded with
/// silence) and crops the takes to round(audio seconds x fps) frames.
class GestureStream {
 public:
  /// `transcript` (may be null: audio only) is known in advance, in seconds from the audio's start.
  static Expected<std::unique_ptr<GestureStream>> create(const GestureModels& models, const Transcript* transcript,
                                                         const GenerateOptions& options, GestureFramesCallback emit);
  /// Appends samples at the prior's audio rate, in [-1, 1].
  Status push_audio(const float* samples, std::size_t count);
  Status finish();
  /// Compute seconds of each window generated so far (sampling, decoding, stitching): the latency
  /// from a window's audio being complete to its frames being emitted.
  const std::vector<double>& window_seconds() const { return window_seconds_; }
  int frames_per_window_step() const { return hop_; }

 private:
  GestureStream() = default;
  Status generate_window(bool pad_with_silence);
  Status emit(int sample, int first_frame, const float* rows, int frames);
  std::vector<std::int32_t> window_word_ids(int start_frame) const;

  GestureModels models_;
  GenerateOptions options_;
  GestureFramesCallback callback_;
  Transcript transcript_;
  std::vector<std::int32_t> token_word_ids_;  // per transcript token: its word id (0 for markers)
  int frames_ = 0, tokens_ = 0, features_ = 0, samples_per_frame_ = 0, overlap_ = 0, hop_ = 0;
  int streams_ = 1, positions_ = 0;  // token streams, tokens of each (tokens_ = streams_ x positions_)
  std::vector<float> audio_;       // samples from audio_start_ on
  std::int64_t audio_start_ = 0;   // sample index of audio_[0]
  std::int64_t total_samples_ = 0;
  int next_window_ = 0, emitted_ = 0, frame_limit_ = -1;
  std::vector<std::vector<float>> held_;  // per take, frames waiting for the next window's blend
  std::vector<std::int32_t> carried_;     // samples x streams x blend_tokens tokens for the next window
  std::vector<double> window_seconds_;
};

/// Turns the modelled features a GestureStream emits (frames x P, not normalised) into BVH clips: on the
/// codec model's cleaned skeleton at the prior's fps, or, with a template, unfolded onto the template's
/// full skeleton (unfold_onto_template).
class GestureClips {
 public:
  /// `template_bvh` may be null (the model's skeleton); it must outlive the GestureClips (it is not
  /// copied); `template_name` names it in errors.
  static Expected<GestureClips> create(const GestureModels& models, const Bvh* template_bvh = nullptr,
                                       const std::string& template_name = "");
  /// The clip of `frames` frames of features (frames x P); 0 frames gives the skeleton alone.
  Expected<Bvh> clip(const float* features, int frames) const;
  /// The root mode of the codec's dataset (velocity must be integrated over a whole take: no streaming).
  RootMode root() const { return root_; }

 private:
  Bvh skeleton_;
  const Bvh* template_ = nullptr;
  std::string template_name_;
  RootMode root_ = RootMode::Keep;
  int feature_size_ = 0;
  double fps_ = 20;
};

/// One generation over a whole utterance.
struct GeneratedGestures {
  std::vector<Bvh> takes;            ///< options.samples clips on the codec model's skeleton, at its fps
  std::vector<std::string> notes;    ///< what the user should know (audio only, silence, words dropped, ...)
  std::vector<double> window_seconds;
};

/// The words of `transcript` that fit in `duration` seconds, with notes on what was left out or is
/// missing (no transcript, no words, words after the audio's end, words the prior does not know,
/// silent audio).
Transcript condition_words(const Transcript* transcript, const Audio& audio, const PriorFile& prior,
                           std::vector<std::string>& notes);

/// Generates options.samples takes for `audio` (at the prior's rate; resample before) and its
/// optional transcript.
Expected<GeneratedGestures> generate_gestures(const GestureModels& models, const Audio& audio, const Transcript* transcript,
                                              const GenerateOptions& options);

}  // namespace pipeline
}  // namespace bvhtok
