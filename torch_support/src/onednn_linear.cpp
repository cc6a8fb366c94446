#include "bvhtok/torch_support/onednn_linear.hpp"

#include <ATen/autocast_mode.h>

#include "bvhtok/base/cpu_features.hpp"
#include "onednn_products.hpp"

namespace bvhtok::torch_support {

namespace {

// x W^T with bfloat16 products and float32 sums and result, as autocast's linear but with the
// gradients too in float32: x (rows, in) and W (out, in) are read as bfloat16; the weight's gradient
// comes out in float32 for its float32 master copy.
struct Bf16LinearFunction : torch::autograd::Function<Bf16LinearFunction> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x, const torch::Tensor& weight) {
    const torch::Tensor xb = x.to(torch::kBFloat16).contiguous(), wb = weight.to(torch::kBFloat16).contiguous();
    ctx->save_for_backward({xb, wb});
    torch::Tensor y = torch::empty({x.size(0), weight.size(0)}, x.options().dtype(torch::kFloat));
    if (x.size(0) > 0) onednn_matmul(xb, wb.t(), y);
    return y;
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx, torch::autograd::variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor &xb = saved[0], &wb = saved[1];
    const torch::Tensor gb = grads[0].to(torch::kBFloat16).contiguous();  // (rows, out)
    torch::Tensor dx, dw;
    if (ctx->needs_input_grad(0)) {  // dx = g W: (rows, in)
      dx = torch::empty({xb.size(0), xb.size(1)}, xb.options().dtype(torch::kFloat));
      if (xb.size(0) > 0) onednn_matmul(gb, wb, dx);
    }
    if (ctx->needs_input_grad(1)) {  // dW = g^T x: (out, in), float32
      dw = torch::empty({wb.size(0), wb.size(1)}, wb.options().dtype(torch::kFloat));
      if (xb.size(0) > 0) onednn_matmul(gb.t(), xb, dw);
      else dw.zero_();
    }
    return {dx, dw};
  }
};

struct LinearFunction : torch::autograd::Function<LinearFunction> {
  // x (rows, in) contiguous, weight (out, in) contiguous -> x W^T (rows, out). (The bias is added
  // outside: autograd's inputs must all be defined tensors.)
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x, const torch::Tensor& weight) {
    ctx->save_for_backward({x, weight});
    const std::int64_t rows = x.size(0), in = x.size(1), out = weight.size(0);
    torch::Tensor y = torch::empty({rows, out}, x.options());
    if (rows > 0) sgemm(false, true, rows, out, in, x.data_ptr<float>(), in, weight.data_ptr<float>(), in, y.data_ptr<float>(), out);
    return y;
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx, torch::autograd::variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor &x = saved[0], &weight = saved[1];
    const torch::Tensor g = grads[0].contiguous();  // (rows, out)
    const std::int64_t rows = x.size(0), in = x.size(1), out = weight.size(0);
    torch::Tensor dx, dw;
    if (ctx->needs_input_grad(0)) {  // dx = g W: (rows, in)
      dx = torch::empty({rows, in}, x.options());
      if (rows > 0) sgemm(false, false, rows, in, out, g.data_ptr<float>(), out, weight.data_ptr<float>(), in, dx.data_ptr<float>(), in);
    }
    if (ctx->needs_input_grad(1)) {  // dW = g^T x: (out, in)
      dw = torch::empty({out, in}, weight.options());
      if (rows > 0) sgemm(true, false, out, in, rows, g.data_ptr<float>(), out, x.data_ptr<float>(), in, dw.data_ptr<float>(), in);
      else dw.zero_();
    }
    return {dx, dw};
  }
};

// Which products linear() runs for `x` on `layer` now.
enum class Products { Libtorch, Float32, BFloat16 };
Products products_for(const torch::nn::LinearImpl& layer, const torch::Tensor& x) {
  if (!torch::GradMode::is_enabled() || x.dim() == 0 || !x.device().is_cpu() || layer.weight.scalar_type() != torch::kFloat ||
      x.size(-1) != layer.weight.size(1))  // a wrong width gets libtorch's own error message
    return Products::Libtorch;
  if (!at::autocast::is_cpu_enabled()) return x.scalar_type() == torch::kFloat ? Products::Float32 : Products::Libtorch;
  const bool bfloat16 = at::autocast::get_autocast_cpu_dtype() == torch::kBFloat16 && cpu_has_bf16() &&
                        (x.scalar_type() == torch::kFloat || x.scalar_type() == torch::kBFloat16);
  return bfloat16 ? Products::BFloat16 : Products::Libtorch;
}

}  // namespace

torch::Tensor linear(torch::nn::LinearImpl& layer, const torch::Tensor& x) {
  const Products products = products_for(layer, x);
  if (products == Products::Libtorch) return layer.forward(x);
  std::vector<std::int64_t> shape = x.sizes().vec();
  shape.back() = layer.weight.size(0);
  const torch::Tensor rows = x.reshape({-1, layer.weight.size(1)}).contiguous();
  torch::Tensor y = products == Products::BFloat16 ? Bf16LinearFunction::apply(rows, layer.weight)
                                                   : LinearFunction::apply(rows, layer.weight.contiguous());
  if (layer.bias.defined()) y.add_(layer.bias);
  return y.view(shape);
}

}  // namespace bvhtok::torch_support
