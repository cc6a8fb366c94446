// torch_support::sum_gradients_and_step: the ranks' gradient sum and AdamW as one pass shared out
// between thread ranks. Every rank must end with exactly the parameters that sum_gradients and
// FusedAdamW::step give, and rank 0's optimizer with exactly their moments; where the optimizer is
// not a FusedAdamW, and on one process, it is those two steps.
#include <torch/torch.h>
#undef CHECK

#include <doctest/doctest.h>

#include <memory>
#include <vector>

#include "bvhtok/torch_support/collective.hpp"
#include "bvhtok/torch_support/fused_adamw.hpp"
#include "bvhtok/torch_support/sharded_step.hpp"

using namespace bvhtok;
using bvhtok::torch_support::Collective;
using bvhtok::torch_support::FusedAdamW;

namespace {

// Deterministic values without a generator (the ranks are threads): sin(0.37 i s + shift).
torch::Tensor wave(torch::IntArrayRef sizes, double scale, double shift) {
  std::int64_t n = 1;
  for (std::int64_t s : sizes) n *= s;
  return torch::sin(torch::arange(n, torch::kFloat) * (0.37 * scale) + shift).reshape(sizes);
}

// Parameters of several sizes: a bias, a channels-last convolution weight, one over several spans of
// the pass (1 << 14 elements each), and one that never gets a gradient.
struct Parameters : torch::nn::Module {
  Parameters() {
    bias = register_parameter("bias", wave({17}, 1, 0.5));
    conv = register_parameter("conv", wave({64, 48, 1, 3}, 2, 0.1).contiguous(at::MemoryFormat::ChannelsLast));
    large = register_parameter("large", wave({96, 90, 5}, 3, 0.2));
    unused = register_parameter("unused", wave({8}, 4, 0.3));
  }
  torch::Tensor bias, conv, large, unused;
};

torch::optim::AdamWOptions options() { return torch::optim::AdamWOptions(2e-3).betas({0.9, 0.95}).weight_decay(0.05); }

// Gives rank r's parameters (but the unused one) the gradients of step k: different per rank, the
// large one's in a transposed layout (the pass copies it into its parameter's; a sum needs the same
// layout on every rank).
void give_gradients(Parameters& p, int r, int k) {
  p.bias.mutable_grad() = wave({17}, r + 1, k);
  p.conv.mutable_grad() = wave({64, 48, 1, 3}, r + 2, k).contiguous(at::MemoryFormat::ChannelsLast);
  torch::Tensor g = wave({96, 90, 5}, r + 3, k) * 0.01;
  p.large.mutable_grad() = g.permute({2, 1, 0}).contiguous().permute({2, 1, 0});
}

enum class Stepping { shared, apart };

// Each rank's parameters and optimizer after `steps` steps on `ranks` thread ranks, stepped with
// sum_gradients_and_step or with sum_gradients then step; `fused`: a FusedAdamW, else libtorch's AdamW.
struct Run {
  std::vector<std::shared_ptr<Parameters>> parameters;
  std::vector<std::unique_ptr<torch::optim::AdamW>> optimizers;
};
Run train(int ranks, int steps, Stepping stepping, bool fused) {
  Run run;
  for (int r = 0; r < ranks; ++r) {
    run.parameters.push_back(std::make_shared<Parameters>());
    const std::vector<torch::Tensor> p = run.parameters.back()->parameters();
    if (fused) run.optimizers.push_back(std::make_unique<FusedAdamW>(p, options()));
    else run.optimizers.push_back(std::make_unique<torch::optim::AdamW>(p, options()));
  }
  const Status s = torch_support::run_on_thread_ranks(ranks, [&](Collective& rank) -> Status {
    const auto r = static_cast<std::size_t>(rank.rank());
    for (int k = 0; k < steps; ++k) {
      give_gradients(*run.parameters[r], rank.rank(), k);
      if (stepping == Stepping::shared) {
        torch_support::sum_gradients_and_step(rank, *run.parameters[r], *run.optimizers[r]);
      } else {
        torch_support::sum_gradients(rank, *run.parameters[r]);
        run.optimizers[r]->step();
      }
    }
    return {};
  });
  REQUIRE_MESSAGE(s.ok(), (s.ok() ? "" : s.error().to_string()));
  return run;
}

const torch::optim::AdamWParamState& state_of(const torch::optim::AdamW& optimizer, const torch::Tensor& p) {
  return static_cast<const torch::optim::AdamWParamState&>(*optimizer.state().at(torch_support::optimizer_state_key(p)));
}

}  // namespace

TEST_CASE("sum_gradients_and_step on thread ranks gives every rank the parameters of summing and stepping apart, to the bit") {
  for (int ranks : {2, 3}) {
    CAPTURE(ranks);
    const Run shared = train(ranks, 6, Stepping::shared, true);
    const Run apart = train(ranks, 6, Stepping::apart, true);
    const Parameters fresh;
    for (int r = 0; r < ranks; ++r) {
      CAPTURE(r);
      const Parameters& got = *shared.parameters[static_cast<std::size_t>(r)];
      const Parameters& want = *apart.parameters[0];
      CHECK(got.bias.equal(want.bias));
      CHECK(got.conv.equal(want.conv));
      CHECK(got.large.equal(want.large));
      CHECK(got.unused.equal(want.unused));  // no gradient: stepped with zeros (weight decay), as after sum_gradients
      CHECK(!got.unused.equal(fresh.unused));
      CHECK(!got.large.equal(fresh.large));
      CHECK(got.conv.strides() == want.conv.strides());  // stepped in place, in its own layout
      const auto& optimizer = *shared.optimizers[static_cast<std::size_t>(r)];
      CHECK(state_of(optimizer, got.large).step() == 6);
    }
    // Rank 0's moments are every element's; the other ranks' were never written (the work was shared).
    const Parameters& rank0 = *shared.parameters[0];
    const auto moments_equal = [&](const torch::Tensor& mine, const torch::Tensor& reference) {
      const auto& a = state_of(*shared.optimizers[0], mine);
      const auto& b = state_of(*apart.optimizers[0], reference);
      return a.exp_avg().equal(b.exp_avg()) && a.exp_avg_sq().equal(b.exp_avg_sq());
    };
    CHECK(moments_equal(rank0.bias, apart.parameters[0]->bias));
    CHECK(moments_equal(rank0.conv, apart.parameters[0]->conv));
    CHECK(moments_equal(rank0.large, apart.parameters[0]->large));
    const auto& other = state_of(*shared.optimizers[1], shared.parameters[1]->large);
    CHECK(other.exp_avg().abs().max().item<float>() == 0);
  }
}

TEST_CASE("sum_gradients_and_step is sum_gradients then step with libtorch's AdamW, and on one process") {
  const Run shared = train(2, 4, Stepping::shared, false);
  const Run apart = train(2, 4, Stepping::apart, false);
  for (std::size_t r = 0; r < 2; ++r) {
    CHECK(shared.parameters[r]->large.equal(apart.parameters[r]->large));
    CHECK(shared.parameters[r]->conv.equal(apart.parameters[r]->conv));
    CHECK(state_of(*shared.optimizers[r], shared.parameters[r]->large).exp_avg().abs().max().item<float>() > 0);
  }
  Parameters one, reference;
  FusedAdamW one_optimizer(one.parameters(), options()), reference_optimizer(reference.parameters(), options());
  Collective alone(DistributedOptions{});
  for (int k = 0; k < 3; ++k) {
    give_gradients(one, 0, k);
    give_gradients(reference, 0, k);
    torch_support::sum_gradients_and_step(alone, one, one_optimizer);
    reference_optimizer.step();
  }
  CHECK(one.large.equal(reference.large));
  CHECK(!one.large.equal(Parameters().large));
}
