// One optimisation step of a FusedAdamW, prepared and not yet run (internal to torch_support:
// fused_adamw.cpp prepares it, and runs it on one rank; sharded_step.cpp runs it across thread ranks).
#pragma once

#include <torch/torch.h>

#include <vector>

#include "adamw_update.hpp"

namespace bvhtok::torch_support {

/// The spans of one step over a FusedAdamW's parameters, the terms they point to, and the copies of
/// gradients they read (those that were in another layout than their parameter's).
struct AdamWPass {
  std::vector<AdamWTerms> terms;  ///< one per parameter stepped; reserved up front (spans point into it)
  std::vector<AdamWSpan> spans;   ///< runs of at most kAdamWSpan elements, in the optimizer's parameter order
  std::vector<torch::Tensor> gradients;
};

/// The most elements of one span: 64 KiB of each array.
constexpr std::int64_t kAdamWSpan = 1 << 14;

}  // namespace bvhtok::torch_support
