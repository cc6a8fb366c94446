#include "networks.hpp"

namespace bvhtok::codec {

namespace {
torch::nn::Conv1d conv(int in, int out, int kernel, int stride = 1, int padding = 0, int dilation = 1) {
  return torch::nn::Conv1d(torch::nn::Conv1dOptions(in, out, kernel).stride(stride).padding(padding).dilation(dilation));
}
}  // namespace

ResidualBlockImpl::ResidualBlockImpl(int width, int dilation)
    : dilated(register_module("dilated", conv(width, width, 3, 1, dilation, dilation))),
      mix(register_module("mix", conv(width, width, 1))) {}

torch::Tensor ResidualBlockImpl::forward(const torch::Tensor& x) {
  return x + mix(torch::relu(dilated(torch::relu(x))));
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

ConvProgram* CompiledLayers::current(const torch::nn::Sequential& layers) {
  if (unsupported_) return nullptr;
  if (!program_ || !program_->current(layers)) {
    program_ = ConvProgram::compile(layers, input_channels_);
    unsupported_ = !program_;
  }
  return program_.get();
}

ConvProgram* CompiledLayers::get(const torch::nn::Sequential& layers) {
  std::lock_guard<std::mutex> lock(mutex_);
  return current(layers);
}

torch::Tensor CompiledLayers::run(const torch::nn::Sequential& layers, const torch::Tensor& x) {
  std::lock_guard<std::mutex> lock(mutex_);  // one caller at a time compiles and runs the program
  ConvProgram* program = current(layers);
  if (!program) return {};
  try {
    return program->run(x);
  } catch (const std::exception&) {
    return {};  // e.g. a primitive oneDNN lacks on this processor: the layers give the answer (or the error)
  }
}

namespace {
bool inference_pass(const torch::nn::Module& m, const torch::Tensor& x) {
  return !m.is_training() && !torch::GradMode::is_enabled() && x.scalar_type() == torch::kFloat && x.dim() == 3;
}
}  // namespace

ConvProgram* EncoderImpl::program() { return compiled_.get(layers); }

torch::Tensor EncoderImpl::forward(const torch::Tensor& x) {
  if (inference_pass(*this, x))
    if (torch::Tensor y = compiled_.run(layers, x); y.defined()) return y;
  return forward_plain(x);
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

torch::Tensor upsample_then_conv(const torch::Tensor& x, const torch::nn::Conv1dImpl& conv) {
  // With u = upsample(x): out[2t] = w0 x[t-1] + (w1 + w2) x[t], out[2t+1] = (w0 + w1) x[t] + w2 x[t+1].
  const torch::Tensor& w = conv.weight;  // (out, in, 3)
  const torch::Tensor w0 = w.select(2, 0), w1 = w.select(2, 1), w2 = w.select(2, 2);
  const torch::Tensor even = torch::stack({w0, w1 + w2}, 2), odd = torch::stack({w0 + w1, w2}, 2);
  const std::int64_t out = w.size(0), length = x.size(2);
  const torch::Tensor bias = conv.bias.defined() ? torch::cat({conv.bias, conv.bias}) : torch::Tensor();
  const torch::Tensor y = torch::conv1d(x, torch::cat({even, odd}, 0), bias, 1, 1);  // (N, 2 out, L + 1)
  return torch::stack({y.slice(1, 0, out).slice(2, 0, length), y.slice(1, out, 2 * out).slice(2, 1, length + 1)}, 3)
      .reshape({x.size(0), out, 2 * length});
}

ConvProgram* DecoderImpl::program() { return compiled_.get(layers); }

torch::Tensor DecoderImpl::forward(const torch::Tensor& z) {
  if (is_training()) return forward_plain(z);
  if (inference_pass(*this, z))
    if (torch::Tensor y = compiled_.run(layers, z); y.defined()) return y;
  return forward_polyphase(z);
}

torch::Tensor DecoderImpl::forward_polyphase(const torch::Tensor& z) {
  torch::Tensor x = z;
  auto layer = layers->begin();
  while (layer != layers->end()) {
    const auto next = std::next(layer);
    const auto* conv = next != layers->end() ? next->ptr()->as<torch::nn::Conv1dImpl>() : nullptr;
    const auto* padding = conv ? c10::get_if<torch::ExpandingArray<1>>(&conv->options.padding()) : nullptr;
    if (layer->ptr()->as<torch::nn::UpsampleImpl>() && conv && padding && (**padding)[0] == 1 &&
        (*conv->options.kernel_size())[0] == 3 && (*conv->options.stride())[0] == 1 &&
        (*conv->options.dilation())[0] == 1) {
      x = upsample_then_conv(x, *conv);
      layer = std::next(next);
      continue;
    }
    x = layer->forward(x);
    layer = next;
  }
  return x;
}

}  // namespace bvhtok::codec
