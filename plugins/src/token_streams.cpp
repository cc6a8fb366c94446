#include "bvhtok/plugins/token_streams.hpp"

#include <algorithm>
#include <cmath>

namespace bvhtok {
inline namespace plugins {

TokenStreams single_stream(int codebook_size, int tokens_per_window) { return {{"tokens", codebook_size, tokens_per_window}}; }

int stream_tokens(const TokenStreams& streams, int count) {
  const std::size_t n = count < 0 ? streams.size() : std::min(streams.size(), static_cast<std::size_t>(count));
  int total = 0;
  for (std::size_t s = 0; s < n; ++s) total += streams[s].tokens_per_window;
  return total;
}

int largest_codebook(const TokenStreams& streams) {
  int largest = 0;
  for (const TokenStream& s : streams) largest = std::max(largest, s.codebook_size);
  return largest;
}

bool streams_aligned(const TokenStreams& streams) {
  return std::all_of(streams.begin(), streams.end(),
                     [&](const TokenStream& s) { return s.tokens_per_window == streams.front().tokens_per_window; });
}

Expected<int> streams_in_prefix(const TokenStreams& streams, int columns) {
  std::string possible;
  for (std::size_t s = 1; s <= streams.size(); ++s) {
    const int total = stream_tokens(streams, static_cast<int>(s));
    if (total == columns) return static_cast<int>(s);
    possible += (s > 1 ? ", " : "") + std::to_string(total);
  }
  return general_error(std::to_string(columns) + " tokens per window are not the first streams of " + describe_streams(streams) +
                       " (possible: " + possible + ")");
}

Status check_stream_tokens(const TokenStreams& streams, const std::int32_t* tokens, std::int64_t windows, int columns) {
  std::vector<int> codebook(static_cast<std::size_t>(std::max(columns, 0)), 0);
  std::vector<std::size_t> stream_of(codebook.size(), 0);
  int column = 0;
  for (std::size_t s = 0; s < streams.size(); ++s)
    for (int t = 0; t < streams[s].tokens_per_window && column < columns; ++t, ++column) {
      codebook[static_cast<std::size_t>(column)] = streams[s].codebook_size;
      stream_of[static_cast<std::size_t>(column)] = s;
    }
  if (column < columns) return general_error(std::to_string(columns) + " tokens per window, more than the " + describe_streams(streams));
  for (std::int64_t w = 0; w < windows; ++w)
    for (int c = 0; c < columns; ++c) {
      const std::int32_t value = tokens[w * columns + c];
      const std::size_t k = static_cast<std::size_t>(c);
      if (value < 0 || value >= codebook[k]) {
        const TokenStream& s = streams[stream_of[k]];
        return general_error("window " + std::to_string(w) + " holds token " + std::to_string(value) +
                             (streams.size() > 1 ? " in stream '" + s.name + "'" : std::string()) + ", outside the codebook of " +
                             std::to_string(s.codebook_size));
      }
    }
  return {};
}

Tensor first_stream_columns(const Tensor& indices, int columns) {
  const std::int64_t n = indices.shape.at(0), all = indices.shape.at(1), keep = std::min<std::int64_t>(columns, all);
  Tensor out = Tensor::ints({n, keep});
  for (std::int64_t w = 0; w < n; ++w)
    std::copy_n(indices.i32.begin() + w * all, keep, out.i32.begin() + w * keep);
  return out;
}

std::vector<StreamCodeUsage> stream_code_usage(const TokenStreams& streams, const TensorView& indices) {
  std::vector<StreamCodeUsage> usage;
  const std::int64_t n = indices.shape.at(0), columns = indices.shape.at(1);
  std::int64_t first = 0;
  for (const TokenStream& s : streams) {
    if (first + s.tokens_per_window > columns) break;
    std::vector<std::int64_t> counts(static_cast<std::size_t>(s.codebook_size), 0);
    for (std::int64_t w = 0; w < n; ++w)
      for (std::int64_t t = first; t < first + s.tokens_per_window; ++t) {
        const std::int32_t v = indices.i32()[w * columns + t];
        if (v >= 0 && v < s.codebook_size) ++counts[static_cast<std::size_t>(v)];
      }
    StreamCodeUsage u;
    double entropy = 0;
    const double total = static_cast<double>(n) * s.tokens_per_window;
    for (std::int64_t c : counts)
      if (c > 0) {
        ++u.codes_used;
        entropy -= c / total * std::log(c / total);
      }
    u.perplexity = std::exp(entropy);
    usage.push_back(u);
    first += s.tokens_per_window;
  }
  return usage;
}

std::string describe_streams(const TokenStreams& streams) {
  std::string text = std::to_string(streams.size()) + (streams.size() == 1 ? " stream: " : " streams: ");
  for (std::size_t s = 0; s < streams.size(); ++s)
    text += (s ? ", " : "") + streams[s].name + " " + std::to_string(streams[s].codebook_size) + " x " +
            std::to_string(streams[s].tokens_per_window);
  return text;
}

}  // namespace plugins
}  // namespace bvhtok
