// Linear layers whose three matrix products (forward, input gradient, weight gradient) run on oneDNN's
// sgemm instead of libtorch's BLAS. Debian's libtorch multiplies float32 matrices with OpenBLAS, whose
// kernel on these AVX-512 processors is its AVX2 one ("HASWELL"): bench_codec measures OpenBLAS's sgemm
// at about 217 GFLOP/s and oneDNN's at about 390 on 2 cores. The prior's training spends about 40 % of
// its time in those products.
#pragma once

#include <torch/torch.h>

namespace bvhtok::torch_support {

/// layer(x) for x (..., in_features): x W^T + b, with gradients for x, W and b, with gradients on
/// (training):
/// - float32 outside autocast: the products on oneDNN's sgemm, torch::nn::Linear's values up to
///   float32 round-off;
/// - under bfloat16 autocast, on a processor with bfloat16 instructions (cpu_has_bf16): the products on oneDNN's bf16 matmul (x and W read as bfloat16, sums
///   and the result in float32, where autocast's linear rounds its result to bfloat16), and W's
///   gradient in float32 for its float32 master copy.
/// Otherwise (sampling and evaluation without gradients, other types or autocast types) it is
/// layer.forward(x).
torch::Tensor linear(torch::nn::LinearImpl& layer, const torch::Tensor& x);

}  // namespace bvhtok::torch_support
