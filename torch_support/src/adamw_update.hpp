// The arithmetic of one AdamW update over contiguous float32 arrays, apart from torch, so that its
// file compiles with -fno-math-errno (the square root then vectorises) and without the torch
// precompiled header; cloned for AVX-512 and AVX2 (BVHTOK_VECTOR_CLONES).
#pragma once

#include <cstdint>

namespace bvhtok::torch_support {

/// The float32 constants of one parameter's update at its step t.
struct AdamWTerms {
  float decay;             ///< 1 - lr wd
  float beta1, one_minus_beta1;
  float beta2, one_minus_beta2;
  float sqrt_correction2;  ///< sqrt(1 - b2^t)
  float eps;
  float negative_step;     ///< -lr / (1 - b1^t)
};

/// One contiguous run of `count` elements of a parameter, its gradient and its two moments.
struct AdamWSpan {
  float* parameter;
  const float* gradient;
  float* exp_avg;
  float* exp_avg_sq;
  std::int64_t count;
  const AdamWTerms* terms;
};

/// m <- b1 m + (1 - b1) g;  v <- b2 v + (1 - b2) g^2;  p <- p decay - step m / (sqrt(v) / sqrt_correction2 + eps).
void adamw_update(const AdamWSpan& span);

/// The same span of every rank's copy of a model (`ranks` of them, rank order): the update of
/// adamw_update with g the ranks' gradients added in rank order (g_0 + g_1 + ...), on rank 0's
/// parameter and moments with rank 0's terms; the new parameter is then written to every rank's
/// copy. The result is the one each rank would get from adamw_update after its gradient had been
/// replaced by that sum, to the bit.
void adamw_update_summed(const AdamWSpan* const* ranks, int count);

}  // namespace bvhtok::torch_support
