// The encoder and decoder of the tokenizer (T2M-GPT topology, see NetworkConfig): 1D convolutions
// over time, features as channels. Shapes: encoder (N, P, T) -> (N, d, T / 2^s); decoder back.
#pragma once

#include <torch/torch.h>

#include <map>

#include "bvhtok/codec/codec_config.hpp"

namespace bvhtok::codec {

/// x + conv1x1(relu(dilated conv3(relu(x)))): one residual block at a fixed width.
struct ResidualBlockImpl : torch::nn::Module {
  ResidualBlockImpl(int width, int dilation);
  torch::Tensor forward(const torch::Tensor& x);
  torch::nn::Conv1d dilated{nullptr}, mix{nullptr};
};
TORCH_MODULE(ResidualBlock);

/// Appends `depth` residual blocks with dilations growth^(depth-1), ..., growth, 1 to `layers`.
void append_residual_stack(torch::nn::Sequential& layers, int width, int depth, int growth);

/// Window of features (N, P, T) -> latents (N, code_dim, T / 2^downsample_steps).
/// In eval mode without gradients (tokenizing) the pass keeps its activations in oneDNN's blocked
/// layout from the first convolution to the last, with each convolution's weights reordered for
/// oneDNN once (again after they change): the plain pass converts every activation to and from that
/// layout and reorders every weight at every call, which cost about a third of the time. Same
/// result (tested against forward_plain); the plain pass where oneDNN is missing.
struct EncoderImpl : torch::nn::Module {
  EncoderImpl(const NetworkConfig& config, int feature_size);
  torch::Tensor forward(const torch::Tensor& x);
  /// The plain layer-by-layer pass (what training uses), for comparison.
  torch::Tensor forward_plain(const torch::Tensor& x) { return layers->forward(x); }
  torch::nn::Sequential layers;

 private:
  struct PackedWeight {
    torch::Tensor weight;      // oneDNN-reordered (out, in, 1, k)
    std::int64_t version = -1; // the conv weight's version it was made from
  };
  torch::Tensor blocked_conv(const torch::Tensor& x, const torch::nn::Conv1dImpl& conv);
  std::map<const torch::nn::Conv1dImpl*, PackedWeight> packed_;
};
TORCH_MODULE(Encoder);

/// Latents (N, code_dim, T / 2^downsample_steps) -> window of features (N, P, T).
/// In eval mode each "nearest x2 upsample, then Conv1d(k3)" runs as its polyphase equivalent (two
/// k2 convolutions at the low rate, interleaved): the same result with a third fewer multiply-adds.
struct DecoderImpl : torch::nn::Module {
  DecoderImpl(const NetworkConfig& config, int feature_size);
  torch::Tensor forward(const torch::Tensor& z);
  /// The plain layer-by-layer pass (what training uses), for comparison.
  torch::Tensor forward_plain(const torch::Tensor& z) { return layers->forward(z); }
  torch::nn::Sequential layers;
};

/// conv(upsample_nearest_x2(x)) for a k3, stride 1, padding 1 convolution, computed at x's rate.
torch::Tensor upsample_then_conv(const torch::Tensor& x, const torch::nn::Conv1dImpl& conv);
TORCH_MODULE(Decoder);

}  // namespace bvhtok::codec
