#include "adamw_update.hpp"

#include <cmath>

#include "bvhtok/base/cpu_features.hpp"

namespace bvhtok::torch_support {

BVHTOK_VECTOR_CLONES
void adamw_update(const AdamWSpan& s) {
  const AdamWTerms t = *s.terms;
  float* __restrict p = s.parameter;
  const float* __restrict g = s.gradient;
  float* __restrict m = s.exp_avg;
  float* __restrict v = s.exp_avg_sq;
  for (std::int64_t i = 0; i < s.count; ++i) {
    const float gi = g[i];
    const float mi = m[i] * t.beta1 + gi * t.one_minus_beta1;
    const float vi = v[i] * t.beta2 + t.one_minus_beta2 * gi * gi;
    m[i] = mi;
    v[i] = vi;
    const float denominator = std::sqrt(vi) / t.sqrt_correction2 + t.eps;
    p[i] = p[i] * t.decay + t.negative_step * (mi / denominator);
  }
}

}  // namespace bvhtok::torch_support
