// Winograd F(4,3) for the stride-1, kernel-3 convolutions of training, over activations in the
// channels-last layout (frame t of window n at ((n * L + t) * C), channels innermost), apart from
// torch so that the channel loops vectorise (internal to torch_support; winograd_conv.cpp drives it).
//
// With dilation d and "same" zero padding d, the frames split into d phases (t = l d + p), each an
// undilated kernel-3 convolution along l. A tile of 4 outputs of a phase reads 6 inputs; with
// y = A^T [(G g) . (B^T x)] its 12 multiply-adds per channel pair become 6, and over all tiles the 6
// products are 6 matrix products: M_r (columns, C_out) = U_r (columns, C_in) (G g)_r (C_in, C_out).
// Columns are the tiles, ordered ((n d + p) tiles + j); U, M and their gradients are (6, columns, C).
// Training's two other passes are the exact gradients of that form: dM = A dY, dU_r = dM_r (G g)_r^T,
// dx = B dU (tiles overlap by two frames: their shares add), d(G g)_r = U_r^T dM_r.
#pragma once

#include <cstdint>
#include <optional>

namespace bvhtok::torch_support::winograd {

/// How a transform stores its float32 results: as float32; or as bfloat16, rounded to nearest even,
/// or with a random stream stochastically (value i of the buffer, counted from its start, with
/// base/bfloat16.hpp's rounding_noise(*stochastic, i): the same bits however the work is split).
struct Output {
  bool bfloat16 = false;
  std::optional<std::uint64_t> stochastic;
};

constexpr int kTile = 4;    ///< outputs per tile
constexpr int kInputs = 6;  ///< inputs per tile, and products per tile

/// The tiling of a convolution over `windows` windows of `length` frames (in and out) with
/// dilation `dilation`.
struct Tiling {
  std::int64_t windows = 0;
  std::int64_t length = 0;
  std::int64_t dilation = 1;
  std::int64_t tiles = 0;  ///< tiles of 4 per phase: ceil(ceil(length / d) / 4)
  std::int64_t columns() const { return windows * dilation * tiles; }
};
Tiling tiling(std::int64_t windows, std::int64_t length, std::int64_t dilation);

/// G (6 x 3), row-major: the weight transform, (G g)_r = sum_k G[r][k] g_k.
extern const float kWeightTransform[kInputs * 3];

/// (G g) for the output channels [begin, end) of a weight g (out, 3, in) float32 (tap k of output
/// channel o at (o * 3 + k) * in, input channels innermost): gw (6, out, in), row r of output o at
/// (r * out + o) * in, stored as `output` says.
void transform_weight(const float* g, std::int64_t out, std::int64_t in, std::int64_t begin, std::int64_t end, void* gw,
                      const Output& output);

/// The weight's gradient dg = G^T d(G g) for the output channels [begin, end): d(G g) (6, out, in)
/// float32, dg (out, 3, in) float32, the layouts of transform_weight.
void transform_weight_gradient(const float* dgw, std::int64_t out, std::int64_t in, std::int64_t begin, std::int64_t end,
                               float* dg);

/// u = B^T x for the columns [begin, end): x (windows, length, channels) float32 or bfloat16 (the
/// raw 16 bits, `bfloat16_input`), u (6, columns, channels) stored as `output` says, computed in
/// float32.
void transform_input(const void* x, bool bfloat16_input, std::int64_t channels, const Tiling& t, std::int64_t begin,
                     std::int64_t end, void* u, const Output& output);

/// y = A^T m + bias for the columns [begin, end): m (6, columns, channels) float32, bias (channels)
/// float32, y (windows, length, channels) stored as `output` says; frames past the end of a window
/// are not written.
void transform_output(const float* m, const float* bias, std::int64_t channels, const Tiling& t, std::int64_t begin,
                      std::int64_t end, void* y, const Output& output);

/// dm = A dy for the columns [begin, end): dy (windows, length, channels) and dm (6, columns,
/// channels) as transform_input's x and u.
void transform_output_gradient(const void* dy, bool bfloat16_input, std::int64_t channels, const Tiling& t,
                               std::int64_t begin, std::int64_t end, void* dm, const Output& output);

/// dx = B du for the phases [begin, end) of (window, phase) pairs n d + p: du (6, columns,
/// channels) float32, dx (windows, length, channels) stored as `output` says (each frame's sum rounded
/// once), every frame of those phases written.
void transform_input_gradient(const float* du, std::int64_t channels, const Tiling& t, std::int64_t begin,
                              std::int64_t end, void* dx, const Output& output);

}  // namespace bvhtok::torch_support::winograd
