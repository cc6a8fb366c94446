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

namespace {

using fuzz_check::fail;

std::string describe(const bvhtok::TimedToken& t, std::size_t i) {
  char buffer[128];
  std::snprintf(buffer, sizeof buffer, "token %zu: start=%.17g end=%.17g raw=", i, t.start, t.end);
  return buffer + t.raw.substr(0, 60) + " word=" + t.word.substr(0, 60);
}

void check(const bvhtok::Expected<bvhtok::Transcript>& result, const char* reader, const char* file) {
  if (!result) {
    const bvhtok::Error& e = result.error();
    fuzz_check::check_error(e, file, reader);
    if (e.line > 0 && e.column == 0) fail("error with a line but no column", std::string(reader) + ": " + e.to_string());
    return;
  }
  const bvhtok::Transcript& t = *result;
  int words = 0;
  for (std::size_t i = 0; i < t.tokens.size(); ++i) {
    const bvhtok::TimedToken& token = t.tokens[i];
    if (!std::isfinite(token.start) || !std::isfinite(token.end) || token.start < 0)
      fail("token time not finite or negative", std::string(reader) + ": " + describe(token, i));
    if (!(token.start <= token.end)) fail("token start > end", std::string(reader) + ": " + describe(token, i));
    if (i > 0 && t.tokens[i - 1].start > token.start)
      fail("token starts go backwards",
           std::string(reader) + ": " + describe(t.tokens[i - 1], i - 1) + "\n" + describe(token, i));
    if (token.is_word == token.word.empty())
      fail("is_word disagrees with the word", std::string(reader) + ": " + describe(token, i));
    words += token.is_word;
  }
  if (t.word_count() != words || t.word_count() > static_cast<int>(t.tokens.size()))
    fail("word_count() is wrong", std::string(reader) + ": word_count=" + std::to_string(t.word_count()) +
                                      " counted=" + std::to_string(words) + " tokens=" + std::to_string(t.tokens.size()));
}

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
