// torch_support::linear: oneDNN's sgemm for the products of a linear layer gives torch::nn::Linear's
// values and gradients, and steps aside where it does not apply.
// libtorch defines a CHECK macro of its own: include it first and let doctest define CHECK last.
#include <torch/torch.h>
#undef CHECK
#include <doctest/doctest.h>

#include <cstdlib>

#include "bvhtok/base/cpu_features.hpp"
#include "bvhtok/torch_support/mixed_precision.hpp"
#include "bvhtok/torch_support/onednn_linear.hpp"

using namespace bvhtok;

namespace {

double max_difference(const torch::Tensor& a, const torch::Tensor& b) { return (a - b).abs().max().item<double>(); }

// The output and the gradients of x, W and b of `layer` on `x` for a fixed random upstream gradient,
// through torch_support::linear (fast) or the layer's own forward.
struct Pass {
  torch::Tensor y, dx, dw, db;
};
Pass run(torch::nn::Linear& layer, const torch::Tensor& input, bool fast) {
  layer->zero_grad();
  const torch::Tensor x = input.detach().clone().requires_grad_(true);
  const torch::Tensor y = fast ? torch_support::linear(*layer, x) : layer->forward(x);
  torch::manual_seed(11);
  y.backward(torch::randn(y.sizes()).to(y.scalar_type()));  // the same draws whatever y's type
  return {y.detach(), x.grad(), layer->weight.grad().clone(), layer->bias.defined() ? layer->bias.grad().clone() : torch::Tensor()};
}

}  // namespace

TEST_CASE("linear on oneDNN's sgemm gives nn::Linear's values and gradients") {
  torch::manual_seed(3);
  for (const bool bias : {true, false}) {
    torch::nn::Linear layer(torch::nn::LinearOptions(48, 40).bias(bias));
    for (const auto& shape : std::vector<std::vector<std::int64_t>>{{7, 48}, {3, 5, 48}, {2, 3, 4, 48}, {0, 48}}) {
      CAPTURE(bias);
      CAPTURE(shape.size());
      const torch::Tensor x = torch::randn(shape);
      const Pass fast = run(layer, x, true), plain = run(layer, x, false);
      REQUIRE(fast.y.sizes() == plain.y.sizes());
      if (x.numel() == 0) {
        CHECK(fast.dw.abs().max().item<double>() == 0);
        continue;
      }
      CHECK(max_difference(fast.y, plain.y) < 1e-4);
      CHECK(max_difference(fast.dx, plain.dx) < 1e-4);
      CHECK(max_difference(fast.dw, plain.dw) < 1e-4);
      CHECK(plain.dw.abs().max().item<double>() > 0.1);  // not trivially zero
      if (bias) CHECK(max_difference(fast.db, plain.db) < 1e-4);
    }
  }
}

TEST_CASE("linear on oneDNN's sgemm reads non-contiguous inputs and leaves frozen weights alone") {
  torch::manual_seed(4);
  torch::nn::Linear layer(16, 8);
  const torch::Tensor x = torch::randn({16, 6}).t();  // (6, 16), transposed strides
  CHECK(max_difference(torch_support::linear(*layer, x), layer->forward(x)) < 1e-5);
  layer->weight.requires_grad_(false);
  const torch::Tensor xg = x.detach().clone().requires_grad_(true);
  torch_support::linear(*layer, xg).sum().backward();
  CHECK(!layer->weight.grad().defined());
  REQUIRE(xg.grad().defined());
  CHECK(max_difference(xg.grad(), layer->weight.sum(0).expand({6, 16})) < 1e-5);
}

TEST_CASE("linear under bfloat16 autocast: bfloat16 products, float32 results, autocast's values") {
  REQUIRE_MESSAGE(cpu_has_bf16(), "this processor has no bfloat16 instructions: the next test covers it");
  torch::manual_seed(6);
  torch::nn::Linear layer(64, 48);
  const torch::Tensor x = torch::randn({3, 10, 64});
  Pass fast, plain;
  {
    torch_support::MixedPrecision mixed(Precision::BFloat16);
    fast = run(layer, x, true);
    plain = run(layer, x, false);
  }
  CHECK((fast.y.scalar_type() == torch::kFloat));    // the sums kept in float32
  CHECK((plain.y.scalar_type() == torch::kBFloat16));  // autocast's linear rounds them
  CHECK((fast.dw.scalar_type() == torch::kFloat));
  // Both read bfloat16 operands: they differ by the rounding of the results (2^-8 relative).
  auto relative = [](const torch::Tensor& a, const torch::Tensor& b) {
    return ((a.to(torch::kFloat) - b.to(torch::kFloat)).abs().max() / b.to(torch::kFloat).abs().max()).item<double>();
  };
  CHECK(relative(fast.y, plain.y) < 1e-2);
  CHECK(relative(fast.dx, plain.dx) < 1e-2);
  CHECK(relative(fast.dw, plain.dw) < 1e-2);
  CHECK(relative(fast.db, plain.db) < 1e-2);
  // Against float32 arithmetic, within bfloat16's precision of the operands.
  const Pass exact = run(layer, x, false);
  CHECK(relative(fast.y, exact.y) < 2e-2);
  CHECK(relative(fast.dw, exact.dw) < 2e-2);
}

TEST_CASE("linear under bfloat16 autocast on a processor without bfloat16 instructions is autocast's linear") {
  setenv("BVHTOK_CPU_BF16", "0", 1);  // cpu_has_bf16() answers false (base/cpu_features.hpp)
  torch::manual_seed(6);
  torch::nn::Linear layer(64, 48);
  const torch::Tensor x = torch::randn({3, 10, 64});
  torch::Tensor fast, plain;
  {
    torch_support::MixedPrecision mixed(Precision::BFloat16);
    fast = torch_support::linear(*layer, x);
    plain = layer->forward(x);
  }
  unsetenv("BVHTOK_CPU_BF16");
  CHECK((fast.scalar_type() == torch::kBFloat16));
  CHECK(torch::equal(fast, plain));
}

TEST_CASE("linear steps aside without gradients and for other types") {
  torch::manual_seed(5);
  torch::nn::Linear layer(16, 8);
  const torch::Tensor x = torch::randn({4, 16});
  {
    torch::NoGradGuard no_grad;  // the layer's own forward: bit for bit
    CHECK(torch::equal(torch_support::linear(*layer, x), layer->forward(x)));
  }
  layer->to(torch::kDouble);
  const torch::Tensor xd = x.to(torch::kDouble);
  CHECK(torch::equal(torch_support::linear(*layer, xd), layer->forward(xd)));
}
