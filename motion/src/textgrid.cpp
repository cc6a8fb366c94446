// Praat TextGrid reader. Both text formats are one sequence of values (numbers, "strings" and
// <flags>); the long format only adds labels. As Praat's own reader does, looking for the next value
// skips every whitespace-separated word that does not start one ("xmin", "=", "item", "[1]:",
// "intervals:"), and '!' starts a comment to the end of the line. Format: data-spec/textgrid.md.
#include "bvhtok/motion/textgrid.hpp"

#include <charconv>
#include <cmath>
#include <cstring>

#include "bvhtok/base/files.hpp"
#include "bvhtok/base/utf8.hpp"

namespace bvhtok {
inline namespace motion {

namespace {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }
bool starts_number(char c) { return (c >= '0' && c <= '9') || c == '-' || c == '+'; }

std::string quote(std::string_view text) { return quoted_excerpt(text); }
std::string seconds_text(double value) { return shortest_decimal(value) + " s"; }

// The values of a TextGrid's text, in order, with the line and column of each.
class ValueReader {
 public:
  ValueReader(std::string_view text, const std::string& file) : text_(text), file_(file) {}

  // The next value, which must be a finite number; `what` names it in errors ("the tier's xmin").
  Status number(const std::string& what, double& out) {
    if (Status s = expect(Kind::number, what); !s) return s;
    std::string_view word = take_word();
    if (word.size() > 1 && word[0] == '+') word.remove_prefix(1);
    double v = 0;
    const auto [ptr, ec] = std::from_chars(word.data(), word.data() + word.size(), v);
    if (ec != std::errc() || ptr != word.data() + word.size() || !std::isfinite(v))
      return error_at_value(what + " must be a finite number, not " + quote(word));
    out = v + 0.0;  // -0 -> +0
    return {};
  }

  // The next value, a whole number in 0 .. `most` (a count of what follows).
  Status count(const std::string& what, std::size_t most, std::size_t& out) {
    if (Status s = expect(Kind::number, what); !s) return s;
    const std::string_view word = take_word();
    unsigned long long v = 0;
    const auto [ptr, ec] = std::from_chars(word.data(), word.data() + word.size(), v);
    if (ec != std::errc() || ptr != word.data() + word.size())
      return error_at_value(what + " must be a whole number of at least 0, not " + quote(word));
    if (v > most)
      return error_at_value(what + " is " + std::to_string(v) + ", more than the rest of the file can hold (" +
                        std::to_string(most) + ")");
    out = static_cast<std::size_t>(v);
    return {};
  }

  // The next value, a "string" (a doubled quote inside is one quote), made UTF-8.
  Status string(const std::string& what, std::string& out) {
    if (Status s = expect(Kind::string, what); !s) return s;
    const int open_line = value_line_, open_column = value_column_;
    std::string text;
    std::size_t at = pos_ + 1;
    for (;;) {
      const void* q = std::memchr(text_.data() + at, '"', text_.size() - at);
      if (q == nullptr)
        return Error{file_, open_line, open_column, "the string that starts here is not closed (a missing '\"')"};
      const std::size_t close = static_cast<std::size_t>(static_cast<const char*>(q) - text_.data());
      text.append(text_.substr(at, close - at));
      if (close + 1 < text_.size() && text_[close + 1] == '"') {  // a doubled quote
        text += '"';
        at = close + 2;
        continue;
      }
      advance_to(close + 1);
      if (pos_ < text_.size() && !is_space(text_[pos_]))
        return error_at_position("unexpected " + quote(text_.substr(pos_, 1)) + " right after the closing quote of " + what +
                                 " (a quote inside a string is written twice)");
      out = utf8_from_mixed(text);
      return {};
    }
  }

  // The next value, the flag <exists> (true) or <absent> (false).
  Status flag(const std::string& what, bool& exists) {
    if (Status s = expect(Kind::flag, what); !s) return s;
    const std::string_view word = take_word();
    if (word != "<exists>" && word != "<absent>")
      return error_at_value(what + " must be <exists> or <absent>, not " + quote(word));
    exists = word == "<exists>";
    return {};
  }

  int line() const { return value_line_; }
  int column() const { return value_column_; }
  /// An error at the value read last.
  Error error_at_value(const std::string& message) const { return Error{file_, value_line_, value_column_, message}; }
  std::size_t remaining() const { return text_.size() - pos_; }

 private:
  enum class Kind { end, number, string, flag };

  static const char* kind_name(Kind k) {
    switch (k) {
      case Kind::number: return "a number";
      case Kind::string: return "a string";
      case Kind::flag: return "a <flag>";
      case Kind::end: break;
    }
    return "the end of the file";
  }

  // Moves to the next value, skipping blanks, labels and comments, and checks that it is a `want`.
  Status expect(Kind want, const std::string& what) {
    const Kind found = skip_to_value();
    if (found == want) return {};
    if (found == Kind::end) return error_at_position("the file ends where " + what + " should be (truncated?)");
    return error_at_value("found " + std::string(kind_name(found)) + " where " + what + " (" + kind_name(want) + ") should be");
  }

  Kind skip_to_value() {
    for (;;) {
      std::size_t at = pos_;
      while (at < text_.size() && is_space(text_[at])) ++at;
      advance_to(at);
      if (pos_ == text_.size()) return Kind::end;
      const char c = text_[pos_];
      value_line_ = line_;
      value_column_ = static_cast<int>(pos_ - line_start_) + 1;
      if (starts_number(c)) return Kind::number;
      if (c == '"') return Kind::string;
      if (c == '<') return Kind::flag;
      if (c == '!') {  // a comment to the end of the line
        const void* nl = std::memchr(text_.data() + pos_, '\n', text_.size() - pos_);
        advance_to(nl ? static_cast<std::size_t>(static_cast<const char*>(nl) - text_.data()) : text_.size());
        continue;
      }
      take_word();  // a label
    }
  }

  std::string_view take_word() {
    std::size_t at = pos_;
    while (at < text_.size() && !is_space(text_[at])) ++at;
    const std::string_view word = text_.substr(pos_, at - pos_);
    advance_to(at);
    return word;
  }

  // Moves to `at` (>= pos_), counting the lines passed.
  void advance_to(std::size_t at) {
    for (std::size_t i = pos_; i < at; ++i)
      if (text_[i] == '\n') {
        ++line_;
        line_start_ = i + 1;
      }
    pos_ = at;
  }

  Error error_at_position(const std::string& message) const {
    return Error{file_, line_, static_cast<int>(pos_ - line_start_) + 1, message};
  }

  std::string_view text_;
  const std::string& file_;
  std::size_t pos_ = 0, line_start_ = 0;
  int line_ = 1, value_line_ = 1, value_column_ = 1;
};

// The text of `bytes` as UTF-8: a UTF-16 byte-order mark decodes the rest, a UTF-8 one is dropped.
// Other bytes are kept as they are (strings are made UTF-8 where they are read).
Expected<std::string> decode_text(std::string_view bytes, const std::string& file) {
  const auto starts = [&](const char* prefix) { return bytes.substr(0, std::strlen(prefix)) == prefix; };
  if (starts("\xFE\xFF")) return utf8_from_utf16(bytes.substr(2), true);
  if (starts("\xFF\xFE")) return utf8_from_utf16(bytes.substr(2), false);
  if (starts("\xEF\xBB\xBF")) bytes.remove_prefix(3);
  if (starts("ooBinaryFile"))
    return file_error(file, "a binary TextGrid: bvhtok reads Praat's text formats (in Praat: Save as text file)");
  if (const void* nul = std::memchr(bytes.data(), '\0', bytes.size()))
    return error_at_offset(bytes, static_cast<std::size_t>(static_cast<const char*>(nul) - bytes.data()), file,
                           "not a text file (it contains a NUL byte; UTF-16 needs a byte-order mark)");
  return std::string(bytes);
}

Status read_header(ValueReader& in) {
  std::string type, object;
  if (Status s = in.string("the file type (\"ooTextFile\")", type); !s) return s;
  if (type != "ooTextFile" && type != "ooTextFile short")
    return in.error_at_value("the file type is " + quote(type) + ", not \"ooTextFile\": not a Praat text file");
  if (Status s = in.string("the object class (\"TextGrid\")", object); !s) return s;
  if (object != "TextGrid")
    return in.error_at_value("the object class is " + quote(object) + ", not \"TextGrid\"");
  return {};
}

// Reads a time range (xmin, xmax) of `what`, xmin <= xmax.
Status read_range(ValueReader& in, const std::string& what, double& start, double& end) {
  if (Status s = in.number(what + "'s xmin", start); !s) return s;
  if (Status s = in.number(what + "'s xmax", end); !s) return s;
  if (end < start)
    return in.error_at_value(what + " ends (" + seconds_text(end) + ") before it starts (" + seconds_text(start) + ")");
  return {};
}

Status read_tier(ValueReader& in, std::size_t number, TextGridTier& tier) {
  const std::string name_of_tier = "tier " + std::to_string(number);
  std::string kind;
  if (Status s = in.string("the class of " + name_of_tier, kind); !s) return s;
  tier.line = in.line();
  tier.column = in.column();
  if (kind != "IntervalTier" && kind != "TextTier")
    return in.error_at_value(name_of_tier + " is a " + quote(kind) + ", not an IntervalTier or a TextTier");
  tier.is_interval_tier = kind == "IntervalTier";
  if (Status s = in.string("the name of " + name_of_tier, tier.name); !s) return s;
  const std::string label = name_of_tier + " (" + quote(tier.name) + ")";
  if (Status s = read_range(in, label, tier.start, tier.end); !s) return s;
  const char* item_kind = tier.is_interval_tier ? "interval" : "point";
  std::size_t n = 0;
  // The shortest item is 4 bytes ("1 \"\"" and a blank), so a count the file cannot hold is refused
  // here instead of looping to the end.
  if (Status s = in.count("the number of " + std::string(item_kind) + "s of " + label, in.remaining() / 4 + 1, n); !s) return s;
  for (std::size_t i = 1; i <= n; ++i) {
    TextGridItem item;
    const std::string where = std::string(item_kind) + " " + std::to_string(i) + " of " + label;
    if (tier.is_interval_tier) {
      if (Status s = read_range(in, where, item.start, item.end); !s) return s;
    } else {
      if (Status s = in.number("the time of " + where, item.start); !s) return s;
      item.end = item.start;
    }
    if (Status s = in.string("the text of " + where, item.text); !s) return s;
    item.line = in.line();
    item.column = in.column();
    tier.items.push_back(std::move(item));
  }
  return {};
}

bool is_blank_text(const std::string& text) {
  for (char c : text)
    if (!is_space(c) && c != '\f' && c != '\v') return false;
  return true;
}

// "'words' (intervals), 'phones' (intervals), 'events' (points)".
std::string tier_list(const TextGrid& grid) {
  std::string out;
  for (const TextGridTier& t : grid.tiers)
    out += (out.empty() ? "" : ", ") + quote(t.name) + (t.is_interval_tier ? " (intervals)" : " (points)");
  return out.empty() ? "none" : out;
}

bool names_words(const std::string& name) {
  const std::string n = ascii_lower(name);
  return n == "words" || (n.size() > 8 && n.compare(n.size() - 8, 8, " - words") == 0);
}

Expected<const TextGridTier*> choose_tier(const TextGrid& grid, const std::string& file, const TranscriptReadOptions& options) {
  const std::string tiers = "; its tiers: " + tier_list(grid);
  const TextGridTier* chosen = nullptr;
  if (!options.textgrid_tier.empty()) {
    for (const TextGridTier& t : grid.tiers)
      if (t.name == options.textgrid_tier) {
        chosen = &t;
        break;
      }
    if (!chosen) return file_error(file, "has no tier named " + quote(options.textgrid_tier) + tiers);
  } else {
    std::vector<const TextGridTier*> words, intervals;
    for (const TextGridTier& t : grid.tiers) {
      if (names_words(t.name)) words.push_back(&t);
      if (t.is_interval_tier) intervals.push_back(&t);
    }
    if (words.size() == 1) chosen = words.front();
    else if (words.empty() && intervals.size() == 1) chosen = intervals.front();
    else if (words.size() > 1)
      return file_error(file, "has several tiers of words" + tiers + ": " + options.textgrid_tier_remedy);
    else
      return file_error(file, "has no tier named 'words' and " + std::to_string(intervals.size()) + " interval tiers" + tiers +
                                  ": " + options.textgrid_tier_remedy);
  }
  if (!chosen->is_interval_tier)
    return Error{file, chosen->line, chosen->column, "tier " + quote(chosen->name) + " is a TextTier (points), not intervals of words"};
  return chosen;
}

}  // namespace

Expected<TextGrid> parse_textgrid(std::string_view bytes, const std::string& file_name) {
  Expected<std::string> text = decode_text(bytes, file_name);
  if (!text) return text.error();
  ValueReader in(*text, file_name);
  if (Status s = read_header(in); !s) return s.error();
  TextGrid grid;
  if (Status s = read_range(in, "the TextGrid", grid.start, grid.end); !s) return s.error();
  bool has_tiers = false;
  if (Status s = in.flag("the tiers flag (tiers? <exists>)", has_tiers); !s) return s.error();
  if (!has_tiers) return grid;
  std::size_t n = 0;
  // A tier is at least 5 values of 2 bytes each.
  if (Status s = in.count("the number of tiers", in.remaining() / 10 + 1, n); !s) return s.error();
  for (std::size_t i = 1; i <= n; ++i) {
    TextGridTier tier;
    if (Status s = read_tier(in, i, tier); !s) return s.error();
    grid.tiers.push_back(std::move(tier));
  }
  return grid;
}

Expected<Transcript> transcript_from_textgrid(const TextGrid& grid, const std::string& file_name,
                                              const TranscriptReadOptions& options) {
  Expected<const TextGridTier*> tier = choose_tier(grid, file_name, options);
  if (!tier) return tier.error();
  Transcript out;
  double last_start = 0;
  for (const TextGridItem& item : (*tier)->items) {
    if (is_blank_text(item.text)) continue;  // silence
    if (item.start < 0)
      return Error{file_name, item.line, item.column, "the interval " + quote(item.text) + " starts at " + seconds_text(item.start) + ", before 0 s"};
    if (item.start < last_start)
      return Error{file_name, item.line, item.column, "the interval " + quote(item.text) + " starts at " + seconds_text(item.start) +
                                                ", before the word before it (" + seconds_text(last_start) + "): intervals must be in time order"};
    append_timed_text(out.tokens, item.text, item.start, item.end);
    // The start of the last token: an interval of several words spreads them to its end, and the
    // next interval (when intervals overlap) must not start before the last of them.
    if (!out.tokens.empty()) last_start = out.tokens.back().start;
  }
  return out;
}

Expected<Transcript> parse_transcript_textgrid(std::string_view bytes, const std::string& file_name,
                                               const TranscriptReadOptions& options) {
  Expected<TextGrid> grid = parse_textgrid(bytes, file_name);
  if (!grid) return grid.error();
  return transcript_from_textgrid(*grid, file_name, options);
}

Expected<Transcript> read_transcript_textgrid(const std::string& path, const TranscriptReadOptions& options) {
  std::string bytes;
  if (Status s = read_file(path, bytes); !s) return s.error();
  return parse_transcript_textgrid(bytes, path, options);
}

}  // namespace motion
}  // namespace bvhtok
