#include "inference/conv_program.hpp"

#include <ATen/Parallel.h>

#include <dnnl.hpp>

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "networks.hpp"
#include "inference/bfloat16.hpp"
#include "inference/winograd.hpp"

namespace bvhtok::codec {

namespace {
using winograd::kLanes;
using winograd::kTileInputs;
using Dims = dnnl::memory::dims;
using Tag = dnnl::memory::format_tag;
constexpr auto kF32 = dnnl::memory::data_type::f32;
constexpr auto kBF16 = dnnl::memory::data_type::bf16;

int padded(int channels) { return (channels + kLanes - 1) / kLanes * kLanes; }

dnnl::engine& cpu_engine() {
  static dnnl::engine engine(dnnl::engine::kind::cpu, 0);
  return engine;
}

std::vector<float> values_of(const torch::Tensor& t) {
  const torch::Tensor c = t.detach().to(torch::kFloat).contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

std::int64_t single(const torch::ExpandingArray<1>& a) { return (*a)[0]; }
}  // namespace

/// How a convolution runs: oneDNN directly, or as Winograd transforms around one grouped oneDNN
/// convolution (winograd.hpp).
enum class Scheme { Direct, Winograd43, Halving32 };

/// One convolution of the program, with the weights it was compiled from.
struct ConvProgram::Convolution {
  const torch::nn::Conv1dImpl* module = nullptr;
  int in = 0, out = 0, kernel = 1, stride = 1, padding = 0, dilation = 1;
  bool upsample = false;    // input repeated x2 in time (nearest) first
  bool relu = false;        // ReLU after
  bool accumulate = false;  // dst += conv(src): the residual sum
  std::vector<float> weight;  // (out, in, kernel) as torch holds it
  std::vector<float> bias;    // padded(out), zeros where there is none
  int in_padded() const { return padded(in); }
  int out_padded() const { return padded(out); }
  std::int64_t output_length(std::int64_t source_length) const {
    const std::int64_t length = upsample ? 2 * source_length : source_length;
    return (length + 2 * padding - dilation * (kernel - 1) - 1) / stride + 1;
  }
  /// How the convolution runs on a source of `source_length` frames: Winograd F(4,3) where it needs
  /// at most 80 % of the direct multiply-adds (its transforms cost the rest), F(3,2) for the
  /// frame-halving convolution, oneDNN's direct convolution otherwise.
  Scheme scheme(std::int64_t source_length) const {
    const std::int64_t length = upsample ? 2 * source_length : source_length;
    if (kernel == 3 && stride == 1 && padding == dilation &&
        10 * winograd::winograd_products(winograd::tiling(length, dilation)) <= 8 * winograd::direct_products(length, dilation))
      return Scheme::Winograd43;
    if (kernel == 4 && stride == 2 && padding == 1 && dilation == 1 && !upsample) return Scheme::Halving32;
    return Scheme::Direct;
  }
};

namespace {
/// The transformed problem of a Winograd scheme: tiles, products per tile, input channels per product.
struct WinogradShape {
  winograd::Tiling tiling;
  int rows = 0, group_in = 0;
  /// Floats of the transformed input and of the products for `windows` windows.
  std::int64_t input_size(std::int64_t windows) const { return rows * group_in * tiling.columns(windows); }
  std::int64_t product_size(std::int64_t windows, int out) const { return rows * out * tiling.columns(windows); }
  /// Multiply-adds of the products for `windows` windows.
  std::int64_t multiply_adds(std::int64_t windows, int out) const { return product_size(windows, out) * group_in; }
};
WinogradShape winograd_shape(const ConvProgram::Convolution& c, Scheme scheme, std::int64_t out_length) {
  if (scheme == Scheme::Winograd43) return {winograd::tiling(out_length, c.dilation), kTileInputs, c.in_padded()};
  return {winograd::halving::tiling(out_length), winograd::halving::kRows, 2 * c.in_padded()};
}
}  // namespace

/// One step: a convolution (index into convolutions_), or dst = max(0, src).
struct ConvProgram::Step {
  enum class Kind { Convolve, Relu } kind = Kind::Relu;
  int convolution = -1;
  int src = 0, dst = 0;  // values
};

/// Everything to run the program on `windows` windows of `length` frames: buffers (shared by
/// values that are never alive together) and oneDNN primitives.
struct ConvProgram::Plan {
  struct Value {
    int channels = 0;  // padded
    std::int64_t length = 0;
    float* data = nullptr;
    dnnl::memory memory;
  };
  struct Executable {
    Scheme scheme = Scheme::Direct;
    WinogradShape shape;  // Winograd schemes
    dnnl::primitive primitive;
    dnnl::memory weights, bias, upsampled;
    dnnl::memory rounded;  // bfloat16 program: the primitive's input, over the plan's `rounded` buffer
    std::int64_t rounded_count = 0;
  };
  std::int64_t windows = 0;
  std::vector<Value> values;
  std::vector<Executable> executables;  // per step (empty for ReLU steps)
  std::vector<dnnl::memory> buffers;    // the storage the values share
  dnnl::memory u, m;                    // Winograd scratch, sized for the largest convolution
  dnnl::memory rounded;                 // bfloat16 program: the convolutions' inputs in bfloat16, sized for the largest
  dnnl::stream stream{cpu_engine()};
  int output = 0;
};

ConvProgram::~ConvProgram() = default;

namespace {
// Reads a torch Conv1d into a program convolution; false when the program cannot run it.
bool read_convolution(const torch::nn::Conv1dImpl& conv, ConvProgram::Convolution& c) {
  const auto& o = conv.options;
  const auto* padding = c10::get_if<torch::ExpandingArray<1>>(&o.padding());
  if (!padding || !c10::get_if<torch::enumtype::kZeros>(&o.padding_mode()) || o.groups() != 1) return false;
  c.module = &conv;
  c.in = static_cast<int>(o.in_channels());
  c.out = static_cast<int>(o.out_channels());
  c.kernel = static_cast<int>(single(o.kernel_size()));
  c.stride = static_cast<int>(single(o.stride()));
  c.padding = static_cast<int>(single(*padding));
  c.dilation = static_cast<int>(single(o.dilation()));
  c.weight = values_of(conv.weight);
  c.bias.assign(c.out_padded(), 0.f);
  if (conv.bias.defined()) {
    const std::vector<float> b = values_of(conv.bias);
    std::copy(b.begin(), b.end(), c.bias.begin());
  }
  return true;
}

}  // namespace

bool is_nearest_upsample_x2(const torch::nn::Module& layer) {
  const auto* up = layer.as<torch::nn::UpsampleImpl>();
  if (!up) return false;
  const auto& o = up->options;
  return c10::get_if<torch::enumtype::kNearest>(&o.mode()) && o.scale_factor() && o.scale_factor()->size() == 1 &&
         (*o.scale_factor())[0] == 2.0 && !o.size();
}

std::unique_ptr<ConvProgram> ConvProgram::compile(const torch::nn::Sequential& layers, int input_channels, bool bfloat16) {
  std::unique_ptr<ConvProgram> p(new ConvProgram());
  p->bfloat16_ = bfloat16;
  p->input_channels_ = input_channels;
  int current = 0, channels = input_channels;
  bool upsample = false;
  // Appends `conv` reading value src; a new value unless accumulating into dst.
  auto convolve = [&](const torch::nn::Conv1dImpl& conv, int src, int dst, bool relu, bool accumulate) {
    Convolution c;
    if (!read_convolution(conv, c) || c.in != channels) return -1;
    c.relu = relu;
    c.accumulate = accumulate;
    c.upsample = std::exchange(upsample, false);
    if (dst < 0) dst = p->value_count_++;
    p->convolutions_.push_back(std::move(c));
    p->steps_.push_back({Step::Kind::Convolve, static_cast<int>(p->convolutions_.size()) - 1, src, dst});
    channels = conv.options.out_channels();
    return dst;
  };
  for (auto layer = layers->begin(); layer != layers->end(); ++layer) {
    const torch::nn::Module* module = layer->ptr().get();
    if (const auto* conv = module->as<torch::nn::Conv1dImpl>()) {
      const auto next = std::next(layer);
      const bool relu = next != layers->end() && next->ptr()->as<torch::nn::ReLUImpl>();
      if ((current = convolve(*conv, current, -1, relu, false)) < 0) return nullptr;
      if (relu) layer = next;
    } else if (module->as<torch::nn::ReLUImpl>()) {
      if (upsample) return nullptr;
      p->steps_.push_back({Step::Kind::Relu, -1, current, current});
    } else if (module->as<torch::nn::UpsampleImpl>()) {
      if (upsample || !is_nearest_upsample_x2(*module)) return nullptr;
      upsample = true;
    } else if (const auto* block = module->as<ResidualBlockImpl>()) {
      if (upsample) return nullptr;
      const int rectified = p->value_count_++;
      p->steps_.push_back({Step::Kind::Relu, -1, current, rectified});
      const int hidden = convolve(*block->dilated, rectified, -1, true, false);
      if (hidden < 0 || convolve(*block->mix, hidden, current, false, true) < 0) return nullptr;
    } else {
      return nullptr;
    }
  }
  if (upsample || p->convolutions_.empty()) return nullptr;
  p->output_channels_ = channels;
  for (const Convolution& c : p->convolutions_) p->weight_versions_.push_back(c.module->weight._version());
  return p;
}

bool ConvProgram::current(const torch::nn::Sequential& layers) const {
  std::size_t i = 0;
  for (const auto& layer : *layers) {
    std::vector<const torch::nn::Conv1dImpl*> convs;
    if (const auto* conv = layer.ptr()->as<torch::nn::Conv1dImpl>()) convs = {conv};
    if (const auto* block = layer.ptr()->as<ResidualBlockImpl>()) convs = {block->dilated.get(), block->mix.get()};
    for (const auto* conv : convs) {
      if (i >= convolutions_.size() || convolutions_[i].module != conv || weight_versions_[i] != conv->weight._version())
        return false;
      ++i;
    }
  }
  return i == convolutions_.size();
}

int ConvProgram::convolutions_run(bool winograd) const {
  int n = 0;
  for (const auto& [key, plan] : plans_)
    for (std::size_t s = 0; s < steps_.size(); ++s)
      n += steps_[s].kind == Step::Kind::Convolve && (plan->executables[s].scheme != Scheme::Direct) == winograd;
  return n;
}

std::vector<std::int64_t> ConvProgram::value_lengths(std::int64_t length) const {
  std::vector<std::int64_t> lengths(value_count_, 0);
  lengths[0] = length;
  for (const Step& step : steps_) {
    const std::int64_t source = lengths[step.src];
    const bool relu = step.kind == Step::Kind::Relu;
    const std::int64_t out = relu ? source : convolutions_[step.convolution].output_length(source);
    if (!relu && convolutions_[step.convolution].accumulate && out != lengths[step.dst])
      throw std::logic_error("convolution program: residual shapes differ");
    lengths[step.dst] = out;
    if (out < 1)
      throw std::invalid_argument("convolution program: a window of " + std::to_string(length) +
                                  " frames is too short for its layers");
  }
  return lengths;
}

namespace {
dnnl::memory::desc blocked(std::int64_t windows, int channels, std::int64_t length,
                           dnnl::memory::data_type type = kF32) {
  return dnnl::memory::desc(Dims{windows, channels, length}, type, Tag::nCw16c);
}

dnnl::memory reordered(dnnl::memory::desc plain, std::vector<float>& values, const dnnl::memory::desc& wanted,
                       dnnl::stream& stream) {
  dnnl::memory user(plain, cpu_engine(), values.data()), out(wanted, cpu_engine());
  dnnl::reorder(user, out).execute(stream, user, out);
  stream.wait();
  return out;
}

// oneDNN's convolution src -> dst with the given post-ops.
dnnl::convolution_forward::primitive_desc convolution_desc(const dnnl::memory::desc& src, const dnnl::memory::desc& weights,
                                                           const dnnl::memory::desc* bias, const dnnl::memory::desc& dst,
                                                           std::int64_t stride, std::int64_t dilation, std::int64_t pad_left,
                                                           std::int64_t pad_right, bool relu, bool accumulate) {
  const auto kind = dnnl::prop_kind::forward_inference;
  const auto algorithm = dnnl::algorithm::convolution_direct;
  const dnnl::convolution_forward::desc d =
      bias ? dnnl::convolution_forward::desc(kind, algorithm, src, weights, *bias, dst, {stride}, {dilation - 1},
                                             {pad_left}, {pad_right})
           : dnnl::convolution_forward::desc(kind, algorithm, src, weights, dst, {stride}, {dilation - 1}, {pad_left},
                                             {pad_right});
  dnnl::post_ops post;
  if (relu) post.append_eltwise(1.f, dnnl::algorithm::eltwise_relu, 0.f, 0.f);
  if (accumulate) post.append_sum(1.f);
  dnnl::primitive_attr attributes;
  attributes.set_post_ops(post);
  return dnnl::convolution_forward::primitive_desc(d, attributes, cpu_engine());
}
}  // namespace

ConvProgram::Plan& ConvProgram::plan(std::int64_t windows, std::int64_t length) {
  std::unique_ptr<Plan>& slot = plans_[{windows, length}];
  if (slot) return *slot;
  if (plans_.size() > 8) {  // odd batch sizes come and go: keep the cache small
    plans_.clear();
    return plan(windows, length);
  }
  auto plan = std::make_unique<Plan>();
  plan->windows = windows;
  plan->values.resize(value_count_);
  plan->values[0].channels = padded(input_channels_);
  plan->values[0].length = length;
  plan->executables.resize(steps_.size());
  // Shapes, and the last step that touches each value.
  const std::vector<std::int64_t> lengths = value_lengths(length);
  std::vector<int> last_use(value_count_, -1);
  std::int64_t scratch_u = 0, scratch_m = 0;
  for (std::size_t s = 0; s < steps_.size(); ++s) {
    const Step& step = steps_[s];
    Plan::Value& dst = plan->values[step.dst];
    dst.length = lengths[step.dst];
    if (step.kind == Step::Kind::Relu) {
      dst.channels = plan->values[step.src].channels;
    } else {
      const Convolution& c = convolutions_[step.convolution];
      if (c.accumulate && dst.channels != c.out_padded()) throw std::logic_error("convolution program: residual shapes differ");
      dst.channels = c.out_padded();
      if (const Scheme scheme = c.scheme(lengths[step.src]); scheme != Scheme::Direct) {
        const WinogradShape shape = winograd_shape(c, scheme, dst.length);
        scratch_u = std::max(scratch_u, shape.input_size(windows));
        scratch_m = std::max(scratch_m, shape.product_size(windows, c.out_padded()));
      }
    }
    last_use[step.src] = last_use[step.dst] = static_cast<int>(s);
  }
  plan->output = steps_.back().dst;
  // Storage: a value takes a free buffer of its size, and gives it back after its last use.
  std::multimap<std::int64_t, std::size_t> free_buffers;  // floats -> index into buffers
  std::vector<int> buffer_of(value_count_, -1);
  auto allocate = [&](int v) {
    Plan::Value& value = plan->values[v];
    const std::int64_t size = windows * value.channels * value.length;
    auto found = free_buffers.find(size);
    if (found == free_buffers.end()) {
      plan->buffers.emplace_back(dnnl::memory::desc(Dims{size}, kF32, Tag::x), cpu_engine());
      buffer_of[v] = static_cast<int>(plan->buffers.size()) - 1;
    } else {
      buffer_of[v] = static_cast<int>(found->second);
      free_buffers.erase(found);
    }
    value.data = static_cast<float*>(plan->buffers[buffer_of[v]].get_data_handle());
    value.memory = dnnl::memory(blocked(windows, value.channels, value.length), cpu_engine(), value.data);
  };
  allocate(0);
  for (std::size_t s = 0; s < steps_.size(); ++s) {
    const Step& step = steps_[s];
    if (buffer_of[step.dst] < 0) allocate(step.dst);
    for (int v : {step.src, step.dst})
      if (last_use[v] == static_cast<int>(s) && v != plan->output && buffer_of[v] >= 0) {
        free_buffers.emplace(windows * plan->values[v].channels * plan->values[v].length, buffer_of[v]);
        buffer_of[v] = -2;  // released (a value is never used again after its last step)
      }
  }
  if (scratch_u > 0) {  // a bfloat16 program's transforms write U into `rounded` instead
    if (!bfloat16_) plan->u = dnnl::memory(dnnl::memory::desc(Dims{scratch_u}, kF32, Tag::x), cpu_engine());
    plan->m = dnnl::memory(dnnl::memory::desc(Dims{scratch_m}, kF32, Tag::x), cpu_engine());
  }
  // Primitives and their weights.
  const auto input_type = bfloat16_ ? kBF16 : kF32;
  std::int64_t rounded_size = 0;
  for (std::size_t s = 0; s < steps_.size(); ++s) {
    const Step& step = steps_[s];
    if (step.kind != Step::Kind::Convolve) continue;
    Convolution& c = convolutions_[step.convolution];
    const Plan::Value& src = plan->values[step.src];
    const Plan::Value& dst = plan->values[step.dst];
    Plan::Executable& e = plan->executables[s];
    const int in = c.in_padded(), out = c.out_padded();
    e.scheme = c.scheme(src.length);
    if (e.scheme != Scheme::Direct) {
      e.shape = winograd_shape(c, e.scheme, dst.length);
      std::vector<float> transformed(static_cast<std::size_t>(e.shape.rows) * out * e.shape.group_in);
      if (e.scheme == Scheme::Winograd43)
        winograd::transform_weights(c.weight.data(), c.out, c.in, out, in, transformed.data());
      else
        winograd::halving::transform_weights(c.weight.data(), c.out, c.in, out, in, transformed.data());
      const std::int64_t columns = e.shape.tiling.columns(windows);
      const Dims weight_dims{e.shape.rows, out, e.shape.group_in, 1};
      const auto pd = convolution_desc(blocked(1, e.shape.rows * e.shape.group_in, columns, input_type),
                                       dnnl::memory::desc(weight_dims, input_type, Tag::any), nullptr,
                                       blocked(1, e.shape.rows * out, columns), 1, 1, 0, 0, false, false);
      e.primitive = dnnl::convolution_forward(pd);
      if (bfloat16_) e.rounded_count = e.shape.input_size(windows);
      rounded_size = std::max(rounded_size, e.rounded_count);
      e.weights = reordered(dnnl::memory::desc(weight_dims, kF32, Tag::goiw), transformed, pd.weights_desc(), plan->stream);
      continue;
    }
    std::vector<float> weight(static_cast<std::size_t>(out) * in * c.kernel, 0.f);
    for (int o = 0; o < c.out; ++o)
      for (int i = 0; i < c.in; ++i)
        std::copy_n(c.weight.data() + (static_cast<std::size_t>(o) * c.in + i) * c.kernel, c.kernel,
                    weight.data() + (static_cast<std::size_t>(o) * in + i) * c.kernel);
    const std::int64_t source = c.upsample ? 2 * src.length : src.length;
    const std::int64_t pad_right = (dst.length - 1) * c.stride + c.dilation * (c.kernel - 1) + 1 - source - c.padding;
    if (c.upsample) e.upsampled = dnnl::memory(blocked(windows, in, source), cpu_engine());
    const dnnl::memory::desc bias(Dims{out}, kF32, Tag::x);
    const auto pd = convolution_desc(blocked(windows, in, source, input_type),
                                     dnnl::memory::desc(Dims{out, in, c.kernel}, input_type, Tag::any), &bias,
                                     dst.memory.get_desc(), c.stride, c.dilation, c.padding, pad_right, c.relu, c.accumulate);
    e.primitive = dnnl::convolution_forward(pd);
    if (bfloat16_) e.rounded_count = windows * in * source;
    rounded_size = std::max(rounded_size, e.rounded_count);
    e.weights = reordered(dnnl::memory::desc(Dims{out, in, c.kernel}, kF32, Tag::oiw), weight, pd.weights_desc(), plan->stream);
    e.bias = dnnl::memory(bias, cpu_engine());
    std::copy(c.bias.begin(), c.bias.end(), static_cast<float*>(e.bias.get_data_handle()));
  }
  if (rounded_size > 0) {  // every bfloat16 input views the one buffer (the steps run one after another)
    plan->rounded = dnnl::memory(dnnl::memory::desc(Dims{rounded_size}, kBF16, Tag::x), cpu_engine());
    for (std::size_t s = 0; s < steps_.size(); ++s) {
      Plan::Executable& e = plan->executables[s];
      if (e.rounded_count == 0) continue;
      const Plan::Value& src = plan->values[steps_[s].src];
      const Convolution& c = convolutions_[steps_[s].convolution];
      const dnnl::memory::desc desc =
          e.scheme != Scheme::Direct
              ? blocked(1, e.shape.rows * e.shape.group_in, e.shape.tiling.columns(windows), kBF16)
              : blocked(windows, c.in_padded(), c.upsample ? 2 * src.length : src.length, kBF16);
      e.rounded = dnnl::memory(desc, cpu_engine(), plan->rounded.get_data_handle());
    }
  }
  slot = std::move(plan);
  return *slot;
}

namespace {
// A strided (n, channels, length) float tensor's data and strides, in floats.
struct Strided {
  float* data;
  std::int64_t window, channel, frame;
};

// Strided (n, channels, length) -> blocked (n, padded channels / 16, length, 16), zero-padded.
void to_blocked(const Strided& x, std::int64_t windows, int channels, std::int64_t length, float* out) {
  const int blocks = padded(channels) / kLanes;
  at::parallel_for(0, windows * blocks, 1, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t wb = begin; wb < end; ++wb) {
      const int first = static_cast<int>(wb % blocks) * kLanes, count = std::min(kLanes, channels - first);
      const float* in = x.data + wb / blocks * x.window + first * x.channel;
      float* o = out + wb * length * kLanes;
      for (std::int64_t t = 0; t < length; ++t)
        for (int lane = 0; lane < kLanes; ++lane)
          o[t * kLanes + lane] = lane < count ? in[t * x.frame + lane * x.channel] : 0.f;
    }
  });
}

// Blocked -> strided (n, channels, length), dropping the padded channels.
void from_blocked(const float* values, std::int64_t windows, int channels, std::int64_t length, const Strided& out) {
  const int blocks = padded(channels) / kLanes;
  at::parallel_for(0, windows * blocks, 1, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t wb = begin; wb < end; ++wb) {
      const int first = static_cast<int>(wb % blocks) * kLanes, count = std::min(kLanes, channels - first);
      const float* in = values + wb * length * kLanes;
      float* o = out.data + wb / blocks * out.window + first * out.channel;
      for (std::int64_t t = 0; t < length; ++t)
        for (int lane = 0; lane < count; ++lane) o[t * out.frame + lane * out.channel] = in[t * kLanes + lane];
    }
  });
}

Strided strided(const torch::Tensor& t, std::int64_t first_window) {
  return {t.data_ptr<float>() + first_window * t.stride(0), t.stride(0), t.stride(1), t.stride(2)};
}

void relu(const float* src, std::int64_t count, float* dst) {
  at::parallel_for(0, count, 1 << 14, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t i = begin; i < end; ++i) dst[i] = std::max(0.f, src[i]);
  });
}

// Nearest x2 upsampling in time of a blocked value.
void upsample(const float* src, std::int64_t rows, std::int64_t length, float* dst) {
  at::parallel_for(0, rows, 1, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t r = begin; r < end; ++r)
      for (std::int64_t t = 0; t < 2 * length; ++t)
        std::copy_n(src + (r * length + t / 2) * kLanes, kLanes, dst + (r * 2 * length + t) * kLanes);
  });
}
}  // namespace

std::int64_t ConvProgram::chunk_windows(std::int64_t length) const {
  // The largest value of one window, so that the chunk's largest activation is kChunkBytes.
  const std::vector<std::int64_t> lengths = value_lengths(length);
  std::int64_t largest = padded(input_channels_) * length;
  for (const Step& step : steps_)
    if (step.kind == Step::Kind::Convolve)
      largest = std::max(largest, convolutions_[step.convolution].out_padded() * lengths[step.dst]);
  const std::int64_t bytes = largest * static_cast<std::int64_t>(sizeof(float));
  return std::clamp<std::int64_t>(kChunkBytes / bytes, 8, 256);
}

std::int64_t ConvProgram::multiply_adds(std::int64_t length) const {
  const std::vector<std::int64_t> lengths = value_lengths(length);
  std::int64_t total = 0;
  for (const Step& step : steps_) {
    if (step.kind != Step::Kind::Convolve) continue;
    const Convolution& c = convolutions_[step.convolution];
    const Scheme scheme = c.scheme(lengths[step.src]);
    if (scheme == Scheme::Direct)
      total += static_cast<std::int64_t>(c.in_padded()) * c.out_padded() * c.kernel * lengths[step.dst];
    else
      total += winograd_shape(c, scheme, lengths[step.dst]).multiply_adds(1, c.out_padded());
  }
  return total;
}

void ConvProgram::run_steps(Plan& p) {
  const std::int64_t n = p.windows;
  for (std::size_t s = 0; s < steps_.size(); ++s) {
    const Step& step = steps_[s];
    const Plan::Value& src = p.values[step.src];
    const Plan::Value& dst = p.values[step.dst];
    if (step.kind == Step::Kind::Relu) {
      relu(src.data, n * src.channels * src.length, dst.data);
      continue;
    }
    const Convolution& c = convolutions_[step.convolution];
    Plan::Executable& e = p.executables[s];
    if (e.scheme == Scheme::Direct) {
      dnnl::memory source = src.memory;
      if (c.upsample) {
        upsample(src.data, n * src.channels / kLanes, src.length, static_cast<float*>(e.upsampled.get_data_handle()));
        source = e.upsampled;
      }
      if (bfloat16_) {
        to_bfloat16(static_cast<const float*>(source.get_data_handle()), e.rounded_count,
                    static_cast<std::uint16_t*>(e.rounded.get_data_handle()));
        source = e.rounded;
      }
      e.primitive.execute(p.stream, {{DNNL_ARG_SRC, source}, {DNNL_ARG_WEIGHTS, e.weights}, {DNNL_ARG_BIAS, e.bias},
                                     {DNNL_ARG_DST, dst.memory}});
      p.stream.wait();
      continue;
    }
    const bool halving = e.scheme == Scheme::Halving32;
    const winograd::Tiling& tiling = e.shape.tiling;
    const std::int64_t columns = tiling.columns(n), in_blocks = c.in_padded() / kLanes,
                       out_blocks = c.out_padded() / kLanes;
    float* m = static_cast<float*>(p.m.get_data_handle());
    // U = B^T x, written in the products' input type (a bfloat16 program rounds it as it goes).
    const auto transform_input = [&](auto* u) {
      at::parallel_for(0, n * in_blocks, 1, [&](std::int64_t begin, std::int64_t end) {
        for (std::int64_t wb = begin; wb < end; ++wb)
          if (halving)
            winograd::halving::transform_input_block(src.data, wb / in_blocks, wb % in_blocks, in_blocks, src.length,
                                                     tiling, columns, u);
          else
            winograd::transform_input_block(src.data, wb / in_blocks, wb % in_blocks, in_blocks, src.length, c.upsample,
                                            tiling, columns, u);
      });
    };
    dnnl::memory u_view = e.rounded;
    if (bfloat16_) {
      transform_input(static_cast<std::uint16_t*>(e.rounded.get_data_handle()));
    } else {
      transform_input(static_cast<float*>(p.u.get_data_handle()));
      u_view = dnnl::memory(blocked(1, e.shape.rows * e.shape.group_in, columns), cpu_engine(), p.u.get_data_handle());
    }
    dnnl::memory m_view(blocked(1, e.shape.rows * c.out_padded(), columns), cpu_engine(), m);
    e.primitive.execute(p.stream, {{DNNL_ARG_SRC, u_view}, {DNNL_ARG_WEIGHTS, e.weights}, {DNNL_ARG_DST, m_view}});
    p.stream.wait();
    const winograd::OutputOptions options{c.bias.data(), c.relu, c.accumulate};
    at::parallel_for(0, n * out_blocks, 1, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t wb = begin; wb < end; ++wb)
        if (halving)
          winograd::halving::transform_output_block(m, wb / out_blocks, wb % out_blocks, out_blocks, tiling, columns,
                                                    options, dst.data);
        else
          winograd::transform_output_block(m, wb / out_blocks, wb % out_blocks, out_blocks, tiling, columns, options,
                                           dst.data);
    });
  }
}

torch::Tensor ConvProgram::run(const torch::Tensor& input) {
  TORCH_CHECK(input.dim() == 3 && input.size(1) == input_channels_, "convolution program: expected (N, ",
              input_channels_, ", T), got ", input.sizes());
  const torch::Tensor x = input.to(torch::kFloat);  // any strides: read as they are
  const std::int64_t total = x.size(0), length = x.size(2), chunk = chunk_windows(length);
  torch::Tensor result;
  for (std::int64_t start = 0; start < total; start += chunk) {
    Plan& p = plan(std::min(chunk, total - start), length);
    const Plan::Value& out = p.values[p.output];
    if (!result.defined())  // frames-major storage: what the callers' permute(0, 2, 1) wants, without a copy
      result = torch::empty({total, out.length, output_channels_}, torch::kFloat).permute({0, 2, 1});
    to_blocked(strided(x, start), p.windows, input_channels_, length, p.values[0].data);
    run_steps(p);
    from_blocked(out.data, p.windows, output_channels_, out.length, strided(result, start));
  }
  return result;
}

}  // namespace bvhtok::codec
