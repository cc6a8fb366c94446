// Convolutions along the length of (N, C, 1, L) tensors in the channels-last layout, as the codec's
// training pass runs its Conv1d layers (codec/src/channels_last_pass.cpp), with the three passes of
// training as matrix products on oneDNN's matmul (which runs these shapes near the processor's peak;
// for layers of fewer than 64 channels in or out only the weight gradient, the rest on oneDNN's
// convolutions):
// the output is the input's unfolded taps (N L_out, K C_in) times the weight's (K C_in, C_out), the
// input gradient the output gradient times the weight, folded back onto the frames, and the weight
// gradient the output gradient against the unfolded taps. The stride-1 kernel-3 convolutions run as
// Winograd F(4,3) where that pays: half the multiply-adds (src/winograd_conv.hpp says where: in both
// precisions at any width, not at dilations that leave mostly padding). oneDNN 2.6's
// bfloat16 backward-weights kernel runs these shapes (16 to 64 frames, 256 to 512 channels) at about a
// third of its float32 kernel's speed, and libtorch's convolutions reorder their operands around every
// call.
#pragma once

#include <torch/torch.h>

#include <cstdint>

namespace bvhtok::torch_support {

/// Stride, padding (frames added at both ends) and dilation of a convolution along L, in frames.
struct ConvAlongLength {
  std::int64_t stride = 1;
  std::int64_t padding = 0;
  std::int64_t dilation = 1;
};

/// Whether conv_along_length runs its bfloat16 products now: gradients on, bfloat16 autocast on this
/// thread, and a processor with bfloat16 instructions.
bool bf16_training_products();

/// conv2d(x, weight, bias, (1, stride), (0, padding), (1, dilation)) for x (N, C_in, 1, L) and weight
/// (C_out, C_in, 1, K), the result (N, C_out, 1, L_out) channels-last:
/// - under bfloat16 autocast with gradients, on a processor with bfloat16 instructions (cpu_has_bf16),
///   with a bias: products of bfloat16 operands with float32 sums, the output and input gradient
///   rounded to bfloat16 as autocast's convolution gives them (to nearest; stochastically within a
///   StochasticRounding scope, stochastic_rounding.hpp), the weight's gradient float32 for its
///   float32 master copy, the bias's gradient summed in float32;
/// - with gradients, without autocast, all float32 with a bias: the same products in float32;
/// - in both, a stride-1 kernel-3 "same" convolution where Winograd pays is its F(4,3) form, within
///   float32 round-off (about 1e-6 of the largest value) of the direct one;
/// - otherwise (no gradients, an empty batch) torch::conv2d itself.
torch::Tensor conv_along_length(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                                ConvAlongLength geometry);

/// `conv` (a Conv1d with numeric padding) applied to x (N, C_in, 1, L) channels-last, as above.
torch::Tensor conv_along_length(const torch::nn::Conv1dImpl& conv, const torch::Tensor& x);

}  // namespace bvhtok::torch_support
