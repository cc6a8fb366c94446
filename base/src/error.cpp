#include "bvhtok/base/error.hpp"

#include <algorithm>

namespace bvhtok {
inline namespace base {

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
