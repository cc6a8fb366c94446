// Transcript readers: GENEA TSV and speech-to-text JSON (data-spec/transcript.md), on the real
// transcripts in ../shared/data and on small inline texts for the word rule and every rejection.
#include <doctest/doctest.h>

#include <fstream>
#include <string>

#include "bvhtok/motion/transcript.hpp"
#include "test_support.hpp"

using namespace bvhtok;

namespace {

Transcript tsv_ok(const std::string& text, const TranscriptReadOptions& options = {}) {
  Expected<Transcript> t = parse_transcript_tsv(text, "inline.tsv", options);
  REQUIRE_MESSAGE(t.ok(), (t.ok() ? "" : t.error().to_string()));
  return std::move(t).value();
}

Error tsv_error(const std::string& text, const TranscriptReadOptions& options = {}) {
  Expected<Transcript> t = parse_transcript_tsv(text, "inline.tsv", options);
  REQUIRE_MESSAGE(!t.ok(), "expected an error for: " << text);
  CHECK(t.error().file == "inline.tsv");
  return t.error();
}

Transcript json_ok(const std::string& text) {
  Expected<Transcript> t = parse_transcript_json(text, "inline.json");
  REQUIRE_MESSAGE(t.ok(), (t.ok() ? "" : t.error().to_string()));
  return std::move(t).value();
}

Error json_error(const std::string& text) {
  Expected<Transcript> t = parse_transcript_json(text, "inline.json");
  REQUIRE_MESSAGE(!t.ok(), "expected an error for: " << text);
  CHECK(t.error().file == "inline.json");
  return t.error();
}

bool contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

// Every token inside its span, starts in order, word_count within the tokens.
void check_invariants(const Transcript& t) {
  for (std::size_t i = 0; i < t.tokens.size(); ++i) {
    CHECK(t.tokens[i].start <= t.tokens[i].end);
    if (i > 0) CHECK(t.tokens[i - 1].start <= t.tokens[i].start);
  }
  CHECK(t.word_count() <= static_cast<int>(t.tokens.size()));
}

void write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

}  // namespace

// --- the word rule --------------------------------------------------------------------------------

TEST_CASE("transcript word rule: '#' is laughter, edge punctuation goes, ASCII lower case") {
  struct Row {
    const char* raw;
    const char* word;
    bool is_word;
    bool laughter;
  };
  const Row rows[] = {
      {"Yeah#.", "yeah", true, true},
      {"###", "", false, true},
      {",", "", false, false},
      {"...", "", false, false},
      {"it's", "it's", true, false},
      {"I'm", "i'm", true, false},
      {"'Cause", "cause", true, false},
      {"goin'", "goin", true, false},
      {"rock'n'roll", "rock'n'roll", true, false},
      {"\"Hello,\"", "hello", true, false},
      {"(well)", "well", true, false},
      {"U.S.", "u.s", true, false},
      {"well-known", "well-known", true, false},
      {"2023", "2023", true, false},
      {"#laughs#", "laughs", true, true},
      {"ha#ha", "haha", true, true},
      {"'", "", false, false},
      {"-", "", false, false},
      {"--'--", "", false, false},
      {"Caf\xC3\xA9", "caf\xC3\xA9", true, false},       // UTF-8 bytes count as letters
      {"\xC3\x89T\xC3\x89", "\xC3\x89t\xC3\x89", true, false},  // only ASCII is lower-cased
      {"understand.", "understand", true, false},
  };
  for (const Row& row : rows) {
    CAPTURE(row.raw);
    std::vector<TimedToken> tokens = tokenize_transcript_text(row.raw);
    REQUIRE(tokens.size() == 1);
    CHECK(tokens[0].raw == row.raw);
    CHECK(tokens[0].word == row.word);
    CHECK(tokens[0].is_word == row.is_word);
    CHECK(tokens[0].laughter == row.laughter);
    CHECK(tokens[0].start == 0);
    CHECK(tokens[0].end == 0);
  }
}

TEST_CASE("transcript tokens: text splits on any whitespace") {
  std::vector<TimedToken> tokens = tokenize_transcript_text("  they are,\tyou\r\nknow ");
  REQUIRE(tokens.size() == 4);
  CHECK(tokens[0].raw == "they");
  CHECK(tokens[1].raw == "are,");
  CHECK(tokens[1].word == "are");
  CHECK(tokens[2].word == "you");
  CHECK(tokens[3].word == "know");
  CHECK(tokenize_transcript_text("").empty());
  CHECK(tokenize_transcript_text(" \t \r\n").empty());
}

// --- real GENEA TSV files -------------------------------------------------------------------------

TEST_CASE("TSV: GENEA 2023 transcript 000: 164 words, 0 to 63.56 s, laughter on the last") {
  Expected<Transcript> t = read_transcript(test::shared_file("genea2023_tsv/trn_2023_v0_000_main-agent.tsv"));
  REQUIRE_MESSAGE(t.ok(), (t.ok() ? "" : t.error().to_string()));
  REQUIRE(t->tokens.size() == 164);
  CHECK(t->word_count() == 164);
  const TimedToken& first = t->tokens.front();
  CHECK(first.raw == "Yeah");
  CHECK(first.word == "yeah");
  CHECK(first.start == 0.0);
  CHECK(first.end == 0.2);
  CHECK(t->tokens[1].raw == "like");
  CHECK(t->tokens[1].start == 0.21);
  const TimedToken& last = t->tokens.back();
  CHECK(last.raw == "Yeah#.");
  CHECK(last.word == "yeah");
  CHECK(last.laughter);
  CHECK(last.is_word);
  CHECK(last.start == 62.64);
  CHECK(last.end == 63.56);
  int laughs = 0;
  for (const TimedToken& token : t->tokens) laughs += token.laughter;
  CHECK(laughs == 1);
  check_invariants(*t);
}

TEST_CASE("TSV: GENEA 2023 transcript 009: no token inside the 10.28 s gap 46.85 -> 57.13 s") {
  Expected<Transcript> t = read_transcript_tsv(test::shared_file("genea2023_tsv/trn_2023_v0_009_main-agent.tsv"));
  REQUIRE_MESSAGE(t.ok(), (t.ok() ? "" : t.error().to_string()));
  CHECK(t->tokens.size() == 69);
  CHECK(t->word_count() == 69);
  CHECK(t->tokens.back().end == doctest::Approx(61.228));
  int before = -1;
  for (std::size_t i = 0; i < t->tokens.size(); ++i) {
    const TimedToken& token = t->tokens[i];
    CHECK_FALSE((token.end > 46.85 && token.start < 57.13));  // nothing overlaps the gap
    if (token.end == 46.85) before = static_cast<int>(i);
  }
  REQUIRE(before >= 0);
  CHECK(t->tokens[static_cast<std::size_t>(before)].raw == "it.");
  CHECK(t->tokens[static_cast<std::size_t>(before) + 1].start == 57.13);
  CHECK(t->tokens[static_cast<std::size_t>(before) + 1].start - t->tokens[static_cast<std::size_t>(before)].end ==
        doctest::Approx(10.28));
  check_invariants(*t);
}

TEST_CASE("TSV: GENEA 2023 transcript 095: first word at 2.94 s, multi-word lines spread evenly") {
  Expected<Transcript> t = read_transcript(test::shared_file("genea2023_tsv/trn_2023_v0_095_main-agent.tsv"));
  REQUIRE_MESSAGE(t.ok(), (t.ok() ? "" : t.error().to_string()));
  CHECK(t->tokens.size() == 118);  // 116 lines, two of them with two tokens
  CHECK(t->word_count() == 118);
  CHECK(t->tokens.front().start == 2.94);
  CHECK(t->tokens.front().word == "yeah");
  CHECK(t->tokens.back().end == 65.0);

  auto find = [&](const std::string& raw, double start) -> const TimedToken* {
    for (const TimedToken& token : t->tokens)
      if (token.raw == raw && std::abs(token.start - start) < 1e-9) return &token;
    return nullptr;
  };
  // 32.3  32.56  they are,
  const TimedToken* they = find("they", 32.3);
  REQUIRE(they != nullptr);
  CHECK(they->end == doctest::Approx(32.43));
  const TimedToken* are = they + 1;
  CHECK(are->raw == "are,");
  CHECK(are->word == "are");
  CHECK(are->start == doctest::Approx(32.43));
  CHECK(are->start == they->end);
  CHECK(are->end == 32.56);
  // 55.09  55.32  did not
  const TimedToken* did = find("did", 55.09);
  REQUIRE(did != nullptr);
  CHECK(did->end == doctest::Approx(55.205));
  CHECK((did + 1)->raw == "not");
  CHECK((did + 1)->start == doctest::Approx(55.205));
  CHECK((did + 1)->end == 55.32);
  CHECK((did + 2)->start == 55.32);  // the next line
  check_invariants(*t);
}

TEST_CASE("TSV: space-separated DiffuseStyleGesture file: refused by default, read with allow_space_separated") {
  const std::string path = test::shared_file("diffusestylegesture_tts/tts_align_process.tsv");
  Expected<Transcript> refused = read_transcript(path);
  REQUIRE_FALSE(refused.ok());
  CHECK(refused.error().file == path);
  CHECK(refused.error().line == 1);
  CHECK(refused.error().column == 5);  // the space after "0.13"
  CHECK(refused.error().message ==
        "fields are separated by spaces, not tabs (some tools write this); allow space-separated fields to accept it");

  TranscriptReadOptions options;
  options.allow_space_separated = true;
  Expected<Transcript> t = read_transcript(path, options);
  REQUIRE_MESSAGE(t.ok(), (t.ok() ? "" : t.error().to_string()));
  REQUIRE(t->tokens.size() == 21);
  CHECK(t->word_count() == 21);
  CHECK(t->tokens[0].raw == "Nice");
  CHECK(t->tokens[0].start == 0.13);
  CHECK(t->tokens[0].end == 0.43);
  CHECK(t->tokens[7].raw == "a");
  CHECK(t->tokens[7].end == 1.9000000000000001);
  CHECK(t->tokens[7].end > 1.9);  // the digits are read, not rounded to 1.9
  CHECK(t->tokens[8].start == 1.9);  // overlaps the previous end by 1e-16: accepted
  CHECK(t->tokens[13].word == "diffusestylegesture");
  CHECK(t->tokens[19].word == "2023");
  CHECK(t->tokens[20].raw == "demo");
  CHECK(t->tokens[20].end == 8.45);
  check_invariants(*t);
}

// --- TSV details ----------------------------------------------------------------------------------

TEST_CASE("TSV: empty file, blank lines, CRLF, no final line break, BOM") {
  CHECK(tsv_ok("").tokens.empty());
  CHECK(tsv_ok("\n\n \t \r\n").tokens.empty());

  Transcript crlf = tsv_ok("0\t0.5\thello\r\n0.5\t1\tworld\r\n");
  REQUIRE(crlf.tokens.size() == 2);
  CHECK(crlf.tokens[1].raw == "world");
  CHECK(crlf.tokens[1].end == 1.0);

  Transcript blanks = tsv_ok("\n0\t1\ta\n\n   \n2\t3\tb");
  REQUIRE(blanks.tokens.size() == 2);
  CHECK(blanks.tokens[1].raw == "b");
  CHECK(blanks.tokens[1].start == 2.0);

  Transcript bom = tsv_ok("\xEF\xBB\xBF" "0\t1\tyes\n");
  REQUIRE(bom.tokens.size() == 1);
  CHECK(bom.tokens[0].word == "yes");
}

TEST_CASE("TSV: number forms, spaces around times, empty text, markers, text with spaces") {
  Transcript t = tsv_ok("0\t.5\tuh\n+0.5\t1e0\t###\n1.25 \t 2\t\n2\t2\tsame instant\n2.5\t3.1\t  spaced   out  text \n");
  REQUIRE(t.tokens.size() == 7);
  CHECK(t.tokens[0].end == 0.5);
  CHECK(t.tokens[1].start == 0.5);
  CHECK(t.tokens[1].end == 1.0);
  CHECK_FALSE(t.tokens[1].is_word);
  CHECK(t.tokens[1].laughter);
  // "1.25 \t 2\t" has an empty text: accepted, no tokens.
  CHECK(t.tokens[2].raw == "same");
  CHECK(t.tokens[2].start == 2.0);
  CHECK(t.tokens[2].end == 2.0);
  CHECK(t.tokens[3].start == 2.0);
  CHECK(t.tokens[3].end == 2.0);
  CHECK(t.tokens[4].raw == "spaced");
  CHECK(t.tokens[4].start == 2.5);
  CHECK(t.tokens[4].end == doctest::Approx(2.7));
  CHECK(t.tokens[5].start == doctest::Approx(2.7));
  CHECK(t.tokens[5].end == doctest::Approx(2.9));
  CHECK(t.tokens[6].start == doctest::Approx(2.9));
  CHECK(t.tokens[6].end == 3.1);
  CHECK(t.word_count() == 6);
  check_invariants(t);

  Transcript negative_zero = tsv_ok("-0\t0\tx\n");
  CHECK(negative_zero.tokens[0].start == 0.0);
  CHECK_FALSE(std::signbit(negative_zero.tokens[0].start));
}

TEST_CASE("TSV: allow_space_separated reads the rest of the line as the text; tab lines still work") {
  TranscriptReadOptions options;
  options.allow_space_separated = true;
  Transcript t = tsv_ok("0.1  0.5  hello there\n0.5\t0.9\tfriend\n1 2\n", options);
  REQUIRE(t.tokens.size() == 3);
  CHECK(t.tokens[0].raw == "hello");
  CHECK(t.tokens[0].end == doctest::Approx(0.3));
  CHECK(t.tokens[1].raw == "there");
  CHECK(t.tokens[2].raw == "friend");

  Error e = tsv_error("0.1 -0.5 x\n", options);
  CHECK(e.line == 1);
  CHECK(e.column == 5);
  CHECK(e.message == "the end time -0.5 is negative");
  Error words = tsv_error("hello world\n", options);
  CHECK(words.message == "expected 3 tab-separated fields (start, end, text), found 1");
}

// --- TSV rejections -------------------------------------------------------------------------------

TEST_CASE("TSV rejections: wrong field count, with line and column") {
  Error two = tsv_error("0\t1\ta\n0\t1\n");
  CHECK(two.line == 2);
  CHECK(two.column == 4);  // where the missing third field would start
  CHECK(two.message == "expected 3 tab-separated fields (start, end, text), found 2");
  CHECK(two.to_string() == "inline.tsv:2:4: error: expected 3 tab-separated fields (start, end, text), found 2");

  Error four = tsv_error("0\t1\ta\tb\n");
  CHECK(four.line == 1);
  CHECK(four.column == 7);  // the fourth field
  CHECK(four.message == "expected 3 tab-separated fields (start, end, text), found 4; the text field cannot hold a tab");

  Error one = tsv_error("\r\nhello\r\n");
  CHECK(one.line == 2);
  CHECK(one.column == 6);
  CHECK(one.message == "expected 3 tab-separated fields (start, end, text), found 1");

  Error crlf_two = tsv_error("0\t1\r\n");
  CHECK(crlf_two.column == 4);

  Error json = tsv_error("[{\"alternatives\": []}]\n");
  CHECK(json.line == 1);
  CHECK(contains(json.message, "this looks like JSON"));
}

TEST_CASE("TSV rejections: space-separated fields name the option") {
  Error e = tsv_error("0\t1\tok\n  1.5 2.25 hello\n");
  CHECK(e.line == 2);
  CHECK(e.column == 6);
  CHECK(e.message == "fields are separated by spaces, not tabs (some tools write this); allow space-separated fields to accept it");
  // The caller says how to accept them (the CLI names its flag); the library names no flag of its own.
  TranscriptReadOptions cli;
  cli.space_separated_remedy = "use --tsv-spaces to accept it";
  Expected<Transcript> named = parse_transcript_tsv("0\t1\tok\n  1.5 2.25 hello\n", "t.tsv", cli);
  REQUIRE_FALSE(named.ok());
  CHECK(named.error().message == "fields are separated by spaces, not tabs (some tools write this); use --tsv-spaces to accept it");
  // Two numbers and nothing else still looks space-separated.
  CHECK(tsv_error("1 2").column == 2);
}

TEST_CASE("TSV rejections: times that are not numbers, negative or not finite") {
  Error text = tsv_error("abc\t1\tx\n");
  CHECK(text.line == 1);
  CHECK(text.column == 1);
  CHECK(text.message == "expected the start time in seconds (a number), found 'abc'");

  Error end = tsv_error("0\t1\ta\n1\t1,5\tb\n");
  CHECK(end.line == 2);
  CHECK(end.column == 3);
  CHECK(end.message == "expected the end time in seconds (a number), found '1,5'");

  Error empty = tsv_error("\t1\tx\n");
  CHECK(empty.column == 1);
  CHECK(empty.message == "expected the start time in seconds (a number), found an empty field");

  Error trailing = tsv_error("1.5s\t2\tx\n");
  CHECK(trailing.message == "expected the start time in seconds (a number), found '1.5s'");

  Error negative = tsv_error("-1\t2\tx\n");
  CHECK(negative.column == 1);
  CHECK(negative.message == "the start time -1 is negative");

  Error inf = tsv_error("0\tinf\tx\n");
  CHECK(inf.column == 3);
  CHECK(inf.message == "the end time 'inf' is not a finite number");

  Error nan = tsv_error("nan\t1\tx\n");
  CHECK(nan.message == "the start time 'nan' is not a finite number");

  Error huge = tsv_error("0\t1e999\tx\n");
  CHECK(huge.column == 3);
  CHECK(huge.message == "the end time '1e999' is out of range for a double (not a finite number)");

  Error spaced = tsv_error("0\t  x \ty\n");
  CHECK(spaced.column == 5);  // the field's text, after the spaces
}

TEST_CASE("TSV rejections: end before start, times going backwards") {
  Error before = tsv_error("2\t1.5\tx\n");
  CHECK(before.line == 1);
  CHECK(before.column == 3);
  CHECK(before.message == "the end time 1.5 s is before the start time 2 s");

  Error backwards = tsv_error("0\t1\ta\n4.0\t5\tb\n\n3.2\t3.5\tc\n");
  CHECK(backwards.line == 4);
  CHECK(backwards.column == 1);
  CHECK(backwards.message == "times go backwards: starts at 3.2 s, before the previous line's 4.0 s");

  // Equal starts and overlapping single tokens are fine.
  CHECK(tsv_ok("1\t2\ta\n1\t1.5\tb\n1.2\t3\tc\n").tokens.size() == 3);

  // A line may not start before the last token another line spread out (tokens stay in time order).
  Error spread = tsv_error("0\t10\ta b\n1\t2\tc\n");
  CHECK(spread.line == 2);
  CHECK(spread.column == 1);
  CHECK(spread.message ==
        "starts at 1 s, before the last token of line 1 (5 s: that line's 2 tokens are spread evenly over 0-10 s), "
        "so the tokens would be out of time order");
  // ... unless it holds no tokens.
  CHECK(tsv_ok("0\t10\ta b\n1\t2\t \n6\t7\tc\n").tokens.size() == 3);
}

TEST_CASE("TSV rejections: NUL bytes") {
  Error e = tsv_error(std::string("0\t1\ta\n2\t3\tb\0c\n", 14));
  CHECK(e.line == 2);
  CHECK(e.column == 6);
  CHECK(e.message == "not a text file (it contains a NUL byte); a transcript is plain text");
  // UTF-16 text (NUL after every ASCII byte)
  CHECK(tsv_error(std::string("0\0\t\0", 4)).message == "not a text file (it contains a NUL byte); a transcript is plain text");
}

// --- JSON -----------------------------------------------------------------------------------------

TEST_CASE("JSON: Gesticulator's Google Speech-to-Text file: 77 words, 0.4 to 26 s") {
  Expected<Transcript> t = read_transcript(test::shared_file("gesticulator_demo/jeremy_howard.json"));
  REQUIRE_MESSAGE(t.ok(), (t.ok() ? "" : t.error().to_string()));
  REQUIRE(t->tokens.size() == 77);
  CHECK(t->word_count() == 77);
  CHECK(t->tokens.front().raw == "deep");
  CHECK(t->tokens.front().word == "deep");
  CHECK(t->tokens.front().start == 0.4);
  CHECK(t->tokens.front().end == 0.8);
  CHECK(t->tokens[1].word == "learning");
  CHECK(t->tokens[1].start == 0.8);
  CHECK(t->tokens[1].end == 1.3);
  CHECK(t->tokens.back().raw == "understand.");
  CHECK(t->tokens.back().word == "understand");
  CHECK(t->tokens.back().start == 25.2);
  CHECK(t->tokens.back().end == 26.0);
  int its = 0;
  for (const TimedToken& token : t->tokens) its += token.word == "it's";
  CHECK(its == 1);
  check_invariants(*t);
  CHECK(read_transcript_json(test::shared_file("gesticulator_demo/jeremy_howard.json")).ok());
}

TEST_CASE("JSON: results object, time forms, camelCase names, empty documents") {
  Transcript t = json_ok(R"({"results": [
    {"alternatives": [{"words": [
      {"start_time": "0s", "end_time": "0.5s", "word": "Hello,"},
      {"start_time": 0.5, "end_time": 1, "word": "###"},
      {"start_time": {"seconds": "1", "nanos": 500000000}, "end_time": {"seconds": 2}, "word": "New York"},
      {"startTime": {"seconds": 2, "nanos": 0}, "endTime": "2.25", "word": "oops"}
    ]}, {"words": [{"start_time": "9s", "end_time": "9s", "word": "ignored"}]}]},
    {"alternatives": []},
    {"alternatives": [{"words": []}]},
    {"alternatives": [{"words": [{"startOffset": "2.500s", "endOffset": "3s", "word": ""}]}]}
  ], "totalBilledTime": "15s"})");
  REQUIRE(t.tokens.size() == 5);
  CHECK(t.tokens[0].word == "hello");
  CHECK(t.tokens[0].start == 0.0);
  CHECK(t.tokens[0].end == 0.5);
  CHECK_FALSE(t.tokens[1].is_word);
  CHECK(t.tokens[1].laughter);
  CHECK(t.tokens[1].end == 1.0);
  CHECK(t.tokens[2].raw == "New York");  // one entry, one token
  CHECK(t.tokens[2].word == "new york");
  CHECK(t.tokens[2].is_word);
  CHECK(t.tokens[2].start == 1.5);
  CHECK(t.tokens[2].end == 2.0);
  CHECK(t.tokens[3].raw == "oops");
  CHECK(t.tokens[3].start == 2.0);
  CHECK(t.tokens[3].end == 2.25);
  CHECK(t.tokens[4].raw == "");  // an empty word is a marker token
  CHECK_FALSE(t.tokens[4].is_word);
  CHECK(t.tokens[4].start == 2.5);
  CHECK(t.tokens[4].end == 3.0);
  CHECK(t.word_count() == 3);
  check_invariants(t);

  CHECK(json_ok("[]").tokens.empty());
  CHECK(json_ok(" {} \n").tokens.empty());  // the service's answer for audio without speech
  CHECK(json_ok(R"({"results": []})").tokens.empty());
  CHECK(json_ok("\xEF\xBB\xBF[]").tokens.empty());
  CHECK(json_ok("[{\"alternatives\": [{\"words\": [{\"start_time\": \"1.5s\", \"end_time\": \"2s\", \"word\": \"a\"}]}]}]\r\n")
            .tokens.size() == 1);
}

// --- JSON rejections ------------------------------------------------------------------------------

TEST_CASE("JSON rejections: syntax errors carry line and column") {
  Error literal = json_error("[\n  {\"alternatives\": x}\n]");
  CHECK(literal.line == 2);
  CHECK(literal.column == 20);
  CHECK(contains(literal.message, "invalid JSON: syntax error while parsing value"));
  CHECK_FALSE(contains(literal.message, "json.exception"));

  Error eof = json_error("[{\"alternatives\": [");
  CHECK(eof.line == 1);
  CHECK(eof.column == 20);  // just past the end
  CHECK(contains(eof.message, "invalid JSON"));

  Error comma = json_error("{\"results\": [\r\n{\"alternatives\": []},\r\n]}");
  CHECK(comma.line == 3);
  CHECK(comma.column == 1);

  CHECK(json_error("").line == 1);
  Error overflow = json_error("[0, 1e999]");
  CHECK(overflow.line == 1);
  CHECK(overflow.column == 5);  // the number
  CHECK(contains(overflow.message, "number overflow"));

  Error nul = json_error(std::string("[\n\0]", 4));
  CHECK(nul.line == 2);
  CHECK(nul.column == 1);
  CHECK(nul.message == "not a text file (it contains a NUL byte); a transcript is plain text");
}

TEST_CASE("JSON rejections: the document's shape") {
  Error text = json_error("  \"hello\"");
  CHECK(text.column == 3);
  CHECK(text.message == "expected a list of results, or an object with \"results\", found string");

  Error no_results = json_error("{\"error\": {\"code\": 400}}");
  CHECK(no_results.column == 1);
  CHECK(contains(no_results.message, "no \"results\""));

  Error results = json_error("{\"results\": {}}");
  CHECK(results.column == 13);
  CHECK(results.message == "\"results\" must be a list, found object");

  Error result = json_error("[{\"alternatives\": []}, 3]");
  CHECK(result.message == "result 2: expected an object, found number");

  Error alternatives = json_error("[\n {\"alternatives\": []},\n {\"transcript\": \"hi\"}]");
  CHECK(alternatives.line == 3);
  CHECK(alternatives.column == 2);
  CHECK(alternatives.message == "result 2: missing \"alternatives\"");

  Error words = json_error("[{\"alternatives\": [{\"transcript\": \"hi\", \"confidence\": 0.9}]}]");
  CHECK(words.column == 20);
  CHECK(contains(words.message, "result 1: missing \"words\" in the first alternative"));

  Error words_type = json_error("[{\"alternatives\": [{\"words\": \"hi\"}]}]");
  CHECK(words_type.column == 30);
  CHECK(words_type.message == "result 1: \"words\" must be a list, found string");
}

TEST_CASE("JSON rejections: missing and bad word fields name the result and the word") {
  const std::string head = "[{\"alternatives\": [{\"words\": [{\"start_time\": \"1s\", \"end_time\": \"2s\", \"word\": \"a\"}]}]},\n"
                           "{\"alternatives\": [{\"words\": [\n";
  const std::string four = "{\"start_time\": \"1s\", \"end_time\": \"1s\", \"word\": \"b\"},\n"
                           "{\"start_time\": \"1s\", \"end_time\": \"1s\", \"word\": \"c\"},\n"
                           "{\"start_time\": \"1s\", \"end_time\": \"1s\", \"word\": \"d\"},\n"
                           "{\"start_time\": \"1s\", \"end_time\": \"1s\", \"word\": \"e\"},\n";
  const std::string tail = "\n]}]}]";

  Error end = json_error(head + four + "  {\"start_time\": \"2s\", \"word\": \"f\"}" + tail);
  CHECK(end.line == 7);
  CHECK(end.column == 3);  // the word's '{'
  CHECK(end.message == "result 2, word 5: missing end_time");

  Error start = json_error(head + four + "  {\"end_time\": \"2s\", \"word\": \"f\"}" + tail);
  CHECK(start.message == "result 2, word 5: missing start_time");

  Error word = json_error(head + four + "  {\"start_time\": \"2s\", \"end_time\": \"2s\"}" + tail);
  CHECK(word.line == 7);
  CHECK(word.message == "result 2, word 5: missing \"word\"");

  Error word_type = json_error(head + "{\"start_time\": \"2s\", \"end_time\": \"2s\", \"word\": 7}" + tail);
  CHECK(word_type.line == 3);
  CHECK(word_type.column == 48);
  CHECK(word_type.message == "result 2, word 1: \"word\" must be a string, found number");

  Error entry = json_error(head + "\"b\"" + tail);
  CHECK(entry.message == "result 2, word 1: expected an object, found string");

  Error bad = json_error(head + "{\"start_time\": \"1.5ms\", \"end_time\": \"2s\", \"word\": \"b\"}" + tail);
  CHECK(bad.line == 3);
  CHECK(bad.column == 16);  // the value of start_time
  CHECK(contains(bad.message, "result 2, word 1: start_time '1.5ms' is not a time"));

  Error negative = json_error(head + "{\"start_time\": \"1s\", \"end_time\": -2, \"word\": \"b\"}" + tail);
  CHECK(negative.column == 34);
  CHECK(negative.message == "result 2, word 1: end_time -2 is negative");

  Error infinite = json_error(head + "{\"start_time\": \"infs\", \"end_time\": \"2s\", \"word\": \"b\"}" + tail);
  CHECK(infinite.message == "result 2, word 1: start_time 'infs' is not a finite number");

  Error type = json_error(head + "{\"start_time\": true, \"end_time\": \"2s\", \"word\": \"b\"}" + tail);
  CHECK(contains(type.message, "result 2, word 1: start_time must be a string, a number or an object, found boolean"));

  Error seconds = json_error(head + "{\"start_time\": {\"seconds\": \"1.5\"}, \"end_time\": \"2s\", \"word\": \"b\"}" + tail);
  CHECK(seconds.column == 28);
  CHECK(seconds.message == "result 2, word 1: start_time seconds '1.5' is not a whole number");

  Error nanos = json_error(head + "{\"start_time\": {\"nanos\": 1000000000}, \"end_time\": \"2s\", \"word\": \"b\"}" + tail);
  CHECK(contains(nanos.message, "nanos must be a whole number from 0 to 999999999, found 1000000000"));

  Error before = json_error(head + "{\"start_time\": \"3s\", \"end_time\": \"2.5s\", \"word\": \"b\"}" + tail);
  CHECK(before.line == 3);
  CHECK(before.column == 34);
  CHECK(before.message == "result 2, word 1: end_time 2.5 s is before start_time 3 s");

  Error backwards = json_error(head + "{\"start_time\": \"0.5s\", \"end_time\": \"2s\", \"word\": \"b\"}" + tail);
  CHECK(backwards.line == 3);
  CHECK(backwards.column == 16);
  CHECK(backwards.message == "times go backwards: result 2, word 1 starts at 0.5 s, before the previous word's 1 s");
  // Starting before the previous word ends is fine.
  CHECK(json_ok(head + "{\"start_time\": \"1.5s\", \"end_time\": \"2s\", \"word\": \"b\"}" + tail).tokens.size() == 2);
}

// --- files ----------------------------------------------------------------------------------------

TEST_CASE("read_transcript: .json in any case is JSON, anything else TSV; file errors name the file") {
  test::TempDir dir;
  const std::string json = "[{\"alternatives\": [{\"words\": [{\"start_time\": \"0s\", \"end_time\": \"1s\", \"word\": \"hi\"}]}]}]";
  const std::string tsv = "0\t1\thi\n";
  write_file(dir.file("a.json"), json);
  write_file(dir.file("b.JSON"), json);
  write_file(dir.file("c.tsv"), tsv);
  write_file(dir.file("d.txt"), tsv);
  write_file(dir.file("e.tsv"), "0 1 hi\n");
  for (const char* name : {"a.json", "b.JSON", "c.tsv", "d.txt"}) {
    CAPTURE(name);
    Expected<Transcript> t = read_transcript(dir.file(name));
    REQUIRE_MESSAGE(t.ok(), (t.ok() ? "" : t.error().to_string()));
    REQUIRE(t->tokens.size() == 1);
    CHECK(t->tokens[0].word == "hi");
    CHECK(t->tokens[0].end == 1.0);
  }
  Expected<Transcript> spaces = read_transcript(dir.file("e.tsv"));
  REQUIRE_FALSE(spaces.ok());
  CHECK(spaces.error().to_string() == dir.file("e.tsv") + ":1:2: error: fields are separated by spaces, not tabs (some "
                                      "tools write this); allow space-separated fields to accept it");
  TranscriptReadOptions options;
  options.allow_space_separated = true;
  CHECK(read_transcript_tsv(dir.file("e.tsv"), options).ok());

  Expected<Transcript> missing = read_transcript(dir.file("missing.tsv"));
  REQUIRE_FALSE(missing.ok());
  CHECK(missing.error().file == dir.file("missing.tsv"));
  CHECK(contains(missing.error().message, "cannot open"));
  Expected<Transcript> missing_json = read_transcript(dir.file("missing.json"));
  REQUIRE_FALSE(missing_json.ok());
  CHECK(contains(missing_json.error().message, "cannot open"));
  Expected<Transcript> directory = read_transcript(dir.path.string());
  REQUIRE_FALSE(directory.ok());
  CHECK(contains(directory.error().message, "is a directory"));

  // A JSON file named .tsv gets a hint.
  write_file(dir.file("f.tsv"), json);
  Expected<Transcript> misnamed = read_transcript(dir.file("f.tsv"));
  REQUIRE_FALSE(misnamed.ok());
  CHECK(contains(misnamed.error().message, "this looks like JSON"));
}
