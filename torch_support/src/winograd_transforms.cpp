#include "winograd_transforms.hpp"

#include <algorithm>
#include <cstring>
#include <vector>

#include "bvhtok/base/bfloat16.hpp"
#include "bvhtok/base/cpu_features.hpp"

namespace bvhtok::torch_support::winograd {

// F(4,3) at the points 0, 1, -1, 2, -2 and infinity.
const float kWeightTransform[kInputs * 3] = {1.f / 4,  0,        0,       -1.f / 6, -1.f / 6, -1.f / 6,
                                             -1.f / 6, 1.f / 6,  -1.f / 6, 1.f / 24, 1.f / 12, 1.f / 6,
                                             1.f / 24, -1.f / 12, 1.f / 6, 0,        0,        1};

namespace {

std::int64_t ceil_div(std::int64_t a, std::int64_t b) { return (a + b - 1) / b; }

// Where column `column` sits: its window, phase and tile.
struct Column {
  std::int64_t window, phase, tile;
};
Column locate(const Tiling& t, std::int64_t column) {
  return {column / (t.dilation * t.tiles), (column / t.tiles) % t.dilation, column % t.tiles};
}

// Frame of position l of a phase, or -1 outside the window.
inline std::int64_t frame_of(const Tiling& t, std::int64_t phase, std::int64_t l) {
  const std::int64_t frame = l * t.dilation + phase;
  return l < 0 || frame >= t.length ? -1 : frame;
}

// Row `frame` of window `window` in float32: a pointer into x, or a copy into `scratch` (bfloat16),
// or zeros (frame -1).
const float* load_row(const void* x, bool bfloat16, std::int64_t channels, const Tiling& t, std::int64_t window,
                      std::int64_t frame, const float* zeros, float* scratch) {
  if (frame < 0) return zeros;
  const std::int64_t at = (window * t.length + frame) * channels;
  if (!bfloat16) return static_cast<const float*>(x) + at;
  const auto* bits = static_cast<const std::uint16_t*>(x) + at;
  for (std::int64_t c = 0; c < channels; ++c) scratch[c] = float_from_bfloat16(bits[c]);
  return scratch;
}

// Stores `count` float32 values at value `offset` of `to`, as `output` says.
inline void store_row(const float* from, std::int64_t count, void* to, std::int64_t offset, const Output& output) {
  if (!output.bfloat16) {
    std::copy_n(from, count, static_cast<float*>(to) + offset);
    return;
  }
  auto* target = static_cast<std::uint16_t*>(to) + offset;
  if (output.stochastic) round_to_bfloat16_stochastic(from, count, target, *output.stochastic, offset);
  else round_to_bfloat16(from, count, target);
}

// The per-channel arithmetic of one tile, over `n` channels, with every row its own restrict-qualified
// pointer (inlined into each clone): with the rows as an array of pointers the compiler cannot tell the
// stores from the loads, and these loops stayed scalar.
#define BVHTOK_TILE_KERNEL __attribute__((always_inline)) inline

// v = B^T d: the 6 products' inputs of a tile from its 6 input rows.
BVHTOK_TILE_KERNEL void input_tile(const float* __restrict d0, const float* __restrict d1, const float* __restrict d2,
                                   const float* __restrict d3, const float* __restrict d4, const float* __restrict d5,
                                   float* __restrict v0, float* __restrict v1, float* __restrict v2, float* __restrict v3,
                                   float* __restrict v4, float* __restrict v5, std::int64_t n) {
  for (std::int64_t c = 0; c < n; ++c) {
    v0[c] = 4 * d0[c] - 5 * d2[c] + d4[c];
    v1[c] = -4 * (d1[c] + d2[c]) + d3[c] + d4[c];
    v2[c] = 4 * (d1[c] - d2[c]) - d3[c] + d4[c];
    v3[c] = 2 * (d3[c] - d1[c]) - d2[c] + d4[c];
    v4[c] = 2 * (d1[c] - d3[c]) - d2[c] + d4[c];
    v5[c] = 4 * d1[c] - 5 * d3[c] + d5[c];
  }
}

// v = A g: the 6 products' gradients of a tile from its 4 output gradients.
BVHTOK_TILE_KERNEL void output_gradient_tile(const float* __restrict g0, const float* __restrict g1, const float* __restrict g2,
                                             const float* __restrict g3, float* __restrict v0, float* __restrict v1,
                                             float* __restrict v2, float* __restrict v3, float* __restrict v4,
                                             float* __restrict v5, std::int64_t n) {
  for (std::int64_t c = 0; c < n; ++c) {
    const float even = g0[c] + g2[c], odd = g1[c] + g3[c], even4 = g0[c] + 4 * g2[c], odd2 = 2 * g1[c] + 8 * g3[c];
    v0[c] = g0[c];
    v1[c] = even + odd;
    v2[c] = even - odd;
    v3[c] = even4 + odd2;
    v4[c] = even4 - odd2;
    v5[c] = g3[c];
  }
}

// d += B u: a tile's 6 input frames' shares of the gradient from its 6 products' gradients.
BVHTOK_TILE_KERNEL void input_gradient_tile(const float* __restrict u0, const float* __restrict u1, const float* __restrict u2,
                                            const float* __restrict u3, const float* __restrict u4, const float* __restrict u5,
                                            float* __restrict d0, float* __restrict d1, float* __restrict d2,
                                            float* __restrict d3, float* __restrict d4, float* __restrict d5, std::int64_t n) {
  for (std::int64_t c = 0; c < n; ++c) {
    const float s12 = u1[c] + u2[c], s34 = u3[c] + u4[c];
    d0[c] += 4 * u0[c];
    d1[c] += 4 * (u2[c] - u1[c]) + 2 * (u4[c] - u3[c]) + 4 * u5[c];
    d2[c] += -5 * u0[c] - 4 * s12 - s34;
    d3[c] += (u1[c] - u2[c]) + 2 * (u3[c] - u4[c]) - 5 * u5[c];
    d4[c] += u0[c] + s12 + s34;
    d5[c] += u5[c];
  }
}

}  // namespace

Tiling tiling(std::int64_t windows, std::int64_t length, std::int64_t dilation) {
  return Tiling{windows, length, dilation, ceil_div(ceil_div(length, dilation), kTile)};
}

BVHTOK_VECTOR_CLONES
void transform_weight(const float* g, std::int64_t out, std::int64_t in, std::int64_t begin, std::int64_t end, void* gw,
                      const Output& output) {
  std::vector<float> row(static_cast<std::size_t>(in));
  for (std::int64_t o = begin; o < end; ++o) {
    const float *g0 = g + o * 3 * in, *g1 = g0 + in, *g2 = g1 + in;
    for (int r = 0; r < kInputs; ++r) {
      const float a = kWeightTransform[r * 3], b = kWeightTransform[r * 3 + 1], c = kWeightTransform[r * 3 + 2];
      for (std::int64_t i = 0; i < in; ++i) row[static_cast<std::size_t>(i)] = a * g0[i] + b * g1[i] + c * g2[i];
      store_row(row.data(), in, gw, (r * out + o) * in, output);
    }
  }
}

BVHTOK_VECTOR_CLONES
void transform_weight_gradient(const float* dgw, std::int64_t out, std::int64_t in, std::int64_t begin, std::int64_t end,
                               float* dg) {
  for (std::int64_t o = begin; o < end; ++o)
    for (int k = 0; k < 3; ++k) {
      float* to = dg + (o * 3 + k) * in;
      std::fill_n(to, in, 0.f);
      for (int r = 0; r < kInputs; ++r) {
        const float weight = kWeightTransform[r * 3 + k];
        if (weight == 0) continue;
        const float* from = dgw + (r * out + o) * in;
        for (std::int64_t i = 0; i < in; ++i) to[i] += weight * from[i];
      }
    }
}

BVHTOK_VECTOR_CLONES
void transform_input(const void* x, bool bfloat16_input, std::int64_t channels, const Tiling& t, std::int64_t begin,
                     std::int64_t end, void* u, const Output& output) {
  const std::vector<float> zeros(static_cast<std::size_t>(channels), 0.f);
  std::vector<float> scratch(static_cast<std::size_t>(kInputs * channels)), rows(static_cast<std::size_t>(kInputs * channels));
  const std::int64_t row_stride = t.columns() * channels;  // from one of the 6 rows of U to the next
  for (std::int64_t column = begin; column < end; ++column) {
    const Column at = locate(t, column);
    const float* d[kInputs];
    for (int r = 0; r < kInputs; ++r)
      d[r] = load_row(x, bfloat16_input, channels, t, at.window, frame_of(t, at.phase, kTile * at.tile - 1 + r), zeros.data(),
                      scratch.data() + r * channels);
    float* v = rows.data();
    input_tile(d[0], d[1], d[2], d[3], d[4], d[5], v, v + channels, v + 2 * channels, v + 3 * channels, v + 4 * channels,
               v + 5 * channels, channels);
    for (int r = 0; r < kInputs; ++r)
      store_row(rows.data() + r * channels, channels, u, r * row_stride + column * channels, output);
  }
}

BVHTOK_VECTOR_CLONES
void transform_output(const float* m, const float* bias, std::int64_t channels, const Tiling& t, std::int64_t begin,
                      std::int64_t end, void* y, const Output& output) {
  std::vector<float> out(static_cast<std::size_t>(kTile * channels));
  const std::int64_t row_stride = t.columns() * channels;
  for (std::int64_t column = begin; column < end; ++column) {
    const Column at = locate(t, column);
    const float* n = m + column * channels;
    float *y0 = out.data(), *y1 = y0 + channels, *y2 = y1 + channels, *y3 = y2 + channels;
    for (std::int64_t c = 0; c < channels; ++c) {
      const float n1 = n[row_stride + c], n2 = n[2 * row_stride + c], n3 = n[3 * row_stride + c], n4 = n[4 * row_stride + c];
      const float a = n1 + n2, b = n1 - n2, p = n3 + n4, q = n3 - n4;
      y0[c] = n[c] + a + p + bias[c];
      y1[c] = b + 2 * q + bias[c];
      y2[c] = a + 4 * p + bias[c];
      y3[c] = b + 8 * q + n[5 * row_stride + c] + bias[c];
    }
    for (int k = 0; k < kTile; ++k) {
      const std::int64_t frame = frame_of(t, at.phase, kTile * at.tile + k);
      if (frame < 0) break;
      store_row(out.data() + k * channels, channels, y, (at.window * t.length + frame) * channels, output);
    }
  }
}

BVHTOK_VECTOR_CLONES
void transform_output_gradient(const void* dy, bool bfloat16_input, std::int64_t channels, const Tiling& t,
                               std::int64_t begin, std::int64_t end, void* dm, const Output& output) {
  const std::vector<float> zeros(static_cast<std::size_t>(channels), 0.f);
  std::vector<float> scratch(static_cast<std::size_t>(kTile * channels)), rows(static_cast<std::size_t>(kInputs * channels));
  const std::int64_t row_stride = t.columns() * channels;
  for (std::int64_t column = begin; column < end; ++column) {
    const Column at = locate(t, column);
    const float* g[kTile];
    for (int k = 0; k < kTile; ++k)
      g[k] = load_row(dy, bfloat16_input, channels, t, at.window, frame_of(t, at.phase, kTile * at.tile + k), zeros.data(),
                      scratch.data() + k * channels);
    float* v = rows.data();  // A (6 x 4) times the tile's 4 output gradients
    output_gradient_tile(g[0], g[1], g[2], g[3], v, v + channels, v + 2 * channels, v + 3 * channels, v + 4 * channels,
                         v + 5 * channels, channels);
    for (int r = 0; r < kInputs; ++r)
      store_row(rows.data() + r * channels, channels, dm, r * row_stride + column * channels, output);
  }
}

BVHTOK_VECTOR_CLONES
void transform_input_gradient(const float* du, std::int64_t channels, const Tiling& t, std::int64_t begin,
                              std::int64_t end, void* dx, const Output& output) {
  const std::int64_t row_stride = t.columns() * channels;
  const std::int64_t phase_frames = ceil_div(t.length, t.dilation);  // the most frames a phase has
  // float32 sums of one phase's frames: dx itself in float32, else a scratch rounded into dx at the end.
  std::vector<float> scratch(output.bfloat16 ? static_cast<std::size_t>(phase_frames * channels) : 0);
  // Where the shares of frames outside the window go (one row per tile row, so that no two rows alias).
  std::vector<float> discard(static_cast<std::size_t>(kInputs * channels));
  for (std::int64_t pair = begin; pair < end; ++pair) {
    const std::int64_t window = pair / t.dilation, phase = pair % t.dilation;
    const auto sums_of = [&](std::int64_t l) {  // frame l of the phase
      return output.bfloat16 ? scratch.data() + l * channels
                             : static_cast<float*>(dx) + (window * t.length + frame_of(t, phase, l)) * channels;
    };
    for (std::int64_t l = 0; frame_of(t, phase, l) >= 0; ++l) std::fill_n(sums_of(l), channels, 0.f);
    for (std::int64_t j = 0; j < t.tiles; ++j) {  // in order: a tile's first two frames are the last tile's last two
      const float* v = du + (pair * t.tiles + j) * channels;
      float* d[kInputs];
      for (int r = 0; r < kInputs; ++r) {
        const std::int64_t l = kTile * j - 1 + r;
        d[r] = frame_of(t, phase, l) < 0 ? discard.data() + r * channels : sums_of(l);
      }
      // B (6 x 6) times the tile's 6 products' gradients
      input_gradient_tile(v, v + row_stride, v + 2 * row_stride, v + 3 * row_stride, v + 4 * row_stride, v + 5 * row_stride,
                          d[0], d[1], d[2], d[3], d[4], d[5], channels);
    }
    if (output.bfloat16)
      for (std::int64_t l = 0; frame_of(t, phase, l) >= 0; ++l)
        store_row(sums_of(l), channels, dx, (window * t.length + frame_of(t, phase, l)) * channels, output);
  }
}

}  // namespace bvhtok::torch_support::winograd
