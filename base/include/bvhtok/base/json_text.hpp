// JSON text for every file bvhtok writes: strings that are still not UTF-8 (a file name from an old
// archive) have their stray bytes written as U+FFFD instead of aborting (see utf8.hpp). Header-only;
// the modules that write JSON link nlohmann-json themselves.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace bvhtok {
inline namespace base {

/// `value` as JSON text, `indent` spaces per level (-1: on one line), never throwing on bad UTF-8.
inline std::string json_text(const nlohmann::json& value, int indent = -1) {
  return value.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace base
}  // namespace bvhtok
