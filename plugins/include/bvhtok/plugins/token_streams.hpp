// A codec's tokens as streams: a residual VQ gives one stream per quantizer layer (coarse to fine),
// a body-part codec one stream per part; the seed paper's VQ-VAE has a single stream. A window's
// indices hold the streams side by side, stream 0's tokens first: for S streams of L tokens each,
// row (N, S x L) with stream s's token t at column s L + t (data-spec/tokens.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "bvhtok/base/error.hpp"
#include "bvhtok/plugins/tensor.hpp"

namespace bvhtok {
inline namespace plugins {

/// One token stream of a codec.
struct TokenStream {
  std::string name;           ///< "tokens", "layer 1", "left_arm", ...: for progress lines and reports
  int codebook_size = 0;      ///< its tokens are in [0, codebook_size)
  int tokens_per_window = 0;  ///< its tokens in one window
};
using TokenStreams = std::vector<TokenStream>;

inline bool operator==(const TokenStream& a, const TokenStream& b) {
  return a.name == b.name && a.codebook_size == b.codebook_size && a.tokens_per_window == b.tokens_per_window;
}
inline bool operator!=(const TokenStream& a, const TokenStream& b) { return !(a == b); }

/// The one stream of a single-codebook codec.
TokenStreams single_stream(int codebook_size, int tokens_per_window);

/// Tokens per window of the first `count` streams (every stream when count is negative or too large).
int stream_tokens(const TokenStreams& streams, int count = -1);

/// The largest codebook of the streams (0 for none).
int largest_codebook(const TokenStreams& streams);

/// Whether every stream has the same tokens per window (a prior can then give each position one token of each stream).
bool streams_aligned(const TokenStreams& streams);

/// How many leading streams `columns` tokens per window are (their total must be exactly that), or
/// an error saying which counts are possible.
Expected<int> streams_in_prefix(const TokenStreams& streams, int columns);

/// Checks that rows (windows x columns, the first streams side by side) hold only tokens inside each
/// stream's codebook. The error names the window, the stream and the value.
Status check_stream_tokens(const TokenStreams& streams, const std::int32_t* tokens, std::int64_t windows, int columns);

/// The first `columns` tokens of every row of int32 indices (N, K): the first streams alone.
Tensor first_stream_columns(const Tensor& indices, int columns);

/// How each stream's codes are used in int32 indices (N, K) of the streams side by side (the first
/// streams, when K covers only those): per stream, distinct codes and exp(entropy) of their frequencies.
struct StreamCodeUsage {
  int codes_used = 0;
  double perplexity = 0;
};
std::vector<StreamCodeUsage> stream_code_usage(const TokenStreams& streams, const TensorView& indices);

/// "3 streams: layer 1 512 x 16, layer 2 512 x 16, ..." for messages and `info`.
std::string describe_streams(const TokenStreams& streams);

}  // namespace plugins
}  // namespace bvhtok
