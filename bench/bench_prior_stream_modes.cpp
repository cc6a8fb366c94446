// bench_prior_stream_modes: the GPT prior's three ways of predicting several token streams
// (transformer.streams: depth, parallel, interleaved; data-spec/prior-config.md) side by side on
// body-part tokens of real motion, with the held-out protocol of bench_codec_quality (each clip
// cleaned to trinity-upper at 20 fps, its last 20 % held out; training windows every 4 frames of the
// first 80 %, held-out windows every 10 frames of the rest). A `parts` codec (arms-torso, a small
// vqvae of |V| = 128 per part) is trained once and tokenizes both sets; then one default-size prior
// per mode trains the same steps from the same seed on the training tokens with silent audio and no
// words (the clips have no speech: this measures how each mode models the motion tokens themselves),
// and is scored on the held-out tokens and on the training tokens: NLL (nats per token; chance is
// ln 128 = 4.85) and top-1 accuracy over every stream's tokens, plus the training time per step and
// the sampling time per window (top-k 10, all cores) against depth's in the same run.
// Usage: bench_prior_stream_modes [--codec-steps 600] [--prior-steps 600] CLIP.bvh [CLIP.bvh ...]
//   (the closing notes' figures use the three Trinity-skeleton clips of bench_codec_quality)
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <thread>

#include "bench_support.hpp"
#include "bvhtok/codec/codecs.hpp"
#include "bvhtok/motion/clip_windows.hpp"
#include "bvhtok/prior/priors.hpp"

using namespace bench;

namespace {

bvhtok::TensorView float_view(const std::vector<float>& v, std::int64_t n, int frames, int features) {
  bvhtok::TensorView t;
  t.shape = {n, frames, features};
  t.data = v.data();
  return t;
}

// Prior windows of `tokens` (N, K) with silent audio and no words.
struct SilentWindows {
  std::vector<float> audio;
  std::vector<std::int32_t> words, tokens;
  std::int64_t n = 0;
  SilentWindows(const bvhtok::Tensor& t, const bvhtok::PriorShape& shape)
      : audio(static_cast<std::size_t>(t.shape[0] * shape.audio_samples_per_window), 0.0f),
        words(static_cast<std::size_t>(t.shape[0] * shape.window_frames), 0), tokens(t.i32), n(t.shape[0]) {}
  bvhtok::PriorWindows view(const bvhtok::PriorShape& s) const {
    bvhtok::PriorWindows w;
    w.audio = {bvhtok::DType::Float32, {n, s.audio_samples_per_window}, audio.data()};
    w.word_ids = {bvhtok::DType::Int32, {n, s.window_frames}, words.data()};
    w.tokens = {bvhtok::DType::Int32, {n, s.tokens_per_window}, tokens.data()};
    return w;
  }
};

bvhtok::Tensor encode(const bvhtok::Codec& codec, const std::vector<float>& windows, std::int64_t n, int frames, int features) {
  bvhtok::Expected<bvhtok::Tensor> t = codec.encode(float_view(windows, n, frames, features));
  if (!t) die(t.error().to_string());
  return std::move(t).value();
}

}  // namespace

int main(int argc, char** argv) {
  reexec_with_passive_openmp(argv, false);
  long codec_steps = 600, prior_steps = 600;
  std::vector<std::string> clips;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--codec-steps" && i + 1 < argc) codec_steps = std::atol(argv[++i]);
    else if (a == "--prior-steps" && i + 1 < argc) prior_steps = std::atol(argv[++i]);
    else clips.push_back(a);
  }
  if (clips.empty() || codec_steps < 1 || prior_steps < 1) {
    std::fprintf(stderr, "usage: bench_prior_stream_modes [--codec-steps 600] [--prior-steps 600] CLIP.bvh [CLIP.bvh ...]\n");
    return 2;
  }
  bvhtok::DatasetOptions options;
  options.joints = *bvhtok::joint_subset_preset("trinity-upper");
  bvhtok::Expected<bvhtok::DatasetWindows> w = bvhtok::windows_from_clips(clips, options, bvhtok::TimeSplit{});
  if (!w) die(w.error().to_string());
  if (w->validation_count == 0) die("no clip is long enough for a held-out window (its last 20 % must hold 64 frames)");
  const unsigned threads = std::max(1u, std::thread::hardware_concurrency());

  bvhtok::CodecShape codec_shape{w->frames, w->features, w->joints, {}};
  codec_shape.create_codec = [](const std::string& inner, const std::string& yaml, const bvhtok::CodecShape& s) {
    return bvhtok::codec::create_codec(inner, yaml, s);
  };
  bvhtok::Expected<std::unique_ptr<bvhtok::Codec>> made = bvhtok::codec::create_codec(
      "parts", "inner: vqvae\ninner_config: {network: {width: 64}, vq: {codebook_size: 128}}\n", codec_shape);
  if (!made) die(made.error().to_string());
  bvhtok::Codec& codec = **made;
  bvhtok::TrainOptions codec_train;
  codec_train.threads = threads;
  codec_train.steps = codec_steps;
  if (bvhtok::Status s = codec.train({float_view(w->train, static_cast<std::int64_t>(w->train_count), w->frames, w->features), {}},
                                     codec_train, {});
      !s)
    die(s.error().to_string());
  const bvhtok::Tensor train_tokens = encode(codec, w->train, static_cast<std::int64_t>(w->train_count), w->frames, w->features);
  const bvhtok::Tensor held_tokens = encode(codec, w->validation, static_cast<std::int64_t>(w->validation_count), w->frames, w->features);

  bvhtok::PriorShape shape;
  shape.window_frames = w->frames;
  shape.streams = codec.streams();
  shape.tokens_per_window = codec.tokens_per_window();
  shape.codebook_size = codec.codebook_size();
  shape.audio_samples_per_window = w->frames * 800;  // 16 kHz at 20 fps
  shape.vocabulary_size = 1;
  const SilentWindows train(train_tokens, shape), held(held_tokens, shape);

  Report report;
  report.fact("cpu", cpu_name());
  report.fact("threads", std::to_string(threads));
  report.fact("windows", std::to_string(train.n) + " train, " + std::to_string(held.n) + " held out");
  report.fact("tokens", bvhtok::describe_streams(shape.streams));
  report.fact("steps", "codec " + std::to_string(codec_steps) + " per part, priors " + std::to_string(prior_steps));
  double depth_step = 0, depth_sample = 0;
  for (const std::string mode : {"depth", "parallel", "interleaved"}) {
    bvhtok::Expected<std::unique_ptr<bvhtok::Prior>> p =
        bvhtok::prior::create_prior("gpt", "transformer: {streams: " + mode + "}\ntraining: {validate_every: 1000000}\n", shape);
    if (!p) die(p.error().to_string());
    bvhtok::Prior& prior = **p;
    bvhtok::TrainOptions o;
    o.threads = threads;
    o.steps = prior_steps;
    const double start = now_seconds();
    if (bvhtok::Status s = prior.train({train.view(shape), {}, {}, {}}, o, {}); !s) die(s.error().to_string());
    const double per_step = (now_seconds() - start) / static_cast<double>(prior_steps);
    bvhtok::Expected<bvhtok::PriorScore> held_score = prior.evaluate(held.view(shape));
    bvhtok::Expected<bvhtok::PriorScore> train_score = prior.evaluate(train.view(shape));
    if (!held_score || !train_score) die("evaluate failed");
    bvhtok::PriorSampleOptions sample;
    sample.top_k = 10;
    sample.threads = threads;
    const double sample_start = now_seconds();
    bvhtok::Expected<bvhtok::PriorSample> drawn = prior.sample(held.view(shape), sample);
    if (!drawn) die(drawn.error().to_string());
    const double per_window = (now_seconds() - sample_start) / static_cast<double>(held.n);
    if (mode == "depth") {
      depth_step = per_step;
      depth_sample = per_window;
    }
    report.add({mode + "_heldout_nll", mode + ": held-out NLL per token", held_score->nll, "nats"});
    report.add({mode + "_heldout_top1", mode + ": held-out top-1 accuracy", held_score->accuracy, ""});
    report.add({mode + "_train_nll", mode + ": training-window NLL per token", train_score->nll, "nats"});
    report.add({mode + "_ms_per_step", mode + ": training time per step", per_step * 1e3, "ms"});
    report.add({mode + "_step_ratio", "  / depth's", per_step / depth_step, "x"});
    report.add({mode + "_ms_per_window", mode + ": sampling time per window (" + std::to_string(held.n) + " windows at once)",
                per_window * 1e3, "ms"});
    report.add({mode + "_sample_ratio", "  / depth's", per_window / depth_sample, "x"});
  }
  report.print();
  return 0;
}
