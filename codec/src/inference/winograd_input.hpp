// The Winograd input transforms' loops (winograd.hpp), for any type of U: winograd.cpp instantiates
// them for float32 (cloned for AVX-512 and AVX2), winograd_bf16.cpp for bfloat16 under AVX512_BF16.
// `store(v, out)` writes the 16 float32 lanes v of one transformed row at `out`.
#pragma once

#include <algorithm>

#include "inference/winograd.hpp"

namespace bvhtok::codec::winograd {

alignas(64) inline constexpr float kZeroLanes[kLanes] = {};

/// B^T x for every tile of window `window`, channel block `block` (see transform_input_block).
template <class Out, class Store>
[[gnu::always_inline]] inline void input_tiles(const float* src, std::int64_t window, std::int64_t block,
                                               std::int64_t blocks, std::int64_t source_length, bool upsample,
                                               const Tiling& t, std::int64_t columns, Out* u, Store store) {
  const float* channel = src + (window * blocks + block) * source_length * kLanes;
  const std::int64_t row_stride = blocks * columns * kLanes;  // from one of the 6 rows of U to the next
  for (std::int64_t p = 0; p < t.dilation; ++p)
    for (std::int64_t j = 0; j < t.tiles; ++j) {
      const float* x[kTileInputs];
      for (int r = 0; r < kTileInputs; ++r) {
        const std::int64_t l = kTile * j - 1 + r, frame = l * t.dilation + p;
        x[r] = (l < 0 || frame >= t.length) ? kZeroLanes : channel + (upsample ? frame / 2 : frame) * kLanes;
      }
      float d[kTileInputs][kLanes], v[kTileInputs][kLanes];  // local copies: no aliasing, so the lanes vectorise
      for (int r = 0; r < kTileInputs; ++r) std::copy_n(x[r], kLanes, d[r]);
      for (int k = 0; k < kLanes; ++k) {
        v[0][k] = 4 * d[0][k] - 5 * d[2][k] + d[4][k];
        v[1][k] = -4 * (d[1][k] + d[2][k]) + d[3][k] + d[4][k];
        v[2][k] = 4 * (d[1][k] - d[2][k]) - d[3][k] + d[4][k];
        v[3][k] = 2 * (d[3][k] - d[1][k]) - d[2][k] + d[4][k];
        v[4][k] = 2 * (d[1][k] - d[3][k]) - d[2][k] + d[4][k];
        v[5][k] = 4 * d[1][k] - 5 * d[3][k] + d[5][k];
      }
      Out* out = u + (block * columns + (window * t.dilation + p) * t.tiles + j) * kLanes;
      for (int r = 0; r < kTileInputs; ++r) store(v[r], out + r * row_stride);
    }
}

namespace halving {
/// Both halves of the stacked signal for channel block `block` (see halving::transform_input_block).
template <class Out, class Store>
[[gnu::always_inline]] inline void input_tiles(const float* src, std::int64_t window, std::int64_t block,
                                               std::int64_t blocks, std::int64_t source_length, const Tiling& t,
                                               std::int64_t columns, Out* u, Store store) {
  const float* channel = src + (window * blocks + block) * source_length * kLanes;
  const std::int64_t row_stride = 2 * blocks * columns * kLanes;
  for (int half = 0; half < 2; ++half)  // s[j] = [x[2j - 1]; x[2j]]
    for (std::int64_t q = 0; q < t.tiles; ++q) {
      float d[kRows][kLanes], v[kRows][kLanes];
      for (int r = 0; r < kRows; ++r) {
        const std::int64_t frame = 2 * (kTile * q + r) - 1 + half;
        std::copy_n(frame < 0 || frame >= source_length ? kZeroLanes : channel + frame * kLanes, kLanes, d[r]);
      }
      for (int k = 0; k < kLanes; ++k) {
        v[0][k] = d[0][k] - d[2][k];
        v[1][k] = d[1][k] + d[2][k];
        v[2][k] = d[2][k] - d[1][k];
        v[3][k] = d[3][k] - d[1][k];
      }
      Out* out = u + ((half * blocks + block) * columns + window * t.tiles + q) * kLanes;
      for (int r = 0; r < kRows; ++r) store(v[r], out + r * row_stride);
    }
}
}  // namespace halving

}  // namespace bvhtok::codec::winograd
