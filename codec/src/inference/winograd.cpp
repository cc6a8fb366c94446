#include "inference/winograd.hpp"

#include <algorithm>

#include "inference/winograd_input.hpp"
#include "bvhtok/base/cpu_features.hpp"

namespace bvhtok::codec::winograd {

namespace {
// F(4,3) at the points 0, 1, -1, 2, -2 and infinity.
constexpr float kG[kTileInputs][3] = {{1.f / 4, 0, 0},          {-1.f / 6, -1.f / 6, -1.f / 6}, {-1.f / 6, 1.f / 6, -1.f / 6},
                                      {1.f / 24, 1.f / 12, 1.f / 6}, {1.f / 24, -1.f / 12, 1.f / 6}, {0, 0, 1}};

std::int64_t ceil_div(std::int64_t a, std::int64_t b) { return (a + b - 1) / b; }

// Writes 16 lanes of a transformed input in float32.
inline void copy_lanes(const float* v, float* out) { std::copy_n(v, kLanes, out); }

// Writes one output frame: bias, ReLU and accumulation as `options` say.
inline void store_output(const float* y, const float* bias, const OutputOptions& options, float* out) {
  for (int k = 0; k < kLanes; ++k) {
    const float v = options.relu ? std::max(0.f, y[k] + bias[k]) : y[k] + bias[k];
    out[k] = options.accumulate ? out[k] + v : v;
  }
}
}  // namespace

Tiling tiling(std::int64_t length, std::int64_t dilation) {
  return Tiling{length, dilation, ceil_div(ceil_div(length, dilation), kTile)};
}

std::int64_t winograd_products(const Tiling& t) { return kTileInputs * t.dilation * t.tiles; }

std::int64_t direct_products(std::int64_t length, std::int64_t dilation) {
  return length + 2 * std::max<std::int64_t>(0, length - dilation);
}

void transform_weights(const float* weights, int out, int in, int out_padded, int in_padded, float* transformed) {
  std::fill_n(transformed, static_cast<std::int64_t>(kTileInputs) * out_padded * in_padded, 0.f);
  for (int r = 0; r < kTileInputs; ++r)
    for (int o = 0; o < out; ++o)
      for (int c = 0; c < in; ++c) {
        const float* g = weights + (static_cast<std::int64_t>(o) * in + c) * 3;
        transformed[(static_cast<std::int64_t>(r) * out_padded + o) * in_padded + c] =
            kG[r][0] * g[0] + kG[r][1] * g[1] + kG[r][2] * g[2];
      }
}

BVHTOK_VECTOR_CLONES
void transform_input_block(const float* src, std::int64_t window, std::int64_t block, std::int64_t blocks,
                           std::int64_t source_length, bool upsample, const Tiling& t, std::int64_t columns, float* u) {
  input_tiles(src, window, block, blocks, source_length, upsample, t, columns, u, copy_lanes);
}

BVHTOK_VECTOR_CLONES
void transform_output_block(const float* m, std::int64_t window, std::int64_t block, std::int64_t blocks,
                            const Tiling& t, std::int64_t columns, const OutputOptions& options, float* dst) {
  float* channel = dst + (window * blocks + block) * t.length * kLanes;
  const float* bias = options.bias ? options.bias + block * kLanes : kZeroLanes;
  const std::int64_t row_stride = blocks * columns * kLanes;
  for (std::int64_t p = 0; p < t.dilation; ++p)
    for (std::int64_t j = 0; j < t.tiles; ++j) {
      const float* in = m + (block * columns + (window * t.dilation + p) * t.tiles + j) * kLanes;
      float n[kTileInputs][kLanes], y[kTile][kLanes];  // local copies: no aliasing, so the lanes vectorise
      for (int r = 0; r < kTileInputs; ++r) std::copy_n(in + r * row_stride, kLanes, n[r]);
      for (int k = 0; k < kLanes; ++k) {
        const float a = n[1][k] + n[2][k], b = n[1][k] - n[2][k], c = n[3][k] + n[4][k], e = n[3][k] - n[4][k];
        y[0][k] = n[0][k] + a + c;
        y[1][k] = b + 2 * e;
        y[2][k] = a + 4 * c;
        y[3][k] = b + 8 * e + n[5][k];
      }
      for (int q = 0; q < kTile; ++q) {
        const std::int64_t frame = (kTile * j + q) * t.dilation + p;
        if (frame >= t.length) break;
        store_output(y[q], bias, options, channel + frame * kLanes);
      }
    }
}

namespace halving {

Tiling tiling(std::int64_t output_length) { return Tiling{output_length, 1, ceil_div(output_length, kTile)}; }

void transform_weights(const float* weights, int out, int in, int out_padded, int in_padded, float* transformed) {
  // Rows: A, (A + B) / 2, (A - B) / 2, B with A = [w0 w1], B = [w2 w3] (the 1/2 taken from the input transform).
  constexpr float kA[kRows] = {1, 0.5f, 0.5f, 0}, kB[kRows] = {0, 0.5f, -0.5f, 1};
  const std::int64_t stacked = 2 * static_cast<std::int64_t>(in_padded);
  std::fill_n(transformed, kRows * out_padded * stacked, 0.f);
  for (int r = 0; r < kRows; ++r)
    for (int o = 0; o < out; ++o)
      for (int half = 0; half < 2; ++half)
        for (int c = 0; c < in; ++c) {
          const float* w = weights + (static_cast<std::int64_t>(o) * in + c) * 4;
          transformed[(static_cast<std::int64_t>(r) * out_padded + o) * stacked + half * in_padded + c] =
              kA[r] * w[half] + kB[r] * w[2 + half];
        }
}

BVHTOK_VECTOR_CLONES
void transform_input_block(const float* src, std::int64_t window, std::int64_t block, std::int64_t blocks,
                           std::int64_t source_length, const Tiling& t, std::int64_t columns, float* u) {
  input_tiles(src, window, block, blocks, source_length, t, columns, u, copy_lanes);
}

BVHTOK_VECTOR_CLONES
void transform_output_block(const float* m, std::int64_t window, std::int64_t block, std::int64_t blocks,
                            const Tiling& t, std::int64_t columns, const OutputOptions& options, float* dst) {
  float* channel = dst + (window * blocks + block) * t.length * kLanes;
  const float* bias = options.bias ? options.bias + block * kLanes : kZeroLanes;
  const std::int64_t row_stride = blocks * columns * kLanes;
  for (std::int64_t q = 0; q < t.tiles; ++q) {
    const float* in = m + (block * columns + window * t.tiles + q) * kLanes;
    float n[kRows][kLanes], y[kTile][kLanes];
    for (int r = 0; r < kRows; ++r) std::copy_n(in + r * row_stride, kLanes, n[r]);
    for (int k = 0; k < kLanes; ++k) {
      y[0][k] = n[0][k] + n[1][k] + n[2][k];
      y[1][k] = n[1][k] - n[2][k];
      y[2][k] = n[1][k] + n[2][k] + n[3][k];
    }
    for (int i = 0; i < kTile && kTile * q + i < t.length; ++i)
      store_output(y[i], bias, options, channel + (kTile * q + i) * kLanes);
  }
}

}  // namespace halving

}  // namespace bvhtok::codec::winograd
