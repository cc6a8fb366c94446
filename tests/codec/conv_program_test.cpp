// The compiled inference pass of the codec's convolution stacks (conv_program.hpp, winograd.hpp)
// against libtorch running the same layers.
#include <torch/torch.h>
#undef CHECK  // libtorch's (glog's) CHECK: doctest's below

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "bvhtok/base/cpu_features.hpp"

#include "inference/bfloat16.hpp"
#include "inference/conv_program.hpp"
#include "networks.hpp"
#include "inference/winograd.hpp"

using namespace bvhtok;
using codec::ConvProgram;

namespace {
torch::nn::Conv1d conv(int in, int out, int kernel, int stride, int padding, int dilation) {
  return torch::nn::Conv1d(torch::nn::Conv1dOptions(in, out, kernel).stride(stride).padding(padding).dilation(dilation));
}

// max |a - b| / max |b|: the error relative to the output's scale.
double relative_error(const torch::Tensor& a, const torch::Tensor& b) {
  REQUIRE(a.sizes() == b.sizes());
  const double scale = b.abs().max().item<double>();
  REQUIRE(scale > 1e-3);  // not trivially zero
  return (a - b).abs().max().item<double>() / scale;
}

// Runs `layers` both ways on `x`; returns the program (for its counts).
std::unique_ptr<ConvProgram> check_same(torch::nn::Sequential& layers, const torch::Tensor& x) {
  torch::NoGradGuard no_grad;
  std::unique_ptr<ConvProgram> program = ConvProgram::compile(layers, static_cast<int>(x.size(1)));
  REQUIRE(program);
  const torch::Tensor expected = layers->forward(x), got = program->run(x);
  CHECK(relative_error(got, expected) < 2e-5);
  return program;
}
}  // namespace

TEST_CASE("tiling and the multiply-add counts that choose Winograd") {
  const codec::winograd::Tiling t = codec::winograd::tiling(32, 9);
  CHECK(t.tiles == 1);  // ceil(32 / 9) = 4 frames per phase: one tile
  CHECK(t.columns(5) == 5 * 9);
  CHECK(codec::winograd::winograd_products(t) == 54);
  CHECK(codec::winograd::direct_products(32, 9) == 32 + 2 * 23);
  CHECK(codec::winograd::tiling(16, 1).tiles == 4);
  CHECK(codec::winograd::tiling(7, 1).tiles == 2);
}

TEST_CASE("a kernel-3 convolution through Winograd F(4,3) gives libtorch's result at every dilation, length and width") {
  torch::manual_seed(11);
  for (int dilation : {1, 3, 9})
    for (std::int64_t length : {64, 32, 17, 7})
      for (auto [in, out] : {std::pair{20, 37}, std::pair{32, 16}}) {
        CAPTURE(dilation);
        CAPTURE(length);
        CAPTURE(in);
        torch::nn::Sequential layers(conv(in, out, 3, 1, dilation, dilation), torch::nn::ReLU());
        const auto program = check_same(layers, torch::randn({3, in, length}));
        const bool winograd = 10 * codec::winograd::winograd_products(codec::winograd::tiling(length, dilation)) <=
                              8 * codec::winograd::direct_products(length, dilation);
        CHECK(program->winograd_convolutions() == (winograd ? 1 : 0));
        CHECK(program->direct_convolutions() == (winograd ? 0 : 1));
      }
}

TEST_CASE("the frame-halving convolution (kernel 4, stride 2) through Winograd F(3,2) gives libtorch's result") {
  torch::manual_seed(15);
  for (std::int64_t length : {64, 32, 17, 8, 3, 2})
    for (auto [in, out] : {std::pair{20, 37}, std::pair{32, 16}}) {
      CAPTURE(length);
      CAPTURE(in);
      torch::nn::Sequential layers(conv(in, out, 4, 2, 1, 1), torch::nn::ReLU());
      const auto program = check_same(layers, torch::randn({3, in, length}));
      CHECK(program->winograd_convolutions() == 1);
    }
  // The residual sum after it: a halving convolution accumulated into by a residual block's mix.
  torch::nn::Sequential stage(conv(16, 32, 4, 2, 1, 1), codec::ResidualBlock(32, 3));
  check_same(stage, torch::randn({5, 16, 64}));
}

TEST_CASE("upsampling folded into the next convolution, strided and pointwise convolutions, residual sums") {
  torch::manual_seed(12);
  torch::nn::Sequential upsample_then_conv(
      torch::nn::Upsample(torch::nn::UpsampleOptions().scale_factor(std::vector<double>{2.0}).mode(torch::kNearest)),
      conv(24, 40, 3, 1, 1, 1));
  for (std::int64_t length : {16, 3, 1}) {  // at 1 and 3 frames the convolution runs directly on an upsampled copy
    CAPTURE(length);
    check_same(upsample_then_conv, torch::randn({4, 24, length}));
  }
  torch::nn::Sequential pointwise(conv(24, 32, 1, 1, 0, 1), torch::nn::ReLU(), conv(32, 16, 2, 2, 0, 1));
  const auto program = check_same(pointwise, torch::randn({4, 24, 64}));
  CHECK(program->direct_convolutions() == 2);
  torch::nn::Sequential residual(conv(24, 32, 3, 1, 1, 1), codec::ResidualBlock(32, 3), codec::ResidualBlock(32, 1));
  check_same(residual, torch::randn({4, 24, 32}));
}

TEST_CASE("the paper's encoder and decoder compiled: the same as their layers for batches across chunks") {
  torch::manual_seed(13);
  codec::NetworkConfig config;
  config.width = 64;
  config.code_dim = 32;
  codec::Encoder encoder(config, 108);
  codec::Decoder decoder(config, 108);
  encoder->eval();
  decoder->eval();
  const std::int64_t chunk = ConvProgram::compile(encoder->layers, 108)->chunk_windows(64);
  CHECK(chunk == 256);  // the largest activation, the input's 112 (padded) x 64 floats, is 28 KiB a window
  CHECK(ConvProgram::compile(decoder->layers, 32)->chunk_windows(16) == 256);
  config.width = 512;
  CHECK(ConvProgram::compile(codec::Encoder(config, 108)->layers, 108)->chunk_windows(64) == 64);  // 128 KiB a window
  for (std::int64_t n : {std::int64_t{1}, chunk + 1, 2 * chunk + 6}) {
    CAPTURE(n);
    const auto encoded = check_same(encoder->layers, torch::randn({n, 108, 64}));
    CHECK(encoded->winograd_convolutions() > 0);
    CHECK(encoded->direct_convolutions() > 0);
    const auto decoded = check_same(decoder->layers, torch::randn({n, 32, 16}));
    CHECK(decoded->winograd_convolutions() > 0);
  }
}

TEST_CASE("what the program cannot run is refused at compile time; too short a window is an error") {
  torch::nn::Sequential other(conv(8, 8, 3, 1, 1, 1), torch::nn::Tanh());
  CHECK_FALSE(ConvProgram::compile(other, 8));
  torch::nn::Sequential circular(torch::nn::Conv1d(torch::nn::Conv1dOptions(8, 8, 3).padding(1).padding_mode(torch::kCircular)));
  CHECK_FALSE(ConvProgram::compile(circular, 8));
  torch::nn::Sequential wrong_channels(conv(8, 8, 3, 1, 1, 1));
  CHECK_FALSE(ConvProgram::compile(wrong_channels, 9));
  torch::nn::Sequential trailing_upsample(
      torch::nn::Upsample(torch::nn::UpsampleOptions().scale_factor(std::vector<double>{2.0}).mode(torch::kNearest)));
  CHECK_FALSE(ConvProgram::compile(trailing_upsample, 8));
  torch::nn::Sequential valid(conv(8, 8, 5, 1, 0, 1));
  auto program = ConvProgram::compile(valid, 8);
  REQUIRE(program);
  CHECK_THROWS_WITH(program->run(torch::randn({1, 8, 3})), doctest::Contains("too short"));
  CHECK_THROWS(program->run(torch::randn({1, 7, 8})));
}

TEST_CASE("a compiled program notices changed weights") {
  torch::manual_seed(14);
  torch::nn::Sequential layers(conv(8, 16, 3, 1, 1, 1), codec::ResidualBlock(16, 1));
  auto program = ConvProgram::compile(layers, 8);
  REQUIRE(program);
  CHECK(program->current(layers));
  {
    torch::NoGradGuard no_grad;
    layers->parameters()[0].mul_(2);
  }
  CHECK_FALSE(program->current(layers));
  torch::nn::Sequential other(conv(8, 16, 3, 1, 1, 1), codec::ResidualBlock(16, 1));
  CHECK_FALSE(ConvProgram::compile(other, 8)->current(layers));
}

TEST_CASE("to_bfloat16 rounds as libtorch does (to nearest even, ties, infinities, NaN, any length), subnormals to zero") {
  torch::manual_seed(17);
  torch::Tensor x = torch::randn({100003}) * torch::pow(10.0, torch::randint(-40, 39, {100003}).to(torch::kFloat));
  float* v = x.data_ptr<float>();
  const float specials[] = {0.f, -0.f, 1.f + 1.f / 256, 1.f + 3.f / 256, 1.f + 1.f / 512, 1.f + 3.f / 512,  // exact ties
                            std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(),
                            std::numeric_limits<float>::denorm_min(), 3.3895e38f /* about the largest finite bfloat16 */};
  std::copy(std::begin(specials), std::end(specials), v + 40);  // inside the vector part
  std::copy(std::begin(specials), std::end(specials), v + x.numel() - 10);  // in the scalar tail
  std::vector<std::uint16_t> out(static_cast<std::size_t>(x.numel()));
  codec::to_bfloat16(v, x.numel(), out.data());
  // libtorch rounds subnormal floats; AVX512_BF16 (and so to_bfloat16 everywhere) makes them zero of their sign.
  const torch::Tensor expected = torch::where(x.abs() < std::numeric_limits<float>::min(), x * 0, x).to(torch::kBFloat16);
  CHECK((x.abs() < std::numeric_limits<float>::min()).logical_and(x != 0).sum().item<std::int64_t>() > 100);
  const auto* reference = static_cast<const std::uint16_t*>(expected.data_ptr());
  std::size_t differ = 0, first = 0;
  for (std::size_t i = 0; i < out.size(); ++i)
    if (out[i] != reference[i] && differ++ == 0) first = i;
  CAPTURE(first);
  CAPTURE(v[first]);
  CAPTURE(out[first]);
  CAPTURE(reference[first]);
  CHECK(differ == 0);
  v[7] = std::numeric_limits<float>::quiet_NaN();
  codec::to_bfloat16(v, 31, out.data());  // all in the scalar tail
  CHECK((out[7] & 0x7f80) == 0x7f80);
  CHECK((out[7] & 0x7f) != 0);  // still a NaN
}

TEST_CASE("the encoder and decoder compiled for bfloat16: float32's result to bfloat16's precision, across chunks") {
  torch::manual_seed(19);
  codec::NetworkConfig config;
  config.width = 64;
  config.code_dim = 32;
  codec::Encoder encoder(config, 108);
  codec::Decoder decoder(config, 108);
  encoder->eval();
  decoder->eval();
  torch::NoGradGuard no_grad;
  for (std::int64_t n : {std::int64_t{1}, std::int64_t{257}}) {
    CAPTURE(n);
    for (auto [layers, x] : {std::pair{encoder->layers, torch::randn({n, 108, 64})}, std::pair{decoder->layers, torch::randn({n, 32, 16})}}) {
      std::unique_ptr<ConvProgram> program = ConvProgram::compile(layers, static_cast<int>(x.size(1)), true);
      REQUIRE(program);
      const torch::Tensor expected = layers->forward(x), got = program->run(x);
      const double error = relative_error(got, expected);
      MESSAGE("relative error " << error);
      CHECK(error < 3e-2);   // bfloat16 keeps 8 significant bits (0.4 %) of each convolution's inputs (measured 0.9-1.2 %)
      CHECK(error > 1e-5);   // and it did round them (float32 programs agree to 2e-5)
      CHECK(program->winograd_convolutions() > 0);
    }
  }
}

TEST_CASE("the bfloat16 Winograd input transforms write float32's U rounded as to_bfloat16, bit for bit") {
  REQUIRE_MESSAGE(cpu_has_bf16(), "this processor has no bfloat16 instructions: a bfloat16 program is refused on it");
  namespace wg = codec::winograd;
  torch::manual_seed(23);
  constexpr std::int64_t kWindows = 2, kBlocks = 3, kLength = 37;  // 37: partial tiles at every dilation
  const torch::Tensor src = torch::randn({kWindows, kBlocks, kLength, wg::kLanes}) * 3;
  // U as float32 rounded afterwards, against U written in bfloat16 by the transform itself.
  const auto compare = [&](std::int64_t size, auto&& transform) {
    std::vector<float> wide(static_cast<std::size_t>(size), std::nanf(""));
    std::vector<std::uint16_t> expected(wide.size()), got(wide.size(), 0xffff);
    for (std::int64_t w = 0; w < kWindows; ++w)
      for (std::int64_t b = 0; b < kBlocks; ++b) transform(w, b, wide.data(), got.data());
    codec::to_bfloat16(wide.data(), size, expected.data());
    CHECK(std::count(wide.begin(), wide.end(), 0.f) < size / 2);  // mostly nonzero values, every one written (no NaN left)
    CHECK(std::none_of(wide.begin(), wide.end(), [](float v) { return std::isnan(v); }));
    CHECK(got == expected);
  };
  for (std::int64_t dilation : {1, 3, 9})
    for (bool upsample : {false, true}) {
      CAPTURE(dilation);
      CAPTURE(upsample);
      const wg::Tiling t = wg::tiling(upsample ? 2 * kLength : kLength, dilation);
      const std::int64_t columns = t.columns(kWindows);
      compare(wg::kTileInputs * kBlocks * columns * wg::kLanes, [&](std::int64_t w, std::int64_t b, float* wide, std::uint16_t* narrow) {
        wg::transform_input_block(src.data_ptr<float>(), w, b, kBlocks, kLength, upsample, t, columns, wide);
        wg::transform_input_block(src.data_ptr<float>(), w, b, kBlocks, kLength, upsample, t, columns, narrow);
      });
    }
  const wg::Tiling t = wg::halving::tiling(kLength / 2);
  const std::int64_t columns = t.columns(kWindows);
  compare(wg::halving::kRows * 2 * kBlocks * columns * wg::kLanes, [&](std::int64_t w, std::int64_t b, float* wide, std::uint16_t* narrow) {
    wg::halving::transform_input_block(src.data_ptr<float>(), w, b, kBlocks, kLength, t, columns, wide);
    wg::halving::transform_input_block(src.data_ptr<float>(), w, b, kBlocks, kLength, t, columns, narrow);
  });
}
