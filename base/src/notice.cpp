#include "bvhtok/base/notice.hpp"

#include <utility>

namespace bvhtok {
inline namespace base {

namespace {
std::function<void(const std::string&)>& handler() {
  static std::function<void(const std::string&)> h;
  return h;
}
}  // namespace

void set_notice_handler(std::function<void(const std::string&)> h) { handler() = std::move(h); }

void notice(const std::string& text) {
  if (handler()) handler()(text);
}

}  // namespace base
}  // namespace bvhtok
