#include "bvhtok/base/error.hpp"

#include <algorithm>
#include <charconv>

namespace bvhtok {
inline namespace base {

std::string quoted_excerpt(std::string_view text, std::size_t max_bytes) {
  std::string out = "'";
  for (char c : text.substr(0, max_bytes)) out += (static_cast<unsigned char>(c) < 32 || c == 127) ? '?' : c;
  if (text.size() > max_bytes) out += "...";
  return out + "'";
}

std::string shortest_decimal(double value) {
  char buffer[64];
  const auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  return ec == std::errc() ? std::string(buffer, ptr) : std::to_string(value);
}

Error general_error(std::string message) { return Error{"", 0, 0, std::move(message)}; }

Error file_error(std::string file, std::string message) { return Error{std::move(file), 0, 0, std::move(message)}; }

Error error_at_offset(std::string_view text, std::size_t offset, std::string file, std::string message) {
  offset = std::min(offset, text.size());
  Error e;
  e.file = std::move(file);
  e.line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(offset), '\n'));
  const std::size_t line_start = offset == 0 ? std::string_view::npos : text.rfind('\n', offset - 1);
  e.column = static_cast<int>(offset - (line_start == std::string_view::npos ? 0 : line_start + 1)) + 1;
  e.message = std::move(message);
  return e;
}

std::string Error::to_string(const char* severity) const {
  std::string out;
  if (!file.empty()) {
    out += file;
    if (line > 0) {
      out += ':' + std::to_string(line);
      if (column > 0) out += ':' + std::to_string(column);
    }
    out += ": ";
  }
  out += severity;
  out += ": ";
  out += message;
  return out;
}

}  // namespace base
}  // namespace bvhtok
