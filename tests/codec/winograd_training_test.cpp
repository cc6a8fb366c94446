// Winograd F(4,3) in the codec's training convolutions (torch_support/src/winograd_conv.hpp): the
// output and all three gradients are torch::conv2d's up to rounding, at every dilation and length
// (phases of unequal length, a last tile past the window's end), in float32 and in bfloat16, and
// conv_along_length runs it exactly where it pays.
// libtorch defines a CHECK macro of its own: include it first and let doctest define CHECK last.
#include <torch/torch.h>
#undef CHECK
#include <doctest/doctest.h>

#include <string>
#include <vector>

#include "bvhtok/base/cpu_features.hpp"
#include "bvhtok/torch_support/mixed_precision.hpp"
#include "bvhtok/torch_support/onednn_conv.hpp"
#include "winograd_conv.hpp"  // torch_support/src

using namespace bvhtok;
using torch_support::ConvAlongLength;

namespace {

struct Pass {
  torch::Tensor y, dx, dw, db;
};

// Output and gradients of a k3 "same" convolution at dilation d for a fixed upstream gradient:
// through winograd_conv in `precision`, or torch::conv2d in float32.
Pass run(const torch::Tensor& input, const torch::Tensor& weight, const torch::Tensor& bias, std::int64_t d, bool winograd,
         c10::ScalarType precision = torch::kFloat) {
  const torch::Tensor x = input.detach().clone().contiguous(at::MemoryFormat::ChannelsLast).requires_grad_(true);
  const torch::Tensor w = weight.detach().clone().requires_grad_(true), b = bias.detach().clone().requires_grad_(true);
  const torch::Tensor y = winograd ? torch_support::winograd_conv(x, w, b, d, precision)
                                   : torch::conv2d(x, w, b, std::vector<std::int64_t>{1, 1}, std::vector<std::int64_t>{0, d},
                                                   std::vector<std::int64_t>{1, d});
  torch::manual_seed(11);
  y.backward(torch::randn(y.sizes()).to(y.scalar_type()));
  return {y.detach(), x.grad(), w.grad(), b.grad()};
}

// max |a - b| / max |b|, in float32.
double relative(const torch::Tensor& a, const torch::Tensor& b) {
  const torch::Tensor fa = a.to(torch::kFloat), fb = b.to(torch::kFloat);
  return ((fa - fb).abs().max() / fb.abs().max()).item<double>();
}

// The largest relative difference of the four results.
double worst(const Pass& a, const Pass& b) {
  return std::max({relative(a.y, b.y), relative(a.dx, b.dx), relative(a.dw, b.dw), relative(a.db, b.db)});
}

// The name of the autograd node that made y.
std::string made_by(const torch::Tensor& y) { return y.grad_fn() ? y.grad_fn()->name() : "none"; }

}  // namespace

TEST_CASE("Winograd F(4,3) training convolution: conv2d's output and gradients in float32, every dilation and length") {
  torch::manual_seed(3);
  for (std::int64_t d : {1, 2, 3, 9})
    for (std::int64_t length : {5, 16, 30, 32, 33, 64}) {
      CAPTURE(d);
      CAPTURE(length);
      const torch::Tensor x = torch::randn({3, 48, 1, length}), w = torch::randn({40, 48, 1, 3}) * 0.1, b = torch::randn({40});
      const Pass fast = run(x, w, b, d, true), plain = run(x, w, b, d, false);
      REQUIRE(fast.y.sizes() == plain.y.sizes());
      REQUIRE(fast.dx.sizes() == plain.dx.sizes());
      REQUIRE(fast.dw.sizes() == plain.dw.sizes());
      CHECK(fast.y.is_contiguous(at::MemoryFormat::ChannelsLast));
      // Float32 round-off of the transforms (factors up to 8): measured up to 1.2e-6 of the largest value.
      CHECK(worst(fast, plain) < 2e-5);
    }
  // That tolerance catches a wrong dilation, swapped taps and a wrong transform of the weight.
  const torch::Tensor x = torch::randn({3, 48, 1, 32}), w = torch::randn({40, 48, 1, 3}) * 0.1, b = torch::randn({40});
  const Pass fast = run(x, w, b, 3, true);
  CHECK(relative(fast.y, run(x, w, b, 2, false).y) > 0.1);
  CHECK(relative(fast.y, run(x, w.flip(3), b, 3, false).y) > 0.1);
  const Pass flipped = run(x, w.flip(3), b, 3, false);
  CHECK(relative(fast.dx, flipped.dx) > 0.1);
  CHECK(relative(fast.dw, flipped.dw.flip(3)) > 0.1);
}

TEST_CASE("Winograd F(4,3) training convolution in bfloat16: within bfloat16's rounding of float32 arithmetic") {
  REQUIRE_MESSAGE(cpu_has_bf16(), "this processor has no bfloat16 instructions: bf16 training is refused on it");
  torch::manual_seed(4);
  // The codec's layers: residual ones at 512 and 256 channels, and its narrow first and last ones
  // (90 features, 128-dimensional codes).
  for (const auto& [in, out, d] : {std::tuple<std::int64_t, std::int64_t, std::int64_t>{512, 512, 1}, {512, 512, 3}, {256, 256, 1},
                                   {256, 256, 9}, {90, 256, 1}, {256, 90, 1}, {128, 256, 1}}) {
    CAPTURE(in);
    CAPTURE(out);
    CAPTURE(d);
    const torch::Tensor x = torch::randn({2, in, 1, 32}), w = torch::randn({out, in, 1, 3}) * 0.03, b = torch::randn({out});
    const Pass fast = run(x, w, b, d, true, torch::kBFloat16), exact = run(x, w, b, d, false);
    CHECK((fast.y.scalar_type() == torch::kBFloat16));
    CHECK((fast.dw.scalar_type() == torch::kFloat));  // for the float32 master weight
    // bfloat16 operands (2^-9 relative each) through transforms with factors up to 8, float32 sums:
    // measured up to 1.3e-2 of the largest value (the weight gradient).
    CHECK(worst(fast, exact) < 3e-2);
    CHECK(relative(fast.y, run(x, w.flip(3), b, d, false).y) > 0.1);
  }
}

TEST_CASE("conv_along_length runs Winograd where it pays, direct products elsewhere") {
  using torch_support::winograd_pays;
  const torch::Tensor w256 = torch::zeros({256, 256, 1, 3}), w512 = torch::zeros({512, 512, 1, 3});
  // The codec's residual convolutions at 32 frames, float32: all three dilations.
  for (std::int64_t d : {1, 3, 9}) CHECK(winograd_pays(32, w256, {1, d, d}));
  CHECK(winograd_pays(16, w256, {1, 3, 3}));        // 36 products per pair against 48
  CHECK_FALSE(winograd_pays(16, w256, {1, 9, 9}));  // 54 against 48: mostly padding
  CHECK_FALSE(winograd_pays(32, w256, {2, 1, 1}));  // strided
  CHECK_FALSE(winograd_pays(32, torch::zeros({256, 256, 1, 4}), {1, 1, 1}));
  CHECK_FALSE(winograd_pays(32, w256, {1, 0, 1}));  // not "same" padding
  CHECK(winograd_pays(32, w512, {1, 1, 1}));
  CHECK(winograd_pays(64, torch::zeros({256, 90, 1, 3}), {1, 1, 1}));  // narrow layers too, in both precisions

  torch::manual_seed(5);
  const torch::Tensor x = torch::randn({2, 64, 1, 32}).contiguous(at::MemoryFormat::ChannelsLast).requires_grad_(true);
  const torch::Tensor w = (torch::randn({64, 64, 1, 3}) * 0.1).requires_grad_(true), b = torch::zeros({64}).requires_grad_(true);
  CHECK(made_by(torch_support::conv_along_length(x, w, b, {1, 1, 1})).find("WinogradFunction") != std::string::npos);
  CHECK(made_by(torch_support::conv_along_length(x.narrow(3, 0, 16), w, b, {1, 9, 9})).find("ConvFunction") != std::string::npos);
  {
    torch::NoGradGuard no_grad;  // inference is torch::conv2d's (the codec's inference runs its own program)
    CHECK(made_by(torch_support::conv_along_length(x, w, b, {1, 1, 1})) == "none");
  }
}
