// Word-timed transcripts: GENEA TSV (`start<TAB>end<TAB>text`, seconds), the JSON word timings
// of speech-to-text services (Google Speech-to-Text's `words` list) and Praat TextGrid word tiers
// (bvhtok/motion/textgrid.hpp). Format, the exact rule for
// what counts as a word, and every rejection: data-spec/transcript.md.
//
//   bvhtok::Expected<bvhtok::Transcript> t = bvhtok::read_transcript("take.tsv");
//   if (!t) { std::cerr << t.error().to_string() << '\n'; return 1; }  // file:line:column: error: ...
//   for (const bvhtok::TimedToken& token : t->tokens) if (token.is_word) use(token.word, token.start, token.end);
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "bvhtok/base/error.hpp"

namespace bvhtok {
inline namespace motion {

/// One whitespace-separated token of a transcript line with its time span (seconds). A line with
/// several tokens is spread evenly over its interval: token i of n gets
/// [start + i (end - start) / n, start + (i + 1) (end - start) / n], the last ending exactly at end.
/// A JSON word entry is always one token.
struct TimedToken {
  double start = 0;     ///< seconds
  double end = 0;       ///< seconds, >= start
  std::string raw;      ///< the token as written ("Yeah#.", "###", "it's")
  std::string word;     ///< normalised: '#' removed, then every byte that is not a letter or digit (ASCII
                        ///< alnum, or any byte >= 0x80) stripped from both ends, then ASCII lower case
                        ///< ("yeah", "", "it's")
  bool is_word = false; ///< true when `word` holds a letter or digit; markers ("###", "...") are not words
  bool laughter = false;///< the token contained '#', the TWH laughter mark
};

/// A take's tokens in time order: starts never decrease (spans may overlap).
struct Transcript {
  std::vector<TimedToken> tokens;
  /// Number of tokens that are words.
  int word_count() const;
};

struct TranscriptReadOptions {
  /// Accept lines whose three fields are separated by spaces instead of tabs (as some tools write
  /// them); the text is then everything after the second field. Off by default: such a file is
  /// refused with a message that says so.
  bool allow_space_separated = false;
  /// How the refusal of space-separated fields says to accept them (the CLI names its flag here).
  std::string space_separated_remedy = "allow space-separated fields to accept it";
  /// TextGrid: the name of the tier of words. Empty: a tier named "words" (any case) or ending in
  /// " - words" (the Montreal Forced Aligner's per-speaker tiers), else the only interval tier.
  std::string textgrid_tier;
  /// How the refusal of an ambiguous or missing tier says to choose one (the CLI names its flag).
  std::string textgrid_tier_remedy = "choose the tier by name";
};

/// Splits `text` into tokens and classifies each (see TimedToken); times are left at 0.
std::vector<TimedToken> tokenize_transcript_text(std::string_view text);

/// Appends the tokens of `text` to `out`, spread evenly over [start, end] seconds (see TimedToken).
void append_timed_text(std::vector<TimedToken>& out, std::string_view text, double start, double end);

/// Parses GENEA TSV text; `file_name` is used in diagnostics (file:line:column). Blank lines are
/// skipped, an empty input is valid (no tokens), and a line with an empty text field gives no tokens.
Expected<Transcript> parse_transcript_tsv(std::string_view text, const std::string& file_name,
                                          const TranscriptReadOptions& options = {});
/// Reads a GENEA TSV file.
Expected<Transcript> read_transcript_tsv(const std::string& path, const TranscriptReadOptions& options = {});

/// Parses speech-to-text JSON: a list (or {"results": [...]}) of results whose first alternative
/// holds "words": [{"start_time": "0.400s", "end_time": "0.800s", "word": "deep"}, ...]; times may
/// also be numbers of seconds, or {"seconds": s, "nanos": n} objects ("startTime"/"endTime" spellings
/// too). Starts must not decrease; words are not sorted.
Expected<Transcript> parse_transcript_json(std::string_view text, const std::string& file_name);
Expected<Transcript> read_transcript_json(const std::string& path);

/// By extension (any case): `.json` -> JSON, `.TextGrid` -> TextGrid, anything else -> TSV.
Expected<Transcript> read_transcript(const std::string& path, const TranscriptReadOptions& options = {});

}  // namespace motion
}  // namespace bvhtok
