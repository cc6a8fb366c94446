// The matrix products that onednn_linear.cpp and onednn_conv.cpp run on oneDNN (internal to
// torch_support).
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <optional>
#include <string>

namespace bvhtok::torch_support {

/// C (m, n) = op(A) op(B) for row-major float32 matrices, on oneDNN's sgemm (beta 0); throws
/// std::runtime_error when oneDNN fails.
void sgemm(bool transpose_a, bool transpose_b, std::int64_t m, std::int64_t n, std::int64_t k, const float* a,
           std::int64_t lda, const float* b, std::int64_t ldb, float* c, std::int64_t ldc);

/// c (m, n) = a (m, k) b (k, n) [+ bias (n), float32, when defined] for matrices given with their
/// strides (in elements), a and b both bfloat16 or both float32, c float32 or bfloat16, on oneDNN's
/// matmul primitive (sums in float32; the primitive is kept in oneDNN's cache per shape). With
/// tensors of three dimensions, the batch of products c[i] = a[i] b[i] (+ bias).
void onednn_matmul(const torch::Tensor& a, const torch::Tensor& b, torch::Tensor& c, const torch::Tensor& bias = {});

/// (N, C, 1, L) channels-last -> the (N L, C) matrix of its memory (a view).
torch::Tensor frames_by_channels(const torch::Tensor& x);

/// The float32 sums (n) of the columns of `rows` (m, n), bfloat16 or float32 (column_sums.hpp's
/// vector loops: libtorch's sum widens a bfloat16 matrix to float32 first, and a product with ones
/// costs a oneDNN call); std::invalid_argument for rows of another type.
torch::Tensor column_sums(const torch::Tensor& rows);

/// Keeps a rounding stream (stochastic_rounding.hpp; nullopt: round to nearest) in an autograd
/// context for the backward pass, as None or its 64 bits.
inline void save_stream(torch::autograd::AutogradContext* ctx, const std::string& key, const std::optional<std::uint64_t>& stream) {
  ctx->saved_data[key] = stream ? c10::IValue(static_cast<std::int64_t>(*stream)) : c10::IValue();
}

/// The stream save_stream kept under `key`.
inline std::optional<std::uint64_t> saved_stream(torch::autograd::AutogradContext* ctx, const std::string& key) {
  const c10::IValue& value = ctx->saved_data[key];
  if (value.isNone()) return std::nullopt;
  return static_cast<std::uint64_t>(value.toInt());
}

}  // namespace bvhtok::torch_support
