// Praat TextGrid reader (data-spec/textgrid.md): the long and short text formats give the same
// tiers, UTF-8 / UTF-16 / Latin-1 text, the choice of the tier of words, and every rejection with
// its file:line:column.
#include <doctest/doctest.h>

#include <fstream>
#include <string>
#include <vector>

#include "bvhtok/base/files.hpp"
#include "bvhtok/motion/textgrid.hpp"
#include "test_support.hpp"

using namespace bvhtok;

namespace {

// What the Montreal Forced Aligner writes: a words tier (with silences as empty intervals) and a
// phones tier, in Praat's long text format.
const char* const kLong = R"(File type = "ooTextFile"
Object class = "TextGrid"

xmin = 0
xmax = 2.5
tiers? <exists>
size = 2
item []:
    item [1]:
        class = "IntervalTier"
        name = "words"
        xmin = 0
        xmax = 2.5
        intervals: size = 4
        intervals [1]:
            xmin = 0
            xmax = 0.3
            text = ""
        intervals [2]:
            xmin = 0.3
            xmax = 0.8
            text = "Hello,"
        intervals [3]:
            xmin = 0.8
            xmax = 1.6
            text = "big world"
        intervals [4]:
            xmin = 1.6
            xmax = 2.5
            text = "  "
    item [2]:
        class = "IntervalTier"
        name = "phones"
        xmin = 0
        xmax = 2.5
        intervals: size = 1
        intervals [1]:
            xmin = 0
            xmax = 2.5
            text = "HH AH0"
)";

// The same TextGrid in the short format.
const char* const kShort = "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\n0\n2.5\n<exists>\n2\n"
                           "\"IntervalTier\"\n\"words\"\n0\n2.5\n4\n0\n0.3\n\"\"\n0.3\n0.8\n\"Hello,\"\n0.8\n1.6\n"
                           "\"big world\"\n1.6\n2.5\n\"  \"\n\"IntervalTier\"\n\"phones\"\n0\n2.5\n1\n0\n2.5\n\"HH AH0\"\n";

Transcript words_of(const std::string& bytes, const TranscriptReadOptions& options = {}) {
  Expected<Transcript> t = parse_transcript_textgrid(bytes, "take.TextGrid", options);
  REQUIRE_MESSAGE(t.ok(), (t.ok() ? "" : t.error().to_string()));
  return std::move(t).value();
}

Error error_of(const std::string& bytes, const TranscriptReadOptions& options = {}) {
  Expected<Transcript> t = parse_transcript_textgrid(bytes, "bad.TextGrid", options);
  REQUIRE_MESSAGE(!t.ok(), "expected an error for: " << bytes.substr(0, 200));
  CHECK(t.error().file == "bad.TextGrid");
  return t.error();
}

bool contains(const std::string& haystack, const std::string& needle) { return haystack.find(needle) != std::string::npos; }

// `text` (ASCII or UTF-8 of the Basic Multilingual Plane) as UTF-16 with a byte-order mark.
std::string utf16(const std::string& text, bool big_endian) {
  std::string out = big_endian ? "\xFE\xFF" : "\xFF\xFE";
  for (std::size_t i = 0; i < text.size();) {
    const auto b = static_cast<unsigned char>(text[i]);
    char32_t c = b;
    std::size_t n = 1;
    if (b >= 0xE0) c = (b & 0x0F) << 12 | (text[i + 1] & 0x3F) << 6 | (text[i + 2] & 0x3F), n = 3;
    else if (b >= 0xC0) c = (b & 0x1F) << 6 | (text[i + 1] & 0x3F), n = 2;
    const char hi = static_cast<char>(c >> 8), lo = static_cast<char>(c & 0xFF);
    out += big_endian ? std::string{hi, lo} : std::string{lo, hi};
    i += n;
  }
  return out;
}

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

}  // namespace

TEST_CASE("TextGrid: the long format's words tier, silences left out, an interval's words spread over it") {
  const Transcript t = words_of(kLong);
  REQUIRE(t.tokens.size() == 3);
  CHECK(t.tokens[0].raw == "Hello,");
  CHECK(t.tokens[0].word == "hello");
  CHECK(t.tokens[0].start == 0.3);
  CHECK(t.tokens[0].end == 0.8);
  CHECK(t.tokens[1].word == "big");
  CHECK(t.tokens[1].start == 0.8);
  CHECK(t.tokens[1].end == doctest::Approx(1.2));
  CHECK(t.tokens[2].word == "world");
  CHECK(t.tokens[2].start == doctest::Approx(1.2));
  CHECK(t.tokens[2].end == 1.6);
  CHECK(t.word_count() == 3);
}

TEST_CASE("TextGrid: the short format reads as the long one; both tiers are kept with their lines") {
  Expected<TextGrid> a = parse_textgrid(kLong, "a"), b = parse_textgrid(kShort, "b");
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  CHECK(a->end == 2.5);
  REQUIRE(a->tiers.size() == 2);
  REQUIRE(b->tiers.size() == 2);
  for (std::size_t k = 0; k < 2; ++k) {
    CHECK(a->tiers[k].name == b->tiers[k].name);
    REQUIRE(a->tiers[k].items.size() == b->tiers[k].items.size());
    for (std::size_t i = 0; i < a->tiers[k].items.size(); ++i) {
      CHECK(a->tiers[k].items[i].start == b->tiers[k].items[i].start);
      CHECK(a->tiers[k].items[i].end == b->tiers[k].items[i].end);
      CHECK(a->tiers[k].items[i].text == b->tiers[k].items[i].text);
    }
  }
  CHECK(a->tiers[0].line == 10);  // class = "IntervalTier"
  CHECK(a->tiers[0].items[1].line == 22);
  CHECK(a->tiers[0].items[1].column == 20);
  CHECK(a->tiers[1].items[0].text == "HH AH0");
}

TEST_CASE("TextGrid: UTF-16 in both byte orders, a UTF-8 byte-order mark and Latin-1 bytes give the same words") {
  const std::string utf8 = replace(kLong, "\"big world\"", "\"caf\xc3\xa9 \xe2\x82\xac\"");
  const Transcript reference = words_of(utf8);
  REQUIRE(reference.tokens.size() == 3);
  CHECK(reference.tokens[1].word == "caf\xc3\xa9");
  for (const std::string& bytes : {utf16(utf8, true), utf16(utf8, false), "\xEF\xBB\xBF" + utf8,
                                   replace(utf8, "caf\xc3\xa9", "caf\xe9")}) {
    const Transcript t = words_of(bytes);
    REQUIRE(t.tokens.size() == 3);
    for (std::size_t i = 0; i < 3; ++i) {
      CHECK(t.tokens[i].raw == reference.tokens[i].raw);
      CHECK(t.tokens[i].start == reference.tokens[i].start);
    }
  }
}

TEST_CASE("TextGrid: doubled quotes, text over several lines, comments and a TextTier") {
  std::string text = replace(kLong, "\"big world\"", "\"say \"\"hi\"\"\nthere\"");
  text = replace(text, "xmax = 2.5\ntiers?", "xmax = 2.5 ! the end\ntiers?");
  const Transcript t = words_of(text);
  REQUIRE(t.tokens.size() == 4);
  CHECK(t.tokens[2].raw == "\"hi\"");
  CHECK(t.tokens[2].word == "hi");
  CHECK(t.tokens[3].word == "there");
  const std::string points = "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\nxmin = 0\nxmax = 3\ntiers? <exists>\n"
                             "size = 1\nitem []:\n item [1]:\n  class = \"TextTier\"\n  name = \"beats\"\n  xmin = 0\n"
                             "  xmax = 3\n  points: size = 2\n  points [1]:\n   number = 1.5\n   mark = \"a\"\n"
                             "  points [2]:\n   number = 2\n   mark = \"b\"\n";
  Expected<TextGrid> g = parse_textgrid(points, "p");
  REQUIRE(g.ok());
  REQUIRE(g->tiers.size() == 1);
  CHECK(!g->tiers[0].is_interval_tier);
  REQUIRE(g->tiers[0].items.size() == 2);
  CHECK(g->tiers[0].items[1].start == 2);
  CHECK(g->tiers[0].items[1].text == "b");
  // A point tier holds no intervals of words.
  TranscriptReadOptions beats;
  beats.textgrid_tier = "beats";
  const Error e = error_of(points, beats);
  CHECK(e.line == 9);
  CHECK(contains(e.message, "tier 'beats' is a TextTier (points), not intervals of words"));
}

TEST_CASE("TextGrid: which tier holds the words") {
  TranscriptReadOptions phones;
  phones.textgrid_tier = "phones";
  const Transcript p = words_of(kLong, phones);
  REQUIRE(p.tokens.size() == 2);
  CHECK(p.tokens[0].word == "hh");
  // The Montreal Forced Aligner's per-speaker tiers ("spk1 - words").
  CHECK(words_of(replace(kLong, "\"words\"", "\"spk1 - words\"")).tokens.size() == 3);
  // No tier named words: the only interval tier, or an error listing the tiers with the remedy.
  const std::string renamed = replace(kLong, "\"words\"", "\"ortho\"");
  TranscriptReadOptions remedy;
  remedy.textgrid_tier_remedy = "use --tier NAME";
  const Error none = error_of(renamed, remedy);
  CHECK(none.message == "has no tier named 'words' and 2 interval tiers; its tiers: 'ortho' (intervals), "
                        "'phones' (intervals): use --tier NAME");
  // A tier named words in any case is the one.
  CHECK(words_of(replace(renamed, "\"phones\"", "\"Words\"")).tokens[0].word == "hh");
  CHECK(contains(error_of(replace(kLong, "\"phones\"", "\"WORDS\"")).message, "has several tiers of words"));
  TranscriptReadOptions missing;
  missing.textgrid_tier = "syllables";
  CHECK(error_of(kLong, missing).message == "has no tier named 'syllables'; its tiers: 'words' (intervals), 'phones' (intervals)");
}

TEST_CASE("TextGrid: bad files are refused at their line and column") {
  struct Case {
    std::string text;
    int line, column;
    const char* message;
  };
  const std::string head = "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n";
  const std::vector<Case> cases = {
      {"", 1, 1, "the file ends where the file type (\"ooTextFile\") should be"},
      {"File type = \"ooBinaryFile\"\n", 1, 13, "the file type is 'ooBinaryFile', not \"ooTextFile\""},
      {"ooBinaryFile\x08TextGrid", 0, 0, "a binary TextGrid"},
      {"File type = \"ooTextFile\"\nObject class = \"Pitch 1\"\n", 2, 16, "the object class is 'Pitch 1', not \"TextGrid\""},
      {head + "xmin = 0\nxmax = 2\ntiers? <exists>\nsize = 1\n", 7, 1, "the file ends where the class of tier 1"},
      {head + "xmin = 0\nxmax = \"2\"\n", 4, 8, "found a string where the TextGrid's xmax (a number) should be"},
      {head + "xmin = 2\nxmax = 1\n", 4, 8, "the TextGrid ends (1 s) before it starts (2 s)"},
      {head + "xmin = 0\nxmax = -inf\n", 4, 8, "the TextGrid's xmax must be a finite number, not '-inf'"},
      {head + "xmin = 0\nxmax = 1x\n", 4, 8, "must be a finite number, not '1x'"},
      {head + "xmin = 0\nxmax = 1\ntiers? maybe\n", 6, 1, "the file ends where the tiers flag"},
      {head + "xmin = 0\nxmax = 1\ntiers? <perhaps>\n", 5, 8, "must be <exists> or <absent>, not '<perhaps>'"},
      {head + "0 1 <exists> 99999999999\n", 3, 14, "the number of tiers is 99999999999, more than the rest of the file can hold"},
      {head + "0 1 <exists> -1\n", 3, 14, "the number of tiers must be a whole number of at least 0, not '-1'"},
      {head + "0 1 <exists> 1 \"PointTier\" \"x\" 0 1 0\n", 3, 16, "tier 1 is a 'PointTier', not an IntervalTier or a TextTier"},
      {head + "0 1 <exists> 1 \"IntervalTier\" \"words\" 0 1 1\n0 1 \"never closed\n", 4, 5,
       "the string that starts here is not closed"},
      {head + "0 1 <exists> 1 \"IntervalTier\" \"words\" 0 1 1\n0 1 \"a\"b\"\n", 4, 8, "unexpected 'b' right after the closing quote"},
      {head + "0 1 <exists> 1 \"IntervalTier\" \"words\" 0 1 2\n0 1 \"a\"\n", 5, 1,
       "the file ends where interval 2 of tier 1 ('words')'s xmin"},
      {head + "0 1 <exists> 1 \"IntervalTier\" \"words\" 0 1 1\n0.5 0.2 \"a\"\n", 4, 5, "interval 1 of tier 1 ('words') ends (0.2 s) before it starts (0.5 s)"},
      {head + "-1 1 <exists> 1 \"IntervalTier\" \"words\" -1 1 1\n-1 0 \"early\"\n", 4, 6, "the interval 'early' starts at -1 s, before 0 s"},
      {head + "0 2 <exists> 1 \"IntervalTier\" \"words\" 0 2 2\n1 2 \"b\"\n0 1 \"a\"\n", 5, 5,
       "starts at 0 s, before the word before it (1 s): intervals must be in time order"},
      // Overlapping intervals: the last of three words spread over 0..3 s starts at 2 s (found by the fuzzer).
      {head + "0 3 <exists> 1 \"IntervalTier\" \"words\" 0 3 2\n0 3 \"a b c\"\n1.5 3 \"d\"\n", 5, 7,
       "starts at 1.5 s, before the word before it (2 s)"},
      {std::string("File type = \"ooTextFile\"\n") + '\0', 2, 1, "not a text file (it contains a NUL byte"},
  };
  for (const Case& c : cases) {
    const Error e = error_of(c.text);
    CHECK_MESSAGE(contains(e.message, c.message), e.to_string() << "\nexpected: " << c.message);
    CHECK_MESSAGE(e.line == c.line, e.to_string());
    CHECK_MESSAGE(e.column == c.column, e.to_string());
  }
}

TEST_CASE("TextGrid: read_transcript picks the reader by extension; a file with no tiers has no words tier") {
  test::TempDir dir;
  for (const char* name : {"take.TextGrid", "take.textgrid"}) {
    std::ofstream(dir.file(name), std::ios::binary) << kShort;
    Expected<Transcript> t = read_transcript(dir.file(name));
    REQUIRE_MESSAGE(t.ok(), (t.ok() ? "" : t.error().to_string()));
    CHECK(t->word_count() == 3);
  }
  const std::string empty = "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n0\n1\n<absent>\n";
  Expected<TextGrid> g = parse_textgrid(empty, "e");
  REQUIRE(g.ok());
  CHECK(g->tiers.empty());
  CHECK(contains(error_of(empty).message, "its tiers: none"));
  Expected<Transcript> missing = read_transcript(dir.file("missing.TextGrid"));
  REQUIRE(!missing.ok());
  CHECK(contains(missing.error().message, "cannot open"));
}

TEST_CASE("TextGrid: the files Praat itself writes, long and short, UTF-8 and UTF-16, read as Praat reads them") {
  // tests/data/textgrid/: written and listed by Praat 6.3.07 (make_textgrids.praat there).
  const std::string folder = std::string(BVHTOK_TEST_DATA) + "/textgrid/";
  struct Listed {
    std::size_t tier;
    double start, end;
    std::string text;
  };
  std::vector<Listed> listing;
  std::ifstream in(folder + "praat_listing.tsv");
  REQUIRE(in.good());
  for (std::string line; std::getline(in, line);) {
    const std::size_t a = line.find('\t'), b = line.find('\t', a + 1), c = line.find('\t', b + 1);
    REQUIRE(c != std::string::npos);
    listing.push_back({std::stoul(line.substr(0, a)) - 1, std::stod(line.substr(a + 1, b - a - 1)),
                       std::stod(line.substr(b + 1, c - b - 1)), line.substr(c + 1)});
  }
  REQUIRE(listing.size() == 8);
  for (const char* name : {"praat_long_utf8.TextGrid", "praat_short_utf8.TextGrid", "praat_long_utf16.TextGrid",
                           "praat_short_utf16.TextGrid"}) {
    CAPTURE(name);
    std::string bytes;
    REQUIRE(read_file(folder + name, bytes).ok());
    Expected<TextGrid> g = parse_textgrid(bytes, name);
    REQUIRE_MESSAGE(g.ok(), (g.ok() ? "" : g.error().to_string()));
    REQUIRE(g->tiers.size() == 3);
    CHECK(g->tiers[0].name == "words");
    CHECK(g->tiers[1].name == "phones");
    std::vector<std::size_t> seen(2, 0);
    for (const Listed& l : listing) {
      const TextGridTier& tier = g->tiers[l.tier];
      REQUIRE(seen[l.tier] < tier.items.size());
      const TextGridItem& item = tier.items[seen[l.tier]++];
      CHECK(item.start == doctest::Approx(l.start).epsilon(1e-9));
      CHECK(item.end == doctest::Approx(l.end).epsilon(1e-9));
      CHECK(item.text == l.text);
    }
    CHECK(seen[0] == g->tiers[0].items.size());
    CHECK(seen[1] == g->tiers[1].items.size());
    REQUIRE(!g->tiers[2].is_interval_tier);
    REQUIRE(g->tiers[2].items.size() == 1);
    CHECK(g->tiers[2].items[0].start == 1.5);
    CHECK(g->tiers[2].items[0].text == "beat");
    Expected<Transcript> t = transcript_from_textgrid(*g, name);
    REQUIRE(t.ok());
    std::string words;
    for (const TimedToken& token : t->tokens) words += token.word + " ";
    CHECK(words == "hello caf\xc3\xa9 quoted word world ");
  }
}
