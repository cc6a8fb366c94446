#include "bvhtok/torch_support/onednn_linear.hpp"

#include <ATen/autocast_mode.h>
#include <oneapi/dnnl/dnnl.h>

#include <stdexcept>
#include <string>

namespace bvhtok::torch_support {

namespace {

// C (m, n) = op(A) op(B) for row-major float32 matrices, on oneDNN's sgemm (beta 0).
void sgemm(bool transpose_a, bool transpose_b, std::int64_t m, std::int64_t n, std::int64_t k, const float* a,
           std::int64_t lda, const float* b, std::int64_t ldb, float* c, std::int64_t ldc) {
  const dnnl_status_t status =
      dnnl_sgemm(transpose_a ? 'T' : 'N', transpose_b ? 'T' : 'N', m, n, k, 1.0f, a, lda, b, ldb, 0.0f, c, ldc);
  if (status != dnnl_success) throw std::runtime_error("oneDNN sgemm failed (status " + std::to_string(status) + ")");
}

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

}  // namespace

torch::Tensor linear(torch::nn::LinearImpl& layer, const torch::Tensor& x) {
  const bool float32 = x.scalar_type() == torch::kFloat && layer.weight.scalar_type() == torch::kFloat && x.device().is_cpu();
  if (!float32 || at::autocast::is_cpu_enabled() || !torch::GradMode::is_enabled() || x.dim() == 0) return layer.forward(x);
  const std::int64_t in = layer.weight.size(1);
  if (x.size(-1) != in) return layer.forward(x);  // libtorch's own error message
  std::vector<std::int64_t> shape = x.sizes().vec();
  shape.back() = layer.weight.size(0);
  const torch::Tensor rows = x.reshape({-1, in}).contiguous();
  torch::Tensor y = LinearFunction::apply(rows, layer.weight.contiguous());
  if (layer.bias.defined()) y.add_(layer.bias);
  return y.view(shape);
}

}  // namespace bvhtok::torch_support
