// bench_prior: the built-in GPT prior (`gpt`, its default config), measured in one run:
//  1. training steps/s at batch 32 against the same model and step in PyTorch (bench/prior_reference.py,
//     Debian's python3-torch) with the same threads: time per step, bvhtok / PyTorch, must be <= 1 (and,
//     for information, both again with glibc keeping freed memory in the heap, as bvhtok's codec sets it;
//     on processors with bfloat16 instructions, bvhtok's float32 and bf16 steps of these settings in
//     turns, and the bf16 speed-up, >= 1.6);
//  2. generation speed with the default vqvae codec (width 256, 64 frames x 108 features, the GENEA 2022
//     upper body): generate_gestures on 60 s of synthetic speech, blend and paper stitching, as seconds
//     of gesture per second of compute (>= 50x), and the latency per window of a GestureStream fed
//     100 ms chunks. The models are untrained (speed does not depend on the weights);
//  3. with --codec, --prior and --audio (a trained pair, e.g. from `bvhtok prior train`): the seam jerk
//     ratio of generated takes (mean jerk near the window seams / mean jerk elsewhere), paper and blend;
//  4. with --streams S: the prior's sampling over S aligned token streams of 16 tokens of 512 codes (an
//     RVQ or body-part codec) against one stream of 16 tokens of 512 codes, as blend generation samples
//     (6 positions of every stream given, one thread): seconds of gesture per second of sampling (>= 50x;
//     the codec's decoding is not included: no multi-stream codec is built in yet).
// --parts picks the parts to run (default: all that apply), e.g. --parts 4 for the streams alone.
// Usage: bench_prior [--threads N] [--python /usr/bin/python3] [--steps 20] [--seconds 60]
//                    [--codec MODEL --prior PRIOR --audio WAV [--transcript TSV] [--takes 8]]
//                    [--streams S] [--parts 1234]
#include <ATen/Parallel.h>

#include <malloc.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <utility>
#include <vector>

#include "bench_support.hpp"
#include "bvhtok/base/cpu_features.hpp"
#include "bvhtok/audio/audio.hpp"
#include "bvhtok/codec/codecs.hpp"
#include "bvhtok/metrics/metrics.hpp"
#include "bvhtok/motion/transcript.hpp"
#include "bvhtok/pipeline/generate.hpp"
#include "bvhtok/pipeline/model_file.hpp"
#include "bvhtok/pipeline/prior_file.hpp"
#include "bvhtok/prior/priors.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/skeleton/bvh_writer.hpp"
#include "bvhtok/skeleton/joint_subset.hpp"
#include "bvhtok/skeleton/pose.hpp"

using namespace bench;

namespace {

struct Options {
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::string python = "/usr/bin/python3";
  std::string reference = BVHTOK_PRIOR_REFERENCE;
  long steps = 20;
  double seconds = 60;  // of synthetic speech for the generation speed
  std::string codec, prior, audio, transcript;  // part 3
  int takes = 8;                                // generated per stitch mode for the seam ratio
  int streams = 0;                              // part 4: token streams (0: skipped)
  std::string parts = "1234";                   // the parts to run
  bool runs(char part) const { return parts.find(part) != std::string::npos; }
};

// The sizes of part 1: windows of 64 frames (3.2 s at 20 fps), 16 tokens of |V| = 128, 16 kHz audio.
constexpr int kFrames = 64, kTokens = 16, kCodebook = 128, kSamples = 51200, kVocabulary = 1000, kBatch = 32;
constexpr int kWindows = 256;  // random training windows the batches are drawn from (the reference has as many)
constexpr int kFeatures = 108;  // GENEA 2022 upper body: 18 joints x 6D rotations (twh-upper, root kept)
constexpr int kAudioRate = 16000;
constexpr double kFps = 20;

template <class T>
T value_or_die(bvhtok::Expected<T> e) {
  if (!e) die(e.error().to_string());
  return std::move(e).value();
}
void ok_or_die(const bvhtok::Status& s) {
  if (!s) die(s.error().to_string());
}

bvhtok::PriorShape part_one_shape() {
  bvhtok::PriorShape shape;
  shape.window_frames = kFrames;
  shape.tokens_per_window = kTokens;
  shape.codebook_size = kCodebook;
  shape.audio_samples_per_window = kSamples;
  shape.vocabulary_size = kVocabulary;
  return shape;
}

// User + system CPU seconds of this process so far (all threads): less disturbed than wall time by
// other processes on a shared machine.
double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// ---------------------------------------------------------------------------------------------
// 1. Training

// Per training step: wall seconds, CPU seconds and minor page faults.
struct StepTiming : Timing {
  double cpu = 0;
};

// The default prior in training on fixed random data, after 2 untimed warm-up steps (a tenth of 2
// steps: no learning-rate warm-up). `precision`: training.precision (fp32 or bf16).
struct TrainingSubject {
  std::vector<float> audio;
  std::vector<std::int32_t> words, tokens;
  bvhtok::PriorTrainingData data;
  std::unique_ptr<bvhtok::Prior> prior;
  bvhtok::TrainOptions options;
};

std::unique_ptr<TrainingSubject> training_subject(const Options& o, const std::string& precision) {
  auto s = std::make_unique<TrainingSubject>();
  s->prior = value_or_die(bvhtok::prior::create_prior("gpt", "training: {precision: " + precision + "}\n", part_one_shape()));
  Rng rng(1);
  s->audio.resize(static_cast<std::size_t>(kWindows) * kSamples);
  for (float& x : s->audio) x = static_cast<float>(rng.uniform(-1, 1));
  s->words.resize(static_cast<std::size_t>(kWindows) * kFrames);
  s->tokens.resize(static_cast<std::size_t>(kWindows) * kTokens);
  for (std::int32_t& w : s->words) w = static_cast<std::int32_t>(rng.next() % (kVocabulary + 2));
  for (std::int32_t& t : s->tokens) t = static_cast<std::int32_t>(rng.next() % kCodebook);
  s->data.train.audio = {bvhtok::DType::Float32, {kWindows, kSamples}, s->audio.data()};
  s->data.train.word_ids = {bvhtok::DType::Int32, {kWindows, kFrames}, s->words.data()};
  s->data.train.tokens = {bvhtok::DType::Int32, {kWindows, kTokens}, s->tokens.data()};
  s->options.threads = static_cast<unsigned>(o.threads);
  s->options.steps = 2;
  ok_or_die(s->prior->train(s->data, s->options, {}));
  return s;
}

// Trains `steps` more steps of the subject's run; returns their wall and CPU seconds and page faults
// per step.
StepTiming train_more(TrainingSubject& s, long steps) {
  s.options.steps += steps;
  const long faults = minor_faults();
  const double start = now_seconds(), cpu = cpu_seconds();
  ok_or_die(s.prior->train(s.data, s.options, {}));
  StepTiming t;
  t.seconds = (now_seconds() - start) / static_cast<double>(steps);
  t.cpu = (cpu_seconds() - cpu) / static_cast<double>(steps);
  t.faults = (minor_faults() - faults) / steps;
  return t;
}

// The default prior's float32 steps: `steps` timed ones after the warm-up.
StepTiming cpp_step(const Options& o) { return train_more(*training_subject(o, "fp32"), o.steps); }

// float32 and bfloat16 in turns (2 turns of o.steps steps each, per step over both), so that a drift
// of the machine's speed falls on both alike.
std::pair<StepTiming, StepTiming> precisions_in_turns(const Options& o) {
  const std::unique_ptr<TrainingSubject> fp32 = training_subject(o, "fp32"), bf16 = training_subject(o, "bf16");
  StepTiming sums[2];
  for (auto& sum : sums) sum.seconds = sum.cpu = 0;
  for (int turn = 0; turn < 2; ++turn)
    for (int i = 0; i < 2; ++i) {
      const StepTiming t = train_more(i == 0 ? *fp32 : *bf16, o.steps);
      sums[i].seconds += t.seconds / 2;
      sums[i].cpu += t.cpu / 2;
      sums[i].faults += t.faults / 2;
    }
  return {sums[0], sums[1]};
}

// A number from the reference's one-line JSON output ("key": value).
double json_number(const std::string& json, const std::string& key) {
  const std::size_t at = json.find("\"" + key + "\":");
  if (at == std::string::npos) die("the PyTorch reference printed no " + key + ": " + json);
  return std::strtod(json.c_str() + at + key.size() + 3, nullptr);
}

// `environment`: extra variables for the reference (e.g. glibc malloc settings).
StepTiming python_step(const Options& o, const std::string& environment = "") {
  const std::string command = environment + " OMP_WAIT_POLICY=PASSIVE " + o.python + " " + o.reference + " --batch " + std::to_string(kBatch) +
                              " --frames " + std::to_string(kFrames) + " --tokens " + std::to_string(kTokens) + " --codebook " +
                              std::to_string(kCodebook) + " --samples " + std::to_string(kSamples) + " --vocabulary " +
                              std::to_string(kVocabulary) + " --windows " + std::to_string(kWindows) + " --threads " +
                              std::to_string(o.threads) + " --steps " + std::to_string(o.steps);
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) die("cannot run " + command);
  std::string out;
  char buffer[4096];
  std::size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) out.append(buffer, n);
  if (pclose(pipe) != 0) die("the PyTorch reference failed (is python3-torch installed?): " + command + "\n" + out);
  StepTiming t;
  t.seconds = json_number(out, "seconds_per_step");
  t.cpu = json_number(out, "cpu_seconds_per_step");
  t.faults = std::lround(json_number(out, "minor_faults_per_step"));
  return t;
}

// ---------------------------------------------------------------------------------------------
// 2. Generation speed

// An untrained codec and prior that belong together, with the model and prior files generation reads.
struct SyntheticModels {
  bvhtok::ModelFile codec_model;
  std::unique_ptr<bvhtok::Codec> codec;
  bvhtok::PriorFile prior_file;
  std::unique_ptr<bvhtok::Prior> prior;
  bvhtok::GestureModels models() const { return {&codec_model, codec.get(), &prior_file, prior.get()}; }
};

// The GENEA 2022 skeleton (bench_support's synthesised one) cut to the twh-upper joints, as a 0-frame BVH.
std::string twh_upper_skeleton(std::vector<std::string>& joints) {
  Rng rng(7);
  const bvhtok::Bvh full = value_or_die(bvhtok::parse_bvh(synthetic_hierarchy(rng) + "Frames: 0\nFrame Time: 0.05\n", "hierarchy"));
  const std::optional<bvhtok::JointSubset> subset = bvhtok::joint_subset_preset("twh-upper");
  if (!subset) die("internal: no twh-upper preset");
  const bvhtok::PoseSubset cut =
      value_or_die(bvhtok::select_joint_poses(full.skeleton, bvhtok::LocalPoses(0, full.skeleton.size()), *subset, "hierarchy"));
  bvhtok::Bvh out;
  out.skeleton = cut.skeleton;
  out.frames = 0;
  out.set_frame_time(1.0 / kFps);
  joints.clear();
  for (const bvhtok::Joint& j : out.skeleton.nodes())
    if (!j.end_site) joints.push_back(j.name);
  return bvhtok::format_bvh(out);
}

SyntheticModels synthetic_models() {
  SyntheticModels m;
  m.codec = value_or_die(bvhtok::codec::create_codec("vqvae", "", kFrames, kFeatures));
  bvhtok::ModelFile& f = m.codec_model;
  f.codec = "vqvae";
  f.codec_config = m.codec->config_yaml();
  f.window_frames = kFrames;
  f.feature_size = kFeatures;
  f.tokens_per_window = m.codec->tokens_per_window();
  f.codebook_size = m.codec->codebook_size();
  f.skeleton_bvh = twh_upper_skeleton(f.joints);
  if (static_cast<int>(f.joints.size()) * 6 != kFeatures) die("internal: twh-upper has " + std::to_string(f.joints.size()) + " joints");
  std::string list;
  for (const std::string& j : f.joints) list += (list.empty() ? "\"" : ",\"") + j + "\"";
  f.dataset_options = "{\"audio_rate\":" + std::to_string(kAudioRate) + ",\"fps\":20.0,\"joint_list\":[" + list +
                      "],\"joint_subset\":\"twh-upper\",\"min_words\":2,\"mirror\":false,\"root\":\"keep\",\"step\":10,"
                      "\"tsv_spaces\":false,\"window\":" + std::to_string(kFrames) + "}";
  f.mean.assign(kFeatures, 0.0f);
  f.std.assign(kFeatures, 1.0f);

  bvhtok::PriorShape shape;
  shape.window_frames = kFrames;
  shape.tokens_per_window = f.tokens_per_window;
  shape.codebook_size = f.codebook_size;
  shape.audio_samples_per_window = kSamples;
  shape.vocabulary_size = kVocabulary;
  m.prior = value_or_die(bvhtok::prior::create_prior("gpt", "", shape));
  bvhtok::PriorFile& p = m.prior_file;
  p.prior = "gpt";
  p.prior_config = m.prior->config_yaml();
  p.shape = shape;
  p.fps = kFps;
  p.audio_rate = kAudioRate;
  for (int k = 1; k <= kVocabulary; ++k) p.vocabulary.push_back("word" + std::to_string(k));
  p.codec = "vqvae";
  return m;
}

// Speech-like noise: bursts of 80-300 ms (syllables) with raised-cosine envelopes, pauses between
// phrases, and a transcript with one vocabulary word every burst or two.
void synthetic_speech(double seconds, bvhtok::Audio& audio, bvhtok::Transcript& transcript) {
  Rng rng(3);
  audio.sample_rate = kAudioRate;
  audio.samples.assign(static_cast<std::size_t>(seconds * kAudioRate), 0.0f);
  transcript.tokens.clear();
  double t = 0.2;
  int in_phrase = 0;
  while (t < seconds - 0.4) {
    const double length = rng.uniform(0.08, 0.3);
    const auto first = static_cast<std::size_t>(t * kAudioRate), count = static_cast<std::size_t>(length * kAudioRate);
    const double loudness = rng.uniform(0.1, 0.6);
    for (std::size_t i = 0; i < count && first + i < audio.samples.size(); ++i) {
      const double envelope = 0.5 - 0.5 * std::cos(2 * M_PI * static_cast<double>(i) / static_cast<double>(count));
      audio.samples[first + i] = static_cast<float>(loudness * envelope * rng.uniform(-1, 1));
    }
    if (rng.uniform() < 0.7) {
      bvhtok::TimedToken word;
      word.start = t;
      word.end = t + length;
      word.word = word.raw = "word" + std::to_string(1 + rng.next() % kVocabulary);
      word.is_word = true;
      transcript.tokens.push_back(word);
    }
    t += length + rng.uniform(0.02, 0.12);
    if (++in_phrase > 8 && rng.uniform() < 0.2) {  // a pause between phrases
      t += rng.uniform(0.3, 0.8);
      in_phrase = 0;
    }
  }
}

struct Generation {
  double best_seconds = 0;  // the fastest of the timed runs
  double best_cpu = 0;      // the least CPU time of the timed runs
  std::size_t windows = 0;
};

// generate_gestures for `audio`: one untimed warm-up run, then the fastest of `runs`.
Generation time_generation(const bvhtok::GestureModels& models, const bvhtok::Audio& audio, const bvhtok::Transcript& transcript,
                           bvhtok::StitchMode stitch, int runs) {
  bvhtok::GenerateOptions options;
  options.stitch = stitch;
  options.samples = 1;
  Generation g;
  g.best_seconds = g.best_cpu = 1e300;
  for (int r = 0; r <= runs; ++r) {
    options.seed = static_cast<std::uint64_t>(r);
    const double start = now_seconds(), cpu = cpu_seconds();
    const bvhtok::GeneratedGestures out = value_or_die(bvhtok::generate_gestures(models, audio, &transcript, options));
    const double seconds = now_seconds() - start;
    if (r > 0) {
      g.best_seconds = std::min(g.best_seconds, seconds);
      g.best_cpu = std::min(g.best_cpu, cpu_seconds() - cpu);
    }
    g.windows = out.window_seconds.size();
  }
  return g;
}

// Where a window's time goes: the prior's sampling (16 tokens, 12 after 4 given as blend does, 8
// after 8 given: the difference is the cost of a token) and the codec's decoding of one window, each
// the fastest of 10 after a warm-up.
struct WindowParts {
  double sample16 = 0, sample12 = 0, sample8 = 0, decode = 0;
};
template <class Run>
double fastest(Run&& run) {
  run();
  double best = 1e300;
  for (int i = 0; i < 10; ++i) {
    const double start = now_seconds();
    run();
    best = std::min(best, now_seconds() - start);
  }
  return best;
}
WindowParts window_parts(const SyntheticModels& m) {
  Rng rng(5);
  std::vector<float> audio(kSamples);
  for (float& x : audio) x = static_cast<float>(0.3 * rng.uniform(-1, 1));
  std::vector<std::int32_t> words(kFrames, 0), given(8, 0);
  for (std::int32_t& w : words) w = static_cast<std::int32_t>(rng.next() % (kVocabulary + 2));
  bvhtok::PriorWindows condition;
  condition.audio = {bvhtok::DType::Float32, {1, kSamples}, audio.data()};
  condition.word_ids = {bvhtok::DType::Int32, {1, kFrames}, words.data()};
  bvhtok::PriorSampleOptions all, after4, after8;
  after4.given = {bvhtok::DType::Int32, {1, 4}, given.data()};
  after8.given = {bvhtok::DType::Int32, {1, 8}, given.data()};
  WindowParts p;
  bvhtok::Tensor tokens;
  p.sample16 = fastest([&] { tokens = value_or_die(m.prior->sample(condition, all)).tokens; });
  p.sample12 = fastest([&] { (void)value_or_die(m.prior->sample(condition, after4)); });
  p.sample8 = fastest([&] { (void)value_or_die(m.prior->sample(condition, after8)); });
  p.decode = fastest([&] { (void)value_or_die(m.codec->decode(tokens.view())); });
  return p;
}

// A GestureStream (blend) fed `audio` in 100 ms chunks: the compute seconds of every window, and
// the seconds of motion a window adds.
std::vector<double> stream_latencies(const bvhtok::GestureModels& models, const bvhtok::Audio& audio,
                                     const bvhtok::Transcript& transcript, double& window_step_seconds) {
  bvhtok::GenerateOptions options;
  long frames = 0;
  std::unique_ptr<bvhtok::GestureStream> stream = value_or_die(bvhtok::GestureStream::create(
      models, &transcript, options, [&](int, int, const float*, int n) -> bvhtok::Status {
        frames += n;
        return {};
      }));
  const std::size_t chunk = kAudioRate / 10;
  for (std::size_t at = 0; at < audio.samples.size(); at += chunk)
    ok_or_die(stream->push_audio(audio.samples.data() + at, std::min(chunk, audio.samples.size() - at)));
  ok_or_die(stream->finish());
  if (frames != std::lround(audio.duration() * kFps)) die("internal: the stream emitted " + std::to_string(frames) + " frames");
  window_step_seconds = stream->frames_per_window_step() / models.prior_file->fps;
  return stream->window_seconds();
}

// ---------------------------------------------------------------------------------------------
// 4. Multi-stream sampling

constexpr int kStreamCodebook = 512;  // codes per stream of part 4
constexpr int kGivenPositions = 6;    // GenerateOptions::blend_tokens: the positions blend gives each window

// The default prior over `streams` aligned streams of kTokens tokens of kStreamCodebook codes (1: the
// seed paper's one stream, no streams listed); an untrained one (speed does not depend on the weights).
std::unique_ptr<bvhtok::Prior> stream_prior(int streams) {
  bvhtok::PriorShape shape = part_one_shape();
  shape.codebook_size = kStreamCodebook;
  shape.tokens_per_window = streams * kTokens;
  if (streams > 1)
    for (int s = 0; s < streams; ++s) shape.streams.push_back({"layer " + std::to_string(s + 1), kStreamCodebook, kTokens});
  return value_or_die(bvhtok::prior::create_prior("gpt", "", shape));
}

// Seconds to sample one window (the fastest of 10 after a warm-up): all positions, and the
// kTokens - kGivenPositions after kGivenPositions of every stream given (blend).
struct StreamSampling {
  double window = 0, given_window = 0;
};
StreamSampling stream_sampling(int streams) {
  const std::unique_ptr<bvhtok::Prior> prior = stream_prior(streams);
  Rng rng(5);
  std::vector<float> audio(kSamples);
  for (float& x : audio) x = static_cast<float>(0.3 * rng.uniform(-1, 1));
  std::vector<std::int32_t> words(kFrames), given(static_cast<std::size_t>(streams * kGivenPositions));
  for (std::int32_t& w : words) w = static_cast<std::int32_t>(rng.next() % (kVocabulary + 2));
  for (std::int32_t& t : given) t = static_cast<std::int32_t>(rng.next() % kStreamCodebook);
  bvhtok::PriorWindows condition;
  condition.audio = {bvhtok::DType::Float32, {1, kSamples}, audio.data()};
  condition.word_ids = {bvhtok::DType::Int32, {1, kFrames}, words.data()};
  bvhtok::PriorSampleOptions all, blend;
  all.threads = blend.threads = bvhtok::GenerateOptions{}.threads;  // as generation samples
  blend.given = {bvhtok::DType::Int32, {1, streams * kGivenPositions}, given.data()};
  StreamSampling out;
  out.window = fastest([&] { (void)value_or_die(prior->sample(condition, all)); });
  out.given_window = fastest([&] { (void)value_or_die(prior->sample(condition, blend)); });
  return out;
}

// ---------------------------------------------------------------------------------------------
// 3. Seam quality

// Jerk near seams and elsewhere (metrics::seam_jerk_ratio_at, data-spec/metrics.md: jerk sample t,
// frames t..t+3, is near a seam before frame s when s-4 <= t <= s), pooled over takes.
struct SeamJerk {
  double seam = 0, other = 0;
  long seam_samples = 0, other_samples = 0;
  void add(const bvhtok::metrics::JointPositions& clip, const std::vector<int>& seams) {
    const bvhtok::metrics::SeamRatio r = bvhtok::metrics::seam_jerk_ratio_at(clip, seams);
    if (r.seam_samples > 0) seam += r.seam * r.seam_samples;
    if (r.other_samples > 0) other += r.elsewhere * r.other_samples;
    seam_samples += r.seam_samples;
    other_samples += r.other_samples;
  }
  double seam_mean() const { return seam_samples ? seam / static_cast<double>(seam_samples) : NAN; }
  double other_mean() const { return other_samples ? other / static_cast<double>(other_samples) : NAN; }
  double ratio() const { return seam_mean() / other_mean(); }
};

// Where the windows of generate.cpp (GestureStream::generate_window) meet, for windows of `window`
// frames overlapping by `overlap` (hop = window - overlap), as seams "before frame s":
//  paper: window w >= 1 starts at w hop and its first `overlap` frames are dropped: it is cut in
//         before frame w hop + overlap (= window + (w - 1) hop);
//  blend: window w >= 1 starts at w hop, and frames [w hop, w hop + overlap) cross-fade the previous
//         window's tail into its head. `part` 0: every frame of the fade and the one after it (the
//         samples from 4 before the fade to its end are near); 1: only its first frame (w hop);
//         2: only the frame after it (w hop + overlap), the two ends of the raised cosine.
std::vector<int> seams(bvhtok::StitchMode stitch, int frames, int window, int overlap, int part = 0) {
  const int hop = window - overlap;
  std::vector<int> out;
  for (int w = 1; w * hop < frames; ++w) {
    if (stitch == bvhtok::StitchMode::Paper) {
      if (w * hop + overlap < frames) out.push_back(w * hop + overlap);
      continue;
    }
    for (int i = part == 2 ? overlap : 0; i <= (part == 1 ? 0 : overlap); ++i)
      if (w * hop + i < frames) out.push_back(w * hop + i);
  }
  return out;
}

struct SeamResult {
  SeamJerk all;          // paper: the cuts; blend: the whole fades
  SeamJerk blend_start;  // blend: the first frame of each fade
  SeamJerk blend_end;    // blend: the frame after each fade
  int frames = 0, seams = 0, takes = 0, hop = 0, overlap = 0;
  double seconds = 0;
};

SeamResult seam_quality(const bvhtok::GestureModels& models, const bvhtok::Audio& audio, const bvhtok::Transcript* transcript,
                        bvhtok::StitchMode stitch, int takes) {
  bvhtok::GenerateOptions options;
  options.stitch = stitch;
  options.samples = takes;
  options.seed = 1;
  const int window = models.codec_model->window_frames;
  const int overlap = stitch == bvhtok::StitchMode::Paper ? options.paper_overlap
                                                          : options.blend_tokens * (window / models.codec->streams().front().tokens_per_window);
  const double start = now_seconds();
  const bvhtok::GeneratedGestures g = value_or_die(bvhtok::generate_gestures(models, audio, transcript, options));
  SeamResult r;
  r.seconds = now_seconds() - start;
  r.hop = window - overlap;
  r.overlap = overlap;
  r.takes = static_cast<int>(g.takes.size());
  for (const bvhtok::Bvh& take : g.takes) {
    const bvhtok::metrics::JointPositions clip = bvhtok::metrics::joint_positions(take);
    r.frames = clip.frames;
    r.seams = static_cast<int>(seams(stitch, clip.frames, window, overlap, 1).size());
    r.all.add(clip, seams(stitch, clip.frames, window, overlap));
    if (stitch == bvhtok::StitchMode::Blend) {
      r.blend_start.add(clip, seams(stitch, clip.frames, window, overlap, 1));
      r.blend_end.add(clip, seams(stitch, clip.frames, window, overlap, 2));
    }
  }
  return r;
}

struct TrainedModels {
  bvhtok::ModelFile codec_model;
  std::unique_ptr<bvhtok::Codec> codec;
  bvhtok::PriorFile prior_file;
  std::unique_ptr<bvhtok::Prior> prior;
  bvhtok::GestureModels models() const { return {&codec_model, codec.get(), &prior_file, prior.get()}; }
};

TrainedModels load_models(const Options& o) {
  TrainedModels m;
  m.codec_model = value_or_die(bvhtok::read_model_file(o.codec));
  m.prior_file = value_or_die(bvhtok::read_prior_file(o.prior));
  ok_or_die(bvhtok::check_prior_codec(m.prior_file, o.prior, o.codec));
  m.codec = value_or_die(bvhtok::codec::create_codec(m.codec_model.codec, m.codec_model.codec_config, m.codec_model.window_frames,
                                                     m.codec_model.feature_size));
  std::istringstream codec_state(m.codec_model.state);
  ok_or_die(m.codec->load(codec_state));
  m.prior = value_or_die(bvhtok::prior::create_prior(m.prior_file.prior, m.prior_file.prior_config, m.prior_file.shape));
  std::istringstream prior_state(m.prior_file.state);
  ok_or_die(m.prior->load(prior_state));
  return m;
}

int run(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; i += 2) {
    const std::string flag = argv[i];
    if (i + 1 >= argc) die("flag " + flag + " needs a value");
    const std::string value = argv[i + 1];
    if (flag == "--threads") o.threads = static_cast<int>(count_flag(flag, value, 1, 1024));
    else if (flag == "--python") o.python = value;
    else if (flag == "--steps") o.steps = count_flag(flag, value, 1, 1000000);
    else if (flag == "--seconds") o.seconds = std::atof(value.c_str());
    else if (flag == "--codec") o.codec = value;
    else if (flag == "--prior") o.prior = value;
    else if (flag == "--audio") o.audio = value;
    else if (flag == "--transcript") o.transcript = value;
    else if (flag == "--takes") o.takes = static_cast<int>(count_flag(flag, value, 1, 10000));
    else if (flag == "--streams") o.streams = static_cast<int>(count_flag(flag, value, 0, 64));
    else if (flag == "--parts") o.parts = value;
    else
      die("unknown flag " + flag +
          " (--threads N, --python PATH, --steps N, --seconds S, --codec MODEL, --prior PRIOR, --audio WAV, --transcript TSV, --takes N,"
          " --streams S, --parts 1234)");
  }
  if (o.threads < 1 || o.steps < 1 || !(o.seconds >= 4) || o.takes < 1) die("--threads, --steps, --takes >= 1 and --seconds >= 4");
  if (o.streams < 0 || o.streams > 64) die("--streams in [0, 64] (0: no multi-stream part)");
  if (o.parts.empty() || o.parts.find_first_not_of("1234") != std::string::npos) die("--parts: some of 1234");
  at::set_num_threads(o.threads);  // for sampling and decoding (training sets it too)
  Report report;
  report.fact("cpu", cpu_name());
  report.fact("threads", std::to_string(o.threads));
  report.fact("load_average_1min", format_number(load_average()));
  report.fact("prior", "gpt defaults: 4 layers x 8 heads, width 256, condition 16 x 256, 16 tokens of |V| 128, vocabulary 1000");

  if (o.runs('1')) {
    // 1. Training: bvhtok first (before any codec exists in this process: glibc's default malloc, as
    // the reference has), then the reference, then both with freed memory kept in the heap.
    std::fprintf(stderr, "training: %ld steps in bvhtok, then in PyTorch, then both with the heap kept ...\n", o.steps);
    const StepTiming cpp = cpp_step(o);
    const StepTiming python = python_step(o);
    // The reference again with glibc keeping freed memory in the heap (what bvhtok's codec sets for its
    // process, torch_codec.cpp): how much of the difference is page faults on fresh activations.
    const StepTiming heap = python_step(o, "GLIBC_TUNABLES=glibc.malloc.mmap_threshold=1073741824:glibc.malloc.trim_threshold=1073741824");
    // bvhtok with the same settings, as `bvhtok prior train` runs (its codec sets them before the prior trains).
    mallopt(M_MMAP_THRESHOLD, 1 << 30);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
    // With a bf16 processor, float32 and bf16 then run in turns (the speed-up is their ratio).
    StepTiming cpp_heap, bf16;
    if (bvhtok::cpu_has_bf16()) std::tie(cpp_heap, bf16) = precisions_in_turns(o);
    else cpp_heap = cpp_step(o);
    report.add({"train_steps_s", "training steps/s at batch 32, bvhtok", 1 / cpp.seconds, "steps/s"}, &cpp);
    report.add({"train_steps_s_python", "  the same in PyTorch", 1 / python.seconds, "steps/s"}, &python);
    report.add({"train_time_ratio", "  time per step, bvhtok / PyTorch", cpp.seconds / python.seconds, "x", Goal::AtMost, 1.0});
    report.add({"train_cpu_ratio", "  CPU time per step, bvhtok / PyTorch", cpp.cpu / python.cpu, "x"});
    report.add({"train_steps_s_python_heap", "  PyTorch, freed memory kept in the heap", 1 / heap.seconds, "steps/s"}, &heap);
    report.add({"train_steps_s_heap", "  bvhtok, freed memory kept in the heap", 1 / cpp_heap.seconds, "steps/s"}, &cpp_heap);
    report.add({"train_time_ratio_heap", "  time per step, both so: bvhtok / PyTorch", cpp_heap.seconds / heap.seconds, "x",
                Goal::AtMost, 0.8});  // issue 20: 1.25x PyTorch's steps/s on equal terms
    report.add({"train_cpu_ratio_heap", "  CPU time per step, both so", cpp_heap.cpu / heap.cpu, "x"});
    if (bvhtok::cpu_has_bf16()) {  // mixed precision against float32 of the same settings (issue 20: 1.6x)
      report.add({"train_steps_s_bf16", "  bvhtok bf16 (training.precision), heap kept", 1 / bf16.seconds, "steps/s"}, &bf16);
      report.add({"train_bf16_speedup", "  bf16 speed / fp32's", cpp_heap.seconds / bf16.seconds, "x", Goal::AtLeast, 1.6});
    } else {
      report.fact("bf16", "not measured: this processor has no bfloat16 instructions");
    }
  }

  if (o.runs('2')) {
    // 2. Generation speed with untrained models.
    std::fprintf(stderr, "generation: %.0f s of synthetic speech ...\n", o.seconds);
    const SyntheticModels synthetic = synthetic_models();
    bvhtok::Audio audio;
    bvhtok::Transcript transcript;
    synthetic_speech(o.seconds, audio, transcript);
    report.fact("codec", "vqvae defaults (width 256), 64 frames x 108 features (twh-upper), |V| " +
                             std::to_string(synthetic.codec->codebook_size()) + ", untrained");
    report.fact("speech", format_number(o.seconds) + " s synthetic noise bursts, " + std::to_string(transcript.word_count()) +
                              " words; 1 take, top-k 10");
    const Generation blend = time_generation(synthetic.models(), audio, transcript, bvhtok::StitchMode::Blend, 3);
    const Generation paper = time_generation(synthetic.models(), audio, transcript, bvhtok::StitchMode::Paper, 3);
    report.add({"generate_rtf_blend", "generation, blend: gesture s per compute s", o.seconds / blend.best_seconds, "x", Goal::AtLeast, 50});
    report.add({"generate_rtf_blend_cpu", "  the same per CPU second (all threads)", o.seconds / blend.best_cpu, "x"});
    report.add({"generate_window_ms_blend", "  compute per window (" + std::to_string(blend.windows) + " windows)",
                1e3 * blend.best_seconds / static_cast<double>(blend.windows), "ms"});
    report.add({"generate_rtf_paper", "generation, paper: gesture s per compute s", o.seconds / paper.best_seconds, "x", Goal::AtLeast, 50});
    report.add({"generate_rtf_paper_cpu", "  the same per CPU second (all threads)", o.seconds / paper.best_cpu, "x"});
    report.add({"generate_window_ms_paper", "  compute per window (" + std::to_string(paper.windows) + " windows)",
                1e3 * paper.best_seconds / static_cast<double>(paper.windows), "ms"});
    report.fact("generation_threads", std::to_string(at::get_num_threads()) + " (torch's setting after generate_gestures, the library's choice)");
    const WindowParts parts = window_parts(synthetic);
    report.add({"sample_window_ms", "  one window: prior samples 16 tokens", 1e3 * parts.sample16, "ms"});
    report.add({"sample_window_given_ms", "  one window: 12 tokens after 4 given (blend)", 1e3 * parts.sample12, "ms"});
    report.add({"sample_token_ms", "  per sampled token (16 vs 8 after 8 given)", 1e3 * (parts.sample16 - parts.sample8) / 8, "ms"});
    report.add({"decode_window_ms", "  one window: codec decodes it", 1e3 * parts.decode, "ms"});
    double window_step = 0;
    const std::vector<double> latency = stream_latencies(synthetic.models(), audio, transcript, window_step);
    double sum = 0, worst = 0;
    for (double s : latency) {
      sum += s;
      worst = std::max(worst, s);
  }
  report.add({"stream_latency_mean_ms", "stream (100 ms chunks): latency/window, mean", 1e3 * sum / static_cast<double>(latency.size()), "ms"});
  report.add({"stream_latency_max_ms", "  max (a window adds " + format_number(window_step) + " s of motion)", 1e3 * worst, "ms"});
  }

  // 3. Seam quality with a trained pair.
  if (o.runs('3') && (o.codec.empty() || o.prior.empty() || o.audio.empty())) {
    const char* message = "skipped (needs --codec MODEL --prior PRIOR --audio WAV [--transcript TSV]: a trained pair)";
    std::fprintf(stderr, "seam quality: %s\n", message);
    report.fact("seam_quality", message);
  } else if (o.runs('3')) {
    std::fprintf(stderr, "seam quality: %d takes of %s per stitch mode ...\n", o.takes, o.audio.c_str());
    const TrainedModels trained = load_models(o);
    const bvhtok::Audio speech = value_or_die(bvhtok::read_audio_at(o.audio, trained.prior_file.audio_rate));
    bvhtok::Transcript words;
    if (!o.transcript.empty()) words = value_or_die(bvhtok::read_transcript(o.transcript));
    const bvhtok::Transcript* text = o.transcript.empty() ? nullptr : &words;
    const SeamResult p = seam_quality(trained.models(), speech, text, bvhtok::StitchMode::Paper, o.takes);
    const SeamResult b = seam_quality(trained.models(), speech, text, bvhtok::StitchMode::Blend, o.takes);
    report.fact("seam_models", o.codec + " (" + trained.codec_model.codec + ", " + std::to_string(trained.codec_model.trained_steps) +
                                   " steps), " + o.prior + " (" + trained.prior_file.prior + ", " +
                                   std::to_string(trained.prior_file.trained_steps) + " steps)");
    report.fact("seam_speech", o.audio + (o.transcript.empty() ? "" : " + " + o.transcript) + ", " + format_number(speech.duration()) +
                                   " s: " + std::to_string(p.takes) + " takes of " + std::to_string(p.frames) + " frames per mode, " +
                                   std::to_string(p.seams) + " paper / " + std::to_string(b.seams) + " blend seams each");
    report.add({"seam_jerk_ratio_paper", "seam jerk ratio, paper (cut at w*" + std::to_string(p.hop) + "+" + std::to_string(p.overlap) + ")", p.all.ratio(), "x"});
    report.add({"seam_jerk_paper", "  jerk near seams", p.all.seam_mean(), "units/s3"});
    report.add({"non_seam_jerk_paper", "  ... elsewhere", p.all.other_mean(), "units/s3"});
    report.add({"seam_jerk_ratio_blend", "seam jerk ratio, blend (fades [w*" + std::to_string(b.hop) + ", +" + std::to_string(b.overlap) + "])", b.all.ratio(), "x", Goal::AtMost, 1.2});
    report.add({"seam_jerk_blend", "  jerk near seams", b.all.seam_mean(), "units/s3"});
    report.add({"non_seam_jerk_blend", "  ... elsewhere", b.all.other_mean(), "units/s3"});
    report.add({"seam_jerk_ratio_blend_start", "  ratio at the fades' first frames only", b.blend_start.ratio(), "x"});
    report.add({"seam_jerk_ratio_blend_end", "  ratio after the fades' last frames only", b.blend_end.ratio(), "x"});
    report.add({"generate_rtf_trained_blend", "trained pair, blend, " + std::to_string(b.takes) + " takes at once: RTF",
                speech.duration() * b.takes / b.seconds, "x"});
  }
  // 4. Multi-stream sampling.
  if (o.runs('4') && o.streams > 0) {
    std::fprintf(stderr, "multi-stream sampling: 1 and %d streams of %d tokens of %d codes ...\n", o.streams, kTokens, kStreamCodebook);
    // A blend window adds the window less its given positions: (16 - 6) x 4 frames, 2 s at 20 fps.
    const double window_adds = (kTokens - kGivenPositions) * (kFrames / kTokens) / kFps;
    report.fact("stream_sampling", "gpt defaults, " + std::to_string(kTokens) + " positions of |V| " + std::to_string(kStreamCodebook) +
                                       " per stream, 1 window, top-k 10, " + std::to_string(bvhtok::GenerateOptions{}.threads) +
                                       " thread(s) as generation; a blend window adds " + format_number(window_adds) + " s");
    const StreamSampling one = stream_sampling(1), many = stream_sampling(o.streams);
    const std::string s = std::to_string(o.streams);
    report.add({"stream1_sample_window_ms", "one stream x 16: prior samples a window", 1e3 * one.window, "ms"});
    report.add({"stream1_sample_given_ms", "  10 positions after 6 given (blend)", 1e3 * one.given_window, "ms"});
    report.add({"stream1_sample_rtf", "  blend: gesture s per sampling s", window_adds / one.given_window, "x", Goal::AtLeast, 50});
    report.add({"streams_sample_window_ms", s + " streams x 16: prior samples a window", 1e3 * many.window, "ms"});
    report.add({"streams_sample_given_ms", "  10 positions after 6 given (blend)", 1e3 * many.given_window, "ms"});
    report.add({"streams_sample_rtf", "  blend: gesture s per sampling s", window_adds / many.given_window, "x", Goal::AtLeast, 50});
    report.add({"streams_sample_cost", "  sampling time, " + s + " streams / 1", many.given_window / one.given_window, "x"});
  }
  report.print();
  return report.all_pass() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  reexec_with_passive_openmp(argv, false);
  return run_reporting_errors("bench_prior", run, argc, argv);
}
