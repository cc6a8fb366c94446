#include "onednn_products.hpp"

#include <oneapi/dnnl/dnnl.hpp>

#include <stdexcept>
#include <string>
#include <unordered_map>

namespace bvhtok::torch_support {

void sgemm(bool transpose_a, bool transpose_b, std::int64_t m, std::int64_t n, std::int64_t k, const float* a,
           std::int64_t lda, const float* b, std::int64_t ldb, float* c, std::int64_t ldc) {
  const dnnl_status_t status =
      dnnl_sgemm(transpose_a ? 'T' : 'N', transpose_b ? 'T' : 'N', m, n, k, 1.0f, a, lda, b, ldb, 0.0f, c, ldc);
  if (status != dnnl_success) throw std::runtime_error("oneDNN sgemm failed (status " + std::to_string(status) + ")");
}

void onednn_matmul(const torch::Tensor& a, const torch::Tensor& b, torch::Tensor& c, const torch::Tensor& bias) {
  static const dnnl::engine engine(dnnl::engine::kind::cpu, 0);
  using dt = dnnl::memory::data_type;
  const auto type = [](const torch::Tensor& t) { return t.scalar_type() == torch::kBFloat16 ? dt::bf16 : dt::f32; };
  const dnnl::memory::desc a_md({a.size(0), a.size(1)}, type(a), {a.stride(0), a.stride(1)});
  const dnnl::memory::desc b_md({b.size(0), b.size(1)}, type(b), {b.stride(0), b.stride(1)});
  const dnnl::memory::desc c_md({c.size(0), c.size(1)}, type(c), {c.stride(0), c.stride(1)});
  dnnl::memory::desc bias_md;
  if (bias.defined()) bias_md = dnnl::memory::desc({1, bias.size(0)}, dt::f32, {bias.size(0), 1});
  const dnnl::matmul::primitive_desc pd(dnnl::matmul::desc(a_md, b_md, bias_md, c_md), engine);
  dnnl::memory a_mem(a_md, engine, a.data_ptr()), b_mem(b_md, engine, b.data_ptr()), c_mem(c_md, engine, c.data_ptr());
  std::unordered_map<int, dnnl::memory> arguments{{DNNL_ARG_SRC, a_mem}, {DNNL_ARG_WEIGHTS, b_mem}, {DNNL_ARG_DST, c_mem}};
  if (bias.defined()) arguments.emplace(DNNL_ARG_BIAS, dnnl::memory(bias_md, engine, bias.data_ptr()));
  dnnl::stream stream(engine);
  dnnl::matmul(pd).execute(stream, arguments);
  stream.wait();
}

}  // namespace bvhtok::torch_support
