#include "stream_json.hpp"

#include "bvhtok/base/json_text.hpp"

#include <algorithm>

namespace bvhtok {
inline namespace pipeline {
namespace detail {

nlohmann::json streams_json(const TokenStreams& streams) {
  nlohmann::json out = nlohmann::json::array();
  for (const TokenStream& s : streams)
    out.push_back({{"name", s.name}, {"codebook_size", s.codebook_size}, {"tokens_per_window", s.tokens_per_window}});
  return out;
}

Expected<TokenStreams> streams_from_header(const nlohmann::json& header, int codebook_size, int tokens_per_window) {
  if (!header.contains("streams")) return single_stream(std::max(codebook_size, 0), tokens_per_window);
  const nlohmann::json& list = header.at("streams");
  if (!list.is_array() || list.empty() || list.size() > 4096) return general_error("'streams' must be a list of 1 to 4096 streams");
  TokenStreams streams;
  long long total = 0;  // checked as it grows: 4096 streams of 2^20 tokens would overflow an int
  for (const nlohmann::json& item : list) {
    TokenStream s;
    s.name = item.at("name").get<std::string>();
    s.codebook_size = whole_number<int>(item.at("codebook_size"), 1);
    s.tokens_per_window = whole_number<int>(item.at("tokens_per_window"), 1, 1 << 20);
    total += s.tokens_per_window;
    if (total > tokens_per_window)
      return general_error("the streams hold more than the " + std::to_string(tokens_per_window) + " tokens per window the header says");
    streams.push_back(std::move(s));
  }
  if (total != tokens_per_window)
    return general_error("the streams hold " + std::to_string(total) + " tokens per window, the header says " +
                         std::to_string(tokens_per_window));
  if (codebook_size >= 0 && largest_codebook(streams) != codebook_size)
    return general_error("the largest stream's codebook is " + std::to_string(largest_codebook(streams)) + ", the header says " +
                         std::to_string(codebook_size));
  return streams;
}

}  // namespace detail
}  // namespace pipeline
}  // namespace bvhtok
