// Transcript readers: GENEA TSV, parsed line by line with std::from_chars, and speech-to-text JSON,
// parsed by nlohmann::json. Line and column of a diagnostic are computed only when one is reported.
// The formats, the word rule and every rejection are specified in data-spec/transcript.md.
#include "bvhtok/base/files.hpp"
#include "bvhtok/motion/transcript.hpp"

#include "bvhtok/motion/textgrid.hpp"
#include "bvhtok/base/utf8.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <optional>
#include <unordered_map>
#include <utility>

#include <nlohmann/json.hpp>

#include "bvhtok/skeleton/bvh_reader.hpp"  // read_file

namespace bvhtok {
inline namespace motion {

namespace {

// --- shared helpers -------------------------------------------------------------------------------

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }

// A letter or digit for the word rule: ASCII alphanumerics, and every byte >= 0x80 (so the bytes of
// UTF-8 encoded letters survive; see data-spec/transcript.md).
bool is_word_byte(char c) {
  const auto u = static_cast<unsigned char>(c);
  return u >= 0x80 || (u >= '0' && u <= '9') || (u >= 'a' && u <= 'z') || (u >= 'A' && u <= 'Z');
}

std::string quote(std::string_view text) { return quoted_excerpt(text); }

std::string format_seconds(double value) { return shortest_decimal(value); }

std::optional<Error> check_text(std::string_view text, const std::string& file) {
  if (const void* nul = std::memchr(text.data(), '\0', text.size()))
    return error_at_offset(text, static_cast<std::size_t>(static_cast<const char*>(nul) - text.data()), file,
                           "not a text file (it contains a NUL byte); a transcript is plain text");
  return std::nullopt;
}

// How a time text reads as seconds.
enum class TimeParse { ok, not_a_number, not_finite, out_of_range, negative };

// Reads all of `text` as a number of seconds (optional leading '+'). -0 reads as 0.
TimeParse parse_seconds(std::string_view text, double& value) {
  const char* first = text.data();
  const char* last = first + text.size();
  if (first < last && *first == '+') ++first;
  if (first == last || *first == '+') return TimeParse::not_a_number;
  double v = 0;
  auto [ptr, ec] = std::from_chars(first, last, v);
  if (ec == std::errc::result_out_of_range && ptr == last) return TimeParse::out_of_range;
  if (ec != std::errc() || ptr != last) return TimeParse::not_a_number;
  if (!std::isfinite(v)) return TimeParse::not_finite;
  if (v < 0) return TimeParse::negative;
  value = v + 0.0;  // -0 -> +0
  return TimeParse::ok;
}

// --- TSV ------------------------------------------------------------------------------------------

class TsvParser {
 public:
  TsvParser(std::string_view text, const std::string& file, const TranscriptReadOptions& options)
      : text_(text), file_(file), options_(options) {}

  Expected<Transcript> run();

 private:
  struct Field {
    std::string_view text;  // spaces around it trimmed
    std::size_t pos = 0;    // offset of `text` (or of the empty field) in text_
  };

  Error error_at(std::size_t pos, std::string message) const {
    return error_at_offset(text_, pos, file_, std::move(message));
  }
  Field field(std::size_t begin, std::size_t end) const {
    while (begin < end && text_[begin] == ' ') ++begin;
    while (end > begin && text_[end - 1] == ' ') --end;
    return {text_.substr(begin, end - begin), begin};
  }
  Status read_time(const Field& f, const char* what, double& value) const;
  Status parse_line(std::size_t begin, std::size_t end);

  std::string_view text_;
  const std::string& file_;
  const TranscriptReadOptions& options_;
  Transcript transcript_;
  bool have_previous_ = false;
  double previous_start_ = 0;
  std::string_view previous_start_text_;
  std::size_t last_token_line_pos_ = 0;  // where the line holding the latest token starts
  std::size_t last_line_tokens_ = 0;     // token count of that line
  double last_line_start_ = 0, last_line_end_ = 0;
};

Status TsvParser::read_time(const Field& f, const char* what, double& value) const {
  switch (parse_seconds(f.text, value)) {
    case TimeParse::ok: return {};
    case TimeParse::not_a_number:
      return error_at(f.pos, std::string("expected the ") + what + " time in seconds (a number), found " +
                                 (f.text.empty() ? std::string("an empty field") : quote(f.text)));
    case TimeParse::not_finite:
      return error_at(f.pos, std::string("the ") + what + " time " + quote(f.text) + " is not a finite number");
    case TimeParse::out_of_range:
      return error_at(f.pos, std::string("the ") + what + " time " + quote(f.text) +
                                 " is out of range for a double (not a finite number)");
    case TimeParse::negative:
      return error_at(f.pos, std::string("the ") + what + " time " + std::string(f.text) + " is negative");
  }
  return {};
}

Status TsvParser::parse_line(std::size_t begin, std::size_t end) {
  const std::string_view line = text_.substr(begin, end - begin);
  Field start_field, end_field;
  std::size_t text_begin = end;  // the text field is [text_begin, end)

  if (line.find('\t') != std::string_view::npos) {
    std::size_t tab1 = line.find('\t');
    std::size_t tab2 = line.find('\t', tab1 + 1);
    std::size_t tab3 = tab2 == std::string_view::npos ? tab2 : line.find('\t', tab2 + 1);
    if (tab2 == std::string_view::npos || tab3 != std::string_view::npos) {
      const std::size_t found = 1 + static_cast<std::size_t>(std::count(line.begin(), line.end(), '\t'));
      std::string message = "expected 3 tab-separated fields (start, end, text), found " + std::to_string(found);
      if (found > 3) message += "; the text field cannot hold a tab";
      return error_at(found > 3 ? begin + tab3 + 1 : end, std::move(message));
    }
    start_field = field(begin, begin + tab1);
    end_field = field(begin + tab1 + 1, begin + tab2);
    text_begin = begin + tab2 + 1;
  } else {
    // No tab: maybe "start end text" separated by spaces.
    std::size_t i = 0;
    while (i < line.size() && line[i] == ' ') ++i;
    const std::size_t a = i;
    while (i < line.size() && line[i] != ' ') ++i;
    const std::size_t a_end = i, separator = i;
    while (i < line.size() && line[i] == ' ') ++i;
    const std::size_t b = i;
    while (i < line.size() && line[i] != ' ') ++i;
    const std::size_t b_end = i;
    double unused = 0;
    const auto number = [&](std::size_t from, std::size_t to) {
      const TimeParse p = parse_seconds(line.substr(from, to - from), unused);
      return p != TimeParse::not_a_number;
    };
    const bool two_numbers = b < b_end && number(a, a_end) && number(b, b_end);
    if (!two_numbers) {
      std::string message = "expected 3 tab-separated fields (start, end, text), found 1";
      const std::size_t first = text_.find_first_not_of(" \t\r\n\f\v");
      if (begin <= first && first < end && (text_[first] == '{' || text_[first] == '['))
        message += " (this looks like JSON: name the file *.json to read it as speech-to-text JSON)";
      return error_at(end, std::move(message));
    }
    if (!options_.allow_space_separated)
      return error_at(begin + separator, "fields are separated by spaces, not tabs (some tools write this); " +
                                             options_.space_separated_remedy);
    start_field = {line.substr(a, a_end - a), begin + a};
    end_field = {line.substr(b, b_end - b), begin + b};
    text_begin = begin + b_end;
  }

  double start = 0, stop = 0;
  if (Status s = read_time(start_field, "start", start); !s) return s;
  if (Status s = read_time(end_field, "end", stop); !s) return s;
  if (stop < start)
    return error_at(end_field.pos, "the end time " + std::string(end_field.text) + " s is before the start time " +
                                       std::string(start_field.text) + " s");
  if (have_previous_ && start < previous_start_)
    return error_at(start_field.pos, "times go backwards: starts at " + std::string(start_field.text) +
                                         " s, before the previous line's " + std::string(previous_start_text_) + " s");

  const std::string_view text = text_.substr(text_begin, end - text_begin);
  const std::size_t before = transcript_.tokens.size();
  if (before > 0 && start < transcript_.tokens.back().start &&
      std::any_of(text.begin(), text.end(), [](char c) { return !is_blank(c); })) {
    // Only possible when an earlier line spread several tokens past this line's start.
    const Error earlier = error_at(last_token_line_pos_, "");
    return error_at(start_field.pos,
                    "starts at " + std::string(start_field.text) + " s, before the last token of line " +
                        std::to_string(earlier.line) + " (" + format_seconds(transcript_.tokens.back().start) +
                        " s: that line's " + std::to_string(last_line_tokens_) + " tokens are spread evenly over " +
                        format_seconds(last_line_start_) + "-" + format_seconds(last_line_end_) +
                        " s), so the tokens would be out of time order");
  }
  append_timed_text(transcript_.tokens, text, start, stop);
  if (transcript_.tokens.size() > before) {
    last_token_line_pos_ = begin;
    last_line_tokens_ = transcript_.tokens.size() - before;
    last_line_start_ = start;
    last_line_end_ = stop;
  }
  have_previous_ = true;
  previous_start_ = start;
  previous_start_text_ = start_field.text;
  return {};
}

Expected<Transcript> TsvParser::run() {
  if (std::optional<Error> e = check_text(text_, file_)) return *e;
  std::size_t pos = text_.substr(0, 3) == "\xEF\xBB\xBF" ? 3 : 0;  // UTF-8 byte order mark
  while (pos < text_.size()) {
    const std::size_t nl = text_.find('\n', pos);
    const std::size_t next = nl == std::string_view::npos ? text_.size() : nl + 1;
    std::size_t end = nl == std::string_view::npos ? text_.size() : nl;
    if (end > pos && text_[end - 1] == '\r') --end;  // CRLF
    bool blank = true;
    for (std::size_t i = pos; i < end && blank; ++i) blank = is_blank(text_[i]);
    if (!blank)
      if (Status s = parse_line(pos, end); !s) return s.error();
    pos = next;
  }
  return std::move(transcript_);
}

// --- JSON -----------------------------------------------------------------------------------------

using json = nlohmann::json;

// An input iterator over the text that reports how far the JSON lexer has read, so that the parser
// callback can note where each object and key is.
class TrackingIterator {
 public:
  using iterator_category = std::input_iterator_tag;
  using value_type = char;
  using difference_type = std::ptrdiff_t;
  using pointer = const char*;
  using reference = const char&;

  TrackingIterator(const char* p, const char** high_water) : p_(p), high_water_(high_water) {}
  reference operator*() const { return *p_; }
  TrackingIterator& operator++() {
    ++p_;
    if (p_ > *high_water_) *high_water_ = p_;
    return *this;
  }
  TrackingIterator operator++(int) {
    TrackingIterator old = *this;
    ++*this;
    return old;
  }
  bool operator==(const TrackingIterator& other) const { return p_ == other.p_; }
  bool operator!=(const TrackingIterator& other) const { return p_ != other.p_; }

 private:
  const char* p_;
  const char** high_water_;
};

// Where an object starts and where the value of each of its keys starts (offsets into the text).
struct ObjectPositions {
  std::size_t pos = 0;
  std::unordered_map<std::string, std::size_t> keys;
};

class JsonReader {
 public:
  JsonReader(std::string_view text, const std::string& file) : text_(text), file_(file) {}
  Expected<Transcript> run();

 private:
  Error error_at(std::size_t pos, std::string message) const {
    return error_at_offset(text_, pos, file_, std::move(message));
  }
  // Offset of `value`, an object in the parsed document; 0 if unknown.
  std::size_t pos_of(const json& value) const {
    if (!value.is_object()) return 0;
    auto it = objects_.find(value.get_ptr<const json::object_t*>());
    return it == objects_.end() ? 0 : it->second.pos;
  }
  // Offset of the value of `key` in `object` (or of the object itself).
  std::size_t pos_of(const json& object, const std::string& key) const {
    if (!object.is_object()) return 0;
    auto it = objects_.find(object.get_ptr<const json::object_t*>());
    if (it == objects_.end()) return 0;
    auto k = it->second.keys.find(key);
    return k == it->second.keys.end() ? it->second.pos : k->second;
  }
  Status parse_document(json& document);
  Status read_time(const json& word, const char* const names[3], const std::string& where, double& value,
                   std::string& name_used) const;

  std::string_view text_;
  const std::string& file_;
  std::unordered_map<const json::object_t*, ObjectPositions> objects_;
};

// Builds the document like nlohmann's own DOM parser (linear; its callback parser is quadratic in the
// length of an array), noting where each object and each key's value start.
class DomBuilder {
 public:
  DomBuilder(std::string_view text, const char* const& high_water,
             std::unordered_map<const json::object_t*, ObjectPositions>& objects)
      : text_(text), high_water_(high_water), objects_(objects) {}

  json root;
  bool failed = false;
  std::size_t error_byte = 0;  // nlohmann's count of characters read, when failed
  std::string error_text;

  bool null() { return add(nullptr); }
  bool boolean(bool v) { return add(v); }
  bool number_integer(json::number_integer_t v) { return add(v); }
  bool number_unsigned(json::number_unsigned_t v) { return add(v); }
  bool number_float(json::number_float_t v, const json::string_t&) { return add(v); }
  bool string(json::string_t& v) { return add(std::move(v)); }
  bool binary(json::binary_t& v) { return add(json::binary(std::move(v))); }
  bool start_object(std::size_t) {
    json* object = place(json(json::value_t::object));
    open_.push_back({here() == 0 ? 0 : here() - 1, {}});  // the lexer has just read '{'
    stack_.push_back(object);
    return true;
  }
  bool key(json::string_t& k) {
    // The lexer has just read the key's closing quote; the value follows ':' and blanks.
    std::size_t p = here();
    while (p < text_.size() && (is_blank(text_[p]) || text_[p] == ':')) ++p;
    open_.back().keys[k] = p;
    key_target_ = &stack_.back()->get_ref<json::object_t&>()[k];
    return true;
  }
  bool end_object() {
    objects_[stack_.back()->get_ptr<const json::object_t*>()] = std::move(open_.back());
    open_.pop_back();
    stack_.pop_back();
    return true;
  }
  bool start_array(std::size_t) {
    stack_.push_back(place(json(json::value_t::array)));
    return true;
  }
  bool end_array() {
    stack_.pop_back();
    return true;
  }
  bool parse_error(std::size_t byte, const std::string&, const json::exception& e) {
    failed = true;
    error_byte = byte;
    error_text = e.what();
    return false;
  }

 private:
  std::size_t here() const { return static_cast<std::size_t>(high_water_ - text_.data()); }
  template <class V>
  bool add(V&& value) {
    place(json(std::forward<V>(value)));
    return true;
  }
  // Puts `value` where the parser is: the root, the next element of the innermost array, or the
  // value of the key just read. Containers are moved by later insertions into their parent only
  // after they are closed, so the pointer stays valid while the container is open.
  json* place(json&& value) {
    if (stack_.empty()) {
      root = std::move(value);
      return &root;
    }
    if (stack_.back()->is_array()) {
      json::array_t& array = stack_.back()->get_ref<json::array_t&>();
      array.push_back(std::move(value));
      return &array.back();
    }
    *key_target_ = std::move(value);
    return key_target_;
  }

  std::string_view text_;
  const char* const& high_water_;
  std::unordered_map<const json::object_t*, ObjectPositions>& objects_;
  std::vector<json*> stack_;
  std::vector<ObjectPositions> open_;  // objects being parsed, innermost last
  json* key_target_ = nullptr;
};

Status JsonReader::parse_document(json& document) {
  const char* high_water = text_.data();
  DomBuilder builder(text_, high_water, objects_);
  const auto strip = [](std::string what) {
    // "[json.exception.parse_error.101] parse error at line 1, column 5: syntax error ..." -> "syntax error ..."
    const std::size_t column = what.find(", column ");
    const std::size_t colon = column == std::string::npos ? std::string::npos : what.find(": ", column);
    if (colon != std::string::npos) return what.substr(colon + 2);
    const std::size_t bracket = what.find("] ");
    return bracket == std::string::npos ? what : what.substr(bracket + 2);
  };
  try {
    json::sax_parse(TrackingIterator(text_.data(), &high_water),
                    TrackingIterator(text_.data() + text_.size(), &high_water), &builder);
  } catch (const json::exception& e) {  // not expected: the builder reports errors without throwing
    const std::size_t read = static_cast<std::size_t>(high_water - text_.data());
    return error_at(read == 0 ? 0 : read - 1, "invalid JSON: " + strip(e.what()));
  }
  if (builder.failed) {
    // The byte count starts at 1 and points at the character read last (one past the end at EOF).
    std::size_t pos = builder.error_byte == 0 ? 0 : builder.error_byte - 1;
    std::string message = strip(builder.error_text);
    if (message.rfind("number overflow", 0) == 0) {  // reported after the lexer looked one past the number
      pos = std::min(pos, text_.size());
      while (pos > 0 && std::strchr("0123456789+-.eE", text_[pos - 1]) != nullptr && text_[pos - 1] != '\0') --pos;
    }
    return error_at(pos, "invalid JSON: " + message);
  }
  document = std::move(builder.root);
  return {};
}

// Reads the time named names[0] (or one of its other spellings names[1], names[2]) from `word`.
Status JsonReader::read_time(const json& word, const char* const names[3], const std::string& where,
                             double& value, std::string& name_used) const {
  const json* t = nullptr;
  for (int i = 0; i < 3 && !t; ++i)
    if (auto it = word.find(names[i]); it != word.end()) {
      t = &*it;
      name_used = names[i];
    }
  if (!t) return error_at(pos_of(word), where + ": missing " + names[0]);
  const std::size_t pos = pos_of(word, name_used);
  const std::string bad = where + ": " + name_used + " ";
  const std::string expected =
      " (expected seconds as \"1.500s\", 1.5 or {\"seconds\": \"1\", \"nanos\": 500000000})";
  if (t->is_string()) {
    std::string_view s = t->get_ref<const std::string&>();
    if (!s.empty() && s.back() == 's') s.remove_suffix(1);
    switch (parse_seconds(s, value)) {
      case TimeParse::ok: return {};
      case TimeParse::not_a_number: return error_at(pos, bad + quote(t->get_ref<const std::string&>()) + " is not a time" + expected);
      case TimeParse::not_finite:
      case TimeParse::out_of_range:
        return error_at(pos, bad + quote(t->get_ref<const std::string&>()) + " is not a finite number");
      case TimeParse::negative: return error_at(pos, bad + quote(t->get_ref<const std::string&>()) + " is negative");
    }
  }
  if (t->is_number()) {
    value = t->get<double>();
    if (!std::isfinite(value)) return error_at(pos, bad + t->dump() + " is not a finite number");
    if (value < 0) return error_at(pos, bad + t->dump() + " is negative");
    value += 0.0;
    return {};
  }
  if (t->is_object()) {
    // A protobuf Duration: whole seconds (a string or a number) and nanoseconds; either may be absent.
    double seconds = 0, nanos = 0;
    if (auto it = t->find("seconds"); it != t->end()) {
      const std::size_t at = pos_of(*t, "seconds");
      if (it->is_string()) {
        const std::string& s = it->get_ref<const std::string&>();
        long long whole = 0;
        auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), whole);
        if (ec != std::errc() || ptr != s.data() + s.size() || s.empty())
          return error_at(at, bad + "seconds " + quote(s) + " is not a whole number");
        seconds = static_cast<double>(whole);
      } else if (it->is_number_integer()) {
        seconds = it->get<double>();
      } else {
        return error_at(at, bad + "seconds must be a whole number (or a string of one), found " + it->dump());
      }
    }
    if (auto it = t->find("nanos"); it != t->end()) {
      if (!it->is_number_integer() || it->get<double>() < 0 || it->get<double>() > 999999999.0)
        return error_at(pos_of(*t, "nanos"), bad + "nanos must be a whole number from 0 to 999999999, found " + it->dump());
      nanos = it->get<double>();
    }
    value = seconds + nanos * 1e-9;
    if (!std::isfinite(value)) return error_at(pos, bad + "is not a finite number");
    if (value < 0) return error_at(pos, bad + format_seconds(value) + " s is negative");
    value += 0.0;
    return {};
  }
  return error_at(pos, bad + "must be a string, a number or an object, found " + std::string(t->type_name()) + expected);
}

Expected<Transcript> JsonReader::run() {
  if (std::optional<Error> e = check_text(text_, file_)) return *e;
  json document;
  if (Status s = parse_document(document); !s) return s.error();

  const json* results = &document;
  if (document.is_object()) {
    auto it = document.find("results");
    if (it == document.end()) {
      if (document.empty()) return Transcript{};  // what the service answers for audio with no speech
      return error_at(pos_of(document), "expected a list of results, or an object with \"results\": this object has "
                                        "no \"results\"");
    }
    results = &*it;
    if (!results->is_array())
      return error_at(pos_of(document, "results"),
                      "\"results\" must be a list, found " + std::string(results->type_name()));
  } else if (!document.is_array()) {
    return error_at(text_.find_first_not_of(" \t\r\n\f\v"),
                    "expected a list of results, or an object with \"results\", found " +
                        std::string(document.type_name()));
  }
  const std::size_t document_pos = text_.find_first_not_of(" \t\r\n\f\v");

  static const char* const start_names[3] = {"start_time", "startTime", "startOffset"};
  static const char* const end_names[3] = {"end_time", "endTime", "endOffset"};
  Transcript transcript;
  double previous_start = 0;
  for (std::size_t r = 0; r < results->size(); ++r) {
    const json& result = (*results)[r];
    const std::string rname = "result " + std::to_string(r + 1);
    if (!result.is_object())
      return error_at(document.is_object() ? pos_of(document, "results") : document_pos,
                      rname + ": expected an object, found " + std::string(result.type_name()));
    auto alts = result.find("alternatives");
    if (alts == result.end()) return error_at(pos_of(result), rname + ": missing \"alternatives\"");
    if (!alts->is_array())
      return error_at(pos_of(result, "alternatives"),
                      rname + ": \"alternatives\" must be a list, found " + std::string(alts->type_name()));
    if (alts->empty()) continue;  // a result with no recognised speech
    const json& alternative = alts->front();
    if (!alternative.is_object())
      return error_at(pos_of(result, "alternatives"),
                      rname + ": alternative 1 must be an object, found " + std::string(alternative.type_name()));
    auto words = alternative.find("words");
    if (words == alternative.end())
      return error_at(pos_of(alternative), rname + ": missing \"words\" in the first alternative (the word timings; "
                                               "ask the service for word time offsets)");
    if (!words->is_array())
      return error_at(pos_of(alternative, "words"),
                      rname + ": \"words\" must be a list, found " + std::string(words->type_name()));
    for (std::size_t w = 0; w < words->size(); ++w) {
      const json& entry = (*words)[w];
      const std::string where = rname + ", word " + std::to_string(w + 1);
      if (!entry.is_object())
        return error_at(pos_of(alternative, "words"),
                        where + ": expected an object, found " + std::string(entry.type_name()));
      auto text = entry.find("word");
      if (text == entry.end()) return error_at(pos_of(entry), where + ": missing \"word\"");
      if (!text->is_string())
        return error_at(pos_of(entry, "word"), where + ": \"word\" must be a string, found " + std::string(text->type_name()));
      double start = 0, end = 0;
      std::string start_name, end_name;
      if (Status s = read_time(entry, start_names, where, start, start_name); !s) return s.error();
      if (Status s = read_time(entry, end_names, where, end, end_name); !s) return s.error();
      if (end < start)
        return error_at(pos_of(entry, end_name), where + ": " + end_name + " " + format_seconds(end) +
                                                     " s is before " + start_name + " " + format_seconds(start) + " s");
      if (!transcript.tokens.empty() && start < previous_start)
        return error_at(pos_of(entry, start_name), "times go backwards: " + where + " starts at " +
                                                       format_seconds(start) + " s, before the previous word's " +
                                                       format_seconds(previous_start) + " s");
      TimedToken token;
      const std::string& raw = text->get_ref<const std::string&>();
      std::vector<TimedToken> classified = tokenize_transcript_text(raw);
      if (classified.size() == 1) {
        token = std::move(classified.front());
      } else {  // empty, blank or several words in one entry: one token all the same
        token.raw = raw;
        for (const TimedToken& t : classified) {
          if (!token.word.empty() && !t.word.empty()) token.word += ' ';
          token.word += t.word;
          token.laughter = token.laughter || t.laughter;
        }
        token.is_word = std::any_of(token.word.begin(), token.word.end(), is_word_byte);
      }
      token.start = start;
      token.end = end;
      transcript.tokens.push_back(std::move(token));
      previous_start = start;
    }
  }
  return transcript;
}

// `path` ends in `extension` (lower case, with the dot), in any case.
bool has_extension(const std::string& path, const std::string& extension) {
  if (path.size() < extension.size()) return false;
  const std::string tail = path.substr(path.size() - extension.size());
  std::string lower;
  for (char c : tail) lower += static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  return lower == extension;
}

}  // namespace

// --- public API -----------------------------------------------------------------------------------

int Transcript::word_count() const {
  return static_cast<int>(std::count_if(tokens.begin(), tokens.end(), [](const TimedToken& t) { return t.is_word; }));
}

std::vector<TimedToken> tokenize_transcript_text(std::string_view text) {
  std::vector<TimedToken> tokens;
  std::size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && is_blank(text[i])) ++i;
    const std::size_t begin = i;
    while (i < text.size() && !is_blank(text[i])) ++i;
    if (i == begin) break;
    TimedToken token;
    token.raw = utf8_from_mixed(text.substr(begin, i - begin));  // words are UTF-8 from here on (base/utf8.hpp)
    std::string word;
    for (char c : token.raw) {
      if (c == '#') token.laughter = true;
      else word += c;
    }
    // Strip everything at either end that is not a letter or digit: punctuation, quotes, apostrophes.
    std::size_t first = 0, last = word.size();
    while (first < last && !is_word_byte(word[first])) ++first;
    while (last > first && !is_word_byte(word[last - 1])) --last;
    token.word = word.substr(first, last - first);
    for (char& c : token.word)
      if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
    token.is_word = !token.word.empty();  // it starts with a letter or digit
    tokens.push_back(std::move(token));
  }
  return tokens;
}

void append_timed_text(std::vector<TimedToken>& out, std::string_view text, double start, double end) {
  std::vector<TimedToken> tokens = tokenize_transcript_text(text);
  const std::size_t n = tokens.size();
  const double step = (end - start) / static_cast<double>(n ? n : 1);
  for (std::size_t i = 0; i < n; ++i) {
    // step * i <= end - start up to rounding; the min keeps every token inside [start, end].
    tokens[i].start = std::min(end, start + step * static_cast<double>(i));
    tokens[i].end = i + 1 == n ? end : std::min(end, start + step * static_cast<double>(i + 1));
    out.push_back(std::move(tokens[i]));
  }
}

Expected<Transcript> parse_transcript_tsv(std::string_view text, const std::string& file_name,
                                          const TranscriptReadOptions& options) {
  return TsvParser(text, file_name, options).run();
}

Expected<Transcript> read_transcript_tsv(const std::string& path, const TranscriptReadOptions& options) {
  std::string text;
  if (Status s = read_file(path, text); !s) return s.error();
  return parse_transcript_tsv(text, path, options);
}

Expected<Transcript> parse_transcript_json(std::string_view text, const std::string& file_name) {
  return JsonReader(text, file_name).run();
}

Expected<Transcript> read_transcript_json(const std::string& path) {
  std::string text;
  if (Status s = read_file(path, text); !s) return s.error();
  return parse_transcript_json(text, path);
}

Expected<Transcript> read_transcript(const std::string& path, const TranscriptReadOptions& options) {
  if (has_extension(path, ".json")) return read_transcript_json(path);
  if (has_extension(path, ".textgrid")) return read_transcript_textgrid(path, options);
  return read_transcript_tsv(path, options);
}

}  // namespace motion
}  // namespace bvhtok
