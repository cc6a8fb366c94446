// The built-in torch codecs (vqvae, fsq): config, the shared interface tests, reproducibility,
// resume, overfitting real Trinity-skeleton clips, and codebook collapse.
// libtorch defines a CHECK macro of its own: include it first and let doctest define CHECK last.
#include <torch/torch.h>
#undef CHECK

#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <set>
#include <sstream>

#include "bvhtok/codec/codec_config.hpp"
#include "codec_test_support.hpp"
#include "channels_last_pass.hpp"  // codec/src: the training pass is tested directly
#include "networks.hpp"  // codec/src: the decoder is tested directly
#include "vqvae.hpp"     // codec/src: the model read top-down
#include "bvhtok/codec/codecs.hpp"
#include "bvhtok/motion/clip_windows.hpp"
#include "bvhtok/pipeline/codec_eval.hpp"
#include "test_support.hpp"

using namespace bvhtok;
using namespace bvhtok::test;


TEST_CASE("the codec config has the paper's numbers as defaults, per preset") {
  Expected<codec::CodecConfig> upper = codec::parse_codec_config("", "vq", 64, 18 * 6);
  REQUIRE(upper.ok());
  CHECK(upper->vq.codebook_size == 128);
  CHECK(upper->network.code_dim == 128);
  CHECK(upper->vq.ema_decay == 0.99);
  CHECK(upper->tokens_per_window(64) == 16);
  Expected<codec::CodecConfig> full = codec::parse_codec_config("", "vq", 64, 24 * 6);
  REQUIRE(full.ok());
  CHECK(full->codebook_size() == 1024);
  Expected<codec::CodecConfig> fsq = codec::parse_codec_config("", "fsq", 64, 24 * 6);
  REQUIRE(fsq.ok());
  CHECK(fsq->codebook_size() == 1000);  // [8, 5, 5, 5]
  CHECK(codec::parse_codec_config("", "fsq", 64, 15 * 6)->codebook_size() == 125);
}

TEST_CASE("the codec config reads YAML overrides, writes itself back, and names bad keys and values") {
  Expected<codec::CodecConfig> c = codec::parse_codec_config(
      "network:\n  width: 64\nvq:\n  codebook_size: 256\n  dead_fraction: 0.2\ntraining: {learning_rate: 0.001}\n", "vq", 64, 90);
  REQUIRE(c.ok());
  CHECK(c->network.width == 64);
  CHECK(c->vq.codebook_size == 256);
  CHECK(c->vq.dead_fraction == 0.2);
  CHECK(c->training.learning_rate == 0.001);
  CHECK(c->training.batch_size == 32);
  CHECK_FALSE(c->training.stochastic_rounding);  // the default: bf16 rounds to nearest
  Expected<codec::CodecConfig> stochastic = codec::parse_codec_config("training: {stochastic_rounding: true}\n", "vq", 64, 90);
  REQUIRE(stochastic.ok());
  CHECK(stochastic->training.stochastic_rounding);
  CHECK(codec::codec_config_yaml(*stochastic).find("stochastic_rounding: true\n") != std::string::npos);
  CHECK_FALSE(codec::parse_codec_config("training: {stochastic_rounding: sometimes}\n", "vq", 64, 90).ok());
  const std::string yaml = codec::codec_config_yaml(*c);
  CHECK(yaml.find("learning_rate: 0.001\n") != std::string::npos);
  Expected<codec::CodecConfig> back = codec::parse_codec_config(yaml, "vq", 64, 90);
  REQUIRE(back.ok());
  CHECK(codec::codec_config_yaml(*back) == yaml);

  Expected<codec::CodecConfig> unknown = codec::parse_codec_config("network:\n  widht: 3\n", "vq", 64, 90);
  REQUIRE(!unknown.ok());
  CHECK(unknown.error().line == 2);
  CHECK(unknown.error().message.find("network.widht") != std::string::npos);
  CHECK(!codec::parse_codec_config("vq: {codebook_size: 1}\n", "vq", 64, 90).ok());
  CHECK(!codec::parse_codec_config("network: {width: many}\n", "vq", 64, 90).ok());
  CHECK(!codec::parse_codec_config("network: {downsample_steps: 3}\n", "vq", 20, 90).ok());  // 20 frames / 8
  CHECK(!codec::parse_codec_config("quantizer: fsq\n", "vq", 64, 90).ok());
  CHECK(!codec::parse_codec_config("[1, 2", "vq", 64, 90).ok());
  CHECK(!codec::create_codec("vqvaex", "", 64, 90).ok());
}

TEST_CASE("vqvae and fsq pass the same interface tests") {
  const DatasetWindows& w = trinity_windows();
  REQUIRE(w.train_count > 40);
  REQUIRE(w.validation_count > 10);
  for (const std::string name : {"vqvae", "fsq"}) {
    CAPTURE(name);
    std::unique_ptr<Codec> codec = make(name, kTinyConfig, w);
    CHECK(codec->name() == name);
    CHECK(codec->window_frames() == 64);
    CHECK(codec->feature_size() == 15 * 6);
    CHECK(codec->tokens_per_window() == 16);
    CHECK(codec->codebook_size() == 32);
    std::vector<CodecTrainProgress> seen;
    REQUIRE(codec->train(training_data(w), steps(30), [&](const CodecTrainProgress& p) { seen.push_back(p); }).ok());
    REQUIRE(seen.size() == 30);
    CHECK(seen.back().step == 30);
    CHECK(seen.back().validation_reconstruction > 0);  // measured at the last step
    CHECK(seen.back().codes_used >= 2);
    CHECK(codec->trained_steps() == 30);

    const TensorView windows = view_of(w.validation, w.validation_count, w.frames, w.features);
    Expected<Tensor> tokens = codec->encode(windows);
    REQUIRE(tokens.ok());
    CHECK(tokens->shape == std::vector<std::int64_t>{static_cast<std::int64_t>(w.validation_count), 16});
    for (std::int32_t t : tokens->i32) REQUIRE((t >= 0 && t < 32));
    Expected<Tensor> decoded = codec->decode(tokens->view());
    REQUIRE(decoded.ok());
    CHECK(decoded->shape == std::vector<std::int64_t>{static_cast<std::int64_t>(w.validation_count), 64, 90});

    // save -> load gives bit-identical outputs
    std::unique_ptr<Codec> copy = make(name, codec->config_yaml(), w);
    std::istringstream state(saved(*codec));
    REQUIRE(copy->load(state).ok());
    Expected<Tensor> tokens2 = copy->encode(windows);
    Expected<Tensor> decoded2 = copy->decode(tokens->view());
    REQUIRE((tokens2.ok() && decoded2.ok()));
    CHECK(tokens2->i32 == tokens->i32);
    CHECK(std::memcmp(decoded2->f32.data(), decoded->f32.data(), decoded->f32.size() * sizeof(float)) == 0);

    // bad input is refused, never a crash
    Tensor bad = tokens.value();
    bad.i32[3] = 32;
    CHECK(!codec->decode(bad.view()).ok());
    CHECK(!codec->encode(view_of(w.validation, w.validation_count, 64, 89)).ok());
    std::istringstream garbage("not a torch archive");
    CHECK(!copy->load(garbage).ok());
    std::unique_ptr<Codec> other_shape = make(name, "network: {width: 40}\n", w);
    std::istringstream mismatched(saved(*codec));
    CHECK(!other_shape->load(mismatched).ok());
  }
}

TEST_CASE("training is bit-reproducible with a seed on one thread, and the seed matters") {
  const DatasetWindows& w = trinity_windows();
  for (const std::string name : {"vqvae", "fsq"}) {
    CAPTURE(name);
    std::unique_ptr<Codec> a = make(name, kTinyConfig, w), b = make(name, kTinyConfig, w), c = make(name, kTinyConfig, w);
    REQUIRE(a->train(training_data(w), steps(12, 7), {}).ok());
    REQUIRE(b->train(training_data(w), steps(12, 7), {}).ok());
    REQUIRE(c->train(training_data(w), steps(12, 8), {}).ok());
    CHECK(saved(*a) == saved(*b));
    CHECK(saved(*a) != saved(*c));
  }
}

TEST_CASE("a run resumed from a checkpoint ends bit-identical to an uninterrupted run") {
  const DatasetWindows& w = trinity_windows();
  for (const std::string name : {"vqvae", "fsq"}) {
    CAPTURE(name);
    std::unique_ptr<Codec> straight = make(name, kTinyConfig, w);
    REQUIRE(straight->train(training_data(w), steps(20, 3), {}).ok());

    std::unique_ptr<Codec> first = make(name, kTinyConfig, w);
    std::string state, training;
    TrainOptions options = steps(20, 3);
    options.checkpoint_every = 10;
    options.checkpoint = [&](long step) -> Status {
      CHECK(step == 10);
      state = saved(*first);
      std::ostringstream out;
      if (Status s = first->save_training_state(out); !s) return s;
      training = out.str();
      return general_error("stop here");  // a checkpoint error stops the run
    };
    const Status stopped = first->train(training_data(w), options, {});
    REQUIRE(!stopped.ok());
    CHECK(stopped.error().message.find("stop here") != std::string::npos);

    std::unique_ptr<Codec> resumed = make(name, kTinyConfig, w);
    std::istringstream state_in(state), training_in(training);
    REQUIRE(resumed->load(state_in).ok());
    REQUIRE(resumed->load_training_state(training_in).ok());
    CHECK(resumed->trained_steps() == 10);
    REQUIRE(resumed->train(training_data(w), steps(20, 99), {}).ok());  // the seed of a resumed run is the checkpoint's
    CHECK(resumed->trained_steps() == 20);
    CHECK(saved(*resumed) == saved(*straight));
    std::istringstream garbage("nonsense");
    CHECK(!resumed->load_training_state(garbage).ok());
  }
}

TEST_CASE("vqvae overfits the real Trinity clips to a low error, and re-tokenizing its output mostly agrees") {
  const DatasetWindows& w = trinity_windows();
  std::unique_ptr<Codec> codec = make("vqvae", std::string(kTinyConfig) + "training: {learning_rate: 0.003, batch_size: 16}\n", w);
  double first_loss = -1, last_loss = -1;
  REQUIRE(codec->train(training_data(w), steps(600), [&](const CodecTrainProgress& p) {
                 if (first_loss < 0) first_loss = p.reconstruction;
                 last_loss = p.reconstruction;
               }).ok());
  CHECK(last_loss < 0.5 * first_loss);
  Expected<CodecEvaluation> e = evaluate_codec_on_windows(model_for(w, *codec), *codec, w.train);
  REQUIRE(e.ok());
  MESSAGE("training windows after 600 steps: " << e->mean_angle_degrees << " deg, " << e->mean_position_cm
                                               << " cm, codes used " << e->codes_used << ", perplexity " << e->perplexity);
  CHECK(e->mean_angle_degrees < 5.5);  // measured 4.3 with 32 codes
  CHECK(e->codes_used >= 16);

  const TensorView windows = view_of(w.train, w.train_count, w.frames, w.features);
  Expected<Tensor> tokens = codec->encode(windows);
  REQUIRE(tokens.ok());
  Expected<Tensor> decoded = codec->decode(tokens->view());
  REQUIRE(decoded.ok());
  Expected<Tensor> again = codec->encode(view_of(decoded->f32, w.train_count, w.frames, w.features));
  REQUIRE(again.ok());
  std::size_t same = 0;
  for (std::size_t i = 0; i < tokens->i32.size(); ++i) same += tokens->i32[i] == again->i32[i];
  MESSAGE("tokenize -> decode -> tokenize: " << same << " of " << tokens->i32.size() << " indices the same");
  CHECK(same > tokens->i32.size() * 7 / 10);
}

TEST_CASE("EMA updates and dead-code reset keep perplexity up on data built to collapse a plain VQ") {
  DatasetWindows w = collapse_prone_windows();
  const std::string common = "network: {width: 48, code_dim: 32}\ntraining: {batch_size: 16, learning_rate: 0.002}\n";
  std::unique_ptr<Codec> plain = make("vqvae", common + "vq: {codebook_size: 32, init: random, reset_dead_codes: false, ema_decay: 0.9}\n", w);
  std::unique_ptr<Codec> ours = make("vqvae", common + "vq: {codebook_size: 32, ema_decay: 0.9}\n", w);
  int resets = 0;
  REQUIRE(plain->train(training_data(w), steps(150), {}).ok());
  REQUIRE(ours->train(training_data(w), steps(150), [&](const CodecTrainProgress& p) { resets += p.resets; }).ok());
  const TensorView all = view_of(w.train, w.train_count, 64, 90);
  const double plain_perplexity = perplexity(*plain->encode(all), 32), our_perplexity = perplexity(*ours->encode(all), 32);
  MESSAGE("perplexity over the data: plain VQ " << plain_perplexity << ", EMA + reset " << our_perplexity << " (" << resets
                                                << " resets)");
  CHECK(plain_perplexity < 4.0);
  CHECK(our_perplexity > 12.0);
  CHECK(resets > 0);
}

TEST_CASE("the channels-last training pass gives layers->forward's values and gradients") {
  torch::manual_seed(5);
  codec::NetworkConfig config;
  config.width = 32;
  config.code_dim = 16;
  codec::Encoder encoder(config, 90);
  codec::Decoder decoder(config, 90);
  const torch::Tensor x = torch::randn({4, 90, 64});
  // The loss of both passes, and every parameter's gradient after each.
  auto run = [&](bool channels_last) {
    encoder->zero_grad();
    decoder->zero_grad();
    const torch::Tensor z = channels_last ? encoder->forward(x) : encoder->layers->forward(x);
    const torch::Tensor y = channels_last ? decoder->forward(z) : decoder->layers->forward(z);
    REQUIRE(z.sizes() == torch::IntArrayRef({4, 16, 16}));
    REQUIRE(y.sizes() == x.sizes());
    if (channels_last) CHECK(z.stride(1) == 1);  // the channels innermost
    const torch::Tensor loss = (y - x).abs().mean() + z.pow(2).mean();
    loss.backward();
    std::vector<torch::Tensor> grads;
    for (const auto& p : encoder->parameters()) grads.push_back(p.grad().clone());
    for (const auto& p : decoder->parameters()) grads.push_back(p.grad().clone());
    return std::make_pair(loss.item<double>(), grads);
  };
  const auto [plain_loss, plain_grads] = run(false);
  const auto [fast_loss, fast_grads] = run(true);
  CHECK(fast_loss == doctest::Approx(plain_loss).epsilon(1e-5));
  REQUIRE(fast_grads.size() == plain_grads.size());
  for (std::size_t i = 0; i < plain_grads.size(); ++i) {
    const double scale = plain_grads[i].abs().max().item<double>();
    CHECK(scale > 0);
    CHECK((fast_grads[i] - plain_grads[i]).abs().max().item<double>() <= 1e-4 * scale + 1e-7);
  }
  // The networks store convolution weights channels-last, as conv_along_length reads them: neither pass
  // copies them, and the weight gradients (products in that layout) arrive in it.
  int weights = 0;
  for (const torch::nn::Module* m : {static_cast<torch::nn::Module*>(encoder.get()), static_cast<torch::nn::Module*>(decoder.get())})
    for (const auto& named : m->named_parameters()) {
      if (named.value().dim() != 3) continue;  // biases
      CAPTURE(named.key());
      ++weights;
      CHECK(named.value().unsqueeze(2).is_contiguous(at::MemoryFormat::ChannelsLast));
      CHECK(named.value().grad().unsqueeze(2).is_contiguous(at::MemoryFormat::ChannelsLast));
      if (named.value().size(2) > 1) CHECK_FALSE(named.value().is_contiguous());  // really not the default layout
    }
  // Encoder: first, 2 steps of (downsampling + 3 blocks of 2), last; the decoder the same and one more before its last.
  CHECK(weights == (1 + 2 * (1 + 3 * 2) + 1) + (1 + 2 * (3 * 2 + 1) + 2));
  // Weights in the contiguous layout (as in model files written before they were stored channels-last)
  // train the same: the same loss and gradients, which arrive in their layout.
  {
    torch::NoGradGuard no_grad;
    for (torch::nn::Module* m : {static_cast<torch::nn::Module*>(encoder.get()), static_cast<torch::nn::Module*>(decoder.get())})
      for (torch::Tensor& p : m->parameters()) {
        p.set_data(p.contiguous());
        p.mutable_grad() = torch::Tensor();  // zero_grad() would keep the old gradients' layout
      }
  }
  const auto [contiguous_loss, contiguous_grads] = run(true);
  CHECK(contiguous_loss == doctest::Approx(fast_loss).epsilon(1e-6));
  for (std::size_t i = 0; i < fast_grads.size(); ++i)
    CHECK((contiguous_grads[i] - fast_grads[i]).abs().max().item<double>() <= 1e-5 * fast_grads[i].abs().max().item<double>());
  for (const auto& p : encoder->parameters()) CHECK(p.grad().is_contiguous());
  // A layer the pass does not know: the plain pass, the same result.
  torch::nn::Sequential with_tanh(torch::nn::Conv1d(torch::nn::Conv1dOptions(90, 8, 3).padding(1)), torch::nn::Tanh());
  const torch::Tensor expected = with_tanh->forward(x);
  CHECK(torch::equal(codec::forward_channels_last(with_tanh, x), expected));
}

TEST_CASE("the decoder's compiled pass and its polyphase upsampling give the plain upsample-then-convolve result") {
  torch::manual_seed(3);
  codec::NetworkConfig config;
  config.width = 24;
  config.code_dim = 8;
  codec::Decoder decoder(config, 90);
  decoder->eval();
  const torch::Tensor z = torch::randn({5, 8, 16});
  const torch::Tensor polyphase = decoder->infer(z);  // eval mode with gradients: the polyphase pass
  CHECK(polyphase.requires_grad());
  torch::NoGradGuard no_grad;
  const torch::Tensor compiled = decoder->infer(z), plain = decoder->forward(z);
  REQUIRE(decoder->program());
  for (const torch::Tensor& fast : {polyphase, compiled}) {
    REQUIRE(fast.sizes() == plain.sizes());
    CHECK(fast.sizes()[2] == 64);
    CHECK((fast - plain).abs().max().item<double>() < 1e-5);
  }
  CHECK(plain.abs().max().item<double>() > 1e-3);  // not trivially zero
}

TEST_CASE("the encoder's compiled inference pass gives the plain pass's result, also after the weights change") {
  torch::manual_seed(4);
  codec::NetworkConfig config;
  config.width = 32;
  config.code_dim = 8;
  codec::Encoder encoder(config, 90);
  encoder->eval();
  const torch::Tensor x = torch::randn({5, 90, 64});
  auto compare = [&] {
    torch::InferenceMode inference;
    const torch::Tensor fast = encoder->infer(x), plain = encoder->forward(x);
    REQUIRE(fast.sizes() == plain.sizes());
    CHECK(fast.sizes()[2] == 16);
    CHECK((fast - plain).abs().max().item<double>() < 1e-4);
    CHECK(plain.abs().max().item<double>() > 1e-3);
    REQUIRE(encoder->program());
    CHECK(encoder->program()->winograd_convolutions() > 0);
  };
  compare();
  {
    torch::NoGradGuard no_grad;
    for (auto& p : encoder->parameters()) p.mul_(1.5);  // the compiled program must follow
  }
  compare();
  // Training and gradient passes take the plain path (the compiled one has no backward).
  encoder->train();
  const torch::Tensor y = encoder->infer(x.clone().requires_grad_(true));
  CHECK(y.requires_grad());
}

TEST_CASE("register_codecs registers vqvae, fsq, rvq and parts by name, register_embedders fgd-conv") {
  struct Collect : PluginRegistrar {
    std::vector<std::string> names;
    void add_codec(CodecEntry entry) override { names.push_back("codec " + entry.name); }
    void add_prior(PriorEntry entry) override { names.push_back("prior " + entry.name); }
    void add_embedder(EmbedderEntry entry) override { names.push_back("embedder " + entry.name); }
  } collect;
  codec::register_codecs(collect);
  codec::register_embedders(collect);
  CHECK(collect.names == std::vector<std::string>{"codec vqvae", "codec fsq", "codec rvq", "codec parts", "embedder fgd-conv"});
}

TEST_CASE("VqVae::forward: encoder -> quantize -> decoder with the paper's shapes and its losses") {
  torch::manual_seed(5);
  Expected<codec::CodecConfig> config = codec::parse_codec_config("network:\n  width: 32\n  code_dim: 8\n", "vq", 64, 90);
  REQUIRE(config.ok());
  codec::VqVae net(*config, 90);
  net->train();
  const torch::Tensor x = torch::randn({6, 90, 64});  // (N, P, T)
  std::mt19937_64 rng(1);
  const codec::VqVaeOutput out =
      net->forward(x, {12, 2.0}, rng, [](const torch::Tensor&) { return codec::BatchContext{}; }, std::nullopt);  // one process
  CHECK(out.reconstruction.sizes() == x.sizes());
  CHECK(out.indices.sizes() == torch::IntArrayRef({6, 16}));  // 64 frames -> 16 tokens
  // The reconstruction loss is normalised by the whole batch (12 windows, not this part's 6) and the variance.
  const double expected = (out.reconstruction - x).abs().sum().item<double>() / (12.0 * 64 * 90) / 2.0;
  CHECK(out.reconstruction_loss.item<double>() == doctest::Approx(expected).epsilon(1e-5));
  CHECK(out.loss.item<double>() >= out.reconstruction_loss.item<double>());
  CHECK(out.loss.requires_grad());
  // Inference: encode gives 16 indices a window, decode the decoder's features of their codes.
  net->eval();
  torch::InferenceMode inference;
  const torch::Tensor indices = net->encode(x);
  CHECK(indices.sizes() == torch::IntArrayRef({6, 16}));
  const torch::Tensor decoded = net->decode(indices);
  CHECK(decoded.sizes() == x.sizes());
  CHECK((decoded - net->decoder->forward(net->quantizer->dequantize(indices))).abs().max().item<double>() < 1e-4);
}
