// Token streams: the layout of several streams side by side in a window's indices, prefixes, the
// per-stream codebook check and usage counts.
#include <doctest/doctest.h>

#include "bvhtok/plugins/token_streams.hpp"

using namespace bvhtok;

namespace {
TokenStreams three_layers() { return {{"layer 1", 8, 4}, {"layer 2", 8, 4}, {"layer 3", 4, 4}}; }
}  // namespace

TEST_CASE("stream prefixes add up their tokens, and other counts are refused with the possible ones") {
  const TokenStreams s = three_layers();
  CHECK(stream_tokens(s) == 12);
  CHECK(stream_tokens(s, 2) == 8);
  CHECK(stream_tokens(s, 9) == 12);
  CHECK(largest_codebook(s) == 8);
  CHECK(streams_aligned(s));
  CHECK_FALSE(streams_aligned({{"a", 8, 4}, {"b", 8, 2}}));
  CHECK(streams_in_prefix(s, 8).value() == 2);
  const Expected<int> odd = streams_in_prefix(s, 6);
  REQUIRE_FALSE(odd.ok());
  CHECK(odd.error().message.find("possible: 4, 8, 12") != std::string::npos);
}

TEST_CASE("a token outside its own stream's codebook is an error naming window and stream") {
  const TokenStreams s = three_layers();
  std::vector<std::int32_t> rows(2 * 12, 3);
  CHECK(check_stream_tokens(s, rows.data(), 2, 12).ok());
  rows[12 + 9] = 5;  // window 1, layer 3 (codebook 4)
  const Status bad = check_stream_tokens(s, rows.data(), 2, 12);
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().message.find("window 1") != std::string::npos);
  CHECK(bad.error().message.find("layer 3") != std::string::npos);
  CHECK(check_stream_tokens(s, rows.data(), 2, 8).ok());  // the first two layers alone: 5 fits their codebooks
  CHECK_FALSE(check_stream_tokens(s, rows.data(), 1, 13).ok());
  rows[0] = -1;
  CHECK_FALSE(check_stream_tokens(s, rows.data(), 2, 12).ok());
}

TEST_CASE("the first streams' columns and each stream's usage") {
  const TokenStreams s = three_layers();
  Tensor t = Tensor::ints({2, 12});
  for (int w = 0; w < 2; ++w)
    for (int c = 0; c < 12; ++c) t.i32[static_cast<std::size_t>(w * 12 + c)] = c < 4 ? c : c < 8 ? 7 : (w + c) % 2;
  const Tensor first = first_stream_columns(t, 4);
  REQUIRE(first.shape == std::vector<std::int64_t>{2, 4});
  CHECK(first.i32 == std::vector<std::int32_t>{0, 1, 2, 3, 0, 1, 2, 3});
  const std::vector<StreamCodeUsage> u = stream_code_usage(s, t.view());
  REQUIRE(u.size() == 3);
  CHECK(u[0].codes_used == 4);
  CHECK(u[0].perplexity == doctest::Approx(4.0));
  CHECK(u[1].codes_used == 1);
  CHECK(u[1].perplexity == doctest::Approx(1.0));
  CHECK(u[2].codes_used == 2);
  CHECK(u[2].perplexity == doctest::Approx(2.0));
  CHECK(stream_code_usage(s, first.view()).size() == 1);
}
