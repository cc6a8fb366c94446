// The encoder and decoder of the tokenizer (T2M-GPT topology, see NetworkConfig): 1D convolutions
// over time, features as channels. Shapes: encoder (N, P, T) -> (N, d, T / 2^s); decoder back.
#pragma once

#include <torch/torch.h>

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
struct EncoderImpl : torch::nn::Module {
  EncoderImpl(const NetworkConfig& config, int feature_size);
  torch::Tensor forward(const torch::Tensor& x) { return layers->forward(x); }
  torch::nn::Sequential layers;
};
TORCH_MODULE(Encoder);

/// Latents (N, code_dim, T / 2^downsample_steps) -> window of features (N, P, T).
struct DecoderImpl : torch::nn::Module {
  DecoderImpl(const NetworkConfig& config, int feature_size);
  torch::Tensor forward(const torch::Tensor& z) { return layers->forward(z); }
  torch::nn::Sequential layers;
};
TORCH_MODULE(Decoder);

}  // namespace bvhtok::codec
