// Convolutions along the length of (N, C, 1, L) tensors in the channels-last layout, as the codec's
// training pass runs its Conv1d layers (codec/src/channels_last_pass.cpp), with the weight gradient of
// training as one matrix product. oneDNN 2.6's bfloat16 backward-weights kernel runs these shapes (16
// to 64 frames, 256 to 512 channels) at about a third of its float32 kernel's speed, so under autocast
// it took as long as in float32 while the forward and input-gradient passes halved; in float32 the
// product is also faster than its backward-weights kernel, and the weight is put in the channels-last
// layout once for both passes rather than by libtorch in each.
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
/// (C_out, C_in, 1, K), the result (N, C_out, 1, L_out):
/// - under bfloat16 autocast with gradients, on a processor with bfloat16 instructions (cpu_has_bf16),
///   with a bias: autocast's bfloat16 convolution forward (its result bfloat16) and input gradient, and
///   the weight's gradient as one product of bfloat16 matrices (the output gradient against x's
///   unfolded taps) with float32 sums and result, for the weight's float32 master copy; the bias's
///   gradient summed in float32;
/// - with gradients, without autocast, all float32 with a bias: torch::conv2d's forward and input
///   gradient (the same values), the weight gradient as the same product in float32;
/// - otherwise torch::conv2d itself.
torch::Tensor conv_along_length(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                                ConvAlongLength geometry);

/// `conv` (a Conv1d with numeric padding) applied to x (N, C_in, 1, L) channels-last, as above.
torch::Tensor conv_along_length(const torch::nn::Conv1dImpl& conv, const torch::Tensor& x);

}  // namespace bvhtok::torch_support
