// Notes the library has for the user that are not errors (a stale temporary removed, an input
// padded): the program decides where they go. By default they are dropped.
#pragma once

#include <functional>
#include <string>

namespace bvhtok {
inline namespace base {

/// Sends every later notice to `handler` (the CLI prints "note: ..." on stderr). Not thread-safe
/// against concurrent notices: set it once, at start-up.
void set_notice_handler(std::function<void(const std::string&)> handler);

/// Passes `text` (one sentence, no trailing newline) to the notice handler.
void notice(const std::string& text);

}  // namespace base
}  // namespace bvhtok
