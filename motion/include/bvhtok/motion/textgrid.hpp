// Praat TextGrid files in Praat's text formats, long ("xmin = 0") and short (the values alone):
// what the Montreal Forced Aligner writes and what BEAT ships. UTF-8 (with or without a byte-order
// mark), UTF-16 with a byte-order mark, and bytes that are not UTF-8 read as Latin-1. Format, the
// choice of tier and every rejection: data-spec/textgrid.md.
//
//   bvhtok::Expected<bvhtok::Transcript> t = bvhtok::read_transcript_textgrid("take.TextGrid");
//   // the tier named "words" (or the only interval tier); --tier in the CLI chooses another
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "bvhtok/base/error.hpp"
#include "bvhtok/motion/transcript.hpp"

namespace bvhtok {
inline namespace motion {

/// One interval of an IntervalTier, or one point of a TextTier (start == end).
struct TextGridItem {
  double start = 0;   ///< seconds
  double end = 0;     ///< seconds, >= start
  std::string text;   ///< UTF-8, as written (a doubled quote read as one)
  int line = 0;       ///< 1-based line and column of the item's text
  int column = 0;
};

/// A tier: a named list of intervals (IntervalTier) or of points (TextTier).
struct TextGridTier {
  std::string name;            ///< UTF-8
  bool is_interval_tier = true;///< IntervalTier (true) or TextTier (false)
  double start = 0, end = 0;   ///< the tier's time range, seconds
  std::vector<TextGridItem> items;
  int line = 0;                ///< 1-based line and column of the tier's class
  int column = 0;
};

/// A whole TextGrid.
struct TextGrid {
  double start = 0, end = 0;   ///< seconds
  std::vector<TextGridTier> tiers;
};

/// Parses a TextGrid held in memory (the file's bytes, any supported encoding); `file_name` is used
/// in diagnostics (file:line:column, counted in the text as UTF-8).
Expected<TextGrid> parse_textgrid(std::string_view bytes, const std::string& file_name);

/// The tier of words `options.textgrid_tier` names (see TranscriptReadOptions), as a transcript:
/// each interval's text split into tokens spread evenly over the interval, as a TSV line's are;
/// intervals with blank text are silence and give no tokens.
Expected<Transcript> transcript_from_textgrid(const TextGrid& grid, const std::string& file_name,
                                              const TranscriptReadOptions& options = {});

/// parse_textgrid, then transcript_from_textgrid.
Expected<Transcript> parse_transcript_textgrid(std::string_view bytes, const std::string& file_name,
                                               const TranscriptReadOptions& options = {});
/// Reads a TextGrid file's tier of words.
Expected<Transcript> read_transcript_textgrid(const std::string& path, const TranscriptReadOptions& options = {});

}  // namespace motion
}  // namespace bvhtok
