// Stochastic rounding in the codec's bfloat16 training convolutions (torch_support/stochastic_rounding.hpp):
// the Winograd transforms store each value with exactly base/bfloat16.hpp's rule and noise, however the
// work is split; conv_along_length within a StochasticRounding scope stays as accurate as rounding to
// nearest, repeats its bits for a seed and changes them with the seed, and its mean over seeds has
// lost the rounding's bias; outside a scope nothing changes.
// libtorch defines a CHECK macro of its own: include it first and let doctest define CHECK last.
#include <torch/torch.h>
#undef CHECK
#include <doctest/doctest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "bvhtok/base/bfloat16.hpp"
#include "bvhtok/base/cpu_features.hpp"
#include "bvhtok/torch_support/mixed_precision.hpp"
#include "bvhtok/torch_support/onednn_conv.hpp"
#include "bvhtok/torch_support/stochastic_rounding.hpp"
#include "winograd_conv.hpp"        // torch_support/src
#include "winograd_transforms.hpp"  // torch_support/src

using namespace bvhtok;
using torch_support::ConvAlongLength;
namespace wg = torch_support::winograd;

namespace {

// Random float32 values of about 1, from torch's generator.
std::vector<float> random_values(std::int64_t count) {
  const torch::Tensor t = torch::randn({count});
  return std::vector<float>(t.data_ptr<float>(), t.data_ptr<float>() + count);
}

// How many of `got` differ from bfloat16_from_float_stochastic(exact[i], rounding_noise(stream, i)).
std::int64_t wrong_bits(const std::vector<std::uint16_t>& got, const std::vector<float>& exact, std::uint64_t stream) {
  std::int64_t wrong = 0;
  for (std::size_t i = 0; i < got.size(); ++i)
    wrong += got[i] != bfloat16_from_float_stochastic(exact[i], rounding_noise(stream, i));
  return wrong;
}

// A convolution of the codec, as in onednn_conv_test.
struct Case {
  std::int64_t in, out, taps;
  ConvAlongLength geometry;
  std::int64_t length;
};
const std::vector<Case> kCases{{64, 64, 3, {1, 1, 1}, 32}, {64, 64, 3, {1, 9, 9}, 16}, {64, 64, 1, {1, 0, 1}, 32},
                               {64, 64, 4, {2, 1, 1}, 32}, {90, 64, 3, {1, 1, 1}, 64}, {64, 90, 3, {1, 1, 1}, 64}};

std::string describe(const Case& c) {
  return std::to_string(c.in) + " -> " + std::to_string(c.out) + ", " + std::to_string(c.taps) + " taps, stride " +
         std::to_string(c.geometry.stride) + ", dilation " + std::to_string(c.geometry.dilation);
}

struct Pass {
  torch::Tensor y, dx;  // float32 copies of the output and the input gradient
};

// Output and input gradient under bfloat16 autocast for a fixed upstream gradient `dy`, in a
// StochasticRounding scope of `seed` (0: none, rounding to nearest); or float32 arithmetic.
Pass run(const Case& c, const torch::Tensor& input, const torch::Tensor& weight, const torch::Tensor& bias,
         const torch::Tensor& dy, bool bf16, std::uint64_t seed) {
  const torch::Tensor x = input.detach().clone().contiguous(at::MemoryFormat::ChannelsLast).requires_grad_(true);
  const torch::Tensor w = weight.detach().clone().requires_grad_(true), b = bias.detach().clone().requires_grad_(true);
  torch::Tensor y;
  {
    torch_support::MixedPrecision mixed(bf16 ? Precision::BFloat16 : Precision::Float32);
    if (seed != 0) {
      torch_support::StochasticRounding stochastic(seed);
      y = torch_support::conv_along_length(x, w, b, c.geometry);
    } else {
      y = torch_support::conv_along_length(x, w, b, c.geometry);
    }
    y.backward(dy.to(y.scalar_type()));
  }
  return {y.detach().to(torch::kFloat), x.grad().to(torch::kFloat)};
}

// Operands exact in bfloat16 (so that the products' only error is the rounding of their results).
torch::Tensor exact_in_bf16(const torch::Tensor& t) { return t.to(torch::kBFloat16).to(torch::kFloat); }

double mean_abs(const torch::Tensor& t) { return t.abs().mean().item<double>(); }
double relative(const torch::Tensor& a, const torch::Tensor& b) { return ((a - b).abs().max() / b.abs().max()).item<double>(); }

}  // namespace

TEST_CASE("Winograd transforms store bfloat16 stochastically with rounding_noise of each value's place, however split") {
  torch::manual_seed(3);
  const std::int64_t channels = 40;
  const wg::Tiling t = wg::tiling(3, 23, 3);  // phases of 8, 8 and 7 frames: a last tile past the end
  const std::int64_t frames = t.windows * t.length * channels, transformed = wg::kInputs * t.columns() * channels;
  const std::uint64_t stream = 0x1234567890abcdefull;
  const wg::Output exact{false, {}}, stochastic{true, stream};

  SUBCASE("transform_output: y = A^T m + bias") {
    const std::vector<float> m = random_values(transformed), bias = random_values(channels);
    std::vector<float> y(static_cast<std::size_t>(frames));
    std::vector<std::uint16_t> whole(y.size()), split(y.size());
    wg::transform_output(m.data(), bias.data(), channels, t, 0, t.columns(), y.data(), exact);
    wg::transform_output(m.data(), bias.data(), channels, t, 0, t.columns(), whole.data(), stochastic);
    wg::transform_output(m.data(), bias.data(), channels, t, 0, 5, split.data(), stochastic);
    wg::transform_output(m.data(), bias.data(), channels, t, 5, t.columns(), split.data(), stochastic);
    CHECK(wrong_bits(whole, y, stream) == 0);
    CHECK(split == whole);
    // Not rounding to nearest: about a third of the values round the other way.
    std::int64_t nearest = 0;
    for (std::size_t i = 0; i < y.size(); ++i) nearest += whole[i] == bfloat16_from_float(y[i]);
    CHECK(nearest < static_cast<std::int64_t>(y.size()) * 9 / 10);
    CHECK(nearest > static_cast<std::int64_t>(y.size()) / 2);
  }
  SUBCASE("transform_input and transform_input_gradient") {
    const std::vector<float> x = random_values(frames), du = random_values(transformed);
    std::vector<float> u(static_cast<std::size_t>(transformed)), dx(static_cast<std::size_t>(frames));
    std::vector<std::uint16_t> u16(u.size()), dx16(dx.size()), dx_split(dx.size());
    wg::transform_input(x.data(), false, channels, t, 0, t.columns(), u.data(), exact);
    wg::transform_input(x.data(), false, channels, t, 0, t.columns(), u16.data(), stochastic);
    CHECK(wrong_bits(u16, u, stream) == 0);
    const std::int64_t pairs = t.windows * t.dilation;
    wg::transform_input_gradient(du.data(), channels, t, 0, pairs, dx.data(), exact);
    wg::transform_input_gradient(du.data(), channels, t, 0, pairs, dx16.data(), stochastic);
    wg::transform_input_gradient(du.data(), channels, t, 0, 4, dx_split.data(), stochastic);
    wg::transform_input_gradient(du.data(), channels, t, 4, pairs, dx_split.data(), stochastic);
    CHECK(wrong_bits(dx16, dx, stream) == 0);
    CHECK(dx_split == dx16);
  }
}

TEST_CASE("round_stochastically keeps sizes and strides and rounds each value by its place in memory") {
  torch::manual_seed(5);
  const torch::Tensor x = torch::randn({3, 20, 1, 50}).contiguous(at::MemoryFormat::ChannelsLast);
  const torch::Tensor r = torch_support::round_stochastically(x, 77);
  CHECK((r.scalar_type() == torch::kBFloat16));
  CHECK(r.sizes() == x.sizes());
  CHECK(r.strides() == x.strides());
  const float* in = x.data_ptr<float>();
  const auto* out = static_cast<const std::uint16_t*>(r.data_ptr());
  std::int64_t wrong = 0;
  for (std::int64_t i = 0; i < x.numel(); ++i) wrong += out[i] != bfloat16_from_float_stochastic(in[i], rounding_noise(77, static_cast<std::uint64_t>(i)));
  CHECK(wrong == 0);
  CHECK_THROWS(torch_support::round_stochastically(x.to(torch::kDouble), 1));
  CHECK_THROWS(torch_support::round_stochastically(x.select(3, 0), 1));  // not dense in memory
}

TEST_CASE("next_rounding_stream: none outside a scope, fresh streams within, repeatable by seed, restored by nesting") {
  CHECK_FALSE(torch_support::next_rounding_stream().has_value());
  std::vector<std::uint64_t> first, again;
  {
    torch_support::StochasticRounding scope(9);
    for (int i = 0; i < 4; ++i) first.push_back(*torch_support::next_rounding_stream());
    {
      torch_support::StochasticRounding inner(10);
      CHECK(*torch_support::next_rounding_stream() != first.front());
    }
    first.push_back(*torch_support::next_rounding_stream());  // the outer scope goes on where it was
  }
  CHECK_FALSE(torch_support::next_rounding_stream().has_value());
  {
    torch_support::StochasticRounding scope(9);
    for (int i = 0; i < 5; ++i) again.push_back(*torch_support::next_rounding_stream());
  }
  CHECK(first == again);
  for (std::size_t i = 0; i + 1 < first.size(); ++i) CHECK(first[i] != first[i + 1]);
  torch_support::StochasticRounding other(8);
  CHECK(*torch_support::next_rounding_stream() != first.front());
}

TEST_CASE("conv_along_length within StochasticRounding: as accurate as nearest, repeatable by seed, unbiased over seeds") {
  REQUIRE_MESSAGE(cpu_has_bf16(), "this processor has no bfloat16 instructions: bfloat16 training is refused there");
  torch::manual_seed(13);
  for (const Case& c : kCases) {
    const std::string shape = describe(c);
    CAPTURE(shape);
    const torch::Tensor x = exact_in_bf16(torch::randn({5, c.in, 1, c.length}));
    const torch::Tensor w = exact_in_bf16(torch::randn({c.out, c.in, 1, c.taps}) * 0.1), b = exact_in_bf16(torch::randn({c.out}));
    const std::int64_t out_length = (c.length + 2 * c.geometry.padding - c.geometry.dilation * (c.taps - 1) - 1) / c.geometry.stride + 1;
    const torch::Tensor dy = exact_in_bf16(torch::randn({5, c.out, 1, out_length}));
    const Pass exact = run(c, x, w, b, dy, false, 0), nearest = run(c, x, w, b, dy, true, 0);
    const Pass once = run(c, x, w, b, dy, true, 1), repeated = run(c, x, w, b, dy, true, 1), other = run(c, x, w, b, dy, true, 2);
    const bool winograd = torch_support::winograd_pays(c.length, w, c.geometry);
    const double bound = winograd ? 3e-2 : 1e-2;  // onednn_conv_test's bounds for rounding to nearest
    CHECK(relative(once.y, exact.y) < bound);
    CHECK(relative(once.dx, exact.dx) < bound);
    CHECK(torch::equal(once.y, repeated.y));
    CHECK(torch::equal(once.dx, repeated.dx));
    CHECK_FALSE(torch::equal(once.y, other.y));
    CHECK_FALSE(torch::equal(once.dx, other.dx));
    CHECK_FALSE(torch::equal(once.y, nearest.y));
    // Over 48 seeds the stochastic results average out to float32's; rounded to nearest, the error stays.
    // With operands exact in bfloat16 the direct products' only error is the rounding of the result:
    // the mean's error is then about a fifth of nearest's (1/4 ulp for nearest, 0.04 ulp for the mean).
    // Winograd also rounds its transformed weight to nearest, which no seed changes.
    torch::Tensor mean_y = torch::zeros_like(exact.y), mean_dx = torch::zeros_like(exact.dx);
    const int seeds = 48;
    for (int s = 0; s < seeds; ++s) {
      const Pass p = run(c, x, w, b, dy, true, 100 + static_cast<std::uint64_t>(s));
      mean_y += p.y / seeds;
      mean_dx += p.dx / seeds;
    }
    const double factor = winograd ? 0.8 : 0.4;
    MESSAGE(shape << std::string(winograd ? " (Winograd)" : "") << ": mean error over seeds / nearest's: output "
                  << mean_abs(mean_y - exact.y) / mean_abs(nearest.y - exact.y) << ", input gradient "
                  << mean_abs(mean_dx - exact.dx) / mean_abs(nearest.dx - exact.dx));
    CHECK(mean_abs(mean_y - exact.y) < factor * mean_abs(nearest.y - exact.y));
    CHECK(mean_abs(mean_dx - exact.dx) < factor * mean_abs(nearest.dx - exact.dx));
  }
}

TEST_CASE("StochasticRounding changes nothing in float32") {
  torch::manual_seed(17);
  const Case c = kCases.front();
  const torch::Tensor x = torch::randn({5, c.in, 1, c.length}), w = torch::randn({c.out, c.in, 1, c.taps}) * 0.1, b = torch::randn({c.out});
  const torch::Tensor dy = torch::randn({5, c.out, 1, c.length});
  const Pass plain = run(c, x, w, b, dy, false, 0), scoped = run(c, x, w, b, dy, false, 3);
  CHECK(torch::equal(plain.y, scoped.y));
  CHECK(torch::equal(plain.dx, scoped.dx));
}
