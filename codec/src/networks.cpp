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

EncoderImpl::EncoderImpl(const NetworkConfig& c, int feature_size) {
  layers->push_back(conv(feature_size, c.width, 3, 1, 1));
  layers->push_back(torch::nn::ReLU());
  for (int step = 0; step < c.downsample_steps; ++step) {
    layers->push_back(conv(c.width, c.width, 4, 2, 1));
    append_residual_stack(layers, c.width, c.residual_depth, c.dilation_growth);
  }
  layers->push_back(conv(c.width, c.code_dim, 3, 1, 1));
  register_module("layers", layers);
}

namespace {
std::int64_t option(const torch::ExpandingArray<1>& a) { return (*a)[0]; }
}  // namespace

torch::Tensor EncoderImpl::blocked_conv(const torch::Tensor& x, const torch::nn::Conv1dImpl& conv) {
  const auto* padding = c10::get_if<torch::ExpandingArray<1>>(&conv.options.padding());
  const std::vector<std::int64_t> pad{0, option(*padding)}, stride{1, option(conv.options.stride())},
      dilation{1, option(conv.options.dilation())};
  PackedWeight& packed = packed_[&conv];
  if (!packed.weight.defined() || packed.version != conv.weight._version()) {
    packed.weight = torch::mkldnn_reorder_conv2d_weight(conv.weight.detach().unsqueeze(2).contiguous().to_mkldnn(), pad,
                                                        stride, dilation, 1);
    packed.version = conv.weight._version();
  }
  const torch::Tensor bias = conv.bias.defined() ? conv.bias.detach() : torch::Tensor();
  return torch::mkldnn_convolution(x, packed.weight, bias, pad, stride, dilation, 1);
}

torch::Tensor EncoderImpl::forward(const torch::Tensor& x) {
  if (is_training() || torch::GradMode::is_enabled() || !at::hasMKLDNN() || x.scalar_type() != torch::kFloat)
    return forward_plain(x);
  // Every layer must be one the blocked pass knows (zero-padded convolutions, ReLU, residual blocks).
  for (const auto& layer : *layers) {
    const auto* conv = layer.ptr()->as<torch::nn::Conv1dImpl>();
    const bool plain_conv = conv && c10::get_if<torch::ExpandingArray<1>>(&conv->options.padding()) &&
                            c10::get_if<torch::enumtype::kZeros>(&conv->options.padding_mode()) &&
                            conv->options.groups() == 1;
    if (!plain_conv && !layer.ptr()->as<torch::nn::ReLUImpl>() && !layer.ptr()->as<ResidualBlockImpl>()) return forward_plain(x);
  }
  torch::Tensor h = x.contiguous().unsqueeze(2).to_mkldnn();  // (N, C, 1, T), blocked
  for (const auto& layer : *layers) {
    if (const auto* conv = layer.ptr()->as<torch::nn::Conv1dImpl>()) {
      h = blocked_conv(h, *conv);
    } else if (layer.ptr()->as<torch::nn::ReLUImpl>()) {
      h = torch::relu(h);
    } else {
      const auto* block = layer.ptr()->as<ResidualBlockImpl>();
      h = h + blocked_conv(torch::relu(blocked_conv(torch::relu(h), *block->dilated)), *block->mix);
    }
  }
  return h.to_dense().squeeze(2);
}

DecoderImpl::DecoderImpl(const NetworkConfig& c, int feature_size) {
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

torch::Tensor DecoderImpl::forward(const torch::Tensor& z) {
  if (is_training()) return forward_plain(z);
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
