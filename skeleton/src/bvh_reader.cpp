// The BVH reader: a hand-written tokenizer for the small HIERARCHY grammar, then one tight loop of
// parse_decimal (std::from_chars's results, with a fast path for short decimals) over the MOTION
// rows. Line and column of a diagnostic are computed only when one is reported, so the hot loop
// tracks nothing but a pointer.
#include "bvhtok/base/files.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"

#include "bvhtok/base/decimal.hpp"
#include "bvhtok/base/limits.hpp"
#include "bvhtok/base/utf8.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <unordered_map>

namespace bvhtok {
inline namespace skeleton {

namespace {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }
bool is_row_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

bool equals_ignore_case(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i]))) return false;
  return true;
}

std::string quote(std::string_view token) { return quoted_excerpt(token); }

// Parses a finite double from [first, last); accepts a leading '+'. Returns the end or nullptr.
const char* parse_double(const char* first, const char* last, double& value) {
  if (first < last && *first == '+') ++first;
  auto [ptr, ec] = parse_decimal(first, last, value);
  if (ec != std::errc() || !std::isfinite(value)) return nullptr;
  return ptr;
}

class Parser {
 public:
  Parser(std::string_view text, const std::string& file, const BvhReadOptions& options)
      : text_(text), file_(file), options_(options) {}

  Expected<Bvh> run();

 private:
  Status parse_all();
  std::optional<Error> nul_error(std::size_t upto) const;  // the first NUL in text_[0, upto)

 private:
  // --- diagnostics ---
  Error error_at(std::size_t pos, std::string message) const { return error_at_offset(text_, pos, file_, std::move(message)); }

  // --- tokens of the hierarchy ---
  struct Token {
    std::string_view text;
    std::size_t pos = 0;
    bool eof() const { return text.empty(); }
  };
  Token next() {
    while (pos_ < text_.size() && is_space(text_[pos_])) ++pos_;
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !is_space(text_[pos_])) ++pos_;
    return {text_.substr(start, pos_ - start), start};
  }
  std::string describe(const Token& t) const { return t.eof() ? std::string("end of file") : quote(t.text); }

  Status expect(std::string_view keyword, const char* context) {
    Token t = next();
    if (!equals_ignore_case(t.text, keyword))
      return error_at(t.pos, "expected '" + std::string(keyword) + "' " + context + ", found " + describe(t));
    return {};
  }
  Status read_number(double& value, const char* what) {
    Token t = next();
    const char* end = t.text.data() + t.text.size();
    const char* stop = t.eof() ? nullptr : parse_double(t.text.data(), end, value);
    if (stop != end) return error_at(t.pos, std::string("expected ") + what + " (a finite number), found " + describe(t));
    return {};
  }

  Status parse_block(bool is_root, int parent, int depth);
  Status parse_offset(Joint& joint);
  Status parse_channels(Joint& joint);
  Status parse_end_site(int parent, int depth);
  Status parse_motion_header(long long& frames_declared, std::size_t& frames_pos);
  Status parse_rows(long long frames_declared, std::size_t frames_pos);

  // The rest of the current line, starting at pos_, without the line break; advances past it.
  std::string_view take_line(std::size_t& line_pos) {
    line_pos = pos_;
    const std::size_t nl = text_.find('\n', pos_);
    const std::size_t end = nl == std::string_view::npos ? text_.size() : nl;
    std::string_view line = text_.substr(pos_, end - pos_);
    pos_ = nl == std::string_view::npos ? text_.size() : nl + 1;
    return line;
  }

  std::string_view text_;
  const std::string& file_;
  const BvhReadOptions& options_;
  std::size_t pos_ = 0;
  Bvh bvh_;
  std::unordered_map<std::string, std::size_t> names_;  // joint name -> position of its definition
};

Status Parser::parse_offset(Joint& joint) {
  for (int axis = 0; axis < 3; ++axis) {
    static const char* const what[] = {"the OFFSET x value", "the OFFSET y value", "the OFFSET z value"};
    if (Status s = read_number(joint.offset[axis], what[axis]); !s) return s;
  }
  return {};
}

Status Parser::parse_channels(Joint& joint) {
  Token count = next();
  int n = -1;
  auto [ptr, ec] = std::from_chars(count.text.data(), count.text.data() + count.text.size(), n);
  if (count.eof() || ec != std::errc() || ptr != count.text.data() + count.text.size() || n < 0 || n > 6)
    return error_at(count.pos, "expected the channel count (0 to 6) after CHANNELS, found " + describe(count));
  for (int c = 0; c < n; ++c) {
    Token name = next();
    std::optional<Channel> channel = parse_channel(name.text);
    if (!channel)
      return error_at(name.pos, "expected a channel name (Xposition, Yposition, Zposition, Xrotation, Yrotation or "
                                "Zrotation) as channel " + std::to_string(c + 1) + " of " + std::to_string(n) +
                                    ", found " + describe(name));
    if (std::find(joint.channels.begin(), joint.channels.end(), *channel) != joint.channels.end())
      return error_at(name.pos, "channel " + quote(name.text) + " is listed twice for joint " + quote(joint.name));
    joint.channels.push_back(*channel);
  }
  return {};
}

Status Parser::parse_end_site(int parent, int depth) {
  Token site = next();
  if (!equals_ignore_case(site.text, "Site"))
    return error_at(site.pos, "expected 'Site' after 'End', found " + describe(site));
  if (depth > options_.max_depth)
    return error_at(site.pos, "nesting deeper than " + std::to_string(options_.max_depth) + " levels");
  if (Status s = expect("{", "to open the End Site"); !s) return s;
  Joint end;
  end.end_site = true;
  end.parent = parent;
  end.name = bvh_.skeleton.node(parent).name + "_End";
  if (Status s = expect("OFFSET", "in the End Site"); !s) return s;
  if (Status s = parse_offset(end); !s) return s;
  if (Status s = expect("}", "to close the End Site (it holds only an OFFSET)"); !s) return s;
  bvh_.skeleton.add(std::move(end));
  return {};
}

Status Parser::parse_block(bool is_root, int parent, int depth) {
  Token name = next();
  if (name.eof() || name.text == "{" || name.text == "}")
    return error_at(name.pos, std::string("expected a joint name after ") + (is_root ? "ROOT" : "JOINT") + ", found " +
                                  describe(name));
  if (depth > options_.max_depth)
    return error_at(name.pos, "nesting deeper than " + std::to_string(options_.max_depth) + " levels");
  std::string joint_name = utf8_from_mixed(name.text);  // names are UTF-8 from here on (base/utf8.hpp)
  if (auto it = names_.find(joint_name); it != names_.end()) {
    const Error first = error_at(it->second, "");
    return error_at(name.pos, "duplicate joint name " + quote(joint_name) + " (first defined on line " +
                                  std::to_string(first.line) + ")");
  }
  names_.emplace(joint_name, name.pos);
  if (Status s = expect("{", ("after the name of joint " + quote(joint_name)).c_str()); !s) return s;

  Joint joint;
  joint.name = joint_name;
  joint.parent = parent;
  bool has_offset = false, has_channels = false;
  int index = -1;  // added once OFFSET and CHANNELS are known (children need the index)
  auto ensure_added = [&](std::size_t pos) -> Status {
    if (index >= 0) return {};
    if (!has_offset) return error_at(pos, "joint " + quote(joint_name) + " has no OFFSET");
    if (!has_channels) return error_at(pos, "joint " + quote(joint_name) + " has no CHANNELS");
    index = bvh_.skeleton.add(joint);
    return {};
  };
  for (;;) {
    Token t = next();
    if (t.eof()) return error_at(t.pos, "unexpected end of file inside joint " + quote(joint_name) + ": expected '}'");
    if (equals_ignore_case(t.text, "OFFSET")) {
      if (has_offset || index >= 0) return error_at(t.pos, "second OFFSET in joint " + quote(joint_name));
      if (Status s = parse_offset(joint); !s) return s;
      has_offset = true;
    } else if (equals_ignore_case(t.text, "CHANNELS")) {
      if (has_channels || index >= 0) return error_at(t.pos, "second CHANNELS in joint " + quote(joint_name));
      if (Status s = parse_channels(joint); !s) return s;
      has_channels = true;
    } else if (equals_ignore_case(t.text, "JOINT")) {
      if (Status s = ensure_added(t.pos); !s) return s;
      if (Status s = parse_block(false, index, depth + 1); !s) return s;
    } else if (equals_ignore_case(t.text, "End")) {
      if (Status s = ensure_added(t.pos); !s) return s;
      if (Status s = parse_end_site(index, depth + 1); !s) return s;
    } else if (t.text == "}") {
      return ensure_added(t.pos);
    } else {
      return error_at(t.pos, "unknown keyword " + quote(t.text) + " in joint " + quote(joint_name) +
                                 ": expected OFFSET, CHANNELS, JOINT, End Site or '}'");
    }
  }
}

Status Parser::parse_motion_header(long long& frames_declared, std::size_t& frames_pos) {
  // "Frames: N" and "Frame Time: T", each on its own line; spacing around ':' is free.
  auto labelled_value = [&](std::string_view label, std::string_view& value, std::size_t& pos) -> Status {
    while (pos_ < text_.size() && is_space(text_[pos_])) ++pos_;
    std::string_view line = take_line(pos);
    std::size_t i = 0;
    auto skip_blanks = [&] { while (i < line.size() && is_space(line[i])) ++i; };
    for (std::size_t w = 0; w < label.size();) {  // match the label word by word, any case
      const std::size_t space = label.find(' ', w);
      const std::string_view word = label.substr(w, space == std::string_view::npos ? label.size() - w : space - w);
      skip_blanks();
      if (!equals_ignore_case(line.substr(i, word.size()), word))
        return error_at(pos + i, "expected '" + std::string(label) + ":' after MOTION, found " +
                                     (line.empty() ? std::string("an empty line") : quote(line.substr(i))));
      i += word.size();
      w = space == std::string_view::npos ? label.size() : space + 1;
    }
    skip_blanks();
    if (i >= line.size() || line[i] != ':')
      return error_at(pos + i, "expected ':' after '" + std::string(label) + "'");
    ++i;
    skip_blanks();
    std::size_t end = line.size();
    while (end > i && is_space(line[end - 1])) --end;
    value = line.substr(i, end - i);
    pos += i;
    return {};
  };

  std::string_view frames_text;
  if (Status s = labelled_value("Frames", frames_text, frames_pos); !s) return s;
  auto [ptr, ec] = std::from_chars(frames_text.data(), frames_text.data() + frames_text.size(), frames_declared);
  if (frames_text.empty() || ec != std::errc() || ptr != frames_text.data() + frames_text.size() || frames_declared < 0 ||
      frames_declared > std::numeric_limits<int>::max())
    return error_at(frames_pos, "expected a frame count (a whole number from 0 to 2147483647) after 'Frames:', found " +
                                    quote(frames_text));

  std::string_view time_text;
  std::size_t time_pos = 0;
  if (Status s = labelled_value("Frame Time", time_text, time_pos); !s) return s;
  double frame_time = 0;
  const char* end = time_text.data() + time_text.size();
  if (time_text.empty() || parse_double(time_text.data(), end, frame_time) != end)
    return error_at(time_pos, "expected the frame time in seconds after 'Frame Time:', found " + quote(time_text));
  if (!(frame_time > 0)) return error_at(time_pos, "frame time must be greater than 0, found " + quote(time_text));
  if (!(frame_time >= 1 / kMaxFrameRate && frame_time <= 1 / kMinFrameRate))
    return error_at(time_pos, "frame time " + quote(time_text) + " is outside the supported " + std::to_string(1 / kMaxFrameRate).substr(0, 7) +
                                  " .. " + std::to_string(static_cast<int>(1 / kMinFrameRate)) + " seconds (see data-spec/limits.md)");
  bvh_.frame_time = frame_time;
  bvh_.frame_time_text = std::string(time_text);
  return {};
}

Status Parser::parse_rows(long long frames_declared, std::size_t frames_pos) {
  const int channels = bvh_.skeleton.channel_count();
  const char* const begin = text_.data();
  const char* const end = begin + text_.size();
  const char* p = begin + pos_;
  // Never trust the header for the allocation: a value takes at least 2 bytes of text.
  const std::size_t bound = static_cast<std::size_t>(end - p) / 2 + 1;
  bvh_.values.reserve(std::min<std::size_t>(static_cast<std::size_t>(frames_declared) * channels, bound));
  long long rows = 0;
  while (p < end) {
    while (p < end && is_row_space(*p)) ++p;
    if (p == end) break;
    if (*p == '\n') { ++p; continue; }  // blank line
    if (channels == 0)
      return error_at(static_cast<std::size_t>(p - begin), "data row found but the hierarchy declares no channels");
    const std::size_t old = bvh_.values.size();
    bvh_.values.resize(old + static_cast<std::size_t>(channels));
    double* out = bvh_.values.data() + old;
    for (int c = 0; c < channels; ++c) {
      while (p < end && is_row_space(*p)) ++p;
      if (p == end || *p == '\n')
        return error_at(static_cast<std::size_t>(p - begin),
                        "too few values on frame " + std::to_string(rows) + ": found " + std::to_string(c) +
                            ", expected " + std::to_string(channels) + " (one per channel)");
      const char* stop = parse_double(p, end, out[c]);
      if (stop == nullptr || (stop < end && !is_space(*stop))) {
        const char* tok_end = p;
        while (tok_end < end && !is_space(*tok_end)) ++tok_end;
        return error_at(static_cast<std::size_t>(p - begin),
                        "expected a finite number as value " + std::to_string(c + 1) + " of frame " +
                            std::to_string(rows) + ", found " + quote(std::string_view(p, static_cast<std::size_t>(tok_end - p))));
      }
      p = stop;
    }
    while (p < end && is_row_space(*p)) ++p;
    if (p < end && *p != '\n')
      return error_at(static_cast<std::size_t>(p - begin),
                      "too many values on frame " + std::to_string(rows) + ": expected " + std::to_string(channels));
    if (p < end) ++p;
    ++rows;
  }
  // With no channels the rows hold no values and cannot be counted: such a clip has 0 frames (a
  // header claiming more gets the mismatch warning below, never an allocation of its size).
  if (rows != frames_declared) {
    Error e = error_at(frames_pos, "'Frames: " + std::to_string(frames_declared) + "' but the file has " +
                                       std::to_string(rows) + " data rows");
    if (options_.strict) {
      e.message += " (strict mode)";
      return e;
    }
    e.message += "; using the " + std::to_string(rows) + " rows";
    if (options_.on_warning) options_.on_warning(e);
  }
  bvh_.frames = static_cast<int>(rows);
  return {};
}

// A file with a NUL byte anywhere is "not a text file", whatever else is wrong with it. The check is
// not a pass of its own over the whole text: the MOTION rows cannot hold a NUL without failing to
// parse, so the text before them is searched before the rows are parsed (before any warning), and
// the whole text only when parsing fails.
std::optional<Error> Parser::nul_error(std::size_t upto) const {
  const void* nul = std::memchr(text_.data(), '\0', std::min(upto, text_.size()));
  if (nul == nullptr) return std::nullopt;
  return error_at(static_cast<std::size_t>(static_cast<const char*>(nul) - text_.data()),
                  "not a text file (it contains a NUL byte); a BVH file is plain text");
}

Expected<Bvh> Parser::run() {
  Status s = parse_all();
  if (!s) {
    if (std::optional<Error> nul = nul_error(text_.size())) return *std::move(nul);
    return s.error();
  }
  return std::move(bvh_);
}

Status Parser::parse_all() {
  if (text_.substr(0, 3) == "\xEF\xBB\xBF") pos_ = 3;  // UTF-8 byte order mark

  if (Status s = expect("HIERARCHY", "at the start of a BVH file"); !s) return s.error();
  for (;;) {
    Token t = next();
    if (equals_ignore_case(t.text, "ROOT")) {
      if (Status s = parse_block(true, -1, 1); !s) return s.error();
    } else if (equals_ignore_case(t.text, "MOTION")) {
      if (bvh_.skeleton.size() == 0) return error_at(t.pos, "MOTION before any ROOT: the hierarchy is empty");
      break;
    } else if (t.eof()) {
      return error_at(t.pos, bvh_.skeleton.size() == 0 ? "unexpected end of file: expected ROOT"
                                                       : "missing MOTION section: the file ends after the hierarchy");
    } else {
      return error_at(t.pos, "expected ROOT or MOTION, found " + describe(t));
    }
  }
  while (pos_ < text_.size() && text_[pos_] != '\n') {  // MOTION stands alone on its line
    if (!is_space(text_[pos_])) return error_at(pos_, "unexpected text after MOTION");
    ++pos_;
  }
  long long frames_declared = 0;
  std::size_t frames_pos = 0;
  if (Status s = parse_motion_header(frames_declared, frames_pos); !s) return s.error();
  if (std::optional<Error> nul = nul_error(pos_)) return *std::move(nul);
  return parse_rows(frames_declared, frames_pos);
}

}  // namespace

Expected<Bvh> parse_bvh(std::string_view text, const std::string& file_name, const BvhReadOptions& options) {
  return Parser(text, file_name, options).run();
}

Expected<Bvh> read_bvh(const std::string& path, const BvhReadOptions& options) {
  FileBytes text;  // read(2) onto huge pages: no 4 KiB first-touch faults, no SIGBUS on truncation
  if (Status s = read_file(path, text); !s) return s.error();
  return parse_bvh(text.view(), path, options);
}

}  // namespace skeleton
}  // namespace bvhtok
