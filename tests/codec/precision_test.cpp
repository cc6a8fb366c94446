// Mixed precision (bf16) of the built-in torch codecs against float32, on the real Trinity-skeleton
// windows: the same tokens almost everywhere, decoded motion within a stated tolerance, training that
// reaches float32's validation loss; and the refusal on a processor without bfloat16 instructions
// (BVHTOK_CPU_BF16=0 makes this one answer as such a processor would).
#include <torch/torch.h>
#undef CHECK

#include <doctest/doctest.h>

#include <cmath>
#include <cstdlib>

#include "bvhtok/base/cpu_features.hpp"
#include "bvhtok/codec/codec_config.hpp"
#include "codec_test_support.hpp"

using namespace bvhtok;
using namespace bvhtok::test;

namespace {

// Pretends, while it lives, that the processor has no bfloat16 instructions.
struct WithoutBf16 {
  WithoutBf16() { ::setenv("BVHTOK_CPU_BF16", "0", 1); }
  ~WithoutBf16() { ::unsetenv("BVHTOK_CPU_BF16"); }
};

Tensor encoded(const Codec& codec, const DatasetWindows& w) {
  Expected<Tensor> tokens = codec.encode(view_of(w.validation, w.validation_count, w.frames, w.features));
  REQUIRE_MESSAGE(tokens.ok(), (tokens.ok() ? "" : tokens.error().to_string()));
  return std::move(tokens).value();
}

Tensor decoded(const Codec& codec, const Tensor& tokens) {
  Expected<Tensor> motion = codec.decode(tokens.view());
  REQUIRE_MESSAGE(motion.ok(), (motion.ok() ? "" : motion.error().to_string()));
  return std::move(motion).value();
}

double rms(const std::vector<float>& a, const std::vector<float>* minus = nullptr) {
  double sum = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double d = a[i] - (minus ? (*minus)[i] : 0.f);
    sum += d * d;
  }
  return std::sqrt(sum / static_cast<double>(a.size()));
}

// A small vqvae trained in float32 on the real windows (shared by the cases below).
const Codec& trained_vqvae() {
  static const std::unique_ptr<Codec> codec = [] {
    std::unique_ptr<Codec> c = make("vqvae", kTinyConfig, trinity_windows());
    REQUIRE(c->train(training_data(trinity_windows()), steps(200), {}).ok());
    return c;
  }();
  return *codec;
}

std::unique_ptr<Codec> copy_in(const Codec& codec, Precision precision) {
  std::unique_ptr<Codec> c = make(codec.name(), codec.config_yaml(), trinity_windows());
  std::istringstream state(saved(codec));
  REQUIRE(c->load(state).ok());
  REQUIRE(c->set_precision(precision).ok());
  return c;
}

}  // namespace

TEST_CASE("the precision config key: fp32 by default, bf16 read and written back, anything else refused with its line") {
  const DatasetWindows& w = trinity_windows();
  Expected<codec::CodecConfig> plain = codec::parse_codec_config("", "vq", w.frames, w.features);
  REQUIRE(plain.ok());
  CHECK(plain->precision == Precision::Float32);
  CHECK(codec::codec_config_yaml(*plain).find("precision: fp32\n") != std::string::npos);
  Expected<codec::CodecConfig> bf16 = codec::parse_codec_config("precision: bf16\n", "vq", w.frames, w.features);
  REQUIRE(bf16.ok());
  CHECK(bf16->precision == Precision::BFloat16);
  Expected<codec::CodecConfig> again = codec::parse_codec_config(codec::codec_config_yaml(*bf16), "vq", w.frames, w.features);
  REQUIRE(again.ok());
  CHECK(again->precision == Precision::BFloat16);
  Expected<codec::CodecConfig> bad = codec::parse_codec_config("network: {width: 48}\nprecision: fp16\n", "vq", w.frames, w.features);
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().message.find("'fp16' is not one of fp32, bf16") != std::string::npos);
  CHECK(bad.error().line == 2);
}

TEST_CASE("without bfloat16 instructions: bf16 training, encoding and decoding are refused with a message, fp32 still runs") {
  const Codec& trained = trained_vqvae();
  const Tensor tokens = encoded(trained, trinity_windows());
  WithoutBf16 pretend;
  CHECK_FALSE(cpu_has_bf16());
  std::unique_ptr<Codec> bf16 = copy_in(trained, Precision::BFloat16);  // setting it is allowed; running it is not
  CHECK(bf16->config_yaml().find("precision: bf16") != std::string::npos);
  Expected<Tensor> refused = bf16->encode(view_of(trinity_windows().validation, 4, 64, trinity_windows().features));
  REQUIRE_FALSE(refused.ok());
  CHECK(refused.error().message.find("encode: precision bf16 needs a processor with bfloat16 instructions (AVX512_BF16 or AMX-BF16)") !=
                std::string::npos);
  CHECK(refused.error().message.find("use --precision fp32") != std::string::npos);
  CHECK_FALSE(bf16->decode(tokens.view()).ok());
  const Status training = bf16->train(training_data(trinity_windows()), steps(210), {});
  REQUIRE_FALSE(training.ok());
  CHECK(training.error().message.find("codec train: precision bf16 needs") != std::string::npos);
  CHECK(bf16->trained_steps() == 0);  // refused before any step (the copy holds the weights, no training state)
  REQUIRE(bf16->set_precision(Precision::Float32).ok());
  CHECK(encoded(*bf16, trinity_windows()).i32 == tokens.i32);
}

TEST_CASE("bf16 encoding and decoding of real clips agree with float32 within the stated tolerance") {
  if (!cpu_has_bf16()) {  // such a processor refuses bf16 (the case above); here it must say so too
    CHECK_FALSE(copy_in(trained_vqvae(), Precision::BFloat16)->encode(view_of(trinity_windows().validation, 1, 64, trinity_windows().features)).ok());
    return;
  }
  const DatasetWindows& w = trinity_windows();
  for (const std::string name : {"vqvae", "rvq", "fsq"}) {
    CAPTURE(name);
    std::unique_ptr<Codec> trained;
    if (name == "vqvae") {
      trained = copy_in(trained_vqvae(), Precision::Float32);
    } else {
      trained = make(name, std::string(kTinyConfig) + "residual: {layers: 3}\n", w);
      REQUIRE(trained->train(training_data(w), steps(120), {}).ok());
    }
    std::unique_ptr<Codec> bf16 = copy_in(*trained, Precision::BFloat16);
    const Tensor tokens = encoded(*trained, w), tokens_bf16 = encoded(*bf16, w);
    std::size_t same = 0;
    for (std::size_t i = 0; i < tokens.i32.size(); ++i) same += tokens.i32[i] == tokens_bf16.i32[i];
    const double agreement = static_cast<double>(same) / static_cast<double>(tokens.i32.size());
    const Tensor motion = decoded(*trained, tokens), motion_bf16 = decoded(*bf16, tokens);
    const double relative = rms(motion_bf16.f32, &motion.f32) / rms(motion.f32);
    MESSAGE("tokens equal: " << agreement << ", decoded relative RMS difference: " << relative);
    // The stated tolerance (data-spec/codec-config.md): at least 95 % of the tokens the same (bfloat16
    // moves latents near a boundary between codes to the neighbour), and the decoded features of the
    // same tokens within 1 % RMS of float32's (measured: 99-100 % and 0.24-0.27 %).
    CHECK(agreement >= 0.95);
    CHECK(relative <= 0.01);
    CHECK(relative > 0);  // it did compute in bfloat16
  }
}

TEST_CASE("training in bf16 reaches float32's validation loss within 5 %, with float32 weights") {
  if (!cpu_has_bf16()) {
    std::unique_ptr<Codec> c = make("vqvae", std::string(kTinyConfig) + "precision: bf16\n", trinity_windows());
    CHECK_FALSE(c->train(training_data(trinity_windows()), steps(10), {}).ok());
    return;
  }
  // One run's loss after 300 steps moves by up to 10 % with the seed (the codebook resets differ),
  // in either precision: the means over six seeds are compared (measured: fp32 0.385, bf16 0.394,
  // +2.3 %; single runs 0.358-0.414 and 0.378-0.431).
  const DatasetWindows& w = trinity_windows();
  double mean[2] = {0, 0};
  for (int bf16 = 0; bf16 < 2; ++bf16)
    for (unsigned seed = 1; seed <= 6; ++seed) {
      std::unique_ptr<Codec> c = make("vqvae", std::string(kTinyConfig) + (bf16 ? "precision: bf16\n" : ""), w);
      double validation = -1;
      REQUIRE(c->train(training_data(w), steps(300, seed), [&](const CodecTrainProgress& p) {
                         if (p.validation_reconstruction >= 0) validation = p.validation_reconstruction;
                       }).ok());
      MESSAGE((bf16 ? "bf16" : "fp32") << " seed " << seed << ": validation loss " << validation);
      REQUIRE(validation > 0);
      mean[bf16] += validation / 6;
      // Float32 weights and codebook: the state is as large as an untrained float32 codec's (bfloat16 would halve it).
      if (seed == 1) CHECK(saved(*c).size() == saved(*make("vqvae", kTinyConfig, w)).size());
    }
  MESSAGE("mean validation loss fp32 " << mean[0] << ", bf16 " << mean[1]);
  CHECK(std::abs(mean[1] - mean[0]) <= 0.05 * mean[0]);
}

TEST_CASE("bf16 training rounds to nearest by default; stochastic_rounding: true rounds the encoder stochastically, repeatably") {
  if (!cpu_has_bf16()) return;  // bf16 training is refused there (the case above)
  const DatasetWindows& w = trinity_windows();
  auto trained = [&](const std::string& extra, unsigned seed) {
    std::unique_ptr<Codec> c = make("vqvae", std::string(kTinyConfig) + "precision: bf16\n" + extra, w);
    REQUIRE(c->train(training_data(w), steps(20, seed), {}).ok());
    return saved(*c);
  };
  const std::string on = "training: {stochastic_rounding: true}\n";
  const std::string stochastic = trained(on, 3), again = trained(on, 3), other_seed = trained(on, 4);
  const std::string nearest = trained("", 3), nearest_again = trained("training: {stochastic_rounding: false}\n", 3);
  CHECK(stochastic == again);         // the rounding's noise comes from the run's seed
  CHECK(nearest == nearest_again);
  CHECK(stochastic != nearest);       // the switch changes the arithmetic
  CHECK(stochastic != other_seed);
  CHECK(stochastic.size() == nearest.size());
}
