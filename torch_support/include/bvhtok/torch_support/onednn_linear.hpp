// Linear layers whose three matrix products (forward, input gradient, weight gradient) run on oneDNN's
// sgemm instead of libtorch's BLAS. Debian's libtorch multiplies float32 matrices with OpenBLAS, whose
// kernel on these AVX-512 processors is its AVX2 one ("HASWELL"): bench_codec measures OpenBLAS's sgemm
// at about 217 GFLOP/s and oneDNN's at about 390 on 2 cores. The prior's training spends about 40 % of
// its time in those products.
#pragma once

#include <torch/torch.h>

namespace bvhtok::torch_support {

/// layer(x) for x (..., in_features): x W^T + b, with gradients for x, W and b, the same values as
/// torch::nn::Linear's up to float32 round-off. For float32 tensors with gradients on (training) and
/// outside autocast the products run on oneDNN's sgemm; otherwise (sampling, evaluation, bfloat16
/// autocast, other types) this is layer.forward(x).
torch::Tensor linear(torch::nn::LinearImpl& layer, const torch::Tensor& x);

}  // namespace bvhtok::torch_support
