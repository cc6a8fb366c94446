// Winograd F(4,3) for 1D convolutions over activations in oneDNN's blocked layout nCw16c
// (index ((n * channel_blocks + block) * length + t) * 16 + lane, channels zero-padded to 16).
//
// A stride-1, kernel-3 convolution with dilation d and "same" zero padding d is split into d
// phases (t = l * d + p), each an undilated kernel-3 convolution along l. Every tile of 4 outputs
// of a phase needs 6 inputs; with y = A^T [(G g) . (B^T x)] its 12 multiply-adds per channel pair
// become 6, and the 6 products over all tiles are 6 matrix products (channels_out x channels_in)
// x (channels_in x columns), which oneDNN runs as one grouped 1x1 convolution. Columns are the
// tiles, ordered ((n * d + p) * tiles + j). Transformed data U and products M share one layout:
// ((r * channel_blocks + block) * columns + column) * 16 + lane for r = 0..5.
//
// The stride-2, kernel-4, padding-1 convolution that halves the frames is, over the stacked
// signal s[j] = [x[2j - 1]; x[2j]] (twice the channels), the kernel-2 convolution
// y[j] = [w0 w1] s[j] + [w2 w3] s[j + 1]: Winograd F(3,2) runs it with 4 products per 3 outputs
// instead of 6, a third fewer multiply-adds. Same layouts, with 4 rows and 2 * channel_blocks
// input blocks (the x[2j - 1] half first).
#pragma once

#include <cstdint>

namespace bvhtok::codec::winograd {

constexpr int kLanes = 16;     ///< channels per block of the nCw16c layout
constexpr int kTile = 4;       ///< outputs per tile (the 4 of F(4,3))
constexpr int kTileInputs = 6; ///< inputs per tile, and products per tile

/// The tiling of one convolution over `length` output frames with dilation `dilation`.
struct Tiling {
  std::int64_t length = 0;    ///< frames in and out (the input after any x2 upsampling)
  std::int64_t dilation = 1;  ///< d, frames between kernel taps
  std::int64_t tiles = 0;     ///< tiles of 4 per phase: ceil(ceil(length / d) / 4)
  /// Matrix columns for `windows` windows: windows * d * tiles.
  std::int64_t columns(std::int64_t windows) const { return windows * dilation * tiles; }
};
Tiling tiling(std::int64_t length, std::int64_t dilation);

/// Multiply-adds per output channel pair and window: Winograd 6 per tile, and direct convolution
/// counting only the taps that fall inside the window (oneDNN skips the padded ones).
std::int64_t winograd_products(const Tiling& t);
std::int64_t direct_products(std::int64_t length, std::int64_t dilation);

/// Weights (out, in, 3) -> the 6 transformed matrices G g, written (6, out_padded, in_padded) with
/// zeros in the padded rows and columns.
void transform_weights(const float* weights, int out, int in, int out_padded, int in_padded, float* transformed);

/// B^T x for every tile of window `window`, channel block `block`: reads `src` (nCw16c, `blocks`
/// channel blocks, `source_length` frames; `upsample`: frame t of the input is source frame t / 2)
/// and writes the 6 rows of the tiles' columns in `u`: float32, or bfloat16 (raw bits, rounded to
/// nearest even as bfloat16_from_float) for a bfloat16 program's products.
void transform_input_block(const float* src, std::int64_t window, std::int64_t block, std::int64_t blocks,
                           std::int64_t source_length, bool upsample, const Tiling& t, std::int64_t columns, float* u);
void transform_input_block(const float* src, std::int64_t window, std::int64_t block, std::int64_t blocks,
                           std::int64_t source_length, bool upsample, const Tiling& t, std::int64_t columns,
                           std::uint16_t* u);

/// What to do with each output of a convolution.
struct OutputOptions {
  const float* bias = nullptr;  ///< out_padded values, or nullptr for none
  bool relu = false;            ///< max(0, y) after the bias
  bool accumulate = false;      ///< dst += y instead of dst = y
};

/// A^T m for every tile of window `window`, output channel block `block`: reads the 6 products of
/// the tiles' columns in `m`, writes the frames of the window in `dst` (nCw16c, `blocks` blocks).
void transform_output_block(const float* m, std::int64_t window, std::int64_t block, std::int64_t blocks,
                            const Tiling& t, std::int64_t columns, const OutputOptions& options, float* dst);

/// F(3,2) for the stride-2 kernel-4 convolution (see the top of this file).
namespace halving {
constexpr int kTile = 3;  ///< outputs per tile
constexpr int kRows = 4;  ///< products per tile
/// The tiling of `output_length` output frames (dilation 1).
Tiling tiling(std::int64_t output_length);
/// Weights (out, in, 4) -> the 4 transformed matrices, written (4, out_padded, 2 in_padded).
void transform_weights(const float* weights, int out, int in, int out_padded, int in_padded, float* transformed);
/// As winograd::transform_input_block: `src` has `blocks` channel blocks and `source_length` frames;
/// writes both halves of the stacked signal for channel block `block` (float32 or bfloat16).
void transform_input_block(const float* src, std::int64_t window, std::int64_t block, std::int64_t blocks,
                           std::int64_t source_length, const Tiling& t, std::int64_t columns, float* u);
void transform_input_block(const float* src, std::int64_t window, std::int64_t block, std::int64_t blocks,
                           std::int64_t source_length, const Tiling& t, std::int64_t columns, std::uint16_t* u);
/// As winograd::transform_output_block, for 3 outputs per tile.
void transform_output_block(const float* m, std::int64_t window, std::int64_t block, std::int64_t blocks,
                            const Tiling& t, std::int64_t columns, const OutputOptions& options, float* dst);
}  // namespace halving

}  // namespace bvhtok::codec::winograd
