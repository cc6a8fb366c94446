#include "inference/compiled_layers.hpp"

#include <ATen/Parallel.h>
#include <ATen/autocast_mode.h>

#include <cstring>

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
// frames interleaved. The forward copies rows of `out` channels (libtorch's stack of the two strided
// slices takes its element-wise path, slower still for bfloat16 than for float32); its backward
// writes the phases' gradients into one tensor (slicing and stacking would allocate and zero a
// full-size gradient per slice).
struct InterleavePhases : torch::autograd::Function<InterleavePhases> {
  static torch::Tensor forward(torch::autograd::AutogradContext*, const torch::Tensor& phases) {
    const torch::Tensor y = phases.contiguous(at::MemoryFormat::ChannelsLast);
    const std::int64_t n = y.size(0), out = y.size(1) / 2, length = y.size(3) - 1;
    torch::Tensor frames = torch::empty({n, out, 1, 2 * length}, y.options().memory_format(at::MemoryFormat::ChannelsLast));
    const std::size_t row = static_cast<std::size_t>(out) * y.element_size();
    const auto* from = static_cast<const char*>(y.data_ptr());  // (N, L + 1, 2 out) in memory
    auto* to = static_cast<char*>(frames.data_ptr());            // (N, 2 L, out) in memory
    at::parallel_for(0, n * length, 16, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t i = begin; i < end; ++i) {
        const std::int64_t clip = i / length, t = i % length;
        const char* source = from + static_cast<std::size_t>(clip * (length + 1) + t) * 2 * row;
        std::memcpy(to + static_cast<std::size_t>(2 * i) * row, source, row);                   // even: frame t, channels [0, out)
        std::memcpy(to + static_cast<std::size_t>(2 * i + 1) * row, source + 3 * row, row);      // odd: frame t + 1, [out, 2 out)
      }
    });
    return frames;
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

// The two k2 phases' weights (2 out, in, 2) of a k3 weight w (out, in, 3) applied after a nearest x2
// upsampling: with u = upsample(x), out[2t] = w0 x[t-1] + (w1 + w2) x[t] (rows [0, out)) and
// out[2t+1] = (w0 + w1) x[t] + w2 x[t+1] (rows [out, 2 out)). The result's memory is (2 out, 2, in),
// the channels-last layout the training convolutions take. One pass over the weight each way, where
// stacking and concatenating the taps' strided views ran six tensor operations and their backward.
struct PolyphaseWeights : torch::autograd::Function<PolyphaseWeights> {
  static torch::Tensor forward(torch::autograd::AutogradContext*, const torch::Tensor& weight) {
    const torch::Tensor w = weight.permute({0, 2, 1}).contiguous();  // (out, 3, in)
    const std::int64_t out = w.size(0), in = w.size(2);
    torch::Tensor both = torch::empty({2 * out, 2, in}, w.options());
    const float* taps = w.data_ptr<float>();
    float* phases = both.data_ptr<float>();
    at::parallel_for(0, out, 16, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t o = begin; o < end; ++o) {
        const float *w0 = taps + o * 3 * in, *w1 = w0 + in, *w2 = w1 + in;
        float *even = phases + o * 2 * in, *odd = phases + (out + o) * 2 * in;
        for (std::int64_t c = 0; c < in; ++c) {
          even[c] = w0[c];
          even[in + c] = w1[c] + w2[c];
          odd[c] = w0[c] + w1[c];
          odd[in + c] = w2[c];
        }
      }
    });
    return both.permute({0, 2, 1});
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext*, torch::autograd::variable_list grads) {
    const torch::Tensor g = grads[0].permute({0, 2, 1}).to(torch::kFloat).contiguous();  // (2 out, 2, in)
    const std::int64_t out = g.size(0) / 2, in = g.size(2);
    torch::Tensor dw = torch::empty({out, 3, in}, g.options());
    const float* phases = g.data_ptr<float>();
    float* taps = dw.data_ptr<float>();
    at::parallel_for(0, out, 16, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t o = begin; o < end; ++o) {
        const float *even = phases + o * 2 * in, *odd = phases + (out + o) * 2 * in;
        float *w0 = taps + o * 3 * in, *w1 = w0 + in, *w2 = w1 + in;
        for (std::int64_t c = 0; c < in; ++c) {
          w0[c] = even[c] + odd[c];
          w1[c] = even[in + c] + odd[c];
          w2[c] = even[in + c] + odd[in + c];
        }
      }
    });
    return {dw.permute({0, 2, 1})};
  }
};
}  // namespace

torch::Tensor upsample_then_conv(const torch::Tensor& x, const torch::nn::Conv1dImpl& conv) {
  const torch::Tensor both = PolyphaseWeights::apply(conv.weight);  // (2 out, in, 2)
  const std::int64_t out = conv.weight.size(0), length = x.size(-1);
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
