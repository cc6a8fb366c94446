// Stochastic rounding of the bfloat16 values a training pass stores. Rounding to nearest is
// deterministic: the same training windows, seen again with nearly the same weights, get the same
// rounding errors, and these add up step after step into a bias of the gradient. Late in codec
// training, summed over 100 steps, the difference between the bf16 and the float32 gradients is
// 35-50 % of the summed gradient itself, and it is coherent (it grows 1.5-2x faster than the
// square root of the steps would let random errors grow). Rounded stochastically, each value's
// error has mean zero and a fresh draw each time: no bias. The codec can round its encoder's
// training pass so (training.stochastic_rounding, codec/src/vqvae.hpp); on its held-out protocol
// that has not shown a clear gain (the README's bfloat16 paragraph), so it is off by default.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <optional>

namespace bvhtok::torch_support {

/// Within its scope, on this thread, the training convolutions (onednn_conv.hpp) round the bfloat16
/// values they store stochastically (base/bfloat16.hpp): their outputs, their input gradients in the
/// backward pass, and the operands Winograd transforms; weights stay rounded to nearest. Random
/// streams come from `seed` and the order of the convolutions, so a run is repeatable. Does nothing
/// to float32 convolutions; scopes nest (the inner one's seed holds within it).
class StochasticRounding {
 public:
  explicit StochasticRounding(std::uint64_t seed);
  ~StochasticRounding();
  StochasticRounding(const StochasticRounding&) = delete;
  StochasticRounding& operator=(const StochasticRounding&) = delete;

 private:
  bool was_active_;
  std::uint64_t was_seed_, was_count_;
};

/// A fresh random stream for one rounded buffer, within a StochasticRounding scope on this thread;
/// nullopt outside one (round to nearest).
std::optional<std::uint64_t> next_rounding_stream();

/// `values` (float32, non-overlapping and dense in memory: contiguous in some layout, channels-last
/// included) as bfloat16 of the same sizes and strides, rounded stochastically with the random
/// stream `stream` (value i of its memory with rounding_noise(stream, i)), on libtorch's threads.
torch::Tensor round_stochastically(const torch::Tensor& values, std::uint64_t stream);

}  // namespace bvhtok::torch_support
