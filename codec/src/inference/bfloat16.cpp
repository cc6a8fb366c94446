#include "inference/bfloat16.hpp"

#include <ATen/Parallel.h>
#include <immintrin.h>

#include <cstring>

namespace bvhtok::codec {

namespace {
// The scalar rounding, for the tail (and the reference of the vector path).
std::uint16_t round_to_bfloat16(float value) {
  std::uint32_t bits;
  std::memcpy(&bits, &value, sizeof bits);
  if ((bits & 0x7fffffffu) > 0x7f800000u) return static_cast<std::uint16_t>((bits >> 16) | 0x40u);  // quiet NaN
  if ((bits & 0x7f800000u) == 0) return static_cast<std::uint16_t>((bits >> 16) & 0x8000u);  // subnormal: zero, as the instruction does
  bits += 0x7fffu + ((bits >> 16) & 1u);
  return static_cast<std::uint16_t>(bits >> 16);
}

__attribute__((target("avx512f,avx512bf16,avx512vl,avx512bw"))) void convert_block(const float* in, std::int64_t count,
                                                                                     std::uint16_t* out) {
  std::int64_t i = 0;
  for (; i + 32 <= count; i += 32) {
    const __m512bh pair = _mm512_cvtne2ps_pbh(_mm512_loadu_ps(in + i + 16), _mm512_loadu_ps(in + i));
    _mm512_storeu_si512(reinterpret_cast<void*>(out + i), reinterpret_cast<__m512i>(pair));
  }
  for (; i < count; ++i) out[i] = round_to_bfloat16(in[i]);
}

void round_block(const float* in, std::int64_t count, std::uint16_t* out) {
  for (std::int64_t i = 0; i < count; ++i) out[i] = round_to_bfloat16(in[i]);
}

bool has_bf16_instructions() {
#if defined(__x86_64__)
  static const bool has = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512bf16") && __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512bw");
  }();
  return has;
#else
  return false;
#endif
}
}  // namespace

void to_bfloat16(const float* in, std::int64_t count, std::uint16_t* out) {
  constexpr std::int64_t kGrain = std::int64_t{1} << 15;
  const auto convert = has_bf16_instructions() ? &convert_block : &round_block;
  at::parallel_for(0, (count + kGrain - 1) / kGrain, 1, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t b = begin; b < end; ++b) {
      const std::int64_t first = b * kGrain;
      convert(in + first, std::min(kGrain, count - first), out + first);
    }
  });
}

}  // namespace bvhtok::codec
