// torch_support::FusedAdamW: libtorch's AdamW as one pass per step. It must step the same way
// (within float32 rounding), keep the same state, and read and write the same archives.
// libtorch defines a CHECK macro of its own: include it first and let doctest define CHECK last.
#include <torch/torch.h>
#undef CHECK
#include <doctest/doctest.h>

#include <sstream>
#include <vector>

#include "bvhtok/torch_support/fused_adamw.hpp"

using bvhtok::torch_support::FusedAdamW;

namespace {

// Parameters of several sizes: a bias, a small matrix, one over several work items (1 << 14
// elements each), and one that never gets a gradient.
std::vector<torch::Tensor> make_parameters() {
  torch::manual_seed(7);
  std::vector<torch::Tensor> p{torch::randn({17}), torch::randn({64, 48}), torch::randn({96, 90, 5}), torch::randn({8})};
  for (torch::Tensor& t : p) t.requires_grad_(true);
  return p;
}

torch::optim::AdamWOptions options(bool amsgrad = false) {
  return torch::optim::AdamWOptions(2e-3).betas({0.9, 0.95}).weight_decay(0.05).eps(1e-8).amsgrad(amsgrad);
}

// Gives every parameter but the last the gradient of step `k` (the same for any optimizer), then
// steps. `strided`: the large parameter's gradient in a transposed layout.
void step(torch::optim::Optimizer& optimizer, std::vector<torch::Tensor>& p, int k, bool strided = false) {
  torch::manual_seed(1000 + k);
  for (std::size_t i = 0; i + 1 < p.size(); ++i) {
    torch::Tensor g = torch::randn(p[i].sizes()) * (0.1 + static_cast<double>(i)) + 0.01 * k;
    if (strided && p[i].dim() == 3) g = g.permute({2, 1, 0}).contiguous().permute({2, 1, 0});
    p[i].mutable_grad() = g;
  }
  optimizer.step();
}

// The largest difference, relative to b's largest magnitude (moments cross zero, so elementwise
// relative differences say little there).
double max_relative_difference(const torch::Tensor& a, const torch::Tensor& b) {
  return ((a - b).abs().max() / b.abs().max()).item<double>();
}

}  // namespace

TEST_CASE("FusedAdamW steps as libtorch's AdamW, for every parameter size and gradient layout") {
  for (bool strided : {false, true}) {
    std::vector<torch::Tensor> fused_p = make_parameters(), plain_p = make_parameters();
    FusedAdamW fused(fused_p, options());
    torch::optim::AdamW plain(plain_p, options());
    for (int k = 0; k < 40; ++k) {
      step(fused, fused_p, k, strided);
      step(plain, plain_p, k, strided);
    }
    for (std::size_t i = 0; i < fused_p.size(); ++i) {
      CAPTURE(i);
      CHECK(max_relative_difference(fused_p[i], plain_p[i]) < 1e-6);
      CHECK(!fused_p[i].equal(make_parameters()[i]) == (i + 1 < fused_p.size()));  // stepped, but for the one without a gradient
    }
    // The same state: step counts and moments.
    for (std::size_t i = 0; i + 1 < fused_p.size(); ++i) {
      const auto key = c10::guts::to_string(fused_p[i].unsafeGetTensorImpl());
      const auto plain_key = c10::guts::to_string(plain_p[i].unsafeGetTensorImpl());
      const auto& a = static_cast<const torch::optim::AdamWParamState&>(*fused.state().at(key));
      const auto& b = static_cast<const torch::optim::AdamWParamState&>(*plain.state().at(plain_key));
      CHECK(a.step() == 40);
      CHECK(b.step() == 40);
      CHECK(max_relative_difference(a.exp_avg(), b.exp_avg()) < 1e-6);
      CHECK(max_relative_difference(a.exp_avg_sq(), b.exp_avg_sq()) < 1e-6);
    }
    CHECK(fused.state().size() == 3);  // none for the parameter without a gradient, as libtorch
  }
}

TEST_CASE("FusedAdamW steps a channels-last parameter, whatever its gradient's layout") {
  // The codec's convolution weights are stored taps-major (strides K in, 1, in).
  for (bool gradient_in_own_layout : {true, false}) {
    CAPTURE(gradient_in_own_layout);
    torch::manual_seed(3);
    const torch::Tensor start = torch::randn({64, 48, 3});
    torch::Tensor fused_p = start.unsqueeze(2).contiguous(at::MemoryFormat::ChannelsLast).squeeze(2).requires_grad_(true);
    torch::Tensor plain_p = start.clone().requires_grad_(true);
    REQUIRE_FALSE(fused_p.is_contiguous());
    FusedAdamW fused(std::vector<torch::Tensor>{fused_p}, options());
    torch::optim::AdamW plain(std::vector<torch::Tensor>{plain_p}, options());
    for (int k = 0; k < 20; ++k) {
      torch::manual_seed(50 + k);
      const torch::Tensor g = torch::randn({64, 48, 3});
      fused_p.mutable_grad() = gradient_in_own_layout ? torch::empty_like(fused_p).copy_(g) : g.clone();
      plain_p.mutable_grad() = g.clone();
      fused.step();
      plain.step();
    }
    CHECK(fused_p.strides() == torch::IntArrayRef{144, 1, 48});  // stepped in place, in its own layout
    CHECK(max_relative_difference(fused_p, plain_p) < 1e-6);
    const auto& state = static_cast<const torch::optim::AdamWParamState&>(
        *fused.state().at(c10::guts::to_string(fused_p.unsafeGetTensorImpl())));
    CHECK(state.exp_avg().strides() == fused_p.strides());
  }
}

TEST_CASE("FusedAdamW moves each stepped parameter's version on, as in-place operations do") {
  // What caches a parameter's values (the codec's compiled inference program) rebuilds on a new version.
  std::vector<torch::Tensor> p = make_parameters();
  FusedAdamW fused(p, options());
  std::vector<std::uint32_t> before;
  for (const torch::Tensor& t : p) before.push_back(t._version());
  step(fused, p, 0);
  for (std::size_t i = 0; i + 1 < p.size(); ++i) CHECK(p[i]._version() > before[i]);
  CHECK(p.back()._version() == before.back());  // no gradient, not stepped
}

TEST_CASE("FusedAdamW's update differs when a term of it is wrong") {
  // The comparison above can fail: libtorch's AdamW with another beta2 (or no weight decay) is caught.
  // Measured: the fused and plain steps differ by about 6e-8 of the largest weight, beta2 0.96 by 2.6e-5.
  std::vector<torch::Tensor> fused_p = make_parameters(), other_p = make_parameters(), decay_p = make_parameters();
  FusedAdamW fused(fused_p, options());
  torch::optim::AdamW other(other_p, options().betas({0.9, 0.96}));
  torch::optim::AdamW no_decay(decay_p, options().weight_decay(0));
  for (int k = 0; k < 10; ++k) {
    step(fused, fused_p, k);
    step(other, other_p, k);
    step(no_decay, decay_p, k);
  }
  CHECK(max_relative_difference(fused_p[1], other_p[1]) > 1e-5);
  CHECK(max_relative_difference(fused_p[1], decay_p[1]) > 1e-5);
}

TEST_CASE("FusedAdamW and AdamW read each other's archives and go on alike") {
  std::vector<torch::Tensor> fused_p = make_parameters();
  FusedAdamW fused(fused_p, options());
  for (int k = 0; k < 5; ++k) step(fused, fused_p, k);
  std::stringstream archive;
  {
    torch::serialize::OutputArchive out;
    fused.save(out);
    out.save_to(archive);
  }
  std::vector<torch::Tensor> plain_p;
  for (const torch::Tensor& t : fused_p) plain_p.push_back(t.detach().clone().requires_grad_(true));
  torch::optim::AdamW plain(plain_p, options());
  std::vector<torch::Tensor> fresh_p;  // the same weights, without the archive's moments
  for (const torch::Tensor& t : fused_p) fresh_p.push_back(t.detach().clone().requires_grad_(true));
  torch::optim::AdamW fresh(fresh_p, options());
  {
    torch::serialize::InputArchive in;
    in.load_from(archive);
    plain.load(in);
  }
  for (int k = 5; k < 15; ++k) {
    step(fused, fused_p, k);
    step(plain, plain_p, k);
    step(fresh, fresh_p, k);
  }
  for (std::size_t i = 0; i < fused_p.size(); ++i) CHECK(max_relative_difference(fused_p[i], plain_p[i]) < 1e-6);
  CHECK(max_relative_difference(fused_p[1], fresh_p[1]) > 1e-5);  // the moments were read, not started over
}

TEST_CASE("FusedAdamW with amsgrad is libtorch's step exactly") {
  std::vector<torch::Tensor> fused_p = make_parameters(), plain_p = make_parameters();
  FusedAdamW fused(fused_p, options(true));
  torch::optim::AdamW plain(plain_p, options(true));
  for (int k = 0; k < 5; ++k) {
    step(fused, fused_p, k);
    step(plain, plain_p, k);
  }
  for (std::size_t i = 0; i < fused_p.size(); ++i) CHECK(fused_p[i].equal(plain_p[i]));
}
