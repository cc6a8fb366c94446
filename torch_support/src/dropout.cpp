#include "bvhtok/torch_support/dropout.hpp"

#include <ATen/CPUGeneratorImpl.h>

namespace bvhtok::torch_support {

namespace {
thread_local at::Generator* current_generator = nullptr;
}  // namespace

DropoutSeed::DropoutSeed(std::uint64_t seed)
    : generator_(at::make_generator<at::CPUGeneratorImpl>(seed)), outer_(current_generator) {
  current_generator = &generator_;
}

DropoutSeed::~DropoutSeed() { current_generator = outer_; }

std::uint64_t rank_dropout_seed(std::uint64_t step_seed, int rank) {
  std::uint64_t z = step_seed + 0x9e3779b97f4a7c15ull * (static_cast<std::uint64_t>(rank) + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

DropoutImpl::DropoutImpl(double p) : probability(p) {
  TORCH_CHECK(p >= 0 && p < 1, "dropout probability must be in [0, 1), got ", p);
}

torch::Tensor DropoutImpl::forward(const torch::Tensor& x) {
  if (!is_training() || probability == 0) return x;
  const c10::optional<at::Generator> generator =
      current_generator ? c10::optional<at::Generator>(*current_generator) : c10::nullopt;
  // What libtorch's CPU dropout computes (x times a Bernoulli(1 - p) mask scaled by 1 / (1 - p)), with the mask's generator ours.
  torch::Tensor keep = torch::empty_like(x, at::MemoryFormat::Preserve).bernoulli_(1 - probability, generator);
  keep.div_(1 - probability);
  return x * keep;
}

}  // namespace bvhtok::torch_support
