// bfloat16 values as their 16 raw bits (the upper half of a float32), converted in plain scalar code
// that compilers vectorise: for the loops that read or write bf16 activations next to oneDNN's kernels.
#pragma once

#include <cstdint>
#include <cstring>

namespace bvhtok {
inline namespace base {

/// The float32 a bfloat16 stands for (exact).
inline float float_from_bfloat16(std::uint16_t bits) {
  const std::uint32_t wide = static_cast<std::uint32_t>(bits) << 16;
  float value;
  std::memcpy(&value, &wide, sizeof value);
  return value;
}

/// `value` rounded to bfloat16 as AVX512_BF16's conversion does: to nearest, ties to even; a NaN stays
/// a (quiet) NaN; a subnormal input (below 1.18e-38 in magnitude) becomes zero of its sign.
/// Branch-free, so that a loop of it vectorises.
inline std::uint16_t bfloat16_from_float(float value) {
  std::uint32_t bits;
  std::memcpy(&bits, &value, sizeof bits);
  const std::uint32_t rounded = (bits + 0x7fffu + ((bits >> 16) & 1u)) >> 16;
  const std::uint32_t quiet_nan = (bits >> 16) | 0x40u, signed_zero = (bits >> 16) & 0x8000u;
  const bool nan = (bits & 0x7fffffffu) > 0x7f800000u, subnormal = (bits & 0x7f800000u) == 0;
  return static_cast<std::uint16_t>(nan ? quiet_nan : subnormal ? signed_zero : rounded);
}

/// out[i] = bfloat16_from_float(in[i]) for i < count, on this thread: AVX512_BF16's conversion (32
/// values per instruction) where the processor has it, the same rounding in scalar code elsewhere.
void round_to_bfloat16(const float* in, std::int64_t count, std::uint16_t* out);

}  // namespace base
}  // namespace bvhtok
