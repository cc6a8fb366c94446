#include "bvhtok/torch_support/onednn_conv.hpp"

#include <ATen/Parallel.h>
#include <ATen/autocast_mode.h>

#include <algorithm>
#include <cstring>
#include <vector>

#include "bvhtok/base/bfloat16.hpp"
#include "bvhtok/base/cpu_features.hpp"
#include "bvhtok/torch_support/stochastic_rounding.hpp"
#include "onednn_products.hpp"
#include "winograd_conv.hpp"

namespace bvhtok::torch_support {

namespace {

using Sizes = std::vector<std::int64_t>;

std::int64_t output_length(std::int64_t length, std::int64_t taps, ConvAlongLength g) {
  return (length + 2 * g.padding - g.dilation * (taps - 1) - 1) / g.stride + 1;
}

// x (N, C, 1, L) channels-last (bfloat16 or float32) -> (N L_out, K C): row (n, t) holds the K input
// frames that output frame t reads, t s + k d - p for k = 0..K-1, zeros outside the clip.
torch::Tensor unfold_taps(const torch::Tensor& x, std::int64_t taps, ConvAlongLength g) {
  const std::int64_t n = x.size(0), channels = x.size(1), length = x.size(3);
  const std::int64_t out_length = output_length(length, taps, g);
  torch::Tensor columns = torch::empty({n * out_length, taps * channels}, x.options().memory_format(at::MemoryFormat::Contiguous));
  const std::size_t element = x.element_size();
  const auto* source = static_cast<const char*>(x.data_ptr());
  auto* target = static_cast<char*>(columns.data_ptr());
  const std::size_t row_bytes = static_cast<std::size_t>(channels) * element;
  at::parallel_for(0, n * out_length, 16, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t row = begin; row < end; ++row) {
      const std::int64_t clip = row / out_length, t = row % out_length;
      for (std::int64_t k = 0; k < taps; ++k) {
        const std::int64_t frame = t * g.stride + k * g.dilation - g.padding;
        char* to = target + static_cast<std::size_t>(row * taps + k) * row_bytes;
        if (frame >= 0 && frame < length)
          std::memcpy(to, source + static_cast<std::size_t>(clip * length + frame) * row_bytes, row_bytes);
        else std::memset(to, 0, row_bytes);
      }
    }
  });
  return columns;
}

// A weight (out, in, 1, K) channels-last -> the (out, K in) matrix of its memory (column k in + c).
torch::Tensor taps_by_channels(const torch::Tensor& w) { return w.permute({0, 2, 3, 1}).reshape({w.size(0), -1}); }

bool is_pointwise(std::int64_t taps, ConvAlongLength g) { return taps == 1 && g.stride == 1 && g.padding == 0; }

// The transpose of unfold_taps: (N L_out, K C) float32 -> dx (N, C, 1, L) float32 channels-last, each
// input frame the sum of the rows' taps that read it.
torch::Tensor fold_taps(const torch::Tensor& columns, std::int64_t n, std::int64_t channels, std::int64_t length,
                        std::int64_t taps, ConvAlongLength g) {
  const std::int64_t out_length = output_length(length, taps, g);
  torch::Tensor dx = torch::empty({n, channels, 1, length}, columns.options().memory_format(at::MemoryFormat::ChannelsLast));
  const float* source = columns.data_ptr<float>();
  float* target = dx.data_ptr<float>();
  at::parallel_for(0, n * length, 16, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t row = begin; row < end; ++row) {
      const std::int64_t clip = row / length, frame = row % length;
      float* to = target + row * channels;
      std::fill_n(to, channels, 0.f);
      for (std::int64_t k = 0; k < taps; ++k) {
        const std::int64_t reach = frame + g.padding - k * g.dilation;  // t s for the output frame t reading this one
        if (reach < 0 || reach % g.stride != 0 || reach / g.stride >= out_length) continue;
        const float* from = source + ((clip * out_length + reach / g.stride) * taps + k) * channels;
        for (std::int64_t c = 0; c < channels; ++c) to[c] += from[c];
      }
    }
  });
  return dx;
}

// xb's unfolded taps (N L_out, K in): for a pointwise convolution, xb's own memory.
torch::Tensor taps_of(const torch::Tensor& xb, std::int64_t taps, ConvAlongLength g) {
  return is_pointwise(taps, g) ? frames_by_channels(xb) : unfold_taps(xb, taps, g);
}

// A float32 result `sums` in the type `type`: itself, rounded to nearest, or (with a stream, to bfloat16)
// stochastically.
torch::Tensor stored_as(const torch::Tensor& sums, c10::ScalarType type, const std::optional<std::uint64_t>& stream) {
  if (stream && type == torch::kBFloat16) return round_stochastically(sums, *stream);
  return sums.to(type);
}

// The type a product writes its result in: `type` itself, or float32 where the result is then
// rounded stochastically (oneDNN rounds to nearest).
c10::ScalarType product_type(c10::ScalarType type, const std::optional<std::uint64_t>& stream) {
  return stream ? torch::kFloat : type;
}

// y (N, out, 1, L_out) channels-last, in the type of `columns` (xb's unfolded taps): the columns times
// the weight's matrix, plus the bias (float32), as one product with float32 sums, rounded with
// `stream` where it is given.
torch::Tensor forward_product(const torch::Tensor& columns, std::int64_t n, const torch::Tensor& wb, const torch::Tensor& bias,
                              const std::optional<std::uint64_t>& stream) {
  torch::Tensor y = torch::empty({n, wb.size(0), 1, columns.size(0) / n},
                                 columns.options().dtype(product_type(columns.scalar_type(), stream)).memory_format(at::MemoryFormat::ChannelsLast));
  torch::Tensor rows = frames_by_channels(y);  // a view of y's memory
  onednn_matmul(columns, taps_by_channels(wb).t(), rows, bias.to(torch::kFloat).contiguous());
  return stream ? stored_as(y, columns.scalar_type(), stream) : y;
}

// dx (N, in, 1, L) channels-last in gb's type for the output gradient gb (N, out, 1, L_out):
// - stride 1: dx[t] = sum_k W_k^T g[t + p - k d], a convolution of g with the weight's taps reversed
//   and transposed: g's unfolded taps times that matrix, written straight into dx;
// - otherwise g's rows times the weight's matrix, each tap's share then added to the input frame it
//   read (fold_taps).
//   In gb's type, rounded with `stream` where it is given.
torch::Tensor input_gradient(const torch::Tensor& gb, const torch::Tensor& wb, torch::IntArrayRef x_sizes, ConvAlongLength g,
                             const std::optional<std::uint64_t>& stream) {
  const std::int64_t taps = wb.size(3), out = wb.size(0), in = wb.size(1);
  const torch::Tensor rows = frames_by_channels(gb);  // (N L_out, out)
  if (g.stride == 1) {
    torch::Tensor dx = torch::empty(x_sizes, gb.options().dtype(product_type(gb.scalar_type(), stream)).memory_format(at::MemoryFormat::ChannelsLast));
    torch::Tensor dx_rows = frames_by_channels(dx);
    if (is_pointwise(taps, g)) {
      onednn_matmul(rows, taps_by_channels(wb), dx_rows);
    } else {
      const ConvAlongLength back{1, (taps - 1) * g.dilation - g.padding, g.dilation};
      const torch::Tensor reversed = wb.flip(3).permute({3, 0, 1, 2}).reshape({taps * out, in});  // row k out + o: W[o][.][K-1-k]
      onednn_matmul(unfold_taps(gb, taps, back), reversed, dx_rows);
    }
    return stream ? stored_as(dx, gb.scalar_type(), stream) : dx;
  }
  torch::Tensor columns = torch::empty({rows.size(0), taps * in}, rows.options().dtype(torch::kFloat));
  onednn_matmul(rows, taps_by_channels(wb), columns);
  return stored_as(fold_taps(columns, x_sizes[0], x_sizes[1], x_sizes[3], taps, g), gb.scalar_type(), stream);
}

// dW (out, in, 1, K) float32 = g^T (x's unfolded taps), for `rows` (N L_out, out) the output gradient
// and `columns` (N L_out, K in) the taps, both bfloat16 or both float32.
torch::Tensor weight_gradient(const torch::Tensor& rows, const torch::Tensor& columns, torch::IntArrayRef weight_sizes) {
  const std::int64_t out = weight_sizes[0], in = weight_sizes[1], taps = weight_sizes[3];
  torch::Tensor product = torch::empty({out, taps * in}, rows.options().dtype(torch::kFloat));
  if (rows.size(0) > 0) onednn_matmul(rows.t(), columns, product);
  else product.zero_();
  // Channels-last (out, in, 1, K): the codec stores its weights so; libtorch copies it into any other layout.
  return product.view({out, taps, in}).permute({0, 2, 1}).unsqueeze(2);
}

// The weight (C_out, C_in, 1, K) in `precision` and the channels-last layout, as the products and oneDNN's
// convolutions read it: the weight itself where it is both already (libtorch's `to` copies a K = 1
// weight, which is contiguous in both layouts), a bfloat16 copy of a channels-last float32 weight in
// one pass of the processor's conversion (base/bfloat16.hpp; libtorch's is slower), else `to`.
torch::Tensor product_weight(const torch::Tensor& weight, c10::ScalarType precision) {
  const bool channels_last = weight.is_contiguous(at::MemoryFormat::ChannelsLast);
  if (channels_last && weight.scalar_type() == precision) return weight;
  if (channels_last && precision == torch::kBFloat16 && weight.scalar_type() == torch::kFloat) {
    torch::Tensor rounded = torch::empty_strided(weight.sizes(), weight.strides(), weight.options().dtype(torch::kBFloat16));
    round_to_bfloat16(weight.data_ptr<float>(), weight.numel(), static_cast<std::uint16_t*>(rounded.data_ptr()));
    return rounded;
  }
  return weight.to(precision, false, false, at::MemoryFormat::ChannelsLast);
}

// Whether the forward pass and input gradient run as products: with at least 64 channels in and out.
// Narrower layers (the prior's audio encoder: 1 to 64 channels, kernel 15, strides 4 to 8) make
// products too thin for oneDNN's matmul, and oneDNN's convolutions are faster there.
bool products_pay(const torch::Tensor& weight) { return std::min(weight.size(0), weight.size(1)) >= 64; }

// The training convolution in `precision` (bfloat16 or float32): the weight and bias gradients as
// products, and where products_pay the forward pass and input gradient too, the forward pass's
// unfolded taps then kept for the weight gradient; elsewhere oneDNN's convolution and its input
// gradient.
struct ConvFunction : torch::autograd::Function<ConvFunction> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x, const torch::Tensor& weight,
                               const torch::Tensor& bias, std::int64_t stride, std::int64_t padding, std::int64_t dilation,
                               c10::ScalarType precision) {
    const ConvAlongLength g{stride, padding, dilation};
    const bool products = products_pay(weight);
    // Stochastic rounding (of the input where it is float32, the output, the input gradient) on products only.
    const std::optional<std::uint64_t> x_stream = products && precision == torch::kBFloat16 ? next_rounding_stream() : std::nullopt;
    const std::optional<std::uint64_t> y_stream = x_stream ? next_rounding_stream() : std::nullopt;
    const std::optional<std::uint64_t> dx_stream = x_stream ? next_rounding_stream() : std::nullopt;
    const torch::Tensor xb = (x.scalar_type() == torch::kFloat ? stored_as(x.contiguous(at::MemoryFormat::ChannelsLast), precision, x_stream)
                                                               : x.to(precision)).contiguous(at::MemoryFormat::ChannelsLast);
    // In the layout of x, as oneDNN's convolutions take it (else libtorch copies it there, in both passes).
    const torch::Tensor wb = product_weight(weight, precision);
    ctx->saved_data["stride"] = stride;
    ctx->saved_data["padding"] = padding;
    ctx->saved_data["dilation"] = dilation;
    ctx->saved_data["products"] = products;
    ctx->saved_data["x_sizes"] = xb.sizes();
    save_stream(ctx, "dx_stream", dx_stream);
    if (!products) {
      ctx->save_for_backward({xb, wb});
      return torch::conv2d(xb, wb, bias.to(precision), Sizes{1, stride}, Sizes{0, padding}, Sizes{1, dilation});
    }
    const torch::Tensor columns = taps_of(xb, wb.size(3), g);
    ctx->save_for_backward({columns, wb});
    return forward_product(columns, xb.size(0), wb, bias, y_stream);
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx, torch::autograd::variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor &kept = saved[0], &wb = saved[1];  // the unfolded taps, or (without products) x
    const ConvAlongLength g{ctx->saved_data["stride"].toInt(), ctx->saved_data["padding"].toInt(),
                            ctx->saved_data["dilation"].toInt()};
    const bool products = ctx->saved_data["products"].toBool();
    const std::vector<std::int64_t> x_sizes = ctx->saved_data["x_sizes"].toIntVector();
    const std::optional<std::uint64_t> dx_stream = saved_stream(ctx, "dx_stream");
    const torch::Tensor gb = grads[0].to(kept.scalar_type()).contiguous(at::MemoryFormat::ChannelsLast);  // (N, out, 1, L_out)
    torch::Tensor dx, dw, db;
    const torch::Tensor rows = frames_by_channels(gb);  // (N L_out, out)
    if (ctx->needs_input_grad(0))
      dx = products ? input_gradient(gb, wb, x_sizes, g, dx_stream)
                    : std::get<0>(at::convolution_backward(gb, kept, wb, c10::nullopt, Sizes{1, g.stride}, Sizes{0, g.padding},
                                                           Sizes{1, g.dilation}, false, Sizes{0, 0}, 1, {true, false, false}));
    if (ctx->needs_input_grad(1)) dw = weight_gradient(rows, products ? kept : taps_of(kept, wb.size(3), g), wb.sizes());
    if (ctx->needs_input_grad(2)) db = column_sums(rows);
    return {dx, dw, db, {}, {}, {}, {}};
  }
};

// The precision ConvFunction runs in for these operands now, or nullopt for torch::conv2d.
c10::optional<c10::ScalarType> product_precision(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias) {
  // An empty batch (a rank's share of a step can be empty) is conv2d's: its channels-last kernels take none.
  const bool shapes = x.device().is_cpu() && x.dim() == 4 && x.size(0) > 0 && x.size(2) == 1 && weight.dim() == 4 && weight.size(2) == 1 &&
                      x.size(1) == weight.size(1) && weight.scalar_type() == torch::kFloat && bias.defined() &&
                      bias.scalar_type() == torch::kFloat;
  if (!shapes || !torch::GradMode::is_enabled()) return c10::nullopt;
  if (bf16_training_products() && (x.scalar_type() == torch::kFloat || x.scalar_type() == torch::kBFloat16))
    return torch::kBFloat16;
  if (!at::autocast::is_cpu_enabled() && x.scalar_type() == torch::kFloat) return torch::kFloat;
  return c10::nullopt;
}

}  // namespace

bool bf16_training_products() {
  return torch::GradMode::is_enabled() && at::autocast::is_cpu_enabled() &&
         at::autocast::get_autocast_cpu_dtype() == torch::kBFloat16 && cpu_has_bf16();
}

torch::Tensor conv_along_length(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                                ConvAlongLength geometry) {
  const c10::optional<c10::ScalarType> precision = product_precision(x, weight, bias);
  if (!precision) {
    // libtorch 1.13 fails on an empty batch with a weight in another layout than the contiguous one.
    const torch::Tensor w = x.size(0) == 0 ? weight.contiguous() : weight;
    return torch::conv2d(x, w, bias, Sizes{1, geometry.stride}, Sizes{0, geometry.padding}, Sizes{1, geometry.dilation});
  }
  if (winograd_pays(x.size(3), weight, geometry)) return winograd_conv(x, weight, bias, geometry.dilation, *precision);
  return ConvFunction::apply(x, weight, bias, geometry.stride, geometry.padding, geometry.dilation, *precision);
}

torch::Tensor conv_along_length(const torch::nn::Conv1dImpl& conv, const torch::Tensor& x) {
  const std::int64_t padding = (*c10::get<torch::ExpandingArray<1>>(conv.options.padding()))[0];
  return conv_along_length(x, conv.weight.unsqueeze(2), conv.bias,
                           {(*conv.options.stride())[0], padding, (*conv.options.dilation())[0]});
}

}  // namespace bvhtok::torch_support
