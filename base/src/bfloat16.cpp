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

namespace {
void round_stochastically_in_scalar_code(const float* in, std::int64_t count, std::uint16_t* out, std::uint64_t stream,
                                         std::uint64_t first) {
  for (std::int64_t i = 0; i < count; ++i)
    out[i] = bfloat16_from_float_stochastic(in[i], rounding_noise(stream, first + static_cast<std::uint64_t>(i)));
}

#if defined(__x86_64__)
// rounding_noise and bfloat16_from_float_stochastic on 16 values at a time (the compiler's own
// vectorisation of the scalar loop runs 10x slower than rounding to nearest: 64-bit index arithmetic).
__attribute__((target("avx512f,avx512bw,avx512vl"))) void round_stochastically_with_avx512(const float* in, std::int64_t count,
                                                                                          std::uint16_t* out, std::uint64_t stream,
                                                                                          std::uint64_t first) {
  const __m512i lanes = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __mmask16 all = 0xffff;
  const __m512i low = _mm512_set1_epi32(static_cast<int>(stream));
  const __m512i high = _mm512_set1_epi32(static_cast<int>(stream >> 32));
  const __m512i mix1 = _mm512_set1_epi32(static_cast<int>(0x85ebca6bu)), mix2 = _mm512_set1_epi32(static_cast<int>(0xc2b2ae35u));
  const __m512i magnitude = _mm512_set1_epi32(0x7fffffff), infinity = _mm512_set1_epi32(0x7f800000);
  const __m512i quiet = _mm512_set1_epi32(0x40), sign = _mm512_set1_epi32(0x8000), noise_bits = _mm512_set1_epi32(0xffff);
  for (std::int64_t i = 0; i < count; i += 16) {
    const std::int64_t left = count - i;
    const __mmask16 mask = left >= 16 ? static_cast<__mmask16>(0xffff) : static_cast<__mmask16>((1u << left) - 1);
    const __m512i index = _mm512_add_epi32(_mm512_set1_epi32(static_cast<int>(first + static_cast<std::uint64_t>(i))), lanes);
    // (The masked shifts with a full mask: GCC 12 warns of its own undefined vector in the plain ones.)
    __m512i h = _mm512_xor_si512(_mm512_add_epi32(index, low), high);
    h = _mm512_xor_si512(h, _mm512_maskz_srli_epi32(all, h, 16));
    h = _mm512_mullo_epi32(h, mix1);
    h = _mm512_xor_si512(h, _mm512_maskz_srli_epi32(all, h, 13));
    h = _mm512_mullo_epi32(h, mix2);
    h = _mm512_xor_si512(h, _mm512_maskz_srli_epi32(all, h, 16));
    const __m512i bits = _mm512_maskz_loadu_epi32(mask, in + i);
    __m512i rounded = _mm512_maskz_srli_epi32(all, _mm512_add_epi32(bits, _mm512_and_si512(h, noise_bits)), 16);
    const __m512i top = _mm512_maskz_srli_epi32(all, bits, 16);
    const __mmask16 nan = _mm512_cmpgt_epu32_mask(_mm512_and_si512(bits, magnitude), infinity);
    const __mmask16 subnormal = _mm512_testn_epi32_mask(bits, infinity);
    rounded = _mm512_mask_mov_epi32(rounded, nan, _mm512_or_si512(top, quiet));
    rounded = _mm512_mask_mov_epi32(rounded, subnormal, _mm512_and_si512(top, sign));
    _mm512_mask_cvtepi32_storeu_epi16(out + i, mask, rounded);
  }
}

bool has_avx512() {
  static const bool has = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl");
  }();
  return has;
}
#endif
}  // namespace

void round_to_bfloat16_stochastic(const float* in, std::int64_t count, std::uint16_t* out, std::uint64_t stream,
                                  std::int64_t first_index) {
  const auto first = static_cast<std::uint64_t>(first_index);
#if defined(__x86_64__)
  if (has_avx512()) return round_stochastically_with_avx512(in, count, out, stream, first);
#endif
  round_stochastically_in_scalar_code(in, count, out, stream, first);
}

}  // namespace base
}  // namespace bvhtok
