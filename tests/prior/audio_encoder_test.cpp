// The prior's audio encoder in bf16 training runs its layers channels-last through
// torch_support::conv_along_length (its weight gradients bf16 products with float32 sums); its output
// and weight gradients are as near float32 arithmetic as the plain pass's (autocast's bf16
// convolutions).
// libtorch defines a CHECK macro of its own: include it first and let doctest define CHECK last.
#include <torch/torch.h>
#undef CHECK
#include <doctest/doctest.h>

#include <cstdlib>
#include <vector>

#include "bvhtok/base/cpu_features.hpp"
#include "bvhtok/torch_support/mixed_precision.hpp"
#include "networks.hpp"  // prior/src

using namespace bvhtok;

namespace {

struct Pass {
  torch::Tensor y;
  std::vector<torch::Tensor> weight_gradients;
};

// The encoder on `audio` under bf16 autocast (or in float32), with the gradients of a fixed upstream
// gradient.
Pass run(prior::AudioEncoder& encoder, const torch::Tensor& audio, bool bf16 = true) {
  encoder->zero_grad();
  Pass pass;
  {
    c10::optional<torch_support::MixedPrecision> mixed;
    if (bf16) mixed.emplace(Precision::BFloat16);
    pass.y = encoder->forward(audio);
  }
  torch::manual_seed(5);
  pass.y.to(torch::kFloat).backward(torch::randn(pass.y.sizes()));
  for (const torch::Tensor& p : encoder->parameters()) pass.weight_gradients.push_back(p.grad().clone());
  pass.y = pass.y.detach().to(torch::kFloat);
  return pass;
}

double relative(const torch::Tensor& a, const torch::Tensor& b) {
  return ((a.to(torch::kFloat) - b.to(torch::kFloat)).abs().max() / b.to(torch::kFloat).abs().max()).item<double>();
}

}  // namespace

TEST_CASE("the audio encoder's bf16 training pass gives the plain pass's values and gradients") {
  REQUIRE_MESSAGE(cpu_has_bf16(), "this processor has no bfloat16 instructions");
  torch::manual_seed(3);
  prior::AudioEncoderConfig config;  // the defaults: 4 layers, kernel 15, 800 samples per frame
  prior::AudioEncoder encoder(config);
  const torch::Tensor audio = torch::randn({3, 800 * 40}) * 0.3;
  const Pass fast = run(encoder, audio);
  setenv("BVHTOK_CPU_BF16", "0", 1);  // the plain pass (torch_support::bf16_training_products() is false)
  const Pass plain = run(encoder, audio);
  unsetenv("BVHTOK_CPU_BF16");
  const Pass exact = run(encoder, audio, false);  // float32 arithmetic
  REQUIRE(fast.y.sizes() == exact.y.sizes());
  CHECK(fast.y.size(1) == 40);
  CHECK(fast.y.is_contiguous());
  // bf16 operands (2^-9 relative rounding each) through 4 layers, relative to the largest value:
  // outputs measured 0.46 % in both passes, weight gradients 5.3-8.4 % in both (the gradient crosses
  // every layer's bf16 activations; float32 sums of the products do not remove that); this pass
  // never much further from float32 than the plain one.
  CHECK(relative(fast.y, exact.y) < 2e-2);
  CHECK(relative(fast.y, exact.y) <= relative(plain.y, exact.y) * 1.5 + 1e-3);
  REQUIRE(fast.weight_gradients.size() == exact.weight_gradients.size());
  for (std::size_t i = 0; i < fast.weight_gradients.size(); ++i) {
    CAPTURE(i);
    CHECK((fast.weight_gradients[i].scalar_type() == torch::kFloat));
    CHECK(relative(fast.weight_gradients[i], exact.weight_gradients[i]) < 0.12);
    CHECK(relative(fast.weight_gradients[i], exact.weight_gradients[i]) <=
          relative(plain.weight_gradients[i], exact.weight_gradients[i]) * 1.5 + 1e-3);
    CHECK(exact.weight_gradients[i].abs().max().item<double>() > 0);
  }
  CHECK(relative(fast.weight_gradients[0], plain.weight_gradients[0]) > 0);  // the two passes did differ
}
