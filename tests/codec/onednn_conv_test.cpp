// torch_support::conv_along_length: the codec training pass's convolutions of (N, C, 1, L)
// channels-last tensors, all three passes as matrix products (float32 sums): in float32 they are
// torch::conv2d's values up to the order of the sums; under bfloat16 autocast, as near float32
// arithmetic as autocast's convolution, for every kind of convolution the codec has.
// libtorch defines a CHECK macro of its own: include it first and let doctest define CHECK last.
#include <torch/torch.h>
#undef CHECK
#include <doctest/doctest.h>

#include <cstdlib>
#include <string>
#include <tuple>
#include <vector>

#include "bvhtok/base/cpu_features.hpp"
#include "bvhtok/torch_support/mixed_precision.hpp"
#include "bvhtok/torch_support/onednn_conv.hpp"
#include "bvhtok/torch_support/torch_support.hpp"
#include "winograd_conv.hpp"  // torch_support/src

using namespace bvhtok;
using torch_support::ConvAlongLength;

namespace {

// A convolution of the codec: channels in and out, taps, and its geometry.
struct Case {
  std::int64_t in, out, taps;
  ConvAlongLength geometry;
  std::int64_t length;
};

// The codec's convolutions (codec/src/networks.cpp): k3 at dilations 1, 3 and 9, the pointwise mix,
// the k4 stride-2 downsampling, the polyphase k2 pair, and the first and last layers (90 features).
const std::vector<Case> kCases{{64, 48, 3, {1, 1, 1}, 32}, {64, 64, 3, {1, 3, 3}, 32},  {64, 64, 3, {1, 9, 9}, 16},
                               {64, 64, 1, {1, 0, 1}, 32}, {64, 64, 4, {2, 1, 1}, 32},  {64, 128, 2, {1, 1, 1}, 16},
                               {90, 64, 3, {1, 1, 1}, 64}, {64, 90, 3, {1, 1, 1}, 64}, {48, 48, 3, {1, 3, 3}, 32},
                               {48, 32, 3, {1, 1, 1}, 16}, {32, 48, 1, {1, 0, 1}, 16},  {48, 96, 2, {1, 1, 1}, 16}};

struct Pass {
  torch::Tensor y, dx, dw, db;
};

// Output and gradients for a fixed upstream gradient, through conv_along_length (fast) or torch::conv2d.
Pass run(const Case& c, const torch::Tensor& input, const torch::Tensor& weight, const torch::Tensor& bias, bool fast) {
  const torch::Tensor x = input.detach().clone().contiguous(at::MemoryFormat::ChannelsLast).requires_grad_(true);
  const torch::Tensor w = weight.detach().clone().requires_grad_(true), b = bias.detach().clone().requires_grad_(true);
  const ConvAlongLength& g = c.geometry;
  const torch::Tensor y = fast ? torch_support::conv_along_length(x, w, b, g)
                               : torch::conv2d(x, w, b, std::vector<std::int64_t>{1, g.stride},
                                               std::vector<std::int64_t>{0, g.padding}, std::vector<std::int64_t>{1, g.dilation});
  torch::manual_seed(11);
  y.backward(torch::randn(y.sizes()).to(y.scalar_type()));
  return {y.detach(), x.grad(), w.grad(), b.grad()};
}

// "in -> out, K taps, stride s, dilation d": which case failed.
std::string describe(const Case& c) {
  return std::to_string(c.in) + " -> " + std::to_string(c.out) + ", " + std::to_string(c.taps) + " taps, stride " +
         std::to_string(c.geometry.stride) + ", dilation " + std::to_string(c.geometry.dilation);
}

// x (5, in, 1, L), a weight of about 0.1 and a bias for case c, from torch's generator.
std::tuple<torch::Tensor, torch::Tensor, torch::Tensor> random_operands(const Case& c) {
  torch::Tensor x = torch::randn({5, c.in, 1, c.length}), w = torch::randn({c.out, c.in, 1, c.taps}) * 0.1;
  return {x, w, torch::randn({c.out})};
}

// max |a - b| / max |b|, in float32.
double relative(const torch::Tensor& a, const torch::Tensor& b) {
  const torch::Tensor fa = a.to(torch::kFloat), fb = b.to(torch::kFloat);
  return ((fa - fb).abs().max() / fb.abs().max()).item<double>();
}

}  // namespace

TEST_CASE("conv_along_length under bfloat16 autocast: autocast's values, float32 weight gradients") {
  REQUIRE_MESSAGE(cpu_has_bf16(), "this processor has no bfloat16 instructions: the next test covers it");
  torch::manual_seed(7);
  for (const Case& c : kCases) {
    const std::string shape = describe(c);
    CAPTURE(shape);
    const auto [x, w, b] = random_operands(c);
    Pass fast, autocast;
    {
      torch_support::MixedPrecision mixed(Precision::BFloat16);
      fast = run(c, x, w, b, true);
      autocast = run(c, x, w, b, false);
    }
    const Pass exact = run(c, x, w, b, false);  // float32 arithmetic
    REQUIRE(fast.y.sizes() == exact.y.sizes());
    CHECK((fast.y.scalar_type() == torch::kBFloat16));  // as autocast's convolution gives it
    CHECK((fast.dx.scalar_type() == autocast.dx.scalar_type()));
    CHECK((fast.dw.scalar_type() == torch::kFloat));
    REQUIRE(fast.dw.sizes() == exact.dw.sizes());
    CHECK(relative(fast.db, exact.db) < 1e-2);
    CHECK(exact.dw.abs().max().item<double>() > 0.1);  // not trivially zero
    if (torch_support::winograd_pays(c.length, w, c.geometry)) {
      // Winograd's transforms (factors up to 8) on bfloat16 operands: about twice the direct products'
      // error, within winograd_training_test's bound (measured up to 1.2e-2 here).
      CHECK(relative(fast.y, exact.y) < 3e-2);
      CHECK(relative(fast.dx, exact.dx) < 3e-2);
      CHECK(relative(fast.dw, exact.dw) < 3e-2);
      continue;
    }
    // Products of bfloat16 operands with float32 sums, the output rounded to bfloat16 (2^-9 relative):
    // as near float32 arithmetic as autocast's convolution, whose kernels sum in another order.
    CHECK(relative(fast.y, exact.y) < 1e-2);
    CHECK(relative(fast.y, exact.y) <= relative(autocast.y, exact.y) * 1.5 + 1e-3);
    CHECK(relative(fast.dx, exact.dx) < 1e-2);
    CHECK(relative(fast.dx, exact.dx) <= relative(autocast.dx, exact.dx) * 1.5 + 1e-3);
    // bfloat16 operands (2^-9 relative rounding each), float32 sums: close to float32 arithmetic,
    // and no further from it than autocast's own weight gradient.
    CHECK(relative(fast.dw, exact.dw) < 1e-2);
    CHECK(relative(fast.dw, exact.dw) <= relative(autocast.dw, exact.dw) * 1.5 + 1e-3);
  }
}

TEST_CASE("conv_along_length's weight gradient is a wrong answer when a tap is misplaced") {
  // The check above would catch a gradient taken from the wrong frames: shifting x by one frame
  // moves the float32 reference's weight gradient well past the tolerance.
  REQUIRE(cpu_has_bf16());
  torch::manual_seed(8);
  const Case& c = kCases[1];
  const torch::Tensor x = torch::randn({5, c.in, 1, c.length}), w = torch::randn({c.out, c.in, 1, c.taps}) * 0.1,
                      b = torch::randn({c.out});
  Pass fast;
  {
    torch_support::MixedPrecision mixed(Precision::BFloat16);
    fast = run(c, x, w, b, true);
  }
  const Pass shifted = run(c, torch::roll(x, 1, 3), w, b, false);
  CHECK(relative(fast.dw, shifted.dw) > 0.1);
}

TEST_CASE("conv_along_length in float32 training: torch::conv2d's values and gradients, all as products") {
  torch::manual_seed(6);
  for (const Case& c : kCases) {
    const std::string shape = describe(c);
    CAPTURE(shape);
    const auto [x, w, b] = random_operands(c);
    const Pass fast = run(c, x, w, b, true), plain = run(c, x, w, b, false);
    REQUIRE(fast.y.sizes() == plain.y.sizes());
    REQUIRE(fast.dx.sizes() == plain.dx.sizes());
    REQUIRE(fast.dw.sizes() == plain.dw.sizes());
    CHECK((fast.y.scalar_type() == torch::kFloat));
    CHECK((fast.dw.scalar_type() == torch::kFloat));
    CHECK(fast.y.is_contiguous(at::MemoryFormat::ChannelsLast));  // as the next layer reads it
    CHECK(fast.dx.is_contiguous(at::MemoryFormat::ChannelsLast));
    // Float32 sums in another order: rounding only (measured up to 9e-7 of the largest value).
    CHECK(relative(fast.y, plain.y) < 1e-5);
    CHECK(relative(fast.dx, plain.dx) < 1e-5);
    CHECK(relative(fast.dw, plain.dw) < 1e-5);
    CHECK(relative(fast.db, plain.db) < 1e-5);
    CHECK(plain.dw.abs().max().item<double>() > 0.1);
  }
  // A tap taken one frame off is caught by that tolerance, in the output, the input gradient (whose
  // upstream gradient is the same) and the weight gradient.
  const Case& c = kCases[1];
  const torch::Tensor x = torch::randn({5, c.in, 1, c.length}), w = torch::randn({c.out, c.in, 1, c.taps}) * 0.1,
                      b = torch::randn({c.out});
  const Pass fast = run(c, x, w, b, true), shifted = run(c, torch::roll(x, 1, 3), w, b, false);
  CHECK(relative(fast.dw, shifted.dw) > 0.1);
  CHECK(relative(fast.y, shifted.y) > 0.1);
  const Pass flipped = run(c, x, w.flip(3), b, false);  // taps in the other order: a different dx
  CHECK(relative(fast.dx, flipped.dx) > 0.1);
}

TEST_CASE("conv_along_length takes an empty batch in training, as conv2d does") {
  // A rank's share of a data-parallel step can hold no windows.
  const Case& c = kCases[0];
  const torch::Tensor x = torch::randn({0, c.in, 1, c.length}), b = torch::randn({c.out});
  for (bool bf16 : {false, true})
  for (bool channels_last_weight : {false, true}) {  // the codec stores its weights channels-last
    CAPTURE(bf16);
    CAPTURE(channels_last_weight);
    torch::Tensor w = torch::randn({c.out, c.in, 1, c.taps});
    if (channels_last_weight) w = w.contiguous(at::MemoryFormat::ChannelsLast);
    if (bf16 && !cpu_has_bf16()) continue;
    Pass fast;
    {
      c10::optional<torch_support::MixedPrecision> mixed;
      if (bf16) mixed.emplace(Precision::BFloat16);
      fast = run(c, x, w, b, true);
    }
    CHECK(fast.y.sizes() == torch::IntArrayRef{0, c.out, 1, c.length});
    REQUIRE(fast.dw.defined());
    CHECK(fast.dw.abs().max().item<double>() == 0);
  }
}

TEST_CASE("conv_along_length is torch::conv2d without gradients and without bfloat16 instructions") {
  torch::manual_seed(9);
  const Case& c = kCases[4];
  const torch::Tensor x = torch::randn({3, c.in, 1, c.length}).contiguous(at::MemoryFormat::ChannelsLast),
                      w = torch::randn({c.out, c.in, 1, c.taps}), b = torch::randn({c.out});
  setenv("BVHTOK_CPU_BF16", "0", 1);  // cpu_has_bf16() answers false (base/cpu_features.hpp)
  Pass fast_bf16, plain_bf16;
  {
    torch_support::MixedPrecision mixed(Precision::BFloat16);
    fast_bf16 = run(c, x, w, b, true);
    plain_bf16 = run(c, x, w, b, false);
  }
  unsetenv("BVHTOK_CPU_BF16");
  CHECK(torch::equal(fast_bf16.dw, plain_bf16.dw));
  CHECK((fast_bf16.dw.scalar_type() == plain_bf16.dw.scalar_type()));
  torch::NoGradGuard no_grad;
  CHECK(torch::equal(torch_support::conv_along_length(x, w, b, c.geometry),
                     torch::conv2d(x, w, b, std::vector<std::int64_t>{1, 2}, std::vector<std::int64_t>{0, 1})));
  torch_support::MixedPrecision mixed(Precision::BFloat16);
  CHECK(torch::equal(torch_support::conv_along_length(x, w, b, c.geometry),
                     torch::conv2d(x, w, b, std::vector<std::int64_t>{1, 2}, std::vector<std::int64_t>{0, 1})));
}

TEST_CASE("drop_gradients: the backward pass stores its gradients; zero_missing_gradients zeros the rest") {
  torch::nn::Linear first(4, 3), second(3, 2);
  torch::nn::Sequential net(first, second);
  for (torch::Tensor& p : net->parameters()) p.mutable_grad() = torch::full_like(p, 7.0);  // a previous step's
  torch_support::drop_gradients(*net);
  for (const torch::Tensor& p : net->parameters()) CHECK_FALSE(p.grad().defined());
  // Only the first layer takes part: the second gets no gradient from this pass.
  const torch::Tensor x = torch::randn({5, 4});
  first->forward(x).sum().backward();
  torch_support::zero_missing_gradients(*net);
  CHECK(torch::allclose(first->weight.grad(), torch::ones({3, 1}) * x.sum(0).unsqueeze(0)));  // not 7 + it
  CHECK(torch::allclose(first->bias.grad(), torch::full({3}, 5.0)));
  for (const torch::Tensor& p : second->parameters()) {
    REQUIRE(p.grad().defined());
    CHECK(p.grad().abs().max().item<double>() == 0);
  }
}
