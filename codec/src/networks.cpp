#include "networks.hpp"

#include "channels_last_pass.hpp"

namespace bvhtok::codec {

namespace {
// A Conv1d whose weight (out, in, K) is stored taps-major (strides K in, 1, in): the channels-last layout
// that the training pass's convolutions read (torch_support::conv_along_length), so that neither pass
// copies the weight there and its gradient arrives in the same layout. The values are the usual
// initialisation's.
torch::nn::Conv1d conv(int in, int out, int kernel, int stride = 1, int padding = 0, int dilation = 1) {
  torch::nn::Conv1d c(torch::nn::Conv1dOptions(in, out, kernel).stride(stride).padding(padding).dilation(dilation));
  torch::NoGradGuard no_grad;
  c->weight.set_data(c->weight.unsqueeze(2).contiguous(at::MemoryFormat::ChannelsLast).squeeze(2));
  return c;
}
}  // namespace

ResidualBlockImpl::ResidualBlockImpl(int width, int dilation)
    : dilated(register_module("dilated", conv(width, width, 3, 1, dilation, dilation))),
      mix(register_module("mix", conv(width, width, 1))) {}

torch::Tensor ResidualBlockImpl::forward(const torch::Tensor& x) {
  return x + mix(torch::relu(dilated(torch::relu(x))));  // (N, W, L) -> (N, W, L)
}

void append_residual_stack(torch::nn::Sequential& layers, int width, int depth, int growth) {
  for (int i = depth - 1; i >= 0; --i) {
    int dilation = 1;
    for (int k = 0; k < i; ++k) dilation *= growth;
    layers->push_back(ResidualBlock(width, dilation));
  }
}

EncoderImpl::EncoderImpl(const NetworkConfig& c, int feature_size) : compiled_(feature_size) {
  layers->push_back(conv(feature_size, c.width, 3, 1, 1));
  layers->push_back(torch::nn::ReLU());
  for (int step = 0; step < c.downsample_steps; ++step) {
    layers->push_back(conv(c.width, c.width, 4, 2, 1));
    append_residual_stack(layers, c.width, c.residual_depth, c.dilation_growth);
  }
  layers->push_back(conv(c.width, c.code_dim, 3, 1, 1));
  register_module("layers", layers);
}

torch::Tensor EncoderImpl::forward(const torch::Tensor& x) { return forward_channels_last(layers, x); }

ConvProgram* EncoderImpl::program() { return compiled_.get(layers); }

torch::Tensor EncoderImpl::infer(const torch::Tensor& x) {
  if (is_inference_pass(*this, x))
    if (torch::Tensor y = compiled_.run(layers, x); y.defined()) return y;
  return forward(x);
}

DecoderImpl::DecoderImpl(const NetworkConfig& c, int feature_size) : compiled_(c.code_dim) {
  layers->push_back(conv(c.code_dim, c.width, 3, 1, 1));
  layers->push_back(torch::nn::ReLU());
  for (int step = 0; step < c.downsample_steps; ++step) {
    append_residual_stack(layers, c.width, c.residual_depth, c.dilation_growth);
    layers->push_back(torch::nn::Upsample(torch::nn::UpsampleOptions().scale_factor(std::vector<double>{2.0}).mode(torch::kNearest)));
    layers->push_back(conv(c.width, c.width, 3, 1, 1));
  }
  layers->push_back(conv(c.width, c.width, 3, 1, 1));
  layers->push_back(torch::nn::ReLU());
  layers->push_back(conv(c.width, feature_size, 3, 1, 1));
  register_module("layers", layers);
}

torch::Tensor DecoderImpl::forward(const torch::Tensor& z) { return forward_channels_last(layers, z); }

ConvProgram* DecoderImpl::program() { return compiled_.get(layers); }

torch::Tensor DecoderImpl::infer(const torch::Tensor& z) {
  if (is_training()) return forward(z);
  if (is_inference_pass(*this, z))
    if (torch::Tensor y = compiled_.run(layers, z); y.defined()) return y;
  return forward_polyphase(layers, z);
}

}  // namespace bvhtok::codec
