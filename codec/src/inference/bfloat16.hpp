// float32 -> bfloat16 conversion of activations for the bf16 convolution program: round to nearest
// even, 32 values per AVX512_BF16 instruction (the program only runs in bf16 on such processors).
#pragma once

#include <cstdint>

namespace bvhtok::codec {

/// out[i] = bfloat16(in[i]) for i < count (round to nearest even; NaN stays NaN; a subnormal input,
/// below 1.18e-38 in magnitude, becomes zero of its sign), on the compute threads: base's
/// round_to_bfloat16 (bvhtok/base/bfloat16.hpp) over chunks of the array.
void to_bfloat16(const float* in, std::int64_t count, std::uint16_t* out);

}  // namespace bvhtok::codec
