// The encoder and decoder of the tokenizer (T2M-GPT topology, see NetworkConfig): 1D convolutions
// over time, features as channels. Shapes: encoder (N, P, T) -> (N, d, T / 2^s); decoder back.
#pragma once

#include <torch/torch.h>

#include <memory>
#include <mutex>

#include "bvhtok/codec/codec_config.hpp"
#include "conv_program.hpp"

namespace bvhtok::codec {

/// A ConvProgram of a layer stack, compiled on first use and again when the weights change; one
/// caller at a time runs it.
class CompiledLayers {
 public:
  explicit CompiledLayers(int input_channels) : input_channels_(input_channels) {}
  /// The program for `layers` as they are now, or nullptr where no program can run them.
  ConvProgram* get(const torch::nn::Sequential& layers);
  /// program(layers)->run(x), or an undefined tensor where no program can run them.
  torch::Tensor run(const torch::nn::Sequential& layers, const torch::Tensor& x);

 private:
  ConvProgram* current(const torch::nn::Sequential& layers);  // with mutex_ held
  int input_channels_;
  bool unsupported_ = false;
  std::unique_ptr<ConvProgram> program_;
  std::mutex mutex_;
};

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
/// In eval mode without gradients (tokenizing) the pass runs as a ConvProgram (conv_program.hpp:
/// oneDNN's blocked layout throughout, fused ReLUs and residual sums, Winograd F(4,3)), compiled
/// once and again after the weights change. The same result up to float32 round-off (tested
/// against forward_plain); the plain pass where the program cannot run.
struct EncoderImpl : torch::nn::Module {
  EncoderImpl(const NetworkConfig& config, int feature_size);
  torch::Tensor forward(const torch::Tensor& x);
  /// The plain layer-by-layer pass (what training uses), for comparison.
  torch::Tensor forward_plain(const torch::Tensor& x) { return layers->forward(x); }
  /// The compiled inference pass, compiled on first use (nullptr where it cannot run).
  ConvProgram* program();
  torch::nn::Sequential layers;

 private:
  CompiledLayers compiled_;
};
TORCH_MODULE(Encoder);

/// Latents (N, code_dim, T / 2^downsample_steps) -> window of features (N, P, T).
/// In eval mode without gradients the pass runs as a ConvProgram like the encoder's (the upsampling
/// folded into the next convolution's Winograd input transform). With gradients in eval mode each
/// "nearest x2 upsample, then Conv1d(k3)" runs as its polyphase equivalent (two k2 convolutions at
/// the low rate, interleaved): the same result with a third fewer multiply-adds.
struct DecoderImpl : torch::nn::Module {
  DecoderImpl(const NetworkConfig& config, int feature_size);
  torch::Tensor forward(const torch::Tensor& z);
  /// The plain layer-by-layer pass (what training uses), for comparison.
  torch::Tensor forward_plain(const torch::Tensor& z) { return layers->forward(z); }
  /// The compiled inference pass, compiled on first use (nullptr where it cannot run).
  ConvProgram* program();
  torch::nn::Sequential layers;

 private:
  torch::Tensor forward_polyphase(const torch::Tensor& z);
  CompiledLayers compiled_;
};

/// conv(upsample_nearest_x2(x)) for a k3, stride 1, padding 1 convolution, computed at x's rate.
torch::Tensor upsample_then_conv(const torch::Tensor& x, const torch::nn::Conv1dImpl& conv);
TORCH_MODULE(Decoder);

}  // namespace bvhtok::codec
