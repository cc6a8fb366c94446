#include "adamw_update.hpp"

#include <algorithm>
#include <cmath>

#include "bvhtok/base/cpu_features.hpp"

namespace bvhtok::torch_support {

namespace {

// adamw_update's arithmetic on element i (inlined into each clone, so both updates round alike).
__attribute__((always_inline)) inline void update_element(const AdamWTerms& t, float* __restrict p, float gi,
                                                          float* __restrict m, float* __restrict v, std::int64_t i) {
  const float mi = m[i] * t.beta1 + gi * t.one_minus_beta1;
  const float vi = v[i] * t.beta2 + t.one_minus_beta2 * gi * gi;
  m[i] = mi;
  v[i] = vi;
  const float denominator = std::sqrt(vi) / t.sqrt_correction2 + t.eps;
  p[i] = p[i] * t.decay + t.negative_step * (mi / denominator);
}

constexpr std::int64_t kChunk = 1024;  // elements of the summed gradient held at once (4 KiB)

}  // namespace

BVHTOK_VECTOR_CLONES
void adamw_update(const AdamWSpan& s) {
  const AdamWTerms t = *s.terms;
  float* __restrict p = s.parameter;
  const float* __restrict g = s.gradient;
  float* __restrict m = s.exp_avg;
  float* __restrict v = s.exp_avg_sq;
  for (std::int64_t i = 0; i < s.count; ++i) update_element(t, p, g[i], m, v, i);
}

BVHTOK_VECTOR_CLONES
void adamw_update_summed(const AdamWSpan* const* ranks, int count) {
  const AdamWSpan& own = *ranks[0];
  const AdamWTerms t = *own.terms;
  float sum[kChunk];
  // Plain loops rather than std::copy_n (see CMakeLists.txt: no `rep movs`).
  for (std::int64_t at = 0; at < own.count; at += kChunk) {
    const std::int64_t n = std::min(kChunk, own.count - at);
    const float* __restrict g0 = own.gradient + at;
    if (count == 1)
      for (std::int64_t i = 0; i < n; ++i) sum[i] = g0[i];
    else {
      const float* __restrict g1 = ranks[1]->gradient + at;
      for (std::int64_t i = 0; i < n; ++i) sum[i] = g0[i] + g1[i];
    }
    for (int r = 2; r < count; ++r) {
      const float* __restrict g = ranks[r]->gradient + at;
      for (std::int64_t i = 0; i < n; ++i) sum[i] += g[i];
    }
    float* __restrict p = own.parameter + at;
    float* __restrict m = own.exp_avg + at;
    float* __restrict v = own.exp_avg_sq + at;
    for (std::int64_t i = 0; i < n; ++i) update_element(t, p, sum[i], m, v, i);
    for (int r = 1; r < count; ++r) {
      float* __restrict to = ranks[r]->parameter + at;
      for (std::int64_t i = 0; i < n; ++i) to[i] = p[i];
    }
  }
}

}  // namespace bvhtok::torch_support
