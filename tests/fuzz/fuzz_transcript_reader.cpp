// libFuzzer harness for the transcript readers (motion/src/transcript.cpp).
// Build and run with `scripts/fuzz.sh SECONDS transcript`; seeds are in tests/fuzz/transcript_seeds/.
//
// Per input:
//   1. parse_transcript_tsv with default options and with allow_space_separated. The option only
//      accepts lines the default refuses, so a default success implies a lenient success with the
//      same tokens (checked).
//   2. parse_transcript_json.
//   3. On every success: each token has start <= end (both finite, >= 0), starts never decrease,
//      word_count() <= number of tokens, and is_word agrees with the word rule (word not empty).
//   4. On every failure: the error has a line >= 1 and a column >= 1 when it names a line, and
//      to_string() is exercised.
// Any violated check prints what differed and aborts, which libFuzzer reports as a crash.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "bvhtok/motion/transcript.hpp"
#include "fuzz_check.hpp"
#include "transcript_checks.hpp"

namespace {

using fuzz_check::fail;
using transcript_checks::check;

bool same_tokens(const bvhtok::Transcript& a, const bvhtok::Transcript& b) {
  if (a.tokens.size() != b.tokens.size()) return false;
  for (std::size_t i = 0; i < a.tokens.size(); ++i) {
    const bvhtok::TimedToken& x = a.tokens[i];
    const bvhtok::TimedToken& y = b.tokens[i];
    if (x.start != y.start || x.end != y.end || x.raw != y.raw || x.word != y.word || x.is_word != y.is_word ||
        x.laughter != y.laughter)
      return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);

  const bvhtok::Expected<bvhtok::Transcript> strict = bvhtok::parse_transcript_tsv(text, "fuzz.tsv");
  bvhtok::TranscriptReadOptions spaces;
  spaces.allow_space_separated = true;
  const bvhtok::Expected<bvhtok::Transcript> lenient = bvhtok::parse_transcript_tsv(text, "fuzz.tsv", spaces);
  check(strict, "tsv", "fuzz.tsv");
  check(lenient, "tsv --tsv-spaces", "fuzz.tsv");
  if (strict && !lenient)
    fail("the default TSV parse succeeded but the space-tolerant one failed", lenient.error().to_string());
  if (strict && lenient && !same_tokens(*strict, *lenient))
    fail("default and space-tolerant TSV parses differ on a file both accept",
         std::to_string(strict->tokens.size()) + " vs " + std::to_string(lenient->tokens.size()) + " tokens");

  check(bvhtok::parse_transcript_json(text, "fuzz.json"), "json", "fuzz.json");
  return 0;
}
