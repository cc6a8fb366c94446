// The training pass of the encoder and decoder: their layer stacks run with the activations in the
// channels-last layout, which oneDNN's convolutions read and write directly, forward and backward.
#pragma once

#include <torch/torch.h>

namespace bvhtok::codec {

/// layers->forward(x) for x (N, C, L), with gradients, computed
/// - with the activations as (N, C, 1, L) tensors in the channels-last layout (C innermost): libtorch
///   then hands oneDNN's convolutions, forward and backward, their own layout, instead of reordering
///   every activation and gradient to and from oneDNN's blocked layout around each of them (5999
///   reorders in 30 steps at width 256, a fifth of the convolutions' time);
/// - with each "nearest x2 Upsample, then Conv1d(k3, stride 1, padding 1)" as upsample_then_conv (a
///   third fewer multiply-adds there);
/// - through torch_support::conv_along_length (under bf16 autocast: the weight gradients as bf16
///   matrix products with float32 sums).
/// The same values up to float32 round-off; the result is (N, C', L') with channels-last strides
/// (stride 1 along C'). A layer it does not know (anything but Conv1d, ReLU, ResidualBlock and nearest
/// x2 Upsample) makes it the plain layers->forward(x).
torch::Tensor forward_channels_last(torch::nn::Sequential layers, const torch::Tensor& x);

}  // namespace bvhtok::codec
