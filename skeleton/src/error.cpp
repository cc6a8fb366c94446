#include "bvhtok/skeleton/error.hpp"

namespace bvhtok {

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

}  // namespace bvhtok
