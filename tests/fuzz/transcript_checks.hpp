// The checks of a transcript reader's result, shared by the transcript and TextGrid fuzz harnesses
// (tests/fuzz/fuzz_transcript_reader.cpp, fuzz_textgrid_reader.cpp).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <string>

#include "bvhtok/motion/transcript.hpp"
#include "fuzz_check.hpp"

namespace transcript_checks {

using fuzz_check::fail;

/// Token i's times and text, for a failure report.
inline std::string describe(const bvhtok::TimedToken& t, std::size_t i) {
  char buffer[128];
  std::snprintf(buffer, sizeof buffer, "token %zu: start=%.17g end=%.17g raw=", i, t.start, t.end);
  return buffer + t.raw.substr(0, 60) + " word=" + t.word.substr(0, 60);
}

/// On failure: the error names `file`, and has a column when it has a line. On success: every token
/// has 0 <= start <= end (finite), starts never decrease, is_word agrees with the word, and word_count()
/// counts the words. `reader` names the parse in reports.
inline void check(const bvhtok::Expected<bvhtok::Transcript>& result, const char* reader, const char* file) {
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

}  // namespace transcript_checks
