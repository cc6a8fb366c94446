#include "channels_last_pass.hpp"

#include "inference/compiled_layers.hpp"
#include "networks.hpp"

#include "bvhtok/torch_support/onednn_conv.hpp"

namespace bvhtok::codec {

namespace {

// One layer on x (N, C, 1, L) channels-last; an undefined tensor for a layer of another kind.
torch::Tensor layer_channels_last(const torch::nn::Module& layer, const torch::Tensor& x) {
  if (const auto* c = layer.as<torch::nn::Conv1dImpl>()) return torch_support::conv_along_length(*c, x);
  if (layer.as<torch::nn::ReLUImpl>()) return torch::relu(x);
  if (const auto* block = layer.as<ResidualBlockImpl>())
    return x + torch_support::conv_along_length(*block->mix, torch::relu(torch_support::conv_along_length(*block->dilated, torch::relu(x))));
  if (is_nearest_upsample_x2(layer)) return torch::upsample_nearest2d(x, std::vector<std::int64_t>{1, 2 * x.size(3)});
  return {};
}

}  // namespace

torch::Tensor forward_channels_last(torch::nn::Sequential layers, const torch::Tensor& x) {
  if (x.dim() != 3) return layers->forward(x);
  torch::Tensor y = x.unsqueeze(2).contiguous(at::MemoryFormat::ChannelsLast);  // (N, C, 1, L), C innermost
  for (auto layer = layers->begin(); layer != layers->end(); ++layer) {
    const auto next = std::next(layer);
    if (const auto* conv = polyphase_pair(*layer->ptr(), next != layers->end() ? next->ptr().get() : nullptr)) {
      y = upsample_then_conv(y, *conv);
      layer = next;
      continue;
    }
    torch::Tensor out = layer_channels_last(*layer->ptr(), y);
    if (!out.defined()) return layers->forward(x);  // a layer this pass does not know: the plain pass
    y = out;
  }
  return y.squeeze(2);
}

}  // namespace bvhtok::codec
