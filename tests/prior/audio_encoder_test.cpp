// The prior's audio encoder in bf16 training runs its layers channels-last through
// torch_support::conv_along_length; its output and weight gradients are those of the plain pass
// (autocast's bf16 convolutions) within bfloat16's precision.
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

// The encoder on `audio` under bf16 autocast, with the gradients of a fixed upstream gradient.
Pass run(prior::AudioEncoder& encoder, const torch::Tensor& audio) {
  encoder->zero_grad();
  Pass pass;
  {
    torch_support::MixedPrecision mixed(Precision::BFloat16);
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
  REQUIRE(fast.y.sizes() == plain.y.sizes());
  CHECK(fast.y.size(1) == 40);
  CHECK(fast.y.is_contiguous());
  CHECK(relative(fast.y, plain.y) < 1e-3);  // the same bf16 convolutions (measured 1e-6)
  REQUIRE(fast.weight_gradients.size() == plain.weight_gradients.size());
  for (std::size_t i = 0; i < fast.weight_gradients.size(); ++i) {
    CAPTURE(i);
    CHECK((fast.weight_gradients[i].scalar_type() == torch::kFloat));
    // float32 sums against autocast's bf16 gradients (measured 0.13-0.33 %)
    CHECK(relative(fast.weight_gradients[i], plain.weight_gradients[i]) < 1e-2);
    CHECK(plain.weight_gradients[i].abs().max().item<double>() > 0);
  }
  CHECK(relative(fast.weight_gradients[0], plain.weight_gradients[0]) > 0);  // the two passes did differ
}
