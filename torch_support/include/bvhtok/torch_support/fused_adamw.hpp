// AdamW as one pass over memory: libtorch's AdamW::step runs six to nine tensor operations per
// parameter (each a pass over its moments, some allocating), about a tenth of a codec training step.
#pragma once

#include <torch/torch.h>

#include <string>
#include <vector>

namespace bvhtok::torch_support {

/// torch::optim::AdamW with the same options, state (AdamWParamState: step, exp_avg, exp_avg_sq) and
/// archives, so checkpoints move freely between the two, whose step() updates every float32
/// parameter, with its two moments, in one parallel pass:
///   p <- p (1 - lr wd);  m <- b1 m + (1 - b1) g;  v <- b2 v + (1 - b2) g^2;
///   p <- p - lr / (1 - b1^t) * m / (sqrt(v) / sqrt(1 - b2^t) + eps)
/// in float32, in the order of libtorch's operations. A parameter may have any dense layout (the
/// codec's convolution weights are channels-last); its moments take the same, and a gradient in
/// another layout is copied into it first.
/// Each stepped parameter's version counter moves on, as after libtorch's in-place operations (the
/// codec's compiled inference program rebuilds itself on that).
/// With amsgrad, a closure, or a parameter that is not a dense float32 tensor, it is libtorch's own
/// step.
/// The key of parameter `p`'s state in a libtorch optimizer's state() map (its TensorImpl's address),
/// as libtorch's optimizers and FusedAdamW file it.
inline std::string optimizer_state_key(const torch::Tensor& p) { return c10::guts::to_string(p.unsafeGetTensorImpl()); }

struct AdamWPass;  // one prepared step (src/adamw_pass.hpp)

class FusedAdamW : public torch::optim::AdamW {
 public:
  using torch::optim::AdamW::AdamW;

  /// One optimisation step over every parameter that has a gradient; returns an undefined tensor.
  torch::Tensor step(LossClosure closure = nullptr) override;

  /// The first half of step(): advances the step count of every parameter with a gradient (creating
  /// its moments at the first) and fills `pass` with the spans that update it; false (nothing
  /// changed) where the fused pass cannot take these parameters. Running every span of the pass with
  /// adamw_update is the rest of the step (torch_support's sum_gradients_and_step runs them across
  /// thread ranks).
  bool prepare_pass(AdamWPass& pass);

 private:
  /// Whether every parameter with a gradient can take the fused pass.
  bool fusable(const LossClosure& closure) const;
};

}  // namespace bvhtok::torch_support
