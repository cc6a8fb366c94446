#include "bvhtok/base/bfloat16.hpp"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace bvhtok {
inline namespace base {

namespace {
void round_in_scalar_code(const float* in, std::int64_t count, std::uint16_t* out) {
  for (std::int64_t i = 0; i < count; ++i) out[i] = bfloat16_from_float(in[i]);
}

#if defined(__x86_64__)
__attribute__((target("avx512f,avx512bf16,avx512vl,avx512bw"))) void round_with_avx512_bf16(const float* in, std::int64_t count,
                                                                                              std::uint16_t* out) {
  std::int64_t i = 0;
  for (; i + 32 <= count; i += 32) {
    const __m512bh pair = _mm512_cvtne2ps_pbh(_mm512_loadu_ps(in + i + 16), _mm512_loadu_ps(in + i));
    _mm512_storeu_si512(reinterpret_cast<void*>(out + i), reinterpret_cast<__m512i>(pair));
  }
  // The last 1 to 31 values in masked vectors (rows of 90 channels would leave 26 to scalar code).
  for (; i < count; i += 16) {
    const std::int64_t left = count - i;
    const __mmask16 mask = left >= 16 ? static_cast<__mmask16>(0xffff) : static_cast<__mmask16>((1u << left) - 1);
    const __m256bh half = _mm512_cvtneps_pbh(_mm512_maskz_loadu_ps(mask, in + i));
    _mm256_mask_storeu_epi16(reinterpret_cast<void*>(out + i), mask, reinterpret_cast<__m256i>(half));
  }
}

// The instructions themselves (not cpu_has_bf16(), which a test may turn off).
bool has_avx512_bf16() {
  static const bool has = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512bf16") && __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512bw");
  }();
  return has;
}
#endif
}  // namespace

void round_to_bfloat16(const float* in, std::int64_t count, std::uint16_t* out) {
#if defined(__x86_64__)
  if (has_avx512_bf16()) return round_with_avx512_bf16(in, count, out);
#endif
  round_in_scalar_code(in, count, out);
}

}  // namespace base
}  // namespace bvhtok
