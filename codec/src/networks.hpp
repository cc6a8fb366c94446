// The encoder and decoder of the tokenizer of S. Lu and A. Feng, "The DeepMotion entry to the GENEA
// Challenge 2022", ICMI '22, ACM, doi:10.1145/3536221.3558059 (section 4.2), in the topology of
// J. Zhang et al., "T2M-GPT: Generating Human Motion from Textual Descriptions with Discrete
// Representations", CVPR 2023, arXiv:2301.06052 (see NetworkConfig): 1D convolutions
// over time, features as channels. Shapes: encoder (N, P, T) -> (N, d, T / 2^s); decoder back.
// forward() is the plain layer-by-layer pass (training, gradients); infer() is the inference pass,
// which runs on the engine in inference/ (oneDNN program, polyphase upsampling) for the same result.
#pragma once

#include <torch/torch.h>

#include "bvhtok/codec/codec_config.hpp"
#include "inference/compiled_layers.hpp"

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
  /// The layer-by-layer pass of training (and gradients): forward_channels_last.
  torch::Tensor forward(const torch::Tensor& x);
  /// The inference pass: in eval mode without gradients a ConvProgram (conv_program.hpp: oneDNN's
  /// blocked layout throughout, fused ReLUs and residual sums, Winograd F(4,3)), compiled once and
  /// again after the weights change; the same result as forward() up to float32 round-off. Elsewhere,
  /// or where the program cannot run, forward().
  torch::Tensor infer(const torch::Tensor& x);
  /// The compiled inference pass, compiled on first use (nullptr where it cannot run).
  ConvProgram* program();
  torch::nn::Sequential layers;

 private:
  CompiledLayers compiled_;
};
TORCH_MODULE(Encoder);

/// Latents (N, code_dim, T / 2^downsample_steps) -> window of features (N, P, T).
struct DecoderImpl : torch::nn::Module {
  DecoderImpl(const NetworkConfig& config, int feature_size);
  /// The layer-by-layer pass of training (and gradients): forward_channels_last.
  torch::Tensor forward(const torch::Tensor& z);
  /// The inference pass: in eval mode without gradients a ConvProgram like the encoder's (the
  /// upsampling folded into the next convolution's Winograd input transform); in eval mode with
  /// gradients, or where the program cannot run, forward_polyphase (the same result with a third fewer
  /// multiply-adds); in training mode forward().
  torch::Tensor infer(const torch::Tensor& z);
  /// The compiled inference pass, compiled on first use (nullptr where it cannot run).
  ConvProgram* program();
  torch::nn::Sequential layers;

 private:
  CompiledLayers compiled_;
};
TORCH_MODULE(Decoder);

}  // namespace bvhtok::codec
