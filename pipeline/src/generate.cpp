#include "bvhtok/pipeline/generate.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <unordered_map>

#include "bvhtok/base/limits.hpp"
#include "bvhtok/motion/dataset.hpp"
#include "bvhtok/motion/dataset_reader.hpp"
#include "bvhtok/motion/window.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"

namespace bvhtok {
inline namespace pipeline {

namespace {

// A well-mixed 64-bit value (splitmix64): window w of seed s gets its own sampling seed.
std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Weight of the new window at frame i of an overlap of n frames: smootherstep 6u^5 - 15u^4 + 10u^3,
// whose first and second derivatives vanish at both ends (a raised cosine's curvature jumps where
// it starts, which shows as jerk). The jerk a fade adds is about the windows' difference times the
// ramp's third derivative, ~60 / n^3: hence the default overlap of 24 frames.
double blend_weight(int i, int n) {
  const double u = (i + 0.5) / n;
  return u * u * u * (u * (6 * u - 15) + 10);
}

std::string seconds(double s) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f s", s);
  return text;
}

// The gestures for `audio_samples` samples of speech stay within the clip limits (frames, and the
// values of `takes` feature matrices of `feature_size` floats per frame held at once): checked
// before any window is generated, so that hours of audio are refused in a moment, not after them.
Status check_gesture_length(double audio_samples, const PriorFile& prior, int feature_size, int takes) {
  const double audio_seconds = audio_samples / prior.audio_rate, frames = audio_seconds * prior.fps;
  char fps[32];
  std::snprintf(fps, sizeof fps, "%g", prior.fps);
  const std::string what = " for " + seconds(audio_seconds) + " of audio at " + fps + " fps";
  if (Status s = check_count(frames, kMaxClipFrames, "frames" + what, ""); !s) return s;
  return check_count(frames * feature_size * takes, kMaxClipValues,
                     "feature values" + what + " (" + std::to_string(takes) + " take(s) of " + std::to_string(feature_size) +
                         " features per frame; generate shorter pieces of the speech)",
                     "");
}

}  // namespace

Status check_gesture_models(const GestureModels& m, const GenerateOptions& o) {
  if (!m.codec_model || !m.codec || !m.prior_file || !m.prior) return general_error("generation needs a codec and a prior");
  const PriorShape s = m.prior->shape();
  if (s.window_frames != m.codec_model->window_frames || s.tokens_per_window != m.codec->tokens_per_window() ||
      s.codebook_size != m.codec->codebook_size())
    return general_error("the prior models windows of " + std::to_string(s.window_frames) + " frames, " +
                               std::to_string(s.tokens_per_window) + " tokens of " + std::to_string(s.codebook_size) +
                               " codes; the codec has " + std::to_string(m.codec_model->window_frames) + ", " +
                               std::to_string(m.codec->tokens_per_window()) + " and " + std::to_string(m.codec->codebook_size()));
  const TokenStreams prior_streams = s.streams.empty() ? single_stream(s.codebook_size, s.tokens_per_window) : s.streams;
  const TokenStreams codec_streams = m.codec->streams();
  if (prior_streams != codec_streams)
    return general_error("the prior models the token streams " + describe_streams(prior_streams) + "; the codec has " +
                         describe_streams(codec_streams));
  if (!streams_aligned(prior_streams))  // blend carries the last positions of every stream
    return general_error("generation needs token streams of equal length; the prior has " + describe_streams(prior_streams));
  if (s.audio_samples_per_window % s.window_frames != 0) return general_error("the prior's audio is not a whole number of samples per frame");
  if (o.stitch == StitchMode::Paper && (o.paper_overlap < 0 || o.paper_overlap >= s.window_frames))
    return general_error("the paper overlap must be in [0, " + std::to_string(s.window_frames) + ") frames");
  const int positions = prior_streams.front().tokens_per_window;  // tokens per stream
  if (o.stitch == StitchMode::Blend && (o.blend_tokens < 1 || o.blend_tokens * 2 > positions))
    return general_error("the blended tokens must be in [1, " + std::to_string(positions / 2) + "]" +
                         (prior_streams.size() > 1 ? " (positions of each of the " + std::to_string(prior_streams.size()) + " streams)" : ""));
  if (o.samples < 1 || o.samples > 1024) return general_error("the number of samples must be in [1, 1024]");
  if (o.top_k < 1) return general_error("top-k must be at least 1");
  if (!(o.temperature > 0) || !std::isfinite(o.temperature)) return general_error("the temperature must be a positive number");
  return {};
}

Expected<std::unique_ptr<GestureStream>> GestureStream::create(const GestureModels& models, const Transcript* transcript,
                                                               const GenerateOptions& options, GestureFramesCallback emit) {
  if (Status s = check_gesture_models(models, options); !s) return s.error();
  std::unique_ptr<GestureStream> g(new GestureStream());
  g->models_ = models;
  g->options_ = options;
  g->callback_ = std::move(emit);
  const PriorShape shape = models.prior->shape();
  g->frames_ = shape.window_frames;
  g->tokens_ = shape.tokens_per_window;
  g->streams_ = std::max<int>(1, static_cast<int>(shape.streams.size()));
  g->positions_ = g->tokens_ / g->streams_;
  g->features_ = models.codec_model->feature_size;
  g->samples_per_frame_ = shape.audio_samples_per_window / shape.window_frames;
  g->overlap_ = options.stitch == StitchMode::Paper ? options.paper_overlap : options.blend_tokens * (shape.window_frames / g->positions_);
  g->hop_ = g->frames_ - g->overlap_;
  g->held_.resize(static_cast<std::size_t>(options.samples));
  if (transcript) g->transcript_ = *transcript;
  std::unordered_map<std::string, std::int32_t> ids;
  const std::vector<std::string>& vocabulary = models.prior_file->vocabulary;
  for (std::size_t k = 0; k < vocabulary.size(); ++k) ids.emplace(vocabulary[k], static_cast<std::int32_t>(k + 1));
  const auto unknown = static_cast<std::int32_t>(vocabulary.size() + 1);
  for (const TimedToken& t : g->transcript_.tokens) {
    const auto found = ids.find(t.word);
    g->token_word_ids_.push_back(!t.is_word ? 0 : found != ids.end() ? found->second : unknown);
  }
  return g;
}

std::vector<std::int32_t> GestureStream::window_word_ids(int start_frame) const {
  WindowOptions options;
  options.fps = models_.prior_file->fps;
  options.frames = frames_;
  const Window w = window_at(start_frame, transcript_, options);
  const std::vector<int> ids = frame_word_ids(w, transcript_, options, [&](int t) { return token_word_ids_[static_cast<std::size_t>(t)]; });
  return std::vector<std::int32_t>(ids.begin(), ids.end());
}

Status GestureStream::emit(int sample, int first_frame, const float* rows, int frames) {
  if (frame_limit_ >= 0) frames = std::min(frames, frame_limit_ - first_frame);
  if (frames <= 0) return {};
  return callback_(sample, first_frame, rows, frames);
}

Status GestureStream::generate_window(bool pad_with_silence) {
  const auto started = std::chrono::steady_clock::now();
  const int w = next_window_;
  const int start_frame = w * hop_, n = options_.samples;
  const std::int64_t s = static_cast<std::int64_t>(frames_) * samples_per_frame_;
  const std::int64_t first_sample = static_cast<std::int64_t>(start_frame) * samples_per_frame_;
  // The condition, the same for every take.
  std::vector<float> audio(static_cast<std::size_t>(s * n), 0.0f);
  const std::int64_t available = std::clamp<std::int64_t>(audio_start_ + static_cast<std::int64_t>(audio_.size()) - first_sample, 0, s);
  if (available < s && !pad_with_silence) return general_error("internal: window audio incomplete");
  const std::vector<std::int32_t> words_one = window_word_ids(start_frame);
  std::vector<std::int32_t> words;
  for (int k = 0; k < n; ++k) {
    std::copy_n(audio_.begin() + (first_sample - audio_start_), available, audio.begin() + k * s);
    words.insert(words.end(), words_one.begin(), words_one.end());
  }
  PriorWindows condition;
  condition.audio = {DType::Float32, {n, s}, audio.data()};
  condition.word_ids = {DType::Int32, {n, frames_}, words.data()};
  PriorSampleOptions sampling;
  sampling.top_k = options_.top_k;
  sampling.temperature = options_.temperature;
  sampling.threads = options_.threads;
  sampling.seed = mix(options_.seed ^ mix(static_cast<std::uint64_t>(w)));
  const bool carry = options_.stitch == StitchMode::Blend && w > 0;
  if (carry) sampling.given = {DType::Int32, {n, static_cast<std::int64_t>(streams_) * options_.blend_tokens}, carried_.data()};
  Expected<PriorSample> drawn = models_.prior->sample(condition, sampling);
  if (!drawn) return drawn.error();
  Expected<Tensor> decoded = models_.codec->decode(drawn->tokens.view());
  if (!decoded) return decoded.error();
  denormalise_features(decoded->f32, models_.codec_model->mean, models_.codec_model->std);

  const std::size_t p = static_cast<std::size_t>(features_);
  for (int k = 0; k < n; ++k) {
    const float* window = decoded->f32.data() + static_cast<std::size_t>(k) * static_cast<std::size_t>(frames_) * p;
    if (options_.stitch == StitchMode::Paper) {
      const int skip = w == 0 ? 0 : overlap_;
      if (Status st = emit(k, start_frame + skip, window + static_cast<std::size_t>(skip) * p, frames_ - skip); !st) return st;
      continue;
    }
    std::vector<float>& held = held_[static_cast<std::size_t>(k)];
    std::vector<float> out;
    int first = start_frame;
    if (w > 0) {  // cross-fade the held tail of the previous window into this one's head
      out.resize(static_cast<std::size_t>(overlap_) * p);
      for (int f = 0; f < overlap_; ++f) {
        const double a = blend_weight(f, overlap_);
        for (std::size_t c = 0; c < p; ++c) {
          const std::size_t i = static_cast<std::size_t>(f) * p + c;
          out[i] = static_cast<float>((1 - a) * held[i] + a * window[i]);
        }
      }
    }
    const int fresh_from = w > 0 ? overlap_ : 0;
    out.insert(out.end(), window + static_cast<std::size_t>(fresh_from) * p, window + static_cast<std::size_t>(hop_) * p);
    if (Status st = emit(k, first, out.data(), static_cast<int>(out.size() / p)); !st) return st;
    held.assign(window + static_cast<std::size_t>(hop_) * p, window + static_cast<std::size_t>(frames_) * p);
  }
  emitted_ = options_.stitch == StitchMode::Paper ? start_frame + frames_ : start_frame + hop_;
  if (options_.stitch == StitchMode::Blend) {
    carried_.clear();
    for (int k = 0; k < n; ++k)  // the last blend_tokens positions of every stream, stream 0's first
      for (int stream = 0; stream < streams_; ++stream)
        for (int t = positions_ - options_.blend_tokens; t < positions_; ++t)
          carried_.push_back(drawn->tokens.i32[static_cast<std::size_t>(k * tokens_ + stream * positions_ + t)]);
  }
  ++next_window_;
  // Audio before the next window's start is no longer needed.
  const std::int64_t keep_from = static_cast<std::int64_t>(next_window_) * hop_ * samples_per_frame_;
  if (keep_from > audio_start_) {
    const std::int64_t drop = std::min<std::int64_t>(keep_from - audio_start_, static_cast<std::int64_t>(audio_.size()));
    audio_.erase(audio_.begin(), audio_.begin() + drop);
    audio_start_ += drop;
  }
  window_seconds_.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
  return {};
}

Status GestureStream::push_audio(const float* samples, std::size_t count) {
  audio_.insert(audio_.end(), samples, samples + count);
  total_samples_ += static_cast<std::int64_t>(count);
  // Frames only: a stream holds no more than a window's features.
  if (Status s = check_gesture_length(static_cast<double>(total_samples_), *models_.prior_file, 0, 0); !s) return s;
  const std::int64_t window_samples = static_cast<std::int64_t>(frames_) * samples_per_frame_;
  while (static_cast<std::int64_t>(next_window_) * hop_ * samples_per_frame_ + window_samples <= total_samples_)
    if (Status s = generate_window(false); !s) return s;
  return {};
}

Status GestureStream::finish() {
  const double rate = models_.prior_file->audio_rate, fps = models_.prior_file->fps;
  frame_limit_ = static_cast<int>(std::lround(static_cast<double>(total_samples_) / rate * fps));
  if (frame_limit_ <= 0) return general_error("the audio is shorter than one frame (" + seconds(1.0 / fps) + ")");
  while (emitted_ < frame_limit_ && !(options_.stitch == StitchMode::Blend && next_window_ > 0 && emitted_ + overlap_ >= frame_limit_))
    if (Status s = generate_window(true); !s) return s;
  if (options_.stitch == StitchMode::Blend)  // the last window's tail has nothing to blend with
    for (int k = 0; k < options_.samples; ++k) {
      const std::vector<float>& held = held_[static_cast<std::size_t>(k)];
      if (Status s = emit(k, emitted_, held.data(), static_cast<int>(held.size() / static_cast<std::size_t>(features_))); !s) return s;
    }
  return {};
}

Transcript condition_words(const Transcript* transcript, const Audio& audio, const PriorFile& prior, std::vector<std::string>& notes) {
  float peak = 0;
  for (float x : audio.samples) peak = std::max(peak, std::fabs(x));
  if (peak < 1e-3f)
    notes.push_back("the audio is silent (peak below -60 dBFS): these are the gestures the prior makes for silence");
  Transcript kept;
  if (!transcript) {
    notes.push_back("no transcript: the gestures are conditioned on the audio alone");
    return kept;
  }
  const double duration = audio.duration();
  int dropped = 0, unknown = 0, words = 0;
  double last_end = 0;
  std::unordered_map<std::string, bool> known;
  for (const std::string& w : prior.vocabulary) known.emplace(w, true);
  for (const TimedToken& t : transcript->tokens) {
    last_end = std::max(last_end, t.end);
    if (t.start >= duration) {
      dropped += t.is_word;
      continue;
    }
    kept.tokens.push_back(t);
    if (t.is_word) {
      ++words;
      unknown += known.count(t.word) == 0;
    }
  }
  if (transcript->word_count() == 0)
    notes.push_back("the transcript has no words: the gestures are conditioned on the audio alone");
  if (dropped > 0)
    notes.push_back("the transcript runs to " + seconds(last_end) + " but the audio ends at " + seconds(duration) + ": " +
                    std::to_string(dropped) + " word(s) after the audio's end are ignored");
  if (unknown > 0)
    notes.push_back(std::to_string(unknown) + " of " + std::to_string(words) +
                    " word(s) are not in the prior's vocabulary (they are conditioned as an unknown word)");
  return kept;
}

Expected<GestureClips> GestureClips::create(const GestureModels& models, const Bvh* template_bvh,
                                            const std::string& template_name) {
  Expected<DatasetOptions> dataset = dataset_options_from_json(models.codec_model->dataset_options);
  if (!dataset) return dataset.error();
  Expected<Bvh> skeleton = parse_bvh(models.codec_model->skeleton_bvh, "model skeleton");
  if (!skeleton) return skeleton.error();
  GestureClips out;
  out.skeleton_ = std::move(*skeleton);
  out.template_ = template_bvh;
  out.template_name_ = template_name;
  out.root_ = dataset->root;
  out.feature_size_ = models.codec_model->feature_size;
  out.fps_ = models.prior_file->fps;
  return out;
}

Expected<Bvh> GestureClips::clip(const float* features, int frames) const {
  Expected<Bvh> clip = bvh_from_feature_matrix(skeleton_.skeleton, features, frames, feature_size_, root_, fps_);
  if (!clip || !template_) return clip;
  return unfold_onto_template(*clip, *template_, root_, template_name_);
}

Expected<GeneratedGestures> generate_gestures(const GestureModels& models, const Audio& audio, const Transcript* transcript,
                                              const GenerateOptions& options) {
  if (Status s = check_gesture_models(models, options); !s) return s.error();
  if (audio.sample_rate != models.prior_file->audio_rate)
    return general_error("the audio is at " + std::to_string(audio.sample_rate) + " Hz; the prior takes " +
                               std::to_string(models.prior_file->audio_rate) + " Hz (resample it first)");
  if (Status s = check_gesture_length(static_cast<double>(audio.samples.size()), *models.prior_file,
                                      models.codec_model->feature_size, options.samples);
      !s)
    return s.error();
  GeneratedGestures out;
  const Transcript words = condition_words(transcript, audio, *models.prior_file, out.notes);
  const std::size_t p = static_cast<std::size_t>(models.codec_model->feature_size);
  std::vector<std::vector<float>> features(static_cast<std::size_t>(options.samples));
  Expected<std::unique_ptr<GestureStream>> stream = GestureStream::create(
      models, transcript ? &words : nullptr, options, [&](int sample, int first, const float* rows, int frames) -> Status {
        std::vector<float>& take = features[static_cast<std::size_t>(sample)];
        if (take.size() != static_cast<std::size_t>(first) * p) return general_error("internal: frames emitted out of order");
        take.insert(take.end(), rows, rows + static_cast<std::size_t>(frames) * p);
        return {};
      });
  if (!stream) return stream.error();
  if (Status s = (*stream)->push_audio(audio.samples.data(), audio.samples.size()); !s) return s.error();
  if (Status s = (*stream)->finish(); !s) return s.error();
  out.window_seconds = (*stream)->window_seconds();
  Expected<GestureClips> clips = GestureClips::create(models);
  if (!clips) return clips.error();
  for (const std::vector<float>& take : features) {
    Expected<Bvh> clip = clips->clip(take.data(), static_cast<int>(take.size() / p));
    if (!clip) return clip.error();
    out.takes.push_back(std::move(*clip));
  }
  return out;
}

}  // namespace pipeline
}  // namespace bvhtok
