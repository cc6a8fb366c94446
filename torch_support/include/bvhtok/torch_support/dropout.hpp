// Dropout whose masks a training rank draws from a generator of its own (libtorch's torch::nn::Dropout
// draws from the one default generator of the process: ranks that are threads would share it, and the
// masks would depend on which thread draws first).
#pragma once

#include <torch/torch.h>

#include <cstdint>

namespace bvhtok::torch_support {

/// While alive, the Dropout modules run on this thread draw their masks from a generator seeded with
/// `seed` (a scope per training step: the masks then depend on the seed only, not on thread timing,
/// and a resumed run draws the same ones). Scopes nest; without one, Dropout draws from libtorch's
/// default generator as torch::nn::Dropout does.
class DropoutSeed {
 public:
  explicit DropoutSeed(std::uint64_t seed);
  ~DropoutSeed();
  DropoutSeed(const DropoutSeed&) = delete;
  DropoutSeed& operator=(const DropoutSeed&) = delete;

 private:
  at::Generator generator_;
  at::Generator* outer_;  // the scope this one hides, restored at its end
};

/// The seed of rank `rank`'s dropout masks in a step whose ranks all drew `step_seed` from the run's
/// generator: distinct ranks get unrelated masks (a splitmix64 mix of the two).
std::uint64_t rank_dropout_seed(std::uint64_t step_seed, int rank);

/// torch::nn::Dropout's function: in training, each element zeroed with probability p and the others
/// scaled by 1 / (1 - p); the identity in eval mode or at p = 0. Masks from the innermost DropoutSeed.
struct DropoutImpl : torch::nn::Module {
  explicit DropoutImpl(double probability);
  torch::Tensor forward(const torch::Tensor& x);
  double probability;
};
TORCH_MODULE(Dropout);

}  // namespace bvhtok::torch_support
