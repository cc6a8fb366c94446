#include "bvhtok/base/limits.hpp"

#include <cmath>
#include <cstdio>

namespace bvhtok {
inline namespace base {

namespace {
std::string number(double x) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.6g", x);
  return buffer;
}
Error error_for(const std::string& file, std::string message) {
  return file.empty() ? general_error(std::move(message)) : file_error(file, std::move(message));
}
}  // namespace

Status check_count(double count, std::int64_t limit, const std::string& what, const std::string& file) {
  if (std::isfinite(count) && count <= static_cast<double>(limit)) return {};
  return error_for(file, "would need " + number(count) + " " + what + ", more than the limit of " + std::to_string(limit) +
                             " (see data-spec/limits.md)");
}

Status check_frame_rate(double fps, const std::string& what, const std::string& file) {
  if (std::isfinite(fps) && fps >= kMinFrameRate && fps <= kMaxFrameRate) return {};
  return error_for(file, what + " of " + number(fps) + " frames per second is outside the supported " + number(kMinFrameRate) +
                             " .. " + number(kMaxFrameRate));
}

}  // namespace base
}  // namespace bvhtok
