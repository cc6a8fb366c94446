// The built-in GPT prior: config, overfitting a tiny dataset, sampling (top-k, seeds, given tokens),
// save/load and resume, the prior file, and generation stitched from windows (lengths, modes,
// streaming, the notes on missing or odd input).
#include <torch/torch.h>
#undef CHECK

#include <doctest/doctest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <set>
#include <sstream>

#include "bvhtok/codec/codecs.hpp"
#include "bvhtok/motion/dataset.hpp"
#include "bvhtok/pipeline/generate.hpp"
#include "bvhtok/pipeline/prior_file.hpp"
#include "bvhtok/prior/prior_config.hpp"
#include "bvhtok/prior/priors.hpp"
#include "networks.hpp"  // prior/src: the key-value cache is checked against the full pass
#include "bvhtok/base/cpu_features.hpp"
#include "bvhtok/base/files.hpp"
#include "bvhtok/base/limits.hpp"
#include "bvhtok/skeleton/bvh_writer.hpp"
#include "test_support.hpp"

using namespace bvhtok;

namespace {

// Small windows so the tests run in seconds: 16 frames of 800 samples (16 kHz at 20 fps), 4 tokens.
PriorShape tiny_shape() {
  PriorShape s;
  s.window_frames = 16;
  s.tokens_per_window = 4;
  s.codebook_size = 32;
  s.audio_samples_per_window = 16 * 800;
  s.vocabulary_size = 5;
  return s;
}

const char* kTinyConfig =
    "transformer: {layers: 2, heads: 4, width: 64, dropout: 0.0}\n"
    "audio: {channels: [8, 8, 16, 16]}\n"
    "text: {embedding_dim: 16, channels: 16, output_dim: 16}\n"
    "training: {batch_size: 16, learning_rate: 0.003, warmup_steps: 0, token_corruption: 0.0, validate_every: 20}\n";

std::unique_ptr<Prior> make_prior(const std::string& yaml = kTinyConfig, PriorShape shape = tiny_shape()) {
  Expected<std::unique_ptr<Prior>> p = prior::create_prior("gpt", yaml, shape);
  REQUIRE_MESSAGE(p.ok(), (p.ok() ? "" : p.error().to_string()));
  return std::move(p).value();
}

// N windows: noise audio, word ids, random tokens; all distinct per window.
struct Windows {
  std::vector<float> audio;
  std::vector<std::int32_t> words, tokens;
  std::int64_t n = 0;
  PriorWindows view(const PriorShape& s) const {
    PriorWindows w;
    w.audio = {DType::Float32, {n, s.audio_samples_per_window}, audio.data()};
    w.word_ids = {DType::Int32, {n, s.window_frames}, words.data()};
    w.tokens = {DType::Int32, {n, s.tokens_per_window}, tokens.data()};
    return w;
  }
};

Windows make_windows(std::int64_t n, const PriorShape& s, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 0.3f);
  std::uniform_int_distribution<int> word(0, s.vocabulary_size + 1), token(0, s.codebook_size - 1);
  Windows w;
  w.n = n;
  for (std::int64_t i = 0; i < n * s.audio_samples_per_window; ++i) w.audio.push_back(noise(rng));
  for (std::int64_t i = 0; i < n * s.window_frames; ++i) w.words.push_back(word(rng));
  for (std::int64_t i = 0; i < n * s.tokens_per_window; ++i) w.tokens.push_back(token(rng));
  return w;
}

PriorSample draw(const Prior& prior, const Windows& w, int top_k, std::uint64_t seed, bool logits = false) {
  PriorSampleOptions o;
  o.top_k = top_k;
  o.seed = seed;
  o.keep_logits = logits;
  Expected<PriorSample> s = prior.sample(w.view(prior.shape()), o);
  REQUIRE_MESSAGE(s.ok(), (s.ok() ? "" : s.error().to_string()));
  return std::move(s).value();
}

}  // namespace

TEST_CASE("prior config: defaults, overrides, errors with lines, the audio strides must make frames") {
  Expected<prior::PriorConfig> defaults = prior::parse_prior_config("", PriorShape{});
  REQUIRE(defaults.ok());
  CHECK(defaults->transformer.layers == 4);
  CHECK(defaults->transformer.width == 256);
  CHECK(defaults->audio.strides == std::vector<int>{5, 5, 4, 8});
  const std::string yaml = prior::prior_config_yaml(*defaults);
  Expected<prior::PriorConfig> again = prior::parse_prior_config(yaml, PriorShape{});
  REQUIRE(again.ok());
  CHECK(prior::prior_config_yaml(*again) == yaml);

  Expected<prior::PriorConfig> unknown = prior::parse_prior_config("transformer:\n  layer: 3\n", PriorShape{});
  REQUIRE(!unknown.ok());
  CHECK(unknown.error().line == 2);
  CHECK(unknown.error().message.find("unknown key 'transformer.layer'") != std::string::npos);
  PriorShape other_rate;
  other_rate.audio_samples_per_window = 64 * 441;  // 44.1 kHz audio at 100 fps... 441 samples a frame
  Expected<prior::PriorConfig> strides = prior::parse_prior_config("", other_rate);
  REQUIRE(!strides.ok());
  CHECK(strides.error().message.find("choose strides whose product is 441") != std::string::npos);
  CHECK(!prior::parse_prior_config("transformer: {width: 100, heads: 8}", PriorShape{}).ok());
  PriorShape vectors;
  vectors.word_vector_size = 300;
  CHECK(prior::parse_prior_config("", vectors)->text.embedding_dim == 300);
}

TEST_CASE("the key-value cache of sampling gives the logits of the full masked pass") {
  torch::manual_seed(1);
  Expected<prior::PriorConfig> config = prior::parse_prior_config(kTinyConfig, tiny_shape());
  REQUIRE(config.ok());
  prior::GptPrior net(*config, tiny_shape());
  net->eval();
  torch::InferenceMode inference;
  const torch::Tensor condition = torch::randn({3, 4, 64});  // 16 frames / 4 per condition vector, width 64
  const torch::Tensor inputs = torch::randint(0, 33, {3, 4}, torch::kLong);
  const torch::Tensor full = net->gpt(condition, inputs);  // (3, 4, 32)
  prior::KeyValueCache cache;
  const torch::Tensor first = net->gpt->start(condition, inputs.slice(1, 0, 1), cache);
  CHECK(torch::allclose(first.select(1, 0), full.select(1, 0), 1e-5, 1e-5));
  for (std::int64_t j = 1; j < 4; ++j) {
    const torch::Tensor next = net->gpt->step(inputs.slice(1, j, j + 1), j, cache);
    CHECK(torch::allclose(next, full.select(1, j), 1e-4, 1e-5));
  }
  // The mask: changing a later token never changes an earlier position's logits.
  torch::Tensor changed = inputs.clone();
  changed.select(1, 3).fill_(5);
  CHECK(torch::allclose(net->gpt(condition, changed).slice(1, 0, 3), full.slice(1, 0, 3), 1e-5, 1e-6));
}

TEST_CASE("the prior overfits a tiny dataset: validation NLL below 0.3 nats within 150 steps") {
  const PriorShape shape = tiny_shape();
  auto prior = make_prior();
  const Windows data = make_windows(8, shape, 3);
  TrainOptions options;
  options.steps = 150;
  options.seed = 2;
  options.threads = 1;
  double first = -1, last = -1;
  const PriorTrainingData training{data.view(shape), data.view(shape), {}, {}};
  REQUIRE(prior->train(training, options, [&](const PriorTrainProgress& p) {
                  if (p.validation_nll >= 0 && first < 0) first = p.validation_nll;
                  if (p.validation_nll >= 0) last = p.validation_nll;
                }).ok());
  MESSAGE("validation NLL " << first << " -> " << last << " (chance " << std::log(32.0) << ")");
  CHECK(first > 1.0);
  CHECK(last < 0.3);
  Expected<PriorScore> score = prior->evaluate(data.view(shape));
  REQUIRE(score.ok());
  CHECK(score->accuracy > 0.95);
  // Greedy sampling now reproduces the memorised tokens.
  const PriorSample greedy = draw(*prior, data, 1, 0);
  CHECK(greedy.tokens.i32 == data.tokens);
}

TEST_CASE("sampling: top-k 1 is the same every run; tokens are among the k most likely; seeds reproduce and differ") {
  const PriorShape shape = tiny_shape();
  auto prior = make_prior();
  const Windows w = make_windows(6, shape, 9);
  CHECK(draw(*prior, w, 1, 1).tokens.i32 == draw(*prior, w, 1, 2).tokens.i32);
  for (int k : {1, 3, 10}) {
    const PriorSample s = draw(*prior, w, k, 5, true);
    const std::size_t v = static_cast<std::size_t>(shape.codebook_size);
    for (std::size_t t = 0; t < s.tokens.i32.size(); ++t) {
      std::vector<float> row(s.logits.f32.begin() + static_cast<std::ptrdiff_t>(t * v), s.logits.f32.begin() + static_cast<std::ptrdiff_t>((t + 1) * v));
      const float chosen = row[static_cast<std::size_t>(s.tokens.i32[t])];
      std::sort(row.begin(), row.end(), std::greater<float>());
      CHECK(chosen >= row[static_cast<std::size_t>(k - 1)]);
    }
  }
  const PriorSample a = draw(*prior, w, 10, 42), b = draw(*prior, w, 10, 42), c = draw(*prior, w, 10, 43);
  CHECK(a.tokens.i32 == b.tokens.i32);
  CHECK(a.tokens.i32 != c.tokens.i32);
  for (std::int32_t t : a.tokens.i32) CHECK((t >= 0 && t < shape.codebook_size));

  // Given tokens are kept as the window's first tokens.
  std::vector<std::int32_t> given(static_cast<std::size_t>(w.n * 2), 7);
  PriorSampleOptions o;
  o.given = {DType::Int32, {w.n, 2}, given.data()};
  Expected<PriorSample> continued = prior->sample(w.view(shape), o);
  REQUIRE(continued.ok());
  for (std::int64_t i = 0; i < w.n; ++i) {
    CHECK(continued->tokens.i32[static_cast<std::size_t>(i * 4)] == 7);
    CHECK(continued->tokens.i32[static_cast<std::size_t>(i * 4 + 1)] == 7);
  }
  // Bad options and inputs are errors, not crashes.
  o.given = {};
  o.temperature = 0;
  CHECK(!prior->sample(w.view(shape), o).ok());
  PriorWindows bad = w.view(shape);
  bad.audio.shape = {w.n, 100};
  CHECK(!prior->sample(bad, PriorSampleOptions{}).ok());
  std::vector<std::int32_t> wild = w.words;
  wild[3] = shape.vocabulary_size + 2;
  PriorWindows wild_words = w.view(shape);
  wild_words.word_ids.data = wild.data();
  CHECK(!prior->sample(wild_words, PriorSampleOptions{}).ok());
}

TEST_CASE("prior state: save and load give the same samples; a resumed run equals a straight one") {
  const PriorShape shape = tiny_shape();
  const Windows data = make_windows(8, shape, 4);
  const PriorTrainingData training{data.view(shape), {}, {}, {}};
  TrainOptions options;
  options.seed = 3;
  options.threads = 1;
  options.steps = 12;
  const std::string yaml = std::string(kTinyConfig) + "";
  auto straight = make_prior(yaml);
  REQUIRE(straight->train(training, options, {}).ok());
  CHECK(straight->trained_steps() == 12);

  auto half = make_prior(yaml);
  options.steps = 6;
  REQUIRE(half->train(training, options, {}).ok());
  std::stringstream state, training_state;
  REQUIRE(half->save(state).ok());
  REQUIRE(half->save_training_state(training_state).ok());
  auto resumed = make_prior(yaml);
  REQUIRE(resumed->load(state).ok());
  REQUIRE(resumed->load_training_state(training_state).ok());
  options.steps = 12;
  REQUIRE(resumed->train(training, options, {}).ok());
  std::stringstream a, b;
  REQUIRE(straight->save(a).ok());
  REQUIRE(resumed->save(b).ok());
  CHECK(draw(*straight, data, 10, 8).tokens.i32 == draw(*resumed, data, 10, 8).tokens.i32);
  Expected<PriorScore> sa = straight->evaluate(data.view(shape)), sb = resumed->evaluate(data.view(shape));
  CHECK(sa->nll == doctest::Approx(sb->nll).epsilon(1e-9));

  // A state from another shape is refused, and the prior stays usable.
  PriorShape bigger = shape;
  bigger.codebook_size = 64;
  auto other = make_prior(yaml, bigger);
  std::stringstream again;
  REQUIRE(straight->save(again).ok());
  CHECK(!other->load(again).ok());
  std::stringstream junk("not a torch archive");
  CHECK(!other->load(junk).ok());
}

namespace {
std::string saved_prior(const Prior& p) {
  std::ostringstream out;
  REQUIRE(p.save(out).ok());
  return out.str();
}

// kTinyConfig with transformer.dropout `dropout`.
std::string with_dropout(double dropout) {
  std::string yaml = kTinyConfig;
  const std::string off = "dropout: 0.0";
  yaml.replace(yaml.find(off), off.size(), "dropout: " + std::to_string(dropout));
  return yaml;
}
}  // namespace

TEST_CASE("prior training on 2 thread ranks: reproducible with dropout, resumable bit for bit, near one thread's weights") {
  const PriorShape shape = tiny_shape();
  const Windows data = make_windows(40, shape, 6), held_out = make_windows(11, shape, 7);
  const PriorTrainingData training{data.view(shape), held_out.view(shape), {}, {}};
  TrainOptions options;
  options.seed = 4;
  options.steps = 20;
  options.threads = 2;

  // With dropout: the same run twice gives the same weights (each rank's masks from its own seed).
  auto a = make_prior(with_dropout(0.2)), b = make_prior(with_dropout(0.2));
  double communication = 0, last_validation = -1;
  REQUIRE(a->train(training, options, [&](const PriorTrainProgress& p) {
               communication = p.communication_seconds;
               if (p.validation_nll >= 0) last_validation = p.validation_nll;
             }).ok());
  CHECK(communication > 0);  // the ranks exchanged gradients: this ran on thread ranks
  REQUIRE(b->train(training, options, {}).ok());
  CHECK(saved_prior(*a) == saved_prior(*b));
  // The ranks' validation shards cover every held-out window once: the final figure is evaluate()'s.
  Expected<PriorScore> score = a->evaluate(held_out.view(shape));
  REQUIRE(score.ok());
  CHECK(last_validation == doctest::Approx(score->nll).epsilon(1e-5));

  // Stopped at a checkpoint after 10 steps and resumed on 2 thread ranks: the uninterrupted run.
  auto first = make_prior(with_dropout(0.2));
  std::string state, training_state;
  TrainOptions stopping = options;
  stopping.checkpoint_every = 10;
  stopping.checkpoint = [&](long step) -> Status {
    CHECK(step == 10);
    state = saved_prior(*first);
    std::ostringstream out;
    if (Status s = first->save_training_state(out); !s) return s;
    training_state = out.str();
    return general_error("stop here");
  };
  const Status stopped = first->train(training, stopping, {});
  REQUIRE(!stopped.ok());
  CHECK(stopped.error().message.find("stop here") != std::string::npos);
  auto resumed = make_prior(with_dropout(0.2));
  std::istringstream state_in(state), training_in(training_state);
  REQUIRE(resumed->load(state_in).ok());
  REQUIRE(resumed->load_training_state(training_in).ok());
  REQUIRE(resumed->train(training, options, {}).ok());
  CHECK(resumed->trained_steps() == 20);
  CHECK(saved_prior(*resumed) == saved_prior(*a));

  // Without dropout, one thread trains on the same whole batches: the weights differ by rounding only.
  auto two = make_prior(with_dropout(0)), one = make_prior(with_dropout(0));
  REQUIRE(two->train(training, options, {}).ok());
  TrainOptions single = options;
  single.threads = 1;
  REQUIRE(one->train(training, single, {}).ok());
  Expected<PriorScore> s1 = one->evaluate(held_out.view(shape)), s2 = two->evaluate(held_out.view(shape));
  REQUIRE(s1.ok());
  REQUIRE(s2.ok());
  CHECK(saved_prior(*one) != saved_prior(*two));  // the batch was split: sums in another order
  CHECK(s1->nll == doctest::Approx(s2->nll).epsilon(1e-4));
}

TEST_CASE("prior file: round trip, truncation and corruption refused, a codec file checked by fingerprint") {
  test::TempDir dir;
  PriorFile f;
  f.prior = "gpt";
  f.prior_config = "transformer: {layers: 2}\n";
  f.shape = tiny_shape();
  f.vocabulary = {"a", "b", "c", "d", "e"};
  f.codec = "vqvae";
  f.codec_path = "x.model";
  f.codec_file = {0x123456789abcdefULL, 99};
  f.trained_steps = 7;
  f.state = std::string(1000, '\x01');
  REQUIRE(write_prior_file(dir.file("p.prior"), f).ok());
  Expected<PriorFile> back = read_prior_file(dir.file("p.prior"));
  REQUIRE_MESSAGE(back.ok(), (back.ok() ? "" : back.error().to_string()));
  CHECK(back->vocabulary == f.vocabulary);
  CHECK(back->codec_file == f.codec_file);
  CHECK(back->state == f.state);
  CHECK(back->shape.audio_samples_per_window == f.shape.audio_samples_per_window);
  std::string bytes;
  REQUIRE(read_file(dir.file("p.prior"), bytes).ok());
  REQUIRE(write_file_atomically(dir.file("cut.prior"), bytes.substr(0, bytes.size() / 2)).ok());
  CHECK(!read_prior_file(dir.file("cut.prior")).ok());
  bytes[40] ^= 0x55;
  REQUIRE(write_file_atomically(dir.file("flip.prior"), bytes).ok());
  Expected<PriorFile> flipped = read_prior_file(dir.file("flip.prior"));
  REQUIRE(!flipped.ok());
  CHECK(flipped.error().message.find("CRC-32") != std::string::npos);
  CHECK(read_prior_file(test::shared_file("naogestures_trinity/rand_21.bvh")).error().message.find("not a bvhtok prior file") !=
        std::string::npos);

  REQUIRE(write_file_atomically(dir.file("codec.model"), "some codec bytes").ok());
  Expected<FileFingerprint> fp = fingerprint_file(dir.file("codec.model"));
  REQUIRE(fp.ok());
  f.codec_file = *fp;
  CHECK(check_prior_codec(f, "p.prior", dir.file("codec.model")).ok());
  REQUIRE(write_file_atomically(dir.file("other.model"), "other codec bytes").ok());
  const Status wrong = check_prior_codec(f, "p.prior", dir.file("other.model"));
  REQUIRE(!wrong.ok());
  CHECK(wrong.error().message.find("this prior was trained with the codec model") != std::string::npos);
}

namespace {

// A tiny codec and prior for 16-frame windows of the Trinity upper body, in memory.
struct TinyModels {
  ModelFile model;
  std::unique_ptr<Codec> codec;
  PriorFile prior_file;
  std::unique_ptr<Prior> prior;
  GestureModels models() const { return {&model, codec.get(), &prior_file, prior.get()}; }
};

TinyModels tiny_models() {
  TinyModels m;
  DatasetOptions options;
  options.joints = *joint_subset_preset("trinity-upper");
  options.windows.frames = 16;
  Expected<CleanedFeatures> clean = clean_features(test::shared_file("naogestures_trinity/rand_21.bvh"), options);
  REQUIRE(clean.ok());
  const int p = clean->feature_size;
  Expected<std::unique_ptr<Codec>> codec = codec::create_codec("vqvae", "network: {width: 32, code_dim: 16}\nvq: {codebook_size: 32}\n", 16, p);
  REQUIRE(codec.ok());
  m.codec = std::move(*codec);
  m.model.codec = "vqvae";
  m.model.window_frames = 16;
  m.model.feature_size = p;
  m.model.tokens_per_window = m.codec->tokens_per_window();
  m.model.codebook_size = m.codec->codebook_size();
  m.model.dataset_options = R"({"fps": 20, "window": 16, "step": 10, "min_words": 2, "joint_subset": "trinity-upper", "joint_list": [], "root": "keep", "audio_rate": 16000})";
  m.model.skeleton_bvh = format_bvh(clean->skeleton);
  m.model.mean.assign(static_cast<std::size_t>(p), 0.0f);
  m.model.std.assign(static_cast<std::size_t>(p), 1.0f);
  m.prior_file.shape = tiny_shape();
  m.prior_file.vocabulary = {"hello", "world", "this", "is", "speech"};
  m.prior = make_prior();
  return m;
}

Audio noise_audio(double seconds, float amplitude = 0.2f) {
  Audio a;
  a.sample_rate = 16000;
  std::mt19937 rng(1);
  std::normal_distribution<float> noise(0.0f, amplitude);
  a.samples.resize(static_cast<std::size_t>(std::lround(seconds * 16000)));
  for (float& x : a.samples) x = noise(rng);
  return a;
}

Transcript words(std::initializer_list<std::pair<double, const char*>> list) {
  Transcript t;
  for (auto [start, word] : list) {
    TimedToken token;
    token.start = start;
    token.end = start + 0.3;
    token.raw = token.word = word;
    token.is_word = true;
    t.tokens.push_back(token);
  }
  return t;
}

}  // namespace

TEST_CASE("generation: takes as long as the audio at 20 fps in both stitch modes; streaming gives the same frames") {
  TinyModels m = tiny_models();
  const Transcript transcript = words({{0.2, "hello"}, {0.6, "world"}, {1.5, "unheard"}, {2.4, "speech"}});
  for (double seconds : {0.33, 0.8, 3.0, 7.77}) {
    for (StitchMode mode : {StitchMode::Paper, StitchMode::Blend}) {
      GenerateOptions o;
      o.stitch = mode;
      o.paper_overlap = 4;
      o.blend_tokens = 1;
      o.samples = 2;
      o.seed = 11;
      const Audio audio = noise_audio(seconds);
      Expected<GeneratedGestures> g = generate_gestures(m.models(), audio, &transcript, o);
      REQUIRE_MESSAGE(g.ok(), (g.ok() ? "" : g.error().to_string()));
      REQUIRE(g->takes.size() == 2);
      for (const Bvh& take : g->takes) CHECK(std::abs(take.frames - seconds * 20) <= 1.0);
      CHECK(format_bvh(g->takes[0]) != format_bvh(g->takes[1]));  // two takes, two gestures
      Expected<GeneratedGestures> again = generate_gestures(m.models(), audio, &transcript, o);
      CHECK(format_bvh(again->takes[0]) == format_bvh(g->takes[0]));  // the seed reproduces them
      // Streamed in uneven chunks, the same frames come out.
      std::vector<float> streamed;
      const std::size_t p = static_cast<std::size_t>(m.model.feature_size);
      o.samples = 1;
      Expected<GeneratedGestures> single = generate_gestures(m.models(), audio, &transcript, o);
      REQUIRE(single.ok());
      std::vector<std::string> notes;
      const Transcript kept = condition_words(&transcript, audio, m.prior_file, notes);
      Expected<std::unique_ptr<GestureStream>> stream = GestureStream::create(
          m.models(), &kept, o, [&](int, int first, const float* rows, int frames) -> Status {
            CHECK(static_cast<std::size_t>(first) * p == streamed.size());
            streamed.insert(streamed.end(), rows, rows + static_cast<std::size_t>(frames) * p);
            return {};
          });
      REQUIRE(stream.ok());
      for (std::size_t at = 0; at < audio.samples.size(); at += 1234)
        REQUIRE((*stream)->push_audio(audio.samples.data() + at, std::min<std::size_t>(1234, audio.samples.size() - at)).ok());
      REQUIRE((*stream)->finish().ok());
      CHECK(streamed.size() == static_cast<std::size_t>(single->takes[0].frames) * p);
      CHECK(!(*stream)->window_seconds().empty());
    }
  }
}

TEST_CASE("generation notes: no transcript, no words, words after the audio, unknown words, silence") {
  TinyModels m = tiny_models();
  GenerateOptions o;
  o.blend_tokens = 1;
  auto notes_for = [&](const Audio& audio, const Transcript* t) {
    Expected<GeneratedGestures> g = generate_gestures(m.models(), audio, t, o);
    REQUIRE_MESSAGE(g.ok(), (g.ok() ? "" : g.error().to_string()));
    std::string all;
    for (const std::string& n : g->notes) all += n + "\n";
    return all;
  };
  const Audio speech = noise_audio(2.0);
  CHECK(notes_for(speech, nullptr).find("no transcript: the gestures are conditioned on the audio alone") != std::string::npos);
  const Transcript empty;
  CHECK(notes_for(speech, &empty).find("the transcript has no words") != std::string::npos);
  const Transcript long_one = words({{0.5, "hello"}, {1.0, "world"}, {3.5, "this"}, {4.5, "is"}});
  const std::string after = notes_for(speech, &long_one);
  CHECK(after.find("the audio ends at 2.00 s: 2 word(s) after the audio's end are ignored") != std::string::npos);
  const Transcript strange = words({{0.5, "hello"}, {1.0, "zebra"}});
  CHECK(notes_for(speech, &strange).find("1 of 2 word(s) are not in the prior's vocabulary") != std::string::npos);
  CHECK(notes_for(noise_audio(2.0, 0.0f), nullptr).find("the audio is silent") != std::string::npos);
  // Audio shorter than a frame, or at the wrong rate, is an error.
  CHECK(!generate_gestures(m.models(), noise_audio(0.01), nullptr, o).ok());
  Audio wrong_rate = speech;
  wrong_rate.sample_rate = 44100;
  CHECK(!generate_gestures(m.models(), wrong_rate, nullptr, o).ok());
  GenerateOptions bad = o;
  bad.blend_tokens = 3;  // more than half the window's 4 tokens
  CHECK(!check_gesture_models(m.models(), bad).ok());
}

TEST_CASE("generation: gestures past the clip limits are refused before any window is generated") {
  TinyModels m = tiny_models();
  GenerateOptions o;
  o.blend_tokens = 1;
  const double p = m.model.feature_size;
  // At 10^5 fps, 2 s of audio make 2 x 10^5 frames: within the frame limit, but enough takes of them
  // pass the value limit (the takes are held at once).
  m.prior_file.fps = 1e5;
  o.samples = static_cast<int>(std::ceil(static_cast<double>(kMaxClipValues) / (2e5 * p))) + 1;
  const auto started = std::chrono::steady_clock::now();
  Expected<GeneratedGestures> g = generate_gestures(m.models(), noise_audio(2.0), nullptr, o);
  REQUIRE(!g.ok());
  CHECK(g.error().message.find("feature values for 2.00 s of audio at 100000 fps") != std::string::npos);
  CHECK(g.error().message.find("more than the limit of " + std::to_string(kMaxClipValues)) != std::string::npos);
  CHECK(std::chrono::steady_clock::now() - started < std::chrono::seconds(5));  // refused, not generated
  // A stream counts the frames as the audio arrives: 101 s at 10^5 fps pass the frame limit on the
  // chunk that crosses it, before that chunk's windows are generated.
  o.samples = 1;
  int windows = 0;
  Expected<std::unique_ptr<GestureStream>> stream =
      GestureStream::create(m.models(), nullptr, o, [&](int, int, const float*, int) -> Status { ++windows; return {}; });
  REQUIRE(stream.ok());
  const Audio chunk = noise_audio(101.0, 0.0f);
  const Status pushed = (*stream)->push_audio(chunk.samples.data(), chunk.samples.size());
  REQUIRE(!pushed.ok());
  CHECK(pushed.error().message.find("frames for 101.00 s of audio at 100000 fps") != std::string::npos);
  CHECK(windows == 0);
}

namespace {
// The parameters of a prior file's gpt state, by name.
std::map<std::string, torch::Tensor> prior_weights(const std::string& path) {
  Expected<PriorFile> file = read_prior_file(path);
  REQUIRE_MESSAGE(file.ok(), (file ? "" : file.error().to_string()));
  Expected<prior::PriorConfig> config = prior::parse_prior_config(file->prior_config, file->shape);
  REQUIRE(config.ok());
  prior::GptPrior net(*config, file->shape);
  std::istringstream state(file->state);
  torch::serialize::InputArchive archive;
  archive.load_from(state);
  net->load(archive);
  std::map<std::string, torch::Tensor> out;
  for (const auto& p : net->named_parameters()) out[p.key()] = p.value().detach().clone();
  return out;
}
}  // namespace

TEST_CASE("data-parallel prior training: 2 ranks train the weights of 1 rank; each rank tokenizes its shard") {
  test::TempDir dir;
  const std::string takes = std::string(BVHTOK_REPO_DATA) + "/takes";
  REQUIRE(test::run_bvhtok("", "dataset build " + takes + " -o " + dir.file("ds") + " --joints trinity-upper").code == 0);
  REQUIRE(write_file_atomically(dir.file("codec.yaml"), "network: {width: 32, code_dim: 16}\nvq: {codebook_size: 16}\n"
                                                        "training: {batch_size: 8, warmup_steps: 0}\n").ok());
  REQUIRE(test::run_bvhtok("", "codec train --dataset " + dir.file("ds") + " --codec vqvae --config " + dir.file("codec.yaml") +
                                   " --threads 1 --steps 5 --checkpoint-every 0 -o " + dir.file("c.model")).code == 0);
  // No dropout (its masks depend on which rank holds a window); token corruption stays on.
  REQUIRE(write_file_atomically(dir.file("prior.yaml"), "transformer: {layers: 1, heads: 2, width: 32, dropout: 0}\n"
                                                        "audio: {channels: [4, 4, 8, 8]}\n"
                                                        "text: {embedding_dim: 8, channels: 8, output_dim: 8}\n"
                                                        "training: {batch_size: 8, validate_every: 5, warmup_steps: 0}\n").ok());
  const std::string train = "prior train --dataset " + dir.file("ds") + " --codec " + dir.file("c.model") + " --config " +
                            dir.file("prior.yaml") + " --threads 1 --seed 3 --steps 15 --checkpoint-every 5 ";
  const test::CliRun two = test::run_bvhtok("", train + "--nproc 2 --cache " + dir.file("shards") + " -o " + dir.file("two.prior"));
  REQUIRE_MESSAGE(two.code == 0, two.output);
  CHECK(two.output.find("all-reduce") != std::string::npos);
  CHECK(std::filesystem::exists(dir.file("shards")));
  int shard_caches = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.file("shards")))
    shard_caches += e.path().filename().string().find("-shard-") != std::string::npos;
  CHECK(shard_caches == 2);
  const test::CliRun one = test::run_bvhtok("", train + "-o " + dir.file("one.prior"));
  REQUIRE_MESSAGE(one.code == 0, one.output);
  const auto a = prior_weights(dir.file("one.prior")), b = prior_weights(dir.file("two.prior"));
  REQUIRE(a.size() == b.size());
  double largest = 0;
  for (const auto& [name, tensor] : a) largest = std::max(largest, (tensor - b.at(name)).abs().max().item<double>());
  CAPTURE(largest);
  CHECK(largest < 1e-4);
  // The 2-rank checkpoint continues on 1 rank.
  const test::CliRun resumed = test::run_bvhtok("", "prior train --dataset " + dir.file("ds") + " --codec " + dir.file("c.model") +
                                                        " --threads 1 --steps 20 --resume " + dir.file("two.prior.ckpt") +
                                                        " -o " + dir.file("resumed.prior"));
  CHECK_MESSAGE(resumed.code == 0, resumed.output);
}

TEST_CASE("GptPrior::forward: condition encoders -> GPT-2 over [BOS, t_0 .. t_K-2], logits and the mean cross-entropy") {
  torch::manual_seed(2);
  const PriorShape shape = tiny_shape();
  Expected<prior::PriorConfig> config = prior::parse_prior_config(kTinyConfig, shape);
  REQUIRE(config.ok());
  prior::GptPrior net(*config, shape);
  net->eval();
  torch::NoGradGuard no_grad;
  const std::int64_t n = 3;
  const torch::Tensor audio = torch::rand({n, shape.audio_samples_per_window}) * 2 - 1;
  const torch::Tensor words = torch::randint(0, shape.vocabulary_size + 2, {n, shape.window_frames}, torch::kLong);
  const torch::Tensor tokens = torch::randint(0, shape.codebook_size, {n, shape.tokens_per_window}, torch::kLong);
  const prior::GptPriorOutput out = net->forward(audio, words, tokens);
  CHECK(out.logits.sizes() == torch::IntArrayRef({n, shape.tokens_per_window, shape.codebook_size}));
  // The decoder's inputs are the targets shifted right behind BOS (token id |V|).
  const torch::Tensor by_hand = net->gpt(net->condition(audio, words), prior::shifted_inputs(tokens, shape.codebook_size));
  CHECK(torch::allclose(out.logits, by_hand));
  const double mean = torch::nn::functional::cross_entropy(by_hand.reshape({-1, shape.codebook_size}), tokens.reshape({-1})).item<double>();
  CHECK(out.loss.item<double>() == doctest::Approx(mean).epsilon(1e-5));
  // Normalised by another count (the whole batch of a data-parallel step): the same sum over that count.
  CHECK(net->forward(audio, words, tokens, {}, 2.0 * out.logits.size(0) * out.logits.size(1)).loss.item<double>() ==
        doctest::Approx(mean / 2).epsilon(1e-5));
}

TEST_CASE("prior training in bf16: the same learning as float32 within 0.1 nats, float32 weights; refused without the instructions") {
  const PriorShape shape = tiny_shape();
  const Windows data = make_windows(8, shape, 3);
  const PriorTrainingData training{data.view(shape), data.view(shape), {}, {}};
  TrainOptions options;
  options.steps = 150;
  options.seed = 2;
  options.threads = 1;
  Expected<prior::PriorConfig> parsed = prior::parse_prior_config("training: {precision: bf16}\n", shape);
  REQUIRE(parsed.ok());
  CHECK(prior::prior_config_yaml(*parsed).find("  precision: bf16\n") != std::string::npos);
  Expected<prior::PriorConfig> bad = prior::parse_prior_config("training: {precision: half}\n", shape);
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().message.find("training.precision must be fp32 or bf16") != std::string::npos);
  {
    ::setenv("BVHTOK_CPU_BF16", "0", 1);  // as a processor without bfloat16 instructions answers
    auto refused = make_prior();
    REQUIRE(refused->set_precision(Precision::BFloat16).ok());
    const Status s = refused->train(training, options, {});
    ::unsetenv("BVHTOK_CPU_BF16");
    REQUIRE_FALSE(s.ok());
    CHECK(s.error().message.find("prior train: precision bf16 needs a processor with bfloat16 instructions") != std::string::npos);
    CHECK(refused->trained_steps() == 0);
  }
  if (!cpu_has_bf16()) return;  // this processor lacks them: refused above, nothing more to run
  std::vector<double> curve[2];  // validation NLL every 20 steps
  std::string states[2];
  for (int bf16 = 0; bf16 < 2; ++bf16) {
    auto prior = make_prior();
    if (bf16) REQUIRE(prior->set_precision(Precision::BFloat16).ok());
    CHECK((prior->config_yaml().find("precision: bf16") != std::string::npos) == (bf16 == 1));
    REQUIRE(prior->train(training, options, [&](const PriorTrainProgress& p) {
                    if (p.validation_nll >= 0) curve[bf16].push_back(p.validation_nll);
                  }).ok());
    std::ostringstream out;
    REQUIRE(prior->save(out).ok());
    states[bf16] = out.str();
  }
  REQUIRE(curve[0].size() == curve[1].size());
  REQUIRE(curve[0].size() >= 7);
  double largest = 0;
  for (std::size_t i = 0; i < curve[0].size(); ++i) {
    MESSAGE("step " << 20 * (i + 1) << ": validation NLL fp32 " << curve[0][i] << ", bf16 " << curve[1][i]);
    largest = std::max(largest, std::abs(curve[1][i] - curve[0][i]));
  }
  CHECK(curve[0][0] > 1.0);        // steps 20 to 60: still learning, where a difference would show
  CHECK(curve[0][2] > 0.05);
  CHECK(curve[0].back() < 0.3);    // and both learn the windows
  CHECK(largest < 0.1);            // the same curve within 0.1 nats at every measurement (measured: 0.041)
  CHECK(states[1].size() == states[0].size());  // float32 weights (bfloat16 ones would halve the state)
  CHECK(states[1] != states[0]);                // and it did compute in bfloat16
}
