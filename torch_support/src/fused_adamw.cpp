#include "bvhtok/torch_support/fused_adamw.hpp"

#include "adamw_pass.hpp"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace bvhtok::torch_support {

namespace {

// Whether t has p's sizes and its elements in the same memory order (strides equal where a size is not 1).
bool same_layout(const torch::Tensor& p, const torch::Tensor& t) {
  if (t.sizes() != p.sizes()) return false;
  for (std::int64_t d = 0; d < p.dim(); ++d)
    if (p.size(d) > 1 && p.stride(d) != t.stride(d)) return false;
  return true;
}

// The values of t in a new tensor with p's strides (p dense).
torch::Tensor in_layout_of(const torch::Tensor& p, const torch::Tensor& t) {
  return torch::empty_like(p, torch::MemoryFormat::Preserve).copy_(t);
}

}  // namespace

bool FusedAdamW::fusable(const LossClosure& closure) const {
  if (closure) return false;
  for (const auto& group : param_groups_) {
    if (static_cast<const torch::optim::AdamWOptions&>(group.options()).amsgrad()) return false;
    for (const auto& p : group.params()) {
      if (!p.grad().defined()) continue;
      const torch::Tensor& g = p.grad();
      if (p.scalar_type() != torch::kFloat || g.scalar_type() != torch::kFloat || !p.is_non_overlapping_and_dense() ||
          g.is_sparse() || g.sizes() != p.sizes())
        return false;
    }
  }
  return true;
}

bool FusedAdamW::prepare_pass(AdamWPass& pass) {
  if (!fusable(nullptr)) return false;
  torch::NoGradGuard no_grad;
  std::size_t parameters = 0;
  for (const auto& group : param_groups_) parameters += group.params().size();
  pass.terms.reserve(parameters);  // spans point into it
  for (auto& group : param_groups_) {
    const auto& options = static_cast<const torch::optim::AdamWOptions&>(group.options());
    const double beta1 = std::get<0>(options.betas()), beta2 = std::get<1>(options.betas());
    for (auto& p : group.params()) {
      if (!p.grad().defined()) continue;
      std::unique_ptr<torch::optim::OptimizerParamState>& slot = state_[optimizer_state_key(p)];
      if (!slot) {
        auto fresh = std::make_unique<torch::optim::AdamWParamState>();
        fresh->step(0);
        fresh->exp_avg(torch::zeros_like(p, torch::MemoryFormat::Preserve));  // p's strides
        fresh->exp_avg_sq(torch::zeros_like(p, torch::MemoryFormat::Preserve));
        slot = std::move(fresh);
      }
      auto& state = static_cast<torch::optim::AdamWParamState&>(*slot);
      // The pass reads p, its gradient and its moments as flat arrays in one order: p's strides.
      if (!same_layout(p, state.exp_avg())) state.exp_avg(in_layout_of(p, state.exp_avg()));
      if (!same_layout(p, state.exp_avg_sq())) state.exp_avg_sq(in_layout_of(p, state.exp_avg_sq()));
      state.step(state.step() + 1);
      const double correction1 = 1 - std::pow(beta1, static_cast<double>(state.step()));
      const double correction2 = 1 - std::pow(beta2, static_cast<double>(state.step()));
      pass.terms.push_back({static_cast<float>(1 - options.lr() * options.weight_decay()), static_cast<float>(beta1),
                            static_cast<float>(1 - beta1), static_cast<float>(beta2), static_cast<float>(1 - beta2),
                            static_cast<float>(std::sqrt(correction2)), static_cast<float>(options.eps()),
                            static_cast<float>(-options.lr() / correction1)});
      p.unsafeGetTensorImpl()->bump_version();  // written through its pointer: what caches its values sees the change
      float* param = p.data_ptr<float>();
      const torch::Tensor& g = same_layout(p, p.grad()) ? p.grad() : pass.gradients.emplace_back(in_layout_of(p, p.grad()));
      const float* grad = g.data_ptr<float>();
      float* m = state.exp_avg().data_ptr<float>();
      float* v = state.exp_avg_sq().data_ptr<float>();
      for (std::int64_t at = 0; at < p.numel(); at += kAdamWSpan)
        pass.spans.push_back({param + at, grad + at, m + at, v + at, std::min(kAdamWSpan, p.numel() - at), &pass.terms.back()});
    }
  }
  return true;
}

torch::Tensor FusedAdamW::step(LossClosure closure) {
  AdamWPass pass;
  if (closure || !prepare_pass(pass)) return torch::optim::AdamW::step(closure);
  at::parallel_for(0, static_cast<std::int64_t>(pass.spans.size()), 1, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t i = begin; i < end; ++i) adamw_update(pass.spans[static_cast<std::size_t>(i)]);
  });
  return {};
}

}  // namespace bvhtok::torch_support
