// The stride-1, kernel-3 convolutions of training as Winograd F(4,3) (winograd_transforms.hpp): half
// the multiply-adds of the direct products in all three passes (internal to torch_support;
// conv_along_length chooses it where it pays).
#pragma once

#include <torch/torch.h>

#include <cstdint>

#include "bvhtok/torch_support/onednn_conv.hpp"

namespace bvhtok::torch_support {

/// Whether a convolution with `weight` (C_out, C_in, 1, K) over `length` frames with geometry `g`
/// (in either precision) is one Winograd runs (3 taps, stride 1, padding = dilation) and one where it pays:
/// its products at most 80 % of the direct ones' (3 per output frame); short windows at a large
/// dilation are mostly padding, and stay direct. The same in both precisions: with the transforms
/// vectorised, bfloat16 Winograd is faster than the direct products at the codec's 90- and 128-channel
/// layers too (at W = 256 a bf16 training step 0.5 ms faster than with those layers direct).
bool winograd_pays(std::int64_t length, const torch::Tensor& weight, ConvAlongLength g);

/// conv2d(x, weight, bias, 1, (0, d), (1, d)) in training for x (N, C_in, 1, L) and weight
/// (C_out, C_in, 1, 3), both float32, as Winograd products of `precision` (float32, or bfloat16 with
/// float32 sums), with its backward pass; the result (N, C_out, 1, L) channels-last in `precision`.
torch::Tensor winograd_conv(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                            std::int64_t dilation, c10::ScalarType precision);

}  // namespace bvhtok::torch_support
