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

// Stores `count` float32 values at `to`, as float32 or as bfloat16 (rounded to nearest even).
inline void store_row(const float* from, std::int64_t count, void* to, std::int64_t offset, bool bfloat16) {
  if (!bfloat16) {
    std::copy_n(from, count, static_cast<float*>(to) + offset);
    return;
  }
  round_to_bfloat16(from, count, static_cast<std::uint16_t*>(to) + offset);
}

}  // namespace

Tiling tiling(std::int64_t windows, std::int64_t length, std::int64_t dilation) {
  return Tiling{windows, length, dilation, ceil_div(ceil_div(length, dilation), kTile)};
}

BVHTOK_VECTOR_CLONES
void transform_weight(const float* g, std::int64_t out, std::int64_t in, std::int64_t begin, std::int64_t end, void* gw,
                      bool bfloat16_output) {
  std::vector<float> row(static_cast<std::size_t>(in));
  for (std::int64_t o = begin; o < end; ++o) {
    const float *g0 = g + o * 3 * in, *g1 = g0 + in, *g2 = g1 + in;
    for (int r = 0; r < kInputs; ++r) {
      const float a = kWeightTransform[r * 3], b = kWeightTransform[r * 3 + 1], c = kWeightTransform[r * 3 + 2];
      for (std::int64_t i = 0; i < in; ++i) row[static_cast<std::size_t>(i)] = a * g0[i] + b * g1[i] + c * g2[i];
      store_row(row.data(), in, gw, (r * out + o) * in, bfloat16_output);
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
                     std::int64_t end, void* u, bool bfloat16_output) {
  const std::vector<float> zeros(static_cast<std::size_t>(channels), 0.f);
  std::vector<float> scratch(static_cast<std::size_t>(kInputs * channels)), rows(static_cast<std::size_t>(kInputs * channels));
  const std::int64_t row_stride = t.columns() * channels;  // from one of the 6 rows of U to the next
  for (std::int64_t column = begin; column < end; ++column) {
    const Column at = locate(t, column);
    const float* d[kInputs];
    for (int r = 0; r < kInputs; ++r)
      d[r] = load_row(x, bfloat16_input, channels, t, at.window, frame_of(t, at.phase, kTile * at.tile - 1 + r), zeros.data(),
                      scratch.data() + r * channels);
    float *v0 = rows.data(), *v1 = v0 + channels, *v2 = v1 + channels, *v3 = v2 + channels, *v4 = v3 + channels, *v5 = v4 + channels;
    for (std::int64_t c = 0; c < channels; ++c) {
      const float d0 = d[0][c], d1 = d[1][c], d2 = d[2][c], d3 = d[3][c], d4 = d[4][c], d5 = d[5][c];
      v0[c] = 4 * d0 - 5 * d2 + d4;
      v1[c] = -4 * (d1 + d2) + d3 + d4;
      v2[c] = 4 * (d1 - d2) - d3 + d4;
      v3[c] = 2 * (d3 - d1) - d2 + d4;
      v4[c] = 2 * (d1 - d3) - d2 + d4;
      v5[c] = 4 * d1 - 5 * d3 + d5;
    }
    for (int r = 0; r < kInputs; ++r)
      store_row(rows.data() + r * channels, channels, u, r * row_stride + column * channels, bfloat16_output);
  }
}

BVHTOK_VECTOR_CLONES
void transform_output(const float* m, const float* bias, std::int64_t channels, const Tiling& t, std::int64_t begin,
                      std::int64_t end, void* y, bool bfloat16_output) {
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
      store_row(out.data() + k * channels, channels, y, (at.window * t.length + frame) * channels, bfloat16_output);
    }
  }
}

BVHTOK_VECTOR_CLONES
void transform_output_gradient(const void* dy, bool bfloat16_input, std::int64_t channels, const Tiling& t,
                               std::int64_t begin, std::int64_t end, void* dm, bool bfloat16_output) {
  const std::vector<float> zeros(static_cast<std::size_t>(channels), 0.f);
  std::vector<float> scratch(static_cast<std::size_t>(kTile * channels)), rows(static_cast<std::size_t>(kInputs * channels));
  const std::int64_t row_stride = t.columns() * channels;
  for (std::int64_t column = begin; column < end; ++column) {
    const Column at = locate(t, column);
    const float* g[kTile];
    for (int k = 0; k < kTile; ++k)
      g[k] = load_row(dy, bfloat16_input, channels, t, at.window, frame_of(t, at.phase, kTile * at.tile + k), zeros.data(),
                      scratch.data() + k * channels);
    float *v0 = rows.data(), *v1 = v0 + channels, *v2 = v1 + channels, *v3 = v2 + channels, *v4 = v3 + channels, *v5 = v4 + channels;
    for (std::int64_t c = 0; c < channels; ++c) {  // A (6 x 4) times the tile's 4 output gradients
      const float g0 = g[0][c], g1 = g[1][c], g2 = g[2][c], g3 = g[3][c];
      const float even = g0 + g2, odd = g1 + g3, even4 = g0 + 4 * g2, odd2 = 2 * g1 + 8 * g3;
      v0[c] = g0;
      v1[c] = even + odd;
      v2[c] = even - odd;
      v3[c] = even4 + odd2;
      v4[c] = even4 - odd2;
      v5[c] = g3;
    }
    for (int r = 0; r < kInputs; ++r)
      store_row(rows.data() + r * channels, channels, dm, r * row_stride + column * channels, bfloat16_output);
  }
}

BVHTOK_VECTOR_CLONES
void transform_input_gradient(const float* du, std::int64_t channels, const Tiling& t, std::int64_t begin,
                              std::int64_t end, void* dx, bool bfloat16_output) {
  const std::int64_t row_stride = t.columns() * channels;
  const std::int64_t phase_frames = ceil_div(t.length, t.dilation);  // the most frames a phase has
  // float32 sums of one phase's frames: dx itself in float32, else a scratch rounded into dx at the end.
  std::vector<float> scratch(bfloat16_output ? static_cast<std::size_t>(phase_frames * channels) : 0);
  for (std::int64_t pair = begin; pair < end; ++pair) {
    const std::int64_t window = pair / t.dilation, phase = pair % t.dilation;
    const auto sums_of = [&](std::int64_t l) {  // frame l of the phase
      return bfloat16_output ? scratch.data() + l * channels
                             : static_cast<float*>(dx) + (window * t.length + frame_of(t, phase, l)) * channels;
    };
    for (std::int64_t l = 0; frame_of(t, phase, l) >= 0; ++l) std::fill_n(sums_of(l), channels, 0.f);
    for (std::int64_t j = 0; j < t.tiles; ++j) {  // in order: a tile's first two frames are the last tile's last two
      const float* v = du + (pair * t.tiles + j) * channels;
      float* d[kInputs];
      for (int r = 0; r < kInputs; ++r) {
        const std::int64_t l = kTile * j - 1 + r;
        d[r] = frame_of(t, phase, l) < 0 ? nullptr : sums_of(l);
      }
      for (std::int64_t c = 0; c < channels; ++c) {  // B (6 x 6) times the tile's 6 products' gradients
        const float u0 = v[c], u1 = v[row_stride + c], u2 = v[2 * row_stride + c], u3 = v[3 * row_stride + c],
                    u4 = v[4 * row_stride + c], u5 = v[5 * row_stride + c];
        const float s12 = u1 + u2, s34 = u3 + u4;
        const float g[kInputs] = {4 * u0,
                                  4 * (u2 - u1) + 2 * (u4 - u3) + 4 * u5,
                                  -5 * u0 - 4 * s12 - s34,
                                  (u1 - u2) + 2 * (u3 - u4) - 5 * u5,
                                  u0 + s12 + s34,
                                  u5};
        for (int r = 0; r < kInputs; ++r)
          if (d[r]) d[r][c] += g[r];
      }
    }
    if (bfloat16_output)
      for (std::int64_t l = 0; frame_of(t, phase, l) >= 0; ++l)
        store_row(sums_of(l), channels, dx, (window * t.length + frame_of(t, phase, l)) * channels, true);
  }
}

}  // namespace bvhtok::torch_support::winograd
