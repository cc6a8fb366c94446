// The residual VQ codec `rvq`: its config, token streams, prefix decoding, the residual quantizer
// read top-down, quantizer dropout and every layer's codebook usage.
// libtorch defines a CHECK macro of its own: include it first and let doctest define CHECK last.
#include <torch/torch.h>
#undef CHECK

#include <doctest/doctest.h>

#include <cstring>

#include "bvhtok/codec/codec_config.hpp"
#include "bvhtok/pipeline/codec_eval.hpp"
#include "codec_test_support.hpp"
#include "quantizers.hpp"  // codec/src: the residual quantizer is tested directly

using namespace bvhtok;
using namespace bvhtok::test;

namespace {

const char* kTinyResidual =
    "network: {width: 48, code_dim: 32}\n"
    "vq: {codebook_size: 32}\n"
    "residual: {layers: 3}\n"
    "training: {batch_size: 16, learning_rate: 0.002, validate_every: 25}\n";

// Mean geodesic angle (degrees) of the windows decoded from their first `streams` streams.
double prefix_error(const Codec& codec, const DatasetWindows& w, const std::vector<float>& windows, int streams) {
  Expected<CodecEvaluation> e = evaluate_codec_on_windows(model_for(w, codec), codec, windows, streams);
  REQUIRE_MESSAGE(e.ok(), (e.ok() ? "" : e.error().to_string()));
  return e->mean_angle_degrees;
}

}  // namespace

TEST_CASE("rvq's config: MoMask's 6 layers of 512 codes and dropout 0.2 by default, written back, bad values named") {
  Expected<codec::CodecConfig> c = codec::parse_codec_config("", "rvq", 64, 15 * 6);
  REQUIRE(c.ok());
  CHECK(c->residual.layers == 6);
  CHECK(c->codebook_size() == 512);
  CHECK(c->residual.dropout_probability == 0.2);
  CHECK(c->streams() == 6);
  CHECK(c->tokens_per_window(64) == 96);
  const std::string yaml = codec::codec_config_yaml(*c);
  CHECK(yaml.find("residual:\n  layers: 6\n  dropout_probability: 0.2\n") != std::string::npos);
  CHECK(codec::codec_config_yaml(*codec::parse_codec_config(yaml, "rvq", 64, 90)) == yaml);
  CHECK(codec::codec_config_yaml(*codec::parse_codec_config("", "vq", 64, 90)).find("\nresidual:") == std::string::npos);
  Expected<codec::CodecConfig> bad = codec::parse_codec_config("residual:\n  layers: 0\n", "rvq", 64, 90);
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().message.find("residual.layers") != std::string::npos);
  CHECK_FALSE(codec::parse_codec_config("residual: {dropout_probability: 1.5}\n", "rvq", 64, 90).ok());
  CHECK_FALSE(codec::parse_codec_config("residual: {layer: 2}\n", "rvq", 64, 90).ok());
}

TEST_CASE("the residual quantizer: layer q quantizes what the layers before it left, and dequantize sums the codes") {
  torch::manual_seed(3);
  codec::VectorQuantizerConfig layer;
  layer.codebook_size = 16;
  codec::ResidualConfig residual;
  residual.layers = 3;
  residual.dropout_probability = 0;
  codec::ResidualQuantizerImpl rvq(residual, layer, 8);
  const torch::Tensor z = torch::randn({4, 8, 5});  // (N, d, L)
  std::mt19937_64 rng(1);
  const codec::Quantized q = rvq.quantize(z, true, rng, {});  // initialises each layer's codebook from its residual
  REQUIRE(q.indices.sizes() == torch::IntArrayRef({4, 3, 5}));
  CHECK(q.layers_used == 3);
  torch::NoGradGuard no_grad;
  const torch::Tensor codes = rvq.indices(z);
  CHECK(codes.sizes() == torch::IntArrayRef({4, 3, 5}));
  // Each prefix of layers is a better approximation of z than the one before.
  double previous = z.pow(2).sum().item<double>();
  for (std::int64_t layers = 1; layers <= 3; ++layers) {
    const double error = (rvq.dequantize(codes.slice(1, 0, layers)) - z).pow(2).sum().item<double>();
    CAPTURE(layers);
    CHECK(error < previous);
    previous = error;
  }
  CHECK((q.latents - rvq.dequantize(q.indices)).abs().max().item<double>() < 1e-5);  // the forward value is the codes' sum
}

TEST_CASE("quantizer dropout keeps only the first q layers of some batches, q drawn from 1..Q") {
  torch::manual_seed(4);
  codec::VectorQuantizerConfig layer;
  layer.codebook_size = 8;
  codec::ResidualConfig residual;
  residual.layers = 4;
  residual.dropout_probability = 0.5;
  codec::ResidualQuantizerImpl rvq(residual, layer, 6);
  std::mt19937_64 rng(2);
  std::vector<int> seen(5, 0);
  for (int step = 0; step < 200; ++step) {
    const codec::Quantized q = rvq.quantize(torch::randn({2, 6, 4}), true, rng, {});
    REQUIRE((q.layers_used >= 1 && q.layers_used <= 4));
    CHECK(q.indices.size(1) == q.layers_used);
    ++seen[static_cast<std::size_t>(q.layers_used)];
  }
  CHECK(seen[4] > 100);  // all layers: 50 % + 12.5 %
  for (int q = 1; q <= 3; ++q) CHECK(seen[static_cast<std::size_t>(q)] > 10);
  const codec::Quantized inference = rvq.quantize(torch::randn({2, 6, 4}), false, rng, {});
  CHECK(inference.layers_used == 4);  // no dropout outside training
}

TEST_CASE("rvq: one token stream per layer, any first layers decode, and every extra layer lowers the error") {
  const DatasetWindows& w = trinity_windows();
  std::unique_ptr<Codec> codec = make("rvq", kTinyResidual, w);
  CHECK(codec->tokens_per_window() == 48);
  CHECK(codec->codebook_size() == 32);
  CHECK(codec->decodes_stream_prefixes());
  const TokenStreams streams = codec->streams();
  REQUIRE(streams.size() == 3);
  CHECK(streams[0].name == "layer 1");
  CHECK(streams[2].tokens_per_window == 16);
  std::vector<CodecTrainProgress> seen;
  REQUIRE(codec->train(training_data(w), steps(300), [&](const CodecTrainProgress& p) { seen.push_back(p); }).ok());
  REQUIRE(seen.back().streams.size() == 3);
  for (const StreamUsage& u : seen.back().streams) CHECK(u.codes_used >= 4);

  const TensorView windows = view_of(w.train, w.train_count, w.frames, w.features);
  Expected<Tensor> tokens = codec->encode(windows);
  REQUIRE(tokens.ok());
  CHECK(tokens->shape == std::vector<std::int64_t>{static_cast<std::int64_t>(w.train_count), 48});
  REQUIRE(check_stream_tokens(streams, tokens->i32.data(), tokens->shape[0], 48).ok());
  for (int layers = 1; layers <= 3; ++layers) {
    Expected<Tensor> decoded = codec->decode(first_stream_columns(*tokens, 16 * layers).view());
    REQUIRE(decoded.ok());
    CHECK(decoded->shape == std::vector<std::int64_t>{static_cast<std::int64_t>(w.train_count), 64, 90});
  }
  CHECK_FALSE(codec->decode(first_stream_columns(*tokens, 20).view()).ok());  // not a whole number of layers
  Tensor bad = *tokens;
  bad.i32[40] = 32;  // layer 3's codebook has 32 codes
  const Expected<Tensor> refused = codec->decode(bad.view());
  REQUIRE_FALSE(refused.ok());
  CHECK(refused.error().message.find("layer 3") != std::string::npos);

  const double one = prefix_error(*codec, w, w.train, 1), two = prefix_error(*codec, w, w.train, 2),
               three = prefix_error(*codec, w, w.train, 3);
  MESSAGE("training windows, degrees, by layers decoded: 1: " << one << ", 2: " << two << ", 3: " << three);
  CHECK(two < one);
  CHECK(three < two);

  // save -> load: the same tokens and motion
  std::unique_ptr<Codec> copy = make("rvq", codec->config_yaml(), w);
  std::istringstream state(saved(*codec));
  REQUIRE(copy->load(state).ok());
  Expected<Tensor> again = copy->encode(windows);
  REQUIRE(again.ok());
  CHECK(again->i32 == tokens->i32);
}

TEST_CASE("rvq trains bit-reproducibly with a seed, and resumes bit-identically") {
  const DatasetWindows& w = trinity_windows();
  std::unique_ptr<Codec> a = make("rvq", kTinyResidual, w), b = make("rvq", kTinyResidual, w);
  REQUIRE(a->train(training_data(w), steps(12, 7), {}).ok());
  REQUIRE(b->train(training_data(w), steps(6, 7), {}).ok());
  std::ostringstream training;
  REQUIRE(b->save_training_state(training).ok());
  std::unique_ptr<Codec> resumed = make("rvq", kTinyResidual, w);
  std::istringstream state_in(saved(*b)), training_in(training.str());
  REQUIRE(resumed->load(state_in).ok());
  REQUIRE(resumed->load_training_state(training_in).ok());
  REQUIRE(resumed->train(training_data(w), steps(12, 7), {}).ok());
  CHECK(saved(*resumed) == saved(*a));
}

TEST_CASE("quantizer dropout is what lets the first layers decode alone") {
  // Small codebooks make the first layer alone a coarse code: without dropout the decoder only ever
  // sees the sum of all three layers; with it, also the first layer alone. What dropout buys is the
  // first layer's decoding close to all layers' (its error over theirs): the absolute errors of two
  // 300-step runs differ by round-off-sized luck (measured 7.06 against 7.27 degrees, and 7.18
  // against 6.90 after a change of convolution layout), the ratios by 1.11 against 1.28-1.31.
  const DatasetWindows& w = trinity_windows();
  const std::string common = "network: {width: 48, code_dim: 32}\nvq: {codebook_size: 8}\n"
                             "training: {batch_size: 16, learning_rate: 0.002}\n";
  std::unique_ptr<Codec> dropout = make("rvq", common + "residual: {layers: 3, dropout_probability: 0.5}\n", w);
  std::unique_ptr<Codec> none = make("rvq", common + "residual: {layers: 3, dropout_probability: 0}\n", w);
  REQUIRE(dropout->train(training_data(w), steps(300), {}).ok());
  REQUIRE(none->train(training_data(w), steps(300), {}).ok());
  const double with = prefix_error(*dropout, w, w.train, 1), with_all = prefix_error(*dropout, w, w.train, 3);
  const double without = prefix_error(*none, w, w.train, 1), without_all = prefix_error(*none, w, w.train, 3);
  MESSAGE("layer 1 alone, degrees: trained with dropout " << with << " (all layers " << with_all << "), without "
                                                           << without << " (all layers " << without_all << ")");
  CHECK(with / with_all < 0.95 * (without / without_all));
}

TEST_CASE("on data built to collapse a codebook, every residual layer keeps its codes in use") {
  DatasetWindows w = collapse_prone_windows();
  std::unique_ptr<Codec> codec = make("rvq", "network: {width: 48, code_dim: 32}\nvq: {codebook_size: 32, ema_decay: 0.9}\n"
                                             "residual: {layers: 3}\ntraining: {batch_size: 16, learning_rate: 0.002}\n", w);
  REQUIRE(codec->train(training_data(w), steps(150), {}).ok());
  Expected<Tensor> tokens = codec->encode(view_of(w.train, w.train_count, 64, 90));
  REQUIRE(tokens.ok());
  const std::vector<StreamCodeUsage> usage = stream_code_usage(codec->streams(), tokens->view());
  REQUIRE(usage.size() == 3);
  for (std::size_t q = 0; q < usage.size(); ++q) {
    CAPTURE(q);
    MESSAGE("layer " << q + 1 << ": " << usage[q].codes_used << " codes, perplexity " << usage[q].perplexity);
    CHECK(usage[q].perplexity > 8.0);
  }
}
