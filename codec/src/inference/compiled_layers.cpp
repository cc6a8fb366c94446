#include "inference/compiled_layers.hpp"

#include <ATen/autocast_mode.h>

#include "bvhtok/torch_support/onednn_conv.hpp"

namespace bvhtok::codec {

bool is_inference_pass(const torch::nn::Module& module, const torch::Tensor& x) {
  return !module.is_training() && !torch::GradMode::is_enabled() && x.scalar_type() == torch::kFloat && x.dim() == 3;
}

ConvProgram* CompiledLayers::current(const torch::nn::Sequential& layers, bool bfloat16) {
  if (unsupported_) return nullptr;
  std::unique_ptr<ConvProgram>& program = bfloat16 ? bfloat16_program_ : program_;
  if (!program || !program->current(layers)) {
    program = ConvProgram::compile(layers, input_channels_, bfloat16);
    unsupported_ = !program;
  }
  return program.get();
}

ConvProgram* CompiledLayers::get(const torch::nn::Sequential& layers) {
  std::lock_guard<std::mutex> lock(mutex_);
  return current(layers, at::autocast::is_cpu_enabled());
}

torch::Tensor CompiledLayers::run(const torch::nn::Sequential& layers, const torch::Tensor& x) {
  std::lock_guard<std::mutex> lock(mutex_);  // one caller at a time compiles and runs the program
  ConvProgram* program = current(layers, at::autocast::is_cpu_enabled());
  if (!program) return {};
  try {
    return program->run(x);
  } catch (const std::exception&) {
    return {};  // e.g. a primitive oneDNN lacks on this processor: the layers give the answer (or the error)
  }
}

const torch::nn::Conv1dImpl* polyphase_pair(const torch::nn::Module& layer, const torch::nn::Module* next) {
  const auto* conv = next ? next->as<torch::nn::Conv1dImpl>() : nullptr;
  const auto* padding = conv ? c10::get_if<torch::ExpandingArray<1>>(&conv->options.padding()) : nullptr;
  const bool pair = is_nearest_upsample_x2(layer) && padding && (**padding)[0] == 1 &&
                    (*conv->options.kernel_size())[0] == 3 && (*conv->options.stride())[0] == 1 &&
                    (*conv->options.dilation())[0] == 1;
  return pair ? conv : nullptr;
}

namespace {
// y (N, 2 out, 1, L + 1) channels-last, the two phases side by side (even outputs in channels [0, out)
// at frames 0..L-1, odd ones in [out, 2 out) at frames 1..L) -> (N, out, 1, 2 L) channels-last, the
// frames interleaved. Its backward writes the phases' gradients into one tensor (slicing and stacking
// would allocate and zero a full-size gradient per slice).
struct InterleavePhases : torch::autograd::Function<InterleavePhases> {
  static torch::Tensor forward(torch::autograd::AutogradContext*, const torch::Tensor& y) {
    const std::int64_t out = y.size(1) / 2, length = y.size(3) - 1;
    const torch::Tensor frames = y.permute({0, 2, 3, 1});  // (N, 1, L + 1, 2 out), the order of its memory
    return torch::stack({frames.slice(2, 0, length).slice(3, 0, out), frames.slice(2, 1, length + 1).slice(3, out, 2 * out)}, 3)
        .reshape({y.size(0), 1, 2 * length, out})
        .permute({0, 3, 1, 2});
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext*, torch::autograd::variable_list grads) {
    const torch::Tensor& g = grads[0];  // (N, out, 1, 2 L)
    const std::int64_t n = g.size(0), out = g.size(1), length = g.size(3) / 2;
    const torch::Tensor phases = g.permute({0, 2, 3, 1}).reshape({n, 1, length, 2, out});
    torch::Tensor frames = torch::empty({n, 1, length + 1, 2 * out}, g.options().memory_format(at::MemoryFormat::Contiguous));
    frames.slice(2, 0, length).slice(3, 0, out).copy_(phases.select(3, 0));
    frames.slice(2, 1, length + 1).slice(3, out, 2 * out).copy_(phases.select(3, 1));
    frames.slice(2, length, length + 1).slice(3, 0, out).zero_();  // the frames no output reads
    frames.slice(2, 0, 1).slice(3, out, 2 * out).zero_();
    return {frames.permute({0, 3, 1, 2})};  // (N, 2 out, 1, L + 1) channels-last
  }
};
}  // namespace

torch::Tensor upsample_then_conv(const torch::Tensor& x, const torch::nn::Conv1dImpl& conv) {
  // With u = upsample(x): out[2t] = w0 x[t-1] + (w1 + w2) x[t], out[2t+1] = (w0 + w1) x[t] + w2 x[t+1].
  const torch::Tensor& w = conv.weight;  // (out, in, 3)
  const torch::Tensor w0 = w.select(2, 0), w1 = w.select(2, 1), w2 = w.select(2, 2);
  const torch::Tensor even = torch::stack({w0, w1 + w2}, 2), odd = torch::stack({w0 + w1, w2}, 2);
  const torch::Tensor both = torch::cat({even, odd}, 0);  // (2 out, in, 2)
  const std::int64_t out = w.size(0), length = x.size(-1);
  const torch::Tensor bias = conv.bias.defined() ? torch::cat({conv.bias, conv.bias}) : torch::Tensor();
  if (x.dim() == 4)  // (N, C, 1, L) channels-last
    return InterleavePhases::apply(torch_support::conv_along_length(x, both.unsqueeze(2), bias, {1, 1, 1}));
  const torch::Tensor y = torch::conv1d(x, both, bias, 1, 1);  // (N, 2 out, L + 1)
  return torch::stack({y.slice(1, 0, out).slice(2, 0, length), y.slice(1, out, 2 * out).slice(2, 1, length + 1)}, 3)
      .reshape({x.size(0), out, 2 * length});
}

torch::Tensor forward_polyphase(torch::nn::Sequential layers, const torch::Tensor& input) {
  torch::Tensor x = input;
  auto layer = layers->begin();
  while (layer != layers->end()) {
    const auto next = std::next(layer);
    if (const auto* conv = polyphase_pair(*layer->ptr(), next != layers->end() ? next->ptr().get() : nullptr)) {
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
