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

/// A 16-bit value (0 to 65535) for position `index` (its low 32 bits) of the random stream `stream`:
/// a counter-based hash (murmur3's finaliser of the index offset and masked by the stream), so that
/// the same stream and index give the same value on any thread, in any order. Every step of the hash
/// is a bijection of 32 bits, so for a stream drawn at random each position's value is exactly
/// uniform: rounding with it has no bias.
inline std::uint32_t rounding_noise(std::uint64_t stream, std::uint64_t index) {
  std::uint32_t h = (static_cast<std::uint32_t>(index) + static_cast<std::uint32_t>(stream)) ^ static_cast<std::uint32_t>(stream >> 32);
  h ^= h >> 16;
  h *= 0x85ebca6bu;
  h ^= h >> 13;
  h *= 0xc2b2ae35u;
  h ^= h >> 16;
  return h & 0xffffu;
}

/// `value` rounded stochastically to one of the two bfloat16 values around it: up (away from zero)
/// with probability equal to its distance from the lower one over their gap, so that the expected
/// result is `value` itself. `noise` (0 to 65535, uniform) is added to the 16 bits that bfloat16
/// drops, which are then dropped. NaN, infinity and subnormals as in bfloat16_from_float; a value
/// above the largest finite bfloat16 may round up to infinity. Branch-free, so that a loop of it
/// vectorises.
inline std::uint16_t bfloat16_from_float_stochastic(float value, std::uint32_t noise) {
  std::uint32_t bits;
  std::memcpy(&bits, &value, sizeof bits);
  const std::uint32_t rounded = (bits + (noise & 0xffffu)) >> 16;
  const std::uint32_t quiet_nan = (bits >> 16) | 0x40u, signed_zero = (bits >> 16) & 0x8000u;
  const bool nan = (bits & 0x7fffffffu) > 0x7f800000u, subnormal = (bits & 0x7f800000u) == 0;
  return static_cast<std::uint16_t>(nan ? quiet_nan : subnormal ? signed_zero : rounded);
}

/// out[i] = bfloat16_from_float_stochastic(in[i], rounding_noise(stream, first_index + i)) for
/// i < count, on this thread: stochastic rounding of a block whose first value is number
/// `first_index` of the stream (a buffer converted in pieces gets the bits it would get whole).
void round_to_bfloat16_stochastic(const float* in, std::int64_t count, std::uint16_t* out, std::uint64_t stream,
                                  std::int64_t first_index);

}  // namespace base
}  // namespace bvhtok
