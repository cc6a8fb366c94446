#include "winograd_conv.hpp"

#include <ATen/Parallel.h>

#include <algorithm>

#include "bvhtok/torch_support/stochastic_rounding.hpp"
#include "onednn_products.hpp"
#include "winograd_transforms.hpp"

namespace bvhtok::torch_support {

namespace {

namespace wg = winograd;

// (G g) (6, C_out, C_in) in `precision` for a weight (C_out, C_in, 1, 3) float32: one pass over the
// weight, rounded once (no float32 copy of the 6 rows).
torch::Tensor transformed_weight(const torch::Tensor& weight, c10::ScalarType precision) {
  const std::int64_t out = weight.size(0), in = weight.size(1);
  const torch::Tensor taps = weight.squeeze(2).permute({0, 2, 1}).contiguous();  // (out, 3, in): the codec stores its weights so
  torch::Tensor transformed = torch::empty({wg::kInputs, out, in}, taps.options().dtype(precision));
  at::parallel_for(0, out, 16, [&](std::int64_t begin, std::int64_t end) {
    wg::transform_weight(taps.data_ptr<float>(), out, in, begin, end, transformed.data_ptr(), {precision == torch::kBFloat16, {}});
  });
  return transformed;
}

// The weight's gradient (C_out, C_in, 1, 3) channels-last from that of (G g), (6, C_out, C_in) float32.
torch::Tensor weight_gradient(const torch::Tensor& transformed_gradient) {
  const std::int64_t out = transformed_gradient.size(1), in = transformed_gradient.size(2);
  const torch::Tensor dgw = transformed_gradient.contiguous();
  torch::Tensor taps = torch::empty({out, 1, 3, in}, dgw.options());  // the channels-last memory of (out, in, 1, 3)
  at::parallel_for(0, out, 16, [&](std::int64_t begin, std::int64_t end) {
    wg::transform_weight_gradient(dgw.data_ptr<float>(), out, in, begin, end, taps.data_ptr<float>());
  });
  return taps.permute({0, 3, 1, 2});
}

bool is_bfloat16(const torch::Tensor& t) { return t.scalar_type() == torch::kBFloat16; }

// How a transform stores into `t`: bfloat16 stochastically where a StochasticRounding scope asks.
wg::Output output_to(const torch::Tensor& t, const std::optional<std::uint64_t>& stream) { return {is_bfloat16(t), is_bfloat16(t) ? stream : std::nullopt}; }

// The random streams of one convolution's stored values (nullopt: round to nearest): U and Y in the
// forward pass, dM and dX in the backward pass.
struct Streams {
  std::optional<std::uint64_t> u, y, dm, dx;
};
Streams draw_streams(c10::ScalarType precision) {
  if (precision != torch::kBFloat16) return {};
  Streams s;
  s.u = next_rounding_stream();
  if (!s.u) return s;
  s.y = next_rounding_stream();
  s.dm = next_rounding_stream();
  s.dx = next_rounding_stream();
  return s;
}

struct WinogradFunction : torch::autograd::Function<WinogradFunction> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x, const torch::Tensor& weight,
                               const torch::Tensor& bias, std::int64_t dilation, c10::ScalarType precision) {
    const Streams streams = draw_streams(precision);
    // A float32 input rounded stochastically is read as it is: its transform is what gets rounded.
    const torch::Tensor xb = (streams.u ? x : x.to(precision)).contiguous(at::MemoryFormat::ChannelsLast);
    const std::int64_t in = x.size(1), out = weight.size(0);
    const wg::Tiling t = wg::tiling(x.size(0), x.size(3), dilation);
    torch::Tensor ub = torch::empty({wg::kInputs, t.columns(), in}, xb.options().dtype(precision).memory_format(at::MemoryFormat::Contiguous));
    at::parallel_for(0, t.columns(), 4, [&](std::int64_t begin, std::int64_t end) {
      wg::transform_input(xb.data_ptr(), is_bfloat16(xb), in, t, begin, end, ub.data_ptr(), output_to(ub, streams.u));
    });
    const torch::Tensor gw = transformed_weight(weight, precision);  // (6, out, in)
    torch::Tensor m = torch::empty({wg::kInputs, t.columns(), out}, ub.options().dtype(torch::kFloat));
    onednn_matmul(ub, gw.transpose(1, 2), m);
    torch::Tensor y = torch::empty({x.size(0), out, 1, x.size(3)}, ub.options().memory_format(at::MemoryFormat::ChannelsLast));
    const torch::Tensor b = bias.to(torch::kFloat).contiguous();
    at::parallel_for(0, t.columns(), 4, [&](std::int64_t begin, std::int64_t end) {
      wg::transform_output(m.data_ptr<float>(), b.data_ptr<float>(), out, t, begin, end, y.data_ptr(), output_to(y, streams.y));
    });
    ctx->save_for_backward({ub, gw});
    save_stream(ctx, "dm_stream", streams.dm);
    save_stream(ctx, "dx_stream", streams.dx);
    ctx->saved_data["dilation"] = dilation;
    ctx->saved_data["in"] = in;
    return y;
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx, torch::autograd::variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor &ub = saved[0], &gw = saved[1];
    const torch::Tensor dy = grads[0].to(ub.scalar_type()).contiguous(at::MemoryFormat::ChannelsLast);  // (N, out, 1, L)
    const std::optional<std::uint64_t> dm_stream = saved_stream(ctx, "dm_stream"), dx_stream = saved_stream(ctx, "dx_stream");
    const std::int64_t out = dy.size(1), in = ctx->saved_data["in"].toInt();
    const wg::Tiling t = wg::tiling(dy.size(0), dy.size(3), ctx->saved_data["dilation"].toInt());
    torch::Tensor dmb = torch::empty({wg::kInputs, t.columns(), out}, ub.options());
    at::parallel_for(0, t.columns(), 4, [&](std::int64_t begin, std::int64_t end) {
      wg::transform_output_gradient(dy.data_ptr(), is_bfloat16(dy), out, t, begin, end, dmb.data_ptr(), output_to(dmb, dm_stream));
    });
    const torch::TensorOptions sums = ub.options().dtype(torch::kFloat);
    torch::Tensor dx, dw, db;
    if (ctx->needs_input_grad(0)) {
      torch::Tensor du = torch::empty({wg::kInputs, t.columns(), in}, sums);
      onednn_matmul(dmb, gw, du);
      dx = torch::empty({dy.size(0), in, 1, dy.size(3)}, ub.options().memory_format(at::MemoryFormat::ChannelsLast));
      at::parallel_for(0, t.windows * t.dilation, 1, [&](std::int64_t begin, std::int64_t end) {
        wg::transform_input_gradient(du.data_ptr<float>(), in, t, begin, end, dx.data_ptr(), output_to(dx, dx_stream));
      });
    }
    if (ctx->needs_input_grad(1)) {
      torch::Tensor dgw = torch::empty({wg::kInputs, out, in}, sums);
      onednn_matmul(dmb.transpose(1, 2), ub, dgw);
      dw = weight_gradient(dgw);
    }
    if (ctx->needs_input_grad(2)) db = column_sums(frames_by_channels(dy));
    return {dx, dw, db, {}, {}};
  }
};

}  // namespace

bool winograd_pays(std::int64_t length, const torch::Tensor& weight, ConvAlongLength g) {
  if (weight.size(3) != 3 || g.stride != 1 || g.padding != g.dilation || g.dilation < 1 || length < 1) return false;
  const wg::Tiling t = wg::tiling(1, length, g.dilation);
  return 5 * wg::kInputs * t.dilation * t.tiles <= 4 * 3 * length;
}

torch::Tensor winograd_conv(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                            std::int64_t dilation, c10::ScalarType precision) {
  return WinogradFunction::apply(x, weight, bias, dilation, precision);
}

}  // namespace bvhtok::torch_support
