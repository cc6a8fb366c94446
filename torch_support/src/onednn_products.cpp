#include "onednn_products.hpp"

#include <oneapi/dnnl/dnnl.hpp>

#include <stdexcept>
#include <string>
#include <unordered_map>

#include "column_sums.hpp"

namespace bvhtok::torch_support {

void sgemm(bool transpose_a, bool transpose_b, std::int64_t m, std::int64_t n, std::int64_t k, const float* a,
           std::int64_t lda, const float* b, std::int64_t ldb, float* c, std::int64_t ldc) {
  const dnnl_status_t status =
      dnnl_sgemm(transpose_a ? 'T' : 'N', transpose_b ? 'T' : 'N', m, n, k, 1.0f, a, lda, b, ldb, 0.0f, c, ldc);
  if (status != dnnl_success) throw std::runtime_error("oneDNN sgemm failed (status " + std::to_string(status) + ")");
}

namespace {
// A tensor's shape and strides (in elements) as a oneDNN memory descriptor of its element type.
dnnl::memory::desc describe(const torch::Tensor& t) {
  using dt = dnnl::memory::data_type;
  return dnnl::memory::desc(dnnl::memory::dims(t.sizes().begin(), t.sizes().end()), t.scalar_type() == torch::kBFloat16 ? dt::bf16 : dt::f32,
                            dnnl::memory::dims(t.strides().begin(), t.strides().end()));
}
}  // namespace

void onednn_matmul(const torch::Tensor& a, const torch::Tensor& b, torch::Tensor& c, const torch::Tensor& bias) {
  static const dnnl::engine engine(dnnl::engine::kind::cpu, 0);
  const dnnl::memory::desc a_md = describe(a), b_md = describe(b), c_md = describe(c);
  dnnl::memory::desc bias_md;
  if (bias.defined()) {  // (1, n) or (1, 1, n)
    dnnl::memory::dims dims(static_cast<std::size_t>(c.dim()), 1), strides(static_cast<std::size_t>(c.dim()), bias.size(0));
    dims.back() = bias.size(0);
    strides.back() = 1;
    bias_md = dnnl::memory::desc(dims, dnnl::memory::data_type::f32, strides);
  }
  const dnnl::matmul::primitive_desc pd(dnnl::matmul::desc(a_md, b_md, bias_md, c_md), engine);
  dnnl::memory a_mem(a_md, engine, a.data_ptr()), b_mem(b_md, engine, b.data_ptr()), c_mem(c_md, engine, c.data_ptr());
  std::unordered_map<int, dnnl::memory> arguments{{DNNL_ARG_SRC, a_mem}, {DNNL_ARG_WEIGHTS, b_mem}, {DNNL_ARG_DST, c_mem}};
  if (bias.defined()) arguments.emplace(DNNL_ARG_BIAS, dnnl::memory(bias_md, engine, bias.data_ptr()));
  dnnl::stream stream(engine);
  dnnl::matmul(pd).execute(stream, arguments);
  stream.wait();
}

torch::Tensor frames_by_channels(const torch::Tensor& x) { return x.permute({0, 2, 3, 1}).reshape({-1, x.size(1)}); }

torch::Tensor column_sums(const torch::Tensor& rows) {
  if (rows.scalar_type() != torch::kFloat && rows.scalar_type() != torch::kBFloat16)
    throw std::invalid_argument(std::string("column_sums: rows must be float32 or bfloat16, not ") + c10::toString(rows.scalar_type()));
  const torch::Tensor x = rows.contiguous();
  torch::Tensor sums = torch::empty({x.size(1)}, x.options().dtype(torch::kFloat));
  sum_columns(x.data_ptr(), x.scalar_type() == torch::kBFloat16, x.size(0), x.size(1), sums.data_ptr<float>());
  return sums;
}

}  // namespace bvhtok::torch_support
