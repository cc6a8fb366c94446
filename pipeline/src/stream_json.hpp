// Token streams in the JSON headers of model, prior and token files (data-spec/model.md, prior.md,
// tokens.md): [{"name": "layer 1", "codebook_size": 512, "tokens_per_window": 16}, ...].
#pragma once

#include <nlohmann/json.hpp>

#include "bvhtok/plugins/token_streams.hpp"

namespace bvhtok {
inline namespace pipeline {
namespace detail {

nlohmann::json streams_json(const TokenStreams& streams);

/// The streams of a header: its "streams" array, or, in a file from before streams (no such key),
/// the one stream of `codebook_size` x `tokens_per_window`. Checks each stream (a name, a codebook of
/// 1 .. 2^31 - 1, at least one token), that the tokens add up to `tokens_per_window` and, unless
/// `codebook_size` is negative, that the largest codebook is `codebook_size`; throws
/// nlohmann::json::exception (the caller reports it with its file) or returns an error message.
Expected<TokenStreams> streams_from_header(const nlohmann::json& header, int codebook_size, int tokens_per_window);

}  // namespace detail
}  // namespace pipeline
}  // namespace bvhtok
