// The built-in GPT prior over several aligned token streams (RVQ layers, body parts; networks.hpp,
// GptImpl): creation refuses unaligned streams, the depth steps see the earlier streams of a
// position and nothing later, sampling (per-stream codebooks and top-k, seeds, given positions)
// equals the teacher-forced pass, a learnable mapping is learned, state and prior files round-trip;
// and generation (GestureStream) with a two-stream test codec carries every stream's last positions.
#include <torch/torch.h>
#undef CHECK

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include "bvhtok/pipeline/generate.hpp"
#include "bvhtok/pipeline/prior_file.hpp"
#include "bvhtok/prior/prior_config.hpp"
#include "bvhtok/prior/priors.hpp"
#include "networks.hpp"  // prior/src: the teacher-forced pass is compared with sampling
#include "test_support.hpp"

using namespace bvhtok;

namespace {

constexpr int kPositions = 4;  // tokens per stream

// 16-frame windows of 800 samples (16 kHz at 20 fps) and three streams of 4 tokens: codebooks 8, 8, 6.
PriorShape three_streams() {
  PriorShape s;
  s.window_frames = 16;
  s.streams = {{"layer 1", 8, kPositions}, {"layer 2", 8, kPositions}, {"layer 3", 6, kPositions}};
  s.tokens_per_window = stream_tokens(s.streams);
  s.codebook_size = largest_codebook(s.streams);
  s.audio_samples_per_window = 16 * 800;
  s.vocabulary_size = 5;
  return s;
}

// As prior_test.cpp's tiny config: trains in seconds on one thread; `streams` is transformer.streams.
std::string tiny_config(const std::string& streams = "depth") {
  return "transformer: {layers: 2, heads: 4, width: 64, dropout: 0.0, streams: " + streams + "}\n"
         "audio: {channels: [8, 8, 16, 16]}\n"
         "text: {embedding_dim: 16, channels: 16, output_dim: 16}\n"
         "training: {batch_size: 16, learning_rate: 0.003, warmup_steps: 0, token_corruption: 0.1, validate_every: 25}\n";
}
const std::string kTinyConfig = tiny_config();
const char* const kStreamModes[] = {"depth", "parallel", "interleaved"};

std::unique_ptr<Prior> make_prior(const PriorShape& shape = three_streams(), const std::string& streams = "depth") {
  Expected<std::unique_ptr<Prior>> p = prior::create_prior("gpt", tiny_config(streams), shape);
  REQUIRE_MESSAGE(p.ok(), (p.ok() ? "" : p.error().to_string()));
  return std::move(p).value();
}

// Windows of one of three classes: the class sets the audio's loudness and the word spoken. Stream
// 0's tokens are random (nothing predicts them), stream 1's are stream 0's of the same position + 1
// (only the depth step can know), stream 2's follow the class and position (the condition tells).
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

std::int32_t class_token(int window_class, int position) { return static_cast<std::int32_t>((2 * window_class + position) % 6); }

Windows make_windows(std::int64_t n, const PriorShape& s, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 1.0f);
  std::uniform_int_distribution<int> pick_class(0, 2), code(0, 7);
  const float loudness[3] = {0.02f, 0.2f, 0.8f};
  Windows w;
  w.n = n;
  for (std::int64_t i = 0; i < n; ++i) {
    const int c = pick_class(rng);
    for (int j = 0; j < s.audio_samples_per_window; ++j) w.audio.push_back(std::clamp(loudness[c] * noise(rng), -1.0f, 1.0f));
    for (int f = 0; f < s.window_frames; ++f) w.words.push_back(c + 1);
    std::vector<std::int32_t> first(kPositions);
    for (auto& t : first) t = code(rng);
    for (int t = 0; t < kPositions; ++t) w.tokens.push_back(first[static_cast<std::size_t>(t)]);
    for (int t = 0; t < kPositions; ++t) w.tokens.push_back((first[static_cast<std::size_t>(t)] + 1) % 8);
    for (int t = 0; t < kPositions; ++t) w.tokens.push_back(class_token(c, t));
  }
  return w;
}

PriorSample draw(const Prior& prior, const Windows& w, int top_k, std::uint64_t seed, bool logits = false, TensorView given = {}) {
  PriorSampleOptions o;
  o.top_k = top_k;
  o.seed = seed;
  o.keep_logits = logits;
  o.given = given;
  Expected<PriorSample> s = prior.sample(w.view(prior.shape()), o);
  REQUIRE_MESSAGE(s.ok(), (s.ok() ? "" : s.error().to_string()));
  return std::move(s).value();
}

// A GptPrior network holding `prior`'s saved weights.
prior::GptPrior network_of(const Prior& prior) {
  Expected<prior::PriorConfig> config = prior::parse_prior_config(prior.config_yaml(), prior.shape());
  REQUIRE(config.ok());
  prior::GptPrior net(*config, prior.shape());
  std::stringstream state;
  REQUIRE(prior.save(state).ok());
  torch::serialize::InputArchive archive;
  archive.load_from(state);
  net->load(archive);
  net->eval();
  return net;
}

torch::Tensor long_tensor(const std::vector<std::int32_t>& values, std::int64_t rows) {
  return torch::tensor(std::vector<std::int64_t>(values.begin(), values.end()), torch::kLong).reshape({rows, -1});
}

}  // namespace

TEST_CASE("multi-stream prior: unaligned or inconsistent streams are refused at creation, naming them") {
  PriorShape unaligned = three_streams();
  unaligned.streams = {{"body", 8, 4}, {"hands", 8, 2}};
  unaligned.tokens_per_window = 6;
  Expected<std::unique_ptr<Prior>> refused = prior::create_prior("gpt", kTinyConfig, unaligned);
  REQUIRE(!refused.ok());
  CHECK(refused.error().message.find("token streams of equal length") != std::string::npos);
  CHECK(refused.error().message.find(describe_streams(unaligned.streams)) != std::string::npos);
  PriorShape inconsistent = three_streams();
  inconsistent.tokens_per_window = 16;  // the streams make 12
  Expected<std::unique_ptr<Prior>> wrong = prior::create_prior("gpt", kTinyConfig, inconsistent);
  REQUIRE(!wrong.ok());
  CHECK(wrong.error().message.find("are not 16 tokens per window") != std::string::npos);
  CHECK(prior::create_prior("gpt", kTinyConfig, three_streams()).ok());
}

TEST_CASE("multi-stream GptPrior: one stream keeps the paper's modules; S streams add theirs; logits -inf past a codebook") {
  Expected<prior::PriorConfig> config = prior::parse_prior_config(kTinyConfig, three_streams());
  REQUIRE(config.ok());
  // One stream, listed or not, is the same network (the names are the saved state's keys).
  PriorShape one = three_streams();
  one.streams.clear();
  one.tokens_per_window = 4;
  one.codebook_size = 8;
  PriorShape listed = one;
  listed.streams = single_stream(8, 4);
  torch::manual_seed(3);
  prior::GptPrior plain(*config, one);
  torch::manual_seed(3);
  prior::GptPrior single(*config, listed);
  const auto plain_parameters = plain->named_parameters(), single_parameters = single->named_parameters();
  REQUIRE(plain_parameters.size() == single_parameters.size());
  for (const auto& p : plain_parameters) {
    CHECK(p.key().find("stream") == std::string::npos);
    REQUIRE(single_parameters.contains(p.key()));
    CHECK(torch::equal(p.value(), single_parameters[p.key()]));
  }
  prior::GptPrior net(*config, three_streams());
  net->eval();
  std::set<std::string> names;
  for (const auto& p : net->named_parameters()) names.insert(p.key());
  for (const char* name : {"gpt.stream_embeddings.1.weight", "gpt.depth_embeddings.1.weight", "gpt.stream_heads.1.weight", "gpt.head.weight"})
    CHECK_MESSAGE(names.count(name) == 1, name);
  CHECK(net->gpt->position_embedding->weight.size(0) == 4 + kPositions);  // 4 condition vectors, then positions, not S x L
  CHECK(net->gpt->stream_heads[1]->as<torch::nn::LinearImpl>()->weight.size(0) == 6);

  torch::NoGradGuard no_grad;
  const PriorShape shape = three_streams();
  const Windows w = make_windows(3, shape, 1);
  const torch::Tensor audio = torch::from_blob(const_cast<float*>(w.audio.data()), {3, shape.audio_samples_per_window}, torch::kFloat);
  const torch::Tensor words = long_tensor(w.words, 3), tokens = long_tensor(w.tokens, 3);
  const prior::GptPriorOutput out = net->forward(audio, words, tokens);
  REQUIRE(out.logits.sizes() == torch::IntArrayRef({3, 12, 8}));
  // Stream 2 (columns 8..11) has 6 codes: logits 6 and 7 are -inf there, finite everywhere else.
  const torch::Tensor infinite = out.logits.isinf();
  CHECK(infinite.slice(1, 8, 12).slice(2, 6, 8).all().item<bool>());
  CHECK(infinite.sum().item<std::int64_t>() == 3 * 4 * 2);
  // The loss is the mean cross-entropy over all S x L tokens.
  const double mean = torch::nn::functional::cross_entropy(out.logits.reshape({-1, 8}), tokens.reshape({-1})).item<double>();
  CHECK(out.loss.item<double>() == doctest::Approx(mean).epsilon(1e-5));
  // Each stream is shifted behind its own BOS (its codebook size).
  const torch::Tensor inputs = net->inputs_for(tokens).reshape({3, 3, kPositions});
  CHECK(inputs.select(2, 0).eq(torch::tensor({8, 8, 6}, torch::kLong).expand({3, 3})).all().item<bool>());
  CHECK(torch::equal(inputs.slice(2, 1, kPositions), tokens.reshape({3, 3, kPositions}).slice(2, 0, kPositions - 1)));

  // What a token changes: stream 0's token at position 1 changes the depth steps (streams 1, 2) at
  // position 1 and everything after it, but neither stream 0 at position 1 nor anything at position 0.
  const auto changed_where = [&](int stream, int position) {
    torch::Tensor other = tokens.clone();
    other[0][stream * kPositions + position] = (other[0][stream * kPositions + position].item<std::int64_t>() + 1) % 6;
    const torch::Tensor moved = (net->forward(audio, words, other).logits - out.logits).abs().nan_to_num(0).amax(2)[0];  // (K)
    return moved.gt(1e-6).reshape({3, kPositions});  // (stream, position): whether its logits moved
  };
  const torch::Tensor by_stream0 = changed_where(0, 1);
  CHECK(!by_stream0.select(1, 0).any().item<bool>());
  CHECK(!by_stream0[0][1].item<bool>());
  CHECK(by_stream0[1][1].item<bool>());
  CHECK(by_stream0[2][1].item<bool>());
  CHECK(by_stream0.slice(1, 2, kPositions).all().item<bool>());
  // The last stream's token feeds only the next positions.
  const torch::Tensor by_stream2 = changed_where(2, 1);
  CHECK(!by_stream2.slice(1, 0, 2).any().item<bool>());
  CHECK(by_stream2.slice(1, 2, kPositions).all().item<bool>());
}

namespace {

// Sampling with transformer.streams `mode`: each stream's codebook and top-k, the teacher-forced
// logits, seeds, given positions, refused given tokens.
void check_sampling(const std::string& mode) {
  CAPTURE(mode);
  const PriorShape shape = three_streams();
  auto prior = make_prior(shape, mode);
  const Windows w = make_windows(5, shape, 2);
  for (int k : {1, 3, 7}) {  // 7: more than stream 2's 6 codes, clamped to them
    const PriorSample s = draw(*prior, w, k, 4, true);
    REQUIRE(s.logits.shape == std::vector<std::int64_t>{5, 12, 8});
    for (std::size_t t = 0; t < s.tokens.i32.size(); ++t) {
      const int stream = static_cast<int>(t % 12) / kPositions, codes = shape.streams[static_cast<std::size_t>(stream)].codebook_size;
      const std::int32_t token = s.tokens.i32[t];
      REQUIRE((token >= 0 && token < codes));
      std::vector<float> row(s.logits.f32.begin() + static_cast<std::ptrdiff_t>(t * 8), s.logits.f32.begin() + static_cast<std::ptrdiff_t>((t + 1) * 8));
      for (int c = 0; c < 8; ++c) CHECK(std::isinf(row[static_cast<std::size_t>(c)]) == (c >= codes));
      const float chosen = row[static_cast<std::size_t>(token)];
      std::sort(row.begin(), row.end(), std::greater<float>());
      CHECK(chosen >= row[static_cast<std::size_t>(std::min(k, codes) - 1)]);
    }
  }
  // The logits sampling drew from (key-value cache, depth steps on the drawn tokens) are those of
  // the teacher-forced pass over the drawn tokens.
  const PriorSample s = draw(*prior, w, 5, 6, true);
  prior::GptPrior net = network_of(*prior);
  torch::NoGradGuard no_grad;
  const torch::Tensor audio = torch::from_blob(const_cast<float*>(w.audio.data()), {5, shape.audio_samples_per_window}, torch::kFloat);
  const torch::Tensor forced = net->forward(audio, long_tensor(w.words, 5), long_tensor(s.tokens.i32, 5)).logits;
  const torch::Tensor sampled = torch::from_blob(const_cast<float*>(s.logits.f32.data()), {5, 12, 8}, torch::kFloat);
  CHECK(torch::equal(forced.isinf(), sampled.isinf()));
  CHECK(torch::allclose(forced.nan_to_num(0, 0, 0), sampled.nan_to_num(0, 0, 0), 1e-4, 1e-5));

  const PriorSample a = draw(*prior, w, 5, 42), b = draw(*prior, w, 5, 42), c = draw(*prior, w, 5, 43);
  CHECK(a.tokens.i32 == b.tokens.i32);
  CHECK(a.tokens.i32 != c.tokens.i32);

  // Given: the first 2 positions of every stream, stream 0's first (N, 3 x 2).
  std::vector<std::int32_t> given;
  for (std::int64_t i = 0; i < w.n; ++i)
    for (int stream = 0; stream < 3; ++stream)
      for (int m = 0; m < 2; ++m) given.push_back(static_cast<std::int32_t>((i + 2 * stream + m) % 6));
  const PriorSample continued = draw(*prior, w, 5, 7, true, {DType::Int32, {w.n, 6}, given.data()});
  for (std::int64_t i = 0; i < w.n; ++i)
    for (int stream = 0; stream < 3; ++stream)
      for (int m = 0; m < 2; ++m)
        CHECK(continued.tokens.i32[static_cast<std::size_t>(i * 12 + stream * kPositions + m)] ==
              given[static_cast<std::size_t>(i * 6 + stream * 2 + m)]);
  // ... and the positions after them are drawn as the teacher-forced pass over them predicts.
  const torch::Tensor after = net->forward(audio, long_tensor(w.words, 5), long_tensor(continued.tokens.i32, 5)).logits;
  const torch::Tensor kept = torch::from_blob(const_cast<float*>(continued.logits.f32.data()), {5, 3, kPositions, 8}, torch::kFloat);
  CHECK(torch::allclose(after.reshape({5, 3, kPositions, 8}).slice(2, 2, kPositions).nan_to_num(0, 0, 0),
                        kept.slice(2, 2, kPositions).nan_to_num(0, 0, 0), 1e-4, 1e-5));
  // Given tokens of the wrong layout or outside their stream's codebook are refused.
  PriorSampleOptions o;
  std::vector<std::int32_t> five(static_cast<std::size_t>(w.n * 5), 0);
  o.given = {DType::Int32, {w.n, 5}, five.data()};
  Expected<PriorSample> odd = prior->sample(w.view(shape), o);
  REQUIRE(!odd.ok());
  CHECK(odd.error().message.find("3 x M") != std::string::npos);
  std::vector<std::int32_t> all_positions(static_cast<std::size_t>(w.n * 12), 0);
  o.given = {DType::Int32, {w.n, 12}, all_positions.data()};
  CHECK(!prior->sample(w.view(shape), o).ok());  // M = L: nothing left to sample
  given[5] = 6;  // window 0, stream 2 (6 codes)
  o.given = {DType::Int32, {w.n, 6}, given.data()};
  Expected<PriorSample> outside = prior->sample(w.view(shape), o);
  REQUIRE(!outside.ok());
  CHECK(outside.error().message.find("stream 'layer 3' outside its codebook of 6") != std::string::npos);
  // Training tokens outside their stream's codebook are refused by name too.
  Windows bad = w;
  bad.tokens[10] = 7;  // window 0, stream 2
  Expected<PriorScore> refused = prior->evaluate(bad.view(shape));
  REQUIRE(!refused.ok());
  CHECK(refused.error().message.find("stream 'layer 3'") != std::string::npos);
}

}  // namespace

TEST_CASE("multi-stream GptPrior, parallel and interleaved: their modules, and what each token's logits see") {
  const PriorShape shape = three_streams();
  const Windows w = make_windows(3, shape, 1);
  const torch::Tensor audio = torch::from_blob(const_cast<float*>(w.audio.data()), {3, shape.audio_samples_per_window}, torch::kFloat);
  const torch::Tensor words = long_tensor(w.words, 3), tokens = long_tensor(w.tokens, 3);
  torch::NoGradGuard no_grad;
  // Which (stream, position)'s logits move when stream `stream`'s token at `position` changes.
  const auto changed_where = [&](prior::GptPrior& net, int stream, int position) {
    const torch::Tensor base = net->forward(audio, words, tokens).logits;
    torch::Tensor other = tokens.clone();
    other[0][stream * kPositions + position] = (other[0][stream * kPositions + position].item<std::int64_t>() + 1) % 6;
    const torch::Tensor moved = (net->forward(audio, words, other).logits - base).abs().nan_to_num(0).amax(2)[0];  // (K)
    return moved.gt(1e-6).reshape({3, kPositions});
  };
  for (const char* mode : {"parallel", "interleaved"}) {
    CAPTURE(mode);
    Expected<prior::PriorConfig> config = prior::parse_prior_config(tiny_config(mode), shape);
    REQUIRE(config.ok());
    CHECK(config->transformer.streams == mode);
    prior::GptPrior net(*config, shape);
    net->eval();
    std::set<std::string> names;
    for (const auto& p : net->named_parameters()) names.insert(p.key());
    CHECK(names.count("gpt.depth_embeddings.0.weight") == 0);
    const prior::GptPriorOutput out = net->forward(audio, words, tokens);
    REQUIRE(out.logits.sizes() == torch::IntArrayRef({3, 12, 8}));
    CHECK(out.logits.isinf().slice(1, 8, 12).slice(2, 6, 8).all().item<bool>());
    CHECK(out.logits.isinf().sum().item<std::int64_t>() == 3 * 4 * 2);
    const double mean = torch::nn::functional::cross_entropy(out.logits.reshape({-1, 8}), tokens.reshape({-1})).item<double>();
    CHECK(out.loss.item<double>() == doctest::Approx(mean).epsilon(1e-5));
    const torch::Tensor by_stream0 = changed_where(net, 0, 1);
    CHECK(!by_stream0.select(1, 0).any().item<bool>());
    CHECK(!by_stream0[0][1].item<bool>());
    CHECK(by_stream0.slice(1, 2, kPositions).all().item<bool>());
    if (std::string(mode) == "parallel") {
      // Each stream from the position's hidden state alone: stream 0's token at 1 reaches no other stream at 1.
      CHECK(names.count("gpt.stream_heads.1.weight") == 1);
      CHECK(!by_stream0[1][1].item<bool>());
      CHECK(!by_stream0[2][1].item<bool>());
      CHECK(net->gpt->position_embedding->weight.size(0) == 4 + kPositions);
    } else {
      // One decoder position per token, one vocabulary of 8 + 8 + 6 codes (and BOS), no stream modules.
      CHECK(names.count("gpt.stream_heads.0.weight") == 0);
      CHECK(net->gpt->position_embedding->weight.size(0) == 4 + 12);
      CHECK(net->gpt->token_embedding->weight.size(0) == 8 + 8 + 6 + 1);
      CHECK(net->offsets == std::vector<std::int64_t>{0, 8, 16});
      // Interleaved order: stream 0's token at 1 comes before streams 1 and 2 at 1; stream 2's at 1 before position 2.
      CHECK(by_stream0[1][1].item<bool>());
      CHECK(by_stream0[2][1].item<bool>());
      const torch::Tensor by_stream1 = changed_where(net, 1, 1);
      CHECK(!by_stream1[0][1].item<bool>());
      CHECK(!by_stream1[1][1].item<bool>());
      CHECK(by_stream1[2][1].item<bool>());
      const torch::Tensor by_stream2 = changed_where(net, 2, 1);
      CHECK(!by_stream2.slice(1, 0, 2).any().item<bool>());
      CHECK(by_stream2.slice(1, 2, kPositions).all().item<bool>());
      // The decoder's inputs: BOS (22), then the tokens interleaved at their streams' offsets.
      const torch::Tensor inputs = net->inputs_for(tokens);
      CHECK(inputs[0][0].item<std::int64_t>() == 22);
      CHECK(inputs[0][1].item<std::int64_t>() == tokens[0][0].item<std::int64_t>());
      CHECK(inputs[0][2].item<std::int64_t>() == tokens[0][kPositions].item<std::int64_t>() + 8);
      CHECK(inputs[0][3].item<std::int64_t>() == tokens[0][2 * kPositions].item<std::int64_t>() + 16);
      CHECK(inputs[0][4].item<std::int64_t>() == tokens[0][1].item<std::int64_t>());
    }
  }
  CHECK(!prior::parse_prior_config("transformer: {streams: braided}\n", shape).ok());
}

TEST_CASE("multi-stream prior, parallel and interleaved: what each can learn; a state saved in one mode is refused by another") {
  const PriorShape shape = three_streams();
  const Windows train = make_windows(512, shape, 11), validation = make_windows(32, shape, 12);
  TrainOptions options;
  options.steps = 300;
  options.seed = 5;
  options.threads = 1;
  std::map<std::string, double> nll;
  std::map<std::string, std::string> states;
  for (const char* mode : {"parallel", "interleaved"}) {
    auto prior = make_prior(shape, mode);
    REQUIRE(prior->train({train.view(shape), validation.view(shape), {}, {}}, options, nullptr).ok());
    Expected<PriorScore> after = prior->evaluate(validation.view(shape));
    REQUIRE(after.ok());
    nll[mode] = after->nll;
    std::stringstream state;
    REQUIRE(prior->save(state).ok());
    states[mode] = state.str();
  }
  MESSAGE("validation NLL: parallel " << nll["parallel"] << ", interleaved " << nll["interleaved"]
                                      << " (best 0.69 with the earlier streams seen, 1.39 without)");
  // Interleaved sees stream 0's token before stream 1's at a position: it learns the +1 mapping.
  CHECK(nll["interleaved"] < 0.85);
  // Parallel heads cannot: stream 1 stays at chance, the mean no lower than 2 ln 8 / 3 = 1.39 (less a margin).
  CHECK(nll["parallel"] > 1.25);
  CHECK(nll["parallel"] < 1.7);  // yet the condition's stream 2 is learned
  for (const auto& [mode, state] : states)
    for (const char* other : kStreamModes)
      if (mode != other) {
        std::istringstream in(state);
        CHECK_MESSAGE(!make_prior(shape, other)->load(in).ok(), mode << " into " << other);
      }
}

TEST_CASE("multi-stream sampling, every stream mode: each stream's codebook and top-k; the teacher-forced logits; seeds; given positions") {
  for (const char* mode : kStreamModes) check_sampling(mode);
}

TEST_CASE("multi-stream prior learns: the condition and the depth steps; save, load and the prior file give the same samples") {
  const PriorShape shape = three_streams();
  auto prior = make_prior();
  const Windows train = make_windows(512, shape, 11), validation = make_windows(32, shape, 12);
  Expected<PriorScore> before = prior->evaluate(validation.view(shape));
  REQUIRE(before.ok());
  TrainOptions options;
  options.steps = 300;
  options.seed = 5;
  options.threads = 1;
  double last = -1;
  REQUIRE(prior->train({train.view(shape), validation.view(shape), {}, {}}, options, [&](const PriorTrainProgress& p) {
                  if (p.validation_nll >= 0) last = p.validation_nll;
                }).ok());
  Expected<PriorScore> after = prior->evaluate(validation.view(shape));
  REQUIRE(after.ok());
  // Stream 0 stays at chance (ln 8 = 2.08 nats); streams 1 and 2 can be learned: a mean of ln 8 / 3 = 0.69 at best.
  // Without the depth steps stream 1 would stay at chance too: a mean of 2 ln 8 / 3 = 1.39 at best.
  MESSAGE("validation NLL " << before->nll << " -> " << after->nll << " (best possible 0.69), accuracy " << after->accuracy);
  CHECK(before->nll > 1.7);
  CHECK(after->nll < 0.85);
  CHECK(last == doctest::Approx(after->nll).epsilon(1e-6));
  CHECK(after->accuracy > 0.6);  // chance: (1/8 + 1/8 + 1/6) / 3; the best: (1/8 + 1 + 1) / 3
  // Greedy sampling: stream 1 follows the stream 0 token drawn at the same position (the depth
  // step), stream 2 the class (the condition).
  const PriorSample greedy = draw(*prior, validation, 1, 0);
  int follows = 0, by_class = 0;
  for (std::int64_t i = 0; i < validation.n; ++i) {
    const int window_class = validation.words[static_cast<std::size_t>(i * shape.window_frames)] - 1;
    for (int t = 0; t < kPositions; ++t) {
      const auto at = [&](int stream) { return greedy.tokens.i32[static_cast<std::size_t>(i * 12 + stream * kPositions + t)]; };
      follows += at(1) == (at(0) + 1) % 8;
      by_class += at(2) == class_token(window_class, t);
    }
  }
  const double positions = static_cast<double>(validation.n * kPositions);
  MESSAGE("greedy: stream 1 follows stream 0 at " << follows / positions << ", stream 2 follows the class at " << by_class / positions);
  CHECK(follows / positions > 0.9);
  CHECK(by_class / positions > 0.9);

  // The state round trip: the same samples (with the logits) and scores.
  std::stringstream state;
  REQUIRE(prior->save(state).ok());
  auto loaded = make_prior();
  REQUIRE(loaded->load(state).ok());
  const PriorSample a = draw(*prior, validation, 5, 9, true), b = draw(*loaded, validation, 5, 9, true);
  CHECK(a.tokens.i32 == b.tokens.i32);
  CHECK(a.logits.f32 == b.logits.f32);
  CHECK(loaded->evaluate(validation.view(shape))->nll == doctest::Approx(after->nll).epsilon(1e-9));
  // Through a prior file: the streams come back and the prior built from its shape samples the same.
  test::TempDir dir;
  PriorFile f;
  f.prior = "gpt";
  f.prior_config = prior->config_yaml();
  f.shape = shape;
  f.vocabulary = {"a", "b", "c", "d", "e"};
  std::stringstream saved;
  REQUIRE(prior->save(saved).ok());
  f.state = saved.str();
  REQUIRE(write_prior_file(dir.file("s.prior"), f).ok());
  Expected<PriorFile> back = read_prior_file(dir.file("s.prior"));
  REQUIRE(back.ok());
  CHECK((back->shape.streams == shape.streams));
  Expected<std::unique_ptr<Prior>> rebuilt = prior::create_prior(back->prior, back->prior_config, back->shape);
  REQUIRE(rebuilt.ok());
  std::istringstream file_state(back->state);
  REQUIRE((*rebuilt)->load(file_state).ok());
  CHECK(draw(**rebuilt, validation, 5, 9).tokens.i32 == a.tokens.i32);
  // A one-stream prior's state does not load into the three-stream prior.
  PriorShape one = shape;
  one.streams.clear();
  one.tokens_per_window = 4;
  std::stringstream one_state;
  REQUIRE(make_prior(one)->save(one_state).ok());
  CHECK(!make_prior()->load(one_state).ok());
}

namespace {

// A test codec with two streams of 4 tokens (codebooks 8 and 5) over 16-frame windows of 2 features:
// frame f shows position f / 4's tokens, stream 0's as feature 0 and stream 1's as feature 1.
class TwoStreamCodec final : public Codec {
 public:
  std::string name() const override { return "two-streams"; }
  std::string config_yaml() const override { return ""; }
  int window_frames() const override { return 16; }
  int feature_size() const override { return 2; }
  int tokens_per_window() const override { return 8; }
  int codebook_size() const override { return 8; }
  TokenStreams streams() const override { return {{"body", 8, 4}, {"hands", 5, 4}}; }
  Status train(const CodecTrainingData&, const TrainOptions&, const std::function<void(const CodecTrainProgress&)>&) override {
    return general_error("not trainable");
  }
  Expected<Tensor> encode(const TensorView&) const override { return general_error("decodes only"); }
  Expected<Tensor> decode(const TensorView& indices) const override {
    if (indices.shape.size() != 2 || indices.shape[1] != 8) return general_error("expected (N, 8) tokens, got " + indices.describe());
    const std::int64_t n = indices.shape[0];
    Tensor out = Tensor::floats({n, 16, 2});
    for (std::int64_t w = 0; w < n; ++w)
      for (int f = 0; f < 16; ++f)
        for (int stream = 0; stream < 2; ++stream)
          out.f32[static_cast<std::size_t>((w * 16 + f) * 2 + stream)] = static_cast<float>(indices.i32()[w * 8 + stream * 4 + f / 4]);
    return out;
  }
  Status save(std::ostream&) const override { return {}; }
  Status load(std::istream&) override { return {}; }
};

// A prior that records what generation asked of the prior it wraps.
class RecordingPrior final : public Prior {
 public:
  explicit RecordingPrior(std::unique_ptr<Prior> inner) : inner_(std::move(inner)) {}
  std::string name() const override { return inner_->name(); }
  std::string config_yaml() const override { return inner_->config_yaml(); }
  PriorShape shape() const override { return inner_->shape(); }
  Status train(const PriorTrainingData& d, const TrainOptions& o, const std::function<void(const PriorTrainProgress&)>& p) override {
    return inner_->train(d, o, p);
  }
  Expected<PriorSample> sample(const PriorWindows& condition, const PriorSampleOptions& options) const override {
    given_shapes.push_back(options.given.data ? options.given.shape : std::vector<std::int64_t>{});
    given.push_back(options.given.data ? std::vector<std::int32_t>(options.given.i32(), options.given.i32() + options.given.numel())
                                       : std::vector<std::int32_t>{});
    Expected<PriorSample> s = inner_->sample(condition, options);
    if (s) drawn.push_back(s->tokens.i32);
    return s;
  }
  Expected<PriorScore> evaluate(const PriorWindows& w) const override { return inner_->evaluate(w); }
  Status save(std::ostream& out) const override { return inner_->save(out); }
  Status load(std::istream& in) override { return inner_->load(in); }
  mutable std::vector<std::vector<std::int64_t>> given_shapes;
  mutable std::vector<std::vector<std::int32_t>> given, drawn;  // per window: the given and the drawn tokens (takes x K)

 private:
  std::unique_ptr<Prior> inner_;
};

PriorShape two_streams() {
  PriorShape s = three_streams();
  s.streams = TwoStreamCodec().streams();
  s.tokens_per_window = 8;
  s.codebook_size = 8;
  return s;
}

}  // namespace

TEST_CASE("generation with a two-stream codec: blend carries every stream's last positions; paper stitching works") {
  const TwoStreamCodec codec;
  ModelFile model;
  model.codec = codec.name();
  model.window_frames = 16;
  model.feature_size = 2;
  model.tokens_per_window = 8;
  model.codebook_size = 8;
  model.mean.assign(2, 0.0f);
  model.std.assign(2, 1.0f);
  PriorFile prior_file;
  prior_file.shape = two_streams();
  prior_file.vocabulary = {"a", "b", "c", "d", "e"};
  RecordingPrior prior(make_prior(two_streams()));
  const GestureModels models{&model, &codec, &prior_file, &prior};
  const int takes = 2;
  std::vector<float> audio(static_cast<std::size_t>(16000 * 3.3));
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.0f, 0.2f);
  for (float& x : audio) x = noise(rng);

  for (int blend_tokens : {1, 2}) {
    CAPTURE(blend_tokens);
    GenerateOptions o;
    o.stitch = StitchMode::Blend;
    o.blend_tokens = blend_tokens;
    o.samples = takes;
    o.seed = 5;
    prior.given.clear();
    prior.given_shapes.clear();
    prior.drawn.clear();
    std::vector<std::vector<float>> frames(takes);
    Expected<std::unique_ptr<GestureStream>> stream = GestureStream::create(models, nullptr, o, [&](int take, int first, const float* rows, int n) -> Status {
      CHECK(static_cast<std::size_t>(first) * 2 == frames[static_cast<std::size_t>(take)].size());
      frames[static_cast<std::size_t>(take)].insert(frames[static_cast<std::size_t>(take)].end(), rows, rows + n * 2);
      return {};
    });
    REQUIRE_MESSAGE(stream.ok(), (stream.ok() ? "" : stream.error().to_string()));
    // The overlap is blend_tokens positions of 16 / 4 frames each (not 16 / 8: the tokens of all streams).
    const int overlap = blend_tokens * 4;
    CHECK((*stream)->frames_per_window_step() == 16 - overlap);
    REQUIRE((*stream)->push_audio(audio.data(), audio.size()).ok());
    REQUIRE((*stream)->finish().ok());
    for (const auto& take : frames) CHECK(take.size() == static_cast<std::size_t>(std::lround(3.3 * 20)) * 2);
    REQUIRE(prior.drawn.size() >= 4);
    CHECK(prior.given_shapes[0].empty());
    for (std::size_t w = 1; w < prior.drawn.size(); ++w) {
      // Window w is given (takes, 2 x blend_tokens): window w - 1's last positions of each stream, which it keeps.
      REQUIRE(prior.given_shapes[w] == std::vector<std::int64_t>{takes, 2 * blend_tokens});
      for (int k = 0; k < takes; ++k)
        for (int stream_index = 0; stream_index < 2; ++stream_index)
          for (int m = 0; m < blend_tokens; ++m) {
            const std::int32_t carried = prior.given[w][static_cast<std::size_t>(k * 2 * blend_tokens + stream_index * blend_tokens + m)];
            CHECK(carried == prior.drawn[w - 1][static_cast<std::size_t>(k * 8 + stream_index * 4 + 4 - blend_tokens + m)]);
            CHECK(carried == prior.drawn[w][static_cast<std::size_t>(k * 8 + stream_index * 4 + m)]);
          }
    }
    // The carried tokens decode alike in both windows, so the cross-faded frames show exactly them, and
    // every frame shows its window's tokens: frame f of window w (starting at w hop) shows position (f - w hop) / 4.
    const int hop = 16 - overlap;
    for (int k = 0; k < takes; ++k)
      for (std::size_t f = 0; f < frames[static_cast<std::size_t>(k)].size() / 2; ++f) {
        const std::size_t w = std::min(f / static_cast<std::size_t>(hop), prior.drawn.size() - 1);
        const std::size_t in_window = f - w * static_cast<std::size_t>(hop);
        if (in_window >= 16) continue;
        for (int stream_index = 0; stream_index < 2; ++stream_index)
          CHECK(frames[static_cast<std::size_t>(k)][f * 2 + static_cast<std::size_t>(stream_index)] ==
                doctest::Approx(prior.drawn[w][static_cast<std::size_t>(k * 8 + stream_index * 4) + in_window / 4]));
      }
  }
  // Paper stitching needs no given tokens.
  GenerateOptions paper;
  paper.stitch = StitchMode::Paper;
  paper.paper_overlap = 4;
  prior.given_shapes.clear();
  int emitted = 0;
  Expected<std::unique_ptr<GestureStream>> stream =
      GestureStream::create(models, nullptr, paper, [&](int, int, const float*, int n) -> Status { emitted += n; return {}; });
  REQUIRE(stream.ok());
  REQUIRE((*stream)->push_audio(audio.data(), audio.size()).ok());
  REQUIRE((*stream)->finish().ok());
  CHECK(emitted == std::lround(3.3 * 20));
  for (const auto& shape : prior.given_shapes) CHECK(shape.empty());

  // Blend tokens are counted per stream: at most half a stream's 4 positions.
  GenerateOptions too_many;
  too_many.blend_tokens = 3;
  const Status refused = check_gesture_models(models, too_many);
  REQUIRE(!refused.ok());
  CHECK(refused.error().message.find("[1, 2]") != std::string::npos);
  // A prior of other streams (the same tokens and largest codebook) does not fit the codec; the error names both.
  PriorShape single = two_streams();
  single.streams = single_stream(8, 8);
  const std::unique_ptr<Prior> one_stream = make_prior(single);
  PriorFile single_file = prior_file;
  single_file.shape = single;
  const Status mismatch = check_gesture_models({&model, &codec, &single_file, one_stream.get()}, GenerateOptions{});
  REQUIRE(!mismatch.ok());
  CHECK(mismatch.error().message.find(describe_streams(single.streams)) != std::string::npos);
  CHECK(mismatch.error().message.find(describe_streams(codec.streams())) != std::string::npos);
}
