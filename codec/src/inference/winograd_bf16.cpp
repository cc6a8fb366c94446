// The Winograd input transforms writing U in bfloat16 for a bfloat16 program: compiled for
// AVX512_BF16 (one conversion instruction per 16 lanes), which such a program needs anyway.
#include <immintrin.h>

#include <algorithm>

#include "inference/winograd.hpp"

#pragma GCC push_options
#pragma GCC target("avx512f,avx512bf16,avx512vl,avx512bw")
#include "inference/winograd_input.hpp"

namespace bvhtok::codec::winograd {

namespace {
// 16 float32 lanes rounded to bfloat16 (to nearest even, as to_bfloat16).
inline void round_lanes(const float* v, std::uint16_t* out) {
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(out), reinterpret_cast<__m256i>(_mm512_cvtneps_pbh(_mm512_loadu_ps(v))));
}
}  // namespace

void transform_input_block(const float* src, std::int64_t window, std::int64_t block, std::int64_t blocks,
                           std::int64_t source_length, bool upsample, const Tiling& t, std::int64_t columns,
                           std::uint16_t* u) {
  input_tiles(src, window, block, blocks, source_length, upsample, t, columns, u, round_lanes);
}

namespace halving {
void transform_input_block(const float* src, std::int64_t window, std::int64_t block, std::int64_t blocks,
                           std::int64_t source_length, const Tiling& t, std::int64_t columns, std::uint16_t* u) {
  input_tiles(src, window, block, blocks, source_length, t, columns, u, round_lanes);
}
}  // namespace halving

}  // namespace bvhtok::codec::winograd

#pragma GCC pop_options
