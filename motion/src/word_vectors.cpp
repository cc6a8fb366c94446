// .vec word-vector reader: the file is read in 1 MiB blocks and split into lines (each at most
// 16 MiB); every vector line is tokenised and its values parsed with std::from_chars, and only the
// rows of vocabulary words are stored. Format, matching rules and rejections: data-spec/word-vectors.md.
#include "bvhtok/motion/word_vectors.hpp"

#include "bvhtok/base/files.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <new>
#include <string_view>
#include <unordered_map>
#include <utility>

namespace bvhtok {
inline namespace motion {

namespace {

bool is_separator(char c) { return c == ' ' || c == '\t'; }
bool is_trailing_blank(char c) { return c == ' ' || c == '\t' || c == '\r'; }

char ascii_lower(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }

void lower_into(std::string_view text, std::string& out) {
  out.assign(text.data(), text.size());
  for (char& c : out) c = ascii_lower(c);
}

std::string quote(std::string_view text) { return quoted_excerpt(text); }

// The read block for a file of `file_bytes` bytes (0 when unknown: a pipe or device): 1 MiB, or
// less for a small regular file (at least 4 KiB), so that reading a small file costs no large
// allocation.
std::size_t block_bytes_for(std::size_t file_bytes) {
  constexpr std::size_t kLargest = std::size_t{1} << 20, kSmallest = std::size_t{1} << 12;
  if (file_bytes == 0 || file_bytes >= kLargest) return kLargest;
  return std::max(kSmallest, file_bytes + 1);
}

// Splits a .vec file into lines ('\n'-terminated; the last needs no line break) without ever holding
// more than one line plus one block. A line is a view into the block when it lies inside one.
class LineReader {
 public:
  enum class Result { line, end, too_long, read_error };

  // Reads `file` in blocks of `block_bytes` (> 0).
  LineReader(std::FILE* file, std::size_t block_bytes)
      : file_(file), block_(new char[block_bytes]), block_bytes_(block_bytes) {}

  Result next(std::string_view& line) {
    carry_.clear();
    for (;;) {
      if (pos_ == end_) {
        if (eof_) {
          if (carry_.empty()) return Result::end;
          line = carry_;
          return Result::line;
        }
        end_ = std::fread(block_.get(), 1, block_bytes_, file_);
        pos_ = 0;
        if (end_ == 0) {
          if (std::ferror(file_)) return Result::read_error;
          eof_ = true;
        }
        continue;
      }
      const char* start = block_.get() + pos_;
      const auto* newline = static_cast<const char*>(std::memchr(start, '\n', end_ - pos_));
      if (newline == nullptr) {
        carry_.append(start, end_ - pos_);
        pos_ = end_;
        if (carry_.size() > kMaxWordVectorLineBytes) return Result::too_long;
        continue;
      }
      const auto length = static_cast<std::size_t>(newline - start);
      pos_ += length + 1;
      if (carry_.empty()) {
        line = std::string_view(start, length);
      } else {
        carry_.append(start, length);
        line = carry_;
      }
      return line.size() > kMaxWordVectorLineBytes ? Result::too_long : Result::line;
    }
  }

 private:
  std::FILE* file_;
  std::unique_ptr<char[]> block_;  // not zeroed: only the bytes fread wrote are read
  std::size_t block_bytes_;
  std::size_t pos_ = 0, end_ = 0;
  bool eof_ = false;
  std::string carry_;
};

// A run of non-separator bytes of a line and its 0-based offset in that line.
struct Token {
  std::string_view text;
  std::size_t offset = 0;
};

// An optionally signed run of ASCII digits: what a header field looks like.
bool looks_like_integer(std::string_view text) {
  if (!text.empty() && (text[0] == '+' || text[0] == '-')) text.remove_prefix(1);
  return !text.empty() && std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
}

enum class ValueParse { ok, not_a_number, not_finite, out_of_range };

// Reads all of `text` as a float (via double, so that values below the float range round to 0 or a
// subnormal instead of failing); an optional leading '+' is accepted.
ValueParse parse_value(std::string_view text, float& value) {
  const char* first = text.data();
  const char* last = first + text.size();
  if (first < last && *first == '+') ++first;
  if (first == last || *first == '+' || (*first == '-' && first != text.data())) return ValueParse::not_a_number;
  double v = 0;
  auto [ptr, ec] = std::from_chars(first, last, v);
  if (ptr != last) return ValueParse::not_a_number;
  if (ec == std::errc::result_out_of_range) return ValueParse::out_of_range;
  if (ec != std::errc()) return ValueParse::not_a_number;
  if (!std::isfinite(v)) return ValueParse::not_finite;
  if (std::fabs(v) > static_cast<double>(std::numeric_limits<float>::max())) return ValueParse::out_of_range;
  value = static_cast<float>(v);
  return ValueParse::ok;
}

// How well a distinct vocabulary word has been matched so far.
enum class Match : std::uint8_t { none, folded, exact };

class Reader {
 public:
  Reader(const std::string& path, const std::vector<std::string>& vocabulary)
      : path_(path), vocabulary_(vocabulary) {}

  Expected<WordVectors> run() {
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path_.c_str(), "rb"), &std::fclose);
    if (!file) return file_error(path_, std::string("cannot open: ") + std::strerror(errno));
    remember_input(path_);
    struct stat info {};
    const bool known = ::fstat(fileno(file.get()), &info) == 0;
    if (known && S_ISDIR(info.st_mode)) return file_error(path_, "is a directory, not a file");
    index_vocabulary();

    const bool regular = known && S_ISREG(info.st_mode) && info.st_size > 0;
    LineReader lines(file.get(), block_bytes_for(regular ? static_cast<std::size_t>(info.st_size) : 0));
    std::string_view line;
    for (;;) {
      const LineReader::Result result = lines.next(line);
      if (result == LineReader::Result::end) break;
      ++line_number_;
      if (result == LineReader::Result::read_error)
        return Error{path_, error_line(), 0, std::string("read failed: ") + std::strerror(errno)};
      if (result == LineReader::Result::too_long)
        return Error{path_, error_line(), 0,
                     "line " + std::to_string(line_number_) + " is longer than 16 MiB (a .vec file has one word per line)"};
      if (Status s = process_line(line); !s) return s.error();
    }
    if (out_.file_words == 0) {
      if (header_line_ > 0)
        return file_error(path_, "no word vectors: the file holds only its header (" + std::to_string(header_count_) +
                                      " words of dimension " + std::to_string(dimension_) + " announced)");
      return file_error(path_, "no word vectors: the file is empty or holds only blank lines");
    }
    finish();
    return std::move(out_);
  }

 private:
  // Distinct vocabulary words (exact spelling) and, for each lower-cased spelling, the distinct words
  // that fold to it.
  void index_vocabulary() {
    vocabulary_unique_.resize(vocabulary_.size());
    std::string folded;
    for (std::size_t k = 0; k < vocabulary_.size(); ++k) {
      auto [it, inserted] = exact_.try_emplace(vocabulary_[k], unique_first_.size());
      if (inserted) {
        unique_first_.push_back(k);
        lower_into(vocabulary_[k], folded);
        folded_[folded].push_back(it->second);
      }
      vocabulary_unique_[k] = it->second;
    }
    match_.assign(unique_first_.size(), Match::none);
  }

  Status process_line(std::string_view line) {
    std::size_t column_offset = 0;  // bytes removed from the front of the line (a BOM), for columns
    if (line_number_ == 1 && line.substr(0, 3) == "\xEF\xBB\xBF") {
      line.remove_prefix(3);
      column_offset = 3;
    }
    if (const void* nul = std::memchr(line.data(), '\0', line.size()))
      return Error{path_, error_line(),
                   static_cast<int>(static_cast<const char*>(nul) - line.data() + column_offset) + 1,
                   "not a text .vec file (it contains a NUL byte); binary word2vec .bin files are not read"};
    while (!line.empty() && is_trailing_blank(line.back())) line.remove_suffix(1);

    tokens_.clear();
    for (std::size_t i = 0; i < line.size();) {
      if (is_separator(line[i])) { ++i; continue; }
      std::size_t j = i;
      while (j < line.size() && !is_separator(line[j])) ++j;
      tokens_.push_back(Token{line.substr(i, j - i), i + column_offset});
      i = j;
    }
    if (tokens_.empty()) return {};  // blank line

    const bool first_content_line = !seen_content_;
    seen_content_ = true;
    if (first_content_line && tokens_.size() == 2 && looks_like_integer(tokens_[0].text) &&
        looks_like_integer(tokens_[1].text))
      return read_header();
    return read_vector(line.size() + column_offset);
  }

  Status read_header() {
    long long count = 0, dimension = 0;
    for (int field = 0; field < 2; ++field) {
      const Token& t = tokens_[static_cast<std::size_t>(field)];
      long long& v = field == 0 ? count : dimension;
      const char* first = t.text.data() + (t.text[0] == '+' ? 1 : 0);
      const char* name = field == 0 ? "header word count " : "header dimension ";
      auto [ptr, ec] = std::from_chars(first, t.text.data() + t.text.size(), v);
      if (ec != std::errc() || ptr != t.text.data() + t.text.size())
        return error_at(t, name + quote(t.text) + " is out of range");
      if (v <= 0)
        return error_at(t, name + std::string(t.text) + " is not positive (the header is \"COUNT DIM\")");
      if (field == 1 && v > kMaxWordVectorDimension)
        return error_at(t, name + std::string(t.text) + " is more than " + std::to_string(kMaxWordVectorDimension));
    }
    header_line_ = line_number_;
    header_count_ = count;
    dimension_ = static_cast<int>(dimension);
    return {};
  }

  Status read_vector(std::size_t line_end_column) {
    const std::size_t values = tokens_.size() - 1;
    const std::string_view word = tokens_[0].text;
    if (dimension_ == 0) {
      if (values == 0)
        return error_at(tokens_[0], "the word " + quote(word) + " has no values (expected \"word v1 v2 ...\")");
      if (values > static_cast<std::size_t>(kMaxWordVectorDimension))
        return Error{path_, error_line(), 0,
                     std::to_string(values) + " values, more than the " + std::to_string(kMaxWordVectorDimension) +
                         " allowed"};
      dimension_ = static_cast<int>(values);
      dimension_line_ = line_number_;
    }
    const auto dim = static_cast<std::size_t>(dimension_);
    if (values != dim) {
      const int column = values > dim ? static_cast<int>(tokens_[dim + 1].offset) + 1
                                      : static_cast<int>(line_end_column) + 1;
      const std::string source =
          header_line_ > 0 ? "the header on line " + std::to_string(header_line_)
                           : "the first vector, on line " + std::to_string(dimension_line_);
      return Error{path_, error_line(), column,
                   std::to_string(values) + " values, expected " + std::to_string(dim) + " (the dimension of " +
                       source + ")"};
    }

    row_.resize(dim);
    for (std::size_t i = 0; i < dim; ++i) {
      const Token& t = tokens_[i + 1];
      const ValueParse p = parse_value(t.text, row_[i]);
      if (p == ValueParse::ok) continue;
      const std::string where = " (value " + std::to_string(i + 1) + " of " + quote(word) + ")";
      if (p == ValueParse::not_finite) return error_at(t, quote(t.text) + " is not a finite number" + where);
      if (p == ValueParse::out_of_range) return error_at(t, quote(t.text) + " is out of range for a float" + where);
      return error_at(t, quote(t.text) + " is not a number" + where);
    }

    if (out_.file_words == 0) {
      try {
        out_.values.assign(vocabulary_.size() * dim, 0.0f);
      } catch (const std::bad_alloc&) {
        return Error{path_, error_line(), 0,
                     "not enough memory for " + std::to_string(vocabulary_.size()) + " x " + std::to_string(dim) +
                         " values"};
      }
    }
    ++out_.file_words;

    word_.assign(word.data(), word.size());
    if (auto it = exact_.find(word_); it != exact_.end() && match_[it->second] != Match::exact) {
      store(it->second);
      match_[it->second] = Match::exact;
    }
    lower_into(word, word_);
    if (auto it = folded_.find(word_); it != folded_.end()) {
      for (std::size_t u : it->second) {
        if (match_[u] != Match::none) continue;
        store(u);
        match_[u] = Match::folded;
      }
    }
    return {};
  }

  void store(std::size_t unique) {
    std::copy(row_.begin(), row_.end(),
              out_.values.begin() + static_cast<std::ptrdiff_t>(unique_first_[unique] * row_.size()));
  }

  // Copies each distinct word's row to its repeats in the vocabulary and fills found / found_count.
  void finish() {
    const auto dim = static_cast<std::size_t>(dimension_);
    out_.dimension = dimension_;
    out_.found.assign(vocabulary_.size(), 0);
    for (std::size_t k = 0; k < vocabulary_.size(); ++k) {
      const std::size_t u = vocabulary_unique_[k];
      if (match_[u] == Match::none) continue;
      out_.found[k] = 1;
      ++out_.found_count;
      const std::size_t first = unique_first_[u];
      if (first != k)
        std::copy_n(out_.values.begin() + static_cast<std::ptrdiff_t>(first * dim), dim,
                    out_.values.begin() + static_cast<std::ptrdiff_t>(k * dim));
    }
  }

  // The current line for an Error (which holds an int).
  int error_line() const { return static_cast<int>(std::min<long long>(line_number_, std::numeric_limits<int>::max())); }

  Error error_at(const Token& token, std::string message) const {
    return Error{path_, error_line(), static_cast<int>(token.offset) + 1, std::move(message)};
  }

  const std::string& path_;
  const std::vector<std::string>& vocabulary_;

  std::unordered_map<std::string, std::size_t> exact_;                 // word -> distinct word
  std::unordered_map<std::string, std::vector<std::size_t>> folded_;   // lower-cased -> distinct words
  std::vector<std::size_t> unique_first_;        // distinct word -> its first vocabulary index
  std::vector<std::size_t> vocabulary_unique_; // vocabulary index -> distinct word
  std::vector<Match> match_;                     // distinct word -> best match so far

  long long line_number_ = 0;  // long long: a hostile file may have more than INT_MAX lines
  bool seen_content_ = false;
  long long header_line_ = 0;
  long long header_count_ = 0;
  int dimension_ = 0;
  long long dimension_line_ = 0;
  std::vector<Token> tokens_;
  std::vector<float> row_;
  std::string word_;
  WordVectors out_;
};

}  // namespace

Expected<WordVectors> read_word_vectors(const std::string& path, const std::vector<std::string>& vocabulary) {
  return Reader(path, vocabulary).run();
}

}  // namespace motion
}  // namespace bvhtok
