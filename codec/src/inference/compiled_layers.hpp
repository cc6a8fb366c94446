// The inference engine of the codec's convolution stacks, as the encoder and decoder use it: a
// ConvProgram (conv_program.hpp) compiled for a torch layer stack on first use and again when its weights
// change, and the polyphase form of "nearest x2 upsample, then Conv1d(k3)" for eval passes with gradients.
#pragma once

#include <torch/torch.h>

#include <memory>
#include <mutex>

#include "inference/conv_program.hpp"

namespace bvhtok::codec {

/// Whether `x` may take the compiled inference pass of `module`: eval mode, no gradients, float32 (N, C, T).
bool is_inference_pass(const torch::nn::Module& module, const torch::Tensor& x);

/// A ConvProgram of a layer stack, compiled on first use and again when the weights change; one
/// caller at a time runs it. Within a torch_support::MixedPrecision scope (libtorch's CPU autocast)
/// the program compiled for bfloat16 runs instead.
class CompiledLayers {
 public:
  explicit CompiledLayers(int input_channels) : input_channels_(input_channels) {}
  /// The program for `layers` as they are now, or nullptr where no program can run them.
  ConvProgram* get(const torch::nn::Sequential& layers);
  /// program(layers)->run(x), or an undefined tensor where no program can run them.
  torch::Tensor run(const torch::nn::Sequential& layers, const torch::Tensor& x);

 private:
  ConvProgram* current(const torch::nn::Sequential& layers, bool bfloat16);  // with mutex_ held
  int input_channels_;
  bool unsupported_ = false;
  std::unique_ptr<ConvProgram> program_, bfloat16_program_;
  std::mutex mutex_;
};

/// next's Conv1d where `layer` is a nearest x2 Upsample and `next` a Conv1d(k3, stride 1, padding 1,
/// dilation 1): a pair upsample_then_conv computes; nullptr otherwise (or where next is nullptr).
const torch::nn::Conv1dImpl* polyphase_pair(const torch::nn::Module& layer, const torch::nn::Module* next);

/// conv(upsample_nearest_x2(x)) for a k3, stride 1, padding 1 convolution, computed at x's rate as two
/// k2 convolutions (a third fewer multiply-adds), with gradients: x (N, C, L) -> (N, out, 2 L), or
/// x (N, C, 1, L) in the channels-last layout -> (N, out, 1, 2 L) channels-last.
torch::Tensor upsample_then_conv(const torch::Tensor& x, const torch::nn::Conv1dImpl& conv);

/// `layers` applied to `x` with every "Upsample x2 nearest, then Conv1d(k3, stride 1, padding 1)" pair
/// run as upsample_then_conv: the same result as layers->forward(x) with a third fewer multiply-adds.
torch::Tensor forward_polyphase(torch::nn::Sequential layers, const torch::Tensor& x);

}  // namespace bvhtok::codec
