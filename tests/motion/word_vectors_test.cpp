// .vec word-vector reader (data-spec/word-vectors.md) on small temporary files: header and headerless
// files, the matching rules (exact before case-folded, first occurrence), and every rejection with its line.
#include <doctest/doctest.h>

#include <unistd.h>

#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "bvhtok/motion/word_vectors.hpp"
#include "test_support.hpp"

using namespace bvhtok;

namespace {

void write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

bool contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

WordVectors vectors_ok(const std::string& text, const std::vector<std::string>& vocabulary) {
  test::TempDir dir;
  const std::string path = dir.file("words.vec");
  write_file(path, text);
  Expected<WordVectors> v = read_word_vectors(path, vocabulary);
  REQUIRE_MESSAGE(v.ok(), (v.ok() ? "" : v.error().to_string()));
  REQUIRE(v->values.size() == vocabulary.size() * static_cast<std::size_t>(v->dimension));
  REQUIRE(v->found.size() == vocabulary.size());
  return std::move(v).value();
}

// The error for `text`, which must name the file and line `line`.
Error vectors_error(const std::string& text, int line, const std::vector<std::string>& vocabulary = {"a"}) {
  test::TempDir dir;
  const std::string path = dir.file("bad.vec");
  write_file(path, text);
  Expected<WordVectors> v = read_word_vectors(path, vocabulary);
  REQUIRE_MESSAGE(!v.ok(), "expected an error for: " << text.substr(0, 200));
  CHECK(v.error().file == path);
  CHECK_MESSAGE(v.error().line == line, v.error().to_string());
  if (line > 0) CHECK(contains(v.error().to_string(), path + ":" + std::to_string(line) + ":"));
  return v.error();
}

std::vector<float> row(const WordVectors& v, std::size_t k) {
  const auto dim = static_cast<std::size_t>(v.dimension);
  return std::vector<float>(v.values.begin() + static_cast<std::ptrdiff_t>(k * dim),
                            v.values.begin() + static_cast<std::ptrdiff_t>((k + 1) * dim));
}

}  // namespace

TEST_CASE("word vectors: a file with a COUNT DIM header") {
  const WordVectors v = vectors_ok("4 3\n"
                                   "the 0.1 0.2 0.3\n"
                                   "yeah -1 2.5e-1 3\n"
                                   ", 0 0 0\n"
                                   "like 1e2 -0.5 .25\n",
                                   {"like", "missing", "the"});
  CHECK(v.dimension == 3);
  CHECK(v.file_words == 4);
  CHECK(v.found_count == 2);
  CHECK(v.found == std::vector<std::uint8_t>{1, 0, 1});
  CHECK(row(v, 0) == std::vector<float>{100.0f, -0.5f, 0.25f});
  CHECK(row(v, 1) == std::vector<float>{0, 0, 0});
  CHECK(row(v, 2) == std::vector<float>{0.1f, 0.2f, 0.3f});
}

TEST_CASE("word vectors: a headerless file takes its dimension from the first vector line") {
  const WordVectors v = vectors_ok("yeah 1 2\nlike 3 4\n", {"like", "yeah"});
  CHECK(v.dimension == 2);
  CHECK(v.file_words == 2);
  CHECK(v.found_count == 2);
  CHECK(row(v, 0) == std::vector<float>{3, 4});
  CHECK(row(v, 1) == std::vector<float>{1, 2});

  // A first line with two fields that are not both integers is a vector, not a header.
  const WordVectors w = vectors_ok("5 0.5\n6 7.25\n", {"5", "6"});
  CHECK(w.dimension == 1);
  CHECK(w.file_words == 2);
  CHECK(row(w, 0) == std::vector<float>{0.5f});
  CHECK(row(w, 1) == std::vector<float>{7.25f});
}

TEST_CASE("word vectors: exact match beats a case-folded one, wherever it is in the file") {
  const WordVectors v = vectors_ok("Hello 1\n"
                                   "HELLO 2\n"
                                   "hello 3\n"
                                   "WORLD 4\n",
                                   {"hello", "HeLLo", "HELLO", "world", "World"});
  CHECK(v.found_count == 5);
  CHECK(row(v, 0) == std::vector<float>{3});  // exact, though "Hello" comes first
  CHECK(row(v, 1) == std::vector<float>{1});  // folded: the first of Hello / HELLO / hello
  CHECK(row(v, 2) == std::vector<float>{2});  // exact
  CHECK(row(v, 3) == std::vector<float>{4});  // folded
  CHECK(row(v, 4) == std::vector<float>{4});  // folded

  // Only ASCII letters fold.
  const WordVectors u = vectors_ok("caf\xC3\xA9 1\n", {"CAF\xC3\xA9", "CAF\xC3\x89"});
  CHECK(u.found == std::vector<std::uint8_t>{1, 0});
}

TEST_CASE("word vectors: the first occurrence wins among equal matches") {
  const WordVectors v = vectors_ok("the 1 1\n"
                                   "The 2 2\n"
                                   "the 3 3\n"
                                   "THE 4 4\n",
                                   {"the", "tHe"});
  CHECK(row(v, 0) == std::vector<float>{1, 1});
  CHECK(row(v, 1) == std::vector<float>{1, 1});  // folded: "the" on line 1 is the first that folds to it
  CHECK(v.file_words == 4);

  const WordVectors w = vectors_ok("The 2 2\nTHE 4 4\n", {"the"});
  CHECK(row(w, 0) == std::vector<float>{2, 2});
}

TEST_CASE("word vectors: words outside the vocabulary are ignored; repeated vocabulary words share a row") {
  const WordVectors v = vectors_ok("2 2\nalpha 1 2\nbeta 3 4\ngamma 5 6\n", {"beta", "delta", "beta", "BETA"});
  CHECK(v.file_words == 3);  // more vectors than the header's COUNT is fine
  CHECK(v.found == std::vector<std::uint8_t>{1, 0, 1, 1});
  CHECK(v.found_count == 3);
  CHECK(row(v, 0) == std::vector<float>{3, 4});
  CHECK(row(v, 1) == std::vector<float>{0, 0});
  CHECK(row(v, 2) == std::vector<float>{3, 4});
  CHECK(row(v, 3) == std::vector<float>{3, 4});

  const WordVectors none = vectors_ok("100 2\nalpha 1 2\n", {});  // fewer than COUNT is fine too
  CHECK(none.dimension == 2);
  CHECK(none.file_words == 1);
  CHECK(none.found_count == 0);
  CHECK(none.values.empty());
}

TEST_CASE("word vectors: CRLF, tabs, trailing spaces, blank lines and a byte-order mark") {
  const WordVectors v = vectors_ok("\xEF\xBB\xBF" "3 2\r\n"
                                   "\r\n"
                                   "one 1 2 \r\n"
                                   "two\t3\t4\t\r\n"
                                   "   \t \r\n"
                                   "three  5   6",  // no final line break
                                   {"one", "two", "three"});
  CHECK(v.dimension == 2);
  CHECK(v.file_words == 3);
  CHECK(v.found_count == 3);
  CHECK(row(v, 0) == std::vector<float>{1, 2});
  CHECK(row(v, 1) == std::vector<float>{3, 4});
  CHECK(row(v, 2) == std::vector<float>{5, 6});
}

TEST_CASE("word vectors: the line numbers of errors count blank lines and the header") {
  // "line 7: 299 values, expected 300"
  std::string text = "6 300\n";
  for (int i = 0; i < 5; ++i) {
    text += "w" + std::to_string(i);
    for (int j = 0; j < 300; ++j) text += " 0.5";
    text += "\n";
  }
  text += "short";
  for (int j = 0; j < 299; ++j) text += " 0.5";
  text += "\n";
  Error e = vectors_error(text, 7);
  CHECK(contains(e.message, "299 values, expected 300"));
  CHECK(contains(e.message, "header on line 1"));

  e = vectors_error("a 1 2 3\n\nb 1 2 3 4\n", 3);
  CHECK(contains(e.message, "4 values, expected 3"));
  CHECK(contains(e.message, "first vector, on line 1"));
  CHECK(e.column == 9);  // the first extra value
  e = vectors_error("2 3\r\na 1 2 3\r\nb\r\n", 3);
  CHECK(contains(e.message, "0 values, expected 3"));
  e = vectors_error("lonely\n", 1);
  CHECK(contains(e.message, "'lonely' has no values"));
}

TEST_CASE("word vectors: a value that is not a finite float is named") {
  Error e = vectors_error("2 3\na 1 2 3\nb 1 x2 3\n", 3);
  CHECK(contains(e.message, "'x2' is not a number"));
  CHECK(contains(e.message, "value 2 of 'b'"));
  CHECK(e.column == 5);
  CHECK(contains(vectors_error("a 1 1.5.5\n", 1).message, "'1.5.5' is not a number"));
  CHECK(contains(vectors_error("a 1 1,5\n", 1).message, "'1,5' is not a number"));
  CHECK(contains(vectors_error("a 1 0x10\n", 1).message, "'0x10' is not a number"));
  CHECK(contains(vectors_error("a 1 ++1\n", 1).message, "'++1' is not a number"));
  CHECK(contains(vectors_error("a 1 +-1\n", 1).message, "'+-1' is not a number"));
  CHECK(contains(vectors_error("a 1 2\nb inf 2\n", 2).message, "'inf' is not a finite number"));
  CHECK(contains(vectors_error("a 1 2\nb 1 nan\n", 2).message, "'nan' is not a finite number"));
  CHECK(contains(vectors_error("a 1 -NaN\n", 1).message, "'-NaN' is not a finite number"));
  CHECK(contains(vectors_error("a 1 1e39\n", 1).message, "'1e39' is out of range for a float"));
  CHECK(contains(vectors_error("a 1 -1e999\n", 1).message, "'-1e999' is out of range for a float"));
  // A mid-line CR is not a separator.
  CHECK(contains(vectors_error("a 1\r2\n", 1).message, "is not a number"));

  // '+' and tiny values are accepted (tiny ones round to a subnormal or 0).
  const WordVectors v = vectors_ok("a +1 1e-40 -3.4e38\n", {"a"});
  CHECK(row(v, 0)[0] == 1.0f);
  CHECK(row(v, 0)[1] >= 0.0f);
  CHECK(row(v, 0)[1] < 1e-37f);
  CHECK(row(v, 0)[2] == -3.4e38f);
}

TEST_CASE("word vectors: header counts and dimensions must be positive, dimensions at most 100000") {
  CHECK(contains(vectors_error("0 3\na 1 2 3\n", 1).message, "header word count 0 is not positive"));
  CHECK(contains(vectors_error("-5 3\na 1 2 3\n", 1).message, "header word count -5 is not positive"));
  CHECK(contains(vectors_error("5 0\na 1 2 3\n", 1).message, "header dimension 0 is not positive"));
  CHECK(contains(vectors_error("\n\n5 -3\n", 3).message, "header dimension -3 is not positive"));
  CHECK(contains(vectors_error("5 100001\n", 1).message, "header dimension 100001 is more than 100000"));
  CHECK(contains(vectors_error("99999999999999999999 3\n", 1).message, "out of range"));
  Error e = vectors_error("5 3\n", 0);
  CHECK(contains(e.message, "no word vectors"));
  CHECK(contains(e.message, "only its header"));

  // The biggest dimension is accepted, and only the first content line can be a header.
  std::string big = "1 100000\nw";
  for (int j = 0; j < 100000; ++j) big += " 1";
  const WordVectors v = vectors_ok(big + "\n", {"w"});
  CHECK(v.dimension == 100000);
  CHECK(vectors_error("a 1 2\n3 4\n", 2).message.find("1 values, expected 2") != std::string::npos);

  // Without a header, a first line of more than 100000 values is refused.
  std::string huge = "w";
  for (int j = 0; j < 100001; ++j) huge += " 1";
  CHECK(contains(vectors_error(huge, 1).message, "100001 values, more than the 100000 allowed"));
}

TEST_CASE("word vectors: files without vectors, missing files, directories") {
  CHECK(contains(vectors_error("", 0).message, "no word vectors"));
  CHECK(contains(vectors_error("\n \r\n\t\n", 0).message, "no word vectors"));

  test::TempDir dir;
  Expected<WordVectors> missing = read_word_vectors(dir.file("nope.vec"), {"a"});
  REQUIRE(!missing.ok());
  CHECK(missing.error().file == dir.file("nope.vec"));
  CHECK(contains(missing.error().message, "cannot open"));
  Expected<WordVectors> directory = read_word_vectors(dir.path.string(), {"a"});
  REQUIRE(!directory.ok());
  CHECK(contains(directory.error().message, "is a directory"));
}

TEST_CASE("word vectors: hostile input: over-long lines, binary files, random bytes") {
  const std::string long_word(kMaxWordVectorLineBytes + 1, 'x');
  Error e = vectors_error("1 2\na 1 2\n" + long_word + " 1 2\n", 3);
  CHECK(contains(e.message, "line 3 is longer than 16 MiB"));
  e = vectors_error(long_word, 1);  // no line break at all
  CHECK(contains(e.message, "line 1 is longer than 16 MiB"));
  // Exactly 16 MiB is still a line.
  std::string at_limit = "w 1";
  at_limit += std::string(kMaxWordVectorLineBytes - at_limit.size(), ' ');
  CHECK(vectors_ok(at_limit + "\n", {"w"}).found_count == 1);

  // A binary word2vec file: text header, then raw floats after each word.
  std::string binary = "2 3\nthe ";
  const float raw[3] = {0.0f, 1.0f, 2.0f};
  binary.append(reinterpret_cast<const char*>(raw), sizeof raw);
  e = vectors_error(binary + "\n", 2);
  CHECK(contains(e.message, "NUL byte"));

  std::mt19937 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    std::string junk(static_cast<std::size_t>(rng() % 4000), '\0');
    for (char& c : junk) c = static_cast<char>(rng() % 256);
    if (trial % 2 == 0)  // mostly printable, to get past the first checks
      for (char& c : junk) c = "0123456789 .-+e\nabAB\t\r"[static_cast<unsigned char>(c) % 22];
    test::TempDir junk_dir;
    write_file(junk_dir.file("junk.vec"), junk);
    Expected<WordVectors> v = read_word_vectors(junk_dir.file("junk.vec"), {"a", "A", "b"});
    if (v.ok()) {
      CHECK(v->dimension > 0);
      CHECK(v->values.size() == 3 * static_cast<std::size_t>(v->dimension));
    } else {
      CHECK(!v.error().message.empty());
    }
  }
}

TEST_CASE("word vectors: lines across read-block boundaries, in small, medium and large files and a pipe") {
  // Lines "wI I -I" until the text passes `bytes`; the vocabulary takes every line that holds one of
  // the block boundaries the reader may use (4 KiB, the file size + 1, 1 MiB and its multiples).
  for (std::size_t bytes : {std::size_t{300}, std::size_t{4095}, std::size_t{4097}, std::size_t{70000},
                            std::size_t{3} << 20}) {
    std::string text;
    std::vector<std::string> vocabulary;
    std::vector<int> expected;
    const std::vector<std::size_t> boundaries = {4096, bytes + 1, std::size_t{1} << 20, std::size_t{2} << 20};
    for (int i = 0; text.size() < bytes; ++i) {
      const std::size_t begin = text.size();
      text += "w" + std::to_string(i) + " " + std::to_string(i) + " " + std::to_string(-i) + "\n";
      for (std::size_t b : boundaries)
        if (begin < b && text.size() >= b) {
          vocabulary.push_back("w" + std::to_string(i));
          expected.push_back(i);
          break;
        }
    }
    vocabulary.push_back("w0");
    expected.push_back(0);
    const WordVectors v = vectors_ok(text, vocabulary);
    CHECK(v.dimension == 2);
    CHECK(v.found_count == vocabulary.size());
    for (std::size_t k = 0; k < vocabulary.size(); ++k) {
      const std::vector<float> want = {static_cast<float>(expected[k]), static_cast<float>(-expected[k])};
      CHECK_MESSAGE(row(v, k) == want, "file of " << bytes << " bytes, word " << vocabulary[k]);
    }
  }
  // A pipe has no size: it is read in full blocks.
  int fds[2];
  REQUIRE(::pipe(fds) == 0);
  const std::string text = "a 1 2\nb 3 4\n";
  REQUIRE(::write(fds[1], text.data(), text.size()) == static_cast<ssize_t>(text.size()));
  ::close(fds[1]);
  Expected<WordVectors> v = read_word_vectors("/proc/self/fd/" + std::to_string(fds[0]), {"b"});
  ::close(fds[0]);
  REQUIRE_MESSAGE(v.ok(), (v.ok() ? "" : v.error().to_string()));
  CHECK(row(*v, 0) == std::vector<float>{3, 4});
}
