#include "bvhtok/torch_support/stochastic_rounding.hpp"

#include <ATen/Parallel.h>

#include "bvhtok/base/bfloat16.hpp"

namespace bvhtok::torch_support {

namespace {

struct RoundingState {
  bool active = false;
  std::uint64_t seed = 0, count = 0;  // count: the streams handed out in this scope
};
thread_local RoundingState state;

// splitmix64's output function: well-mixed 64-bit streams from consecutive counts.
std::uint64_t mixed(std::uint64_t x) {
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

}  // namespace

StochasticRounding::StochasticRounding(std::uint64_t seed)
    : was_active_(state.active), was_seed_(state.seed), was_count_(state.count) {
  state = {true, mixed(seed), 0};
}

StochasticRounding::~StochasticRounding() { state = {was_active_, was_seed_, was_count_}; }

std::optional<std::uint64_t> next_rounding_stream() {
  if (!state.active) return std::nullopt;
  return mixed(state.seed + 0x9e3779b97f4a7c15ull * ++state.count);
}

torch::Tensor round_stochastically(const torch::Tensor& values, std::uint64_t stream) {
  TORCH_CHECK(values.scalar_type() == torch::kFloat && values.is_non_overlapping_and_dense(),
              "round_stochastically: float32 values dense in memory expected");
  torch::Tensor rounded = torch::empty_strided(values.sizes(), values.strides(), values.options().dtype(torch::kBFloat16));
  const float* in = values.data_ptr<float>();
  auto* out = static_cast<std::uint16_t*>(rounded.data_ptr());
  at::parallel_for(0, values.numel(), 1 << 14, [&](std::int64_t begin, std::int64_t end) {
    round_to_bfloat16_stochastic(in + begin, end - begin, out + begin, stream, begin);
  });
  return rounded;
}

}  // namespace bvhtok::torch_support
