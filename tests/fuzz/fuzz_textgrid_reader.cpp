// libFuzzer harness for the Praat TextGrid reader (motion/src/textgrid.cpp; format in
// data-spec/textgrid.md). Build and run with `scripts/fuzz.sh SECONDS textgrid`; seeds are in
// tests/fuzz/textgrid_seeds/ and the Praat-written files of tests/data/textgrid/.
//
// Per input:
//   1. parse_textgrid. On failure: the error names the file, has a message, and a column when it has a
//      line. On success: the grid's and every tier's range has start <= end; every item's times are
//      finite with start <= end (start == end for a point); names and texts are UTF-8.
//   2. On success, transcript_from_textgrid with the default tier choice and with each tier chosen by
//      name: the transcript checks of the TSV harness (tests/fuzz/transcript_checks.hpp).
// Any violated check prints what differed and aborts, which libFuzzer reports as a crash.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "bvhtok/base/utf8.hpp"
#include "bvhtok/motion/textgrid.hpp"
#include "fuzz_check.hpp"
#include "transcript_checks.hpp"

namespace {

using fuzz_check::fail;

std::string where(std::size_t tier, std::size_t item, const bvhtok::TextGridItem& it) {
  return "tier " + std::to_string(tier) + " item " + std::to_string(item) + ": start=" + std::to_string(it.start) +
         " end=" + std::to_string(it.end) + " line=" + std::to_string(it.line);
}

void check_grid(const bvhtok::TextGrid& g) {
  if (!(g.start <= g.end)) fail("grid range backwards", std::to_string(g.start) + " > " + std::to_string(g.end));
  for (std::size_t k = 0; k < g.tiers.size(); ++k) {
    const bvhtok::TextGridTier& t = g.tiers[k];
    if (!(t.start <= t.end)) fail("tier range backwards", std::to_string(k));
    if (!bvhtok::is_utf8(t.name)) fail("tier name not UTF-8", std::to_string(k));
    if (t.line < 1 || t.column < 1) fail("tier without a position", std::to_string(k));
    for (std::size_t i = 0; i < t.items.size(); ++i) {
      const bvhtok::TextGridItem& it = t.items[i];
      if (!std::isfinite(it.start) || !std::isfinite(it.end) || !(it.start <= it.end)) fail("item times", where(k, i, it));
      if (!t.is_interval_tier && it.start != it.end) fail("a point with a duration", where(k, i, it));
      if (!bvhtok::is_utf8(it.text)) fail("item text not UTF-8", where(k, i, it));
      if (it.line < t.line || it.column < 1) fail("item position", where(k, i, it));
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const bvhtok::Expected<bvhtok::TextGrid> grid = bvhtok::parse_textgrid(bytes, "fuzz.TextGrid");
  if (!grid) {
    const bvhtok::Error& e = grid.error();
    fuzz_check::check_error(e, "fuzz.TextGrid", "parse_textgrid");
    if (e.line > 0 && e.column == 0) fail("error with a line but no column", e.to_string());
    return 0;
  }
  check_grid(*grid);
  transcript_checks::check(bvhtok::transcript_from_textgrid(*grid, "fuzz.TextGrid"), "default tier", "fuzz.TextGrid");
  for (const bvhtok::TextGridTier& tier : grid->tiers) {
    bvhtok::TranscriptReadOptions options;
    options.textgrid_tier = tier.name;
    transcript_checks::check(bvhtok::transcript_from_textgrid(*grid, "fuzz.TextGrid", options), "named tier", "fuzz.TextGrid");
  }
  return 0;
}
