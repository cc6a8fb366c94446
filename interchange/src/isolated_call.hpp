// Private to interchange/: runs a third-party parser (assimp) in a child process, so that its crash, hang or
// memory exhaustion on a hostile file becomes an Error naming the file instead of ending bvhtok.
#pragma once

#include <functional>
#include <string>

#include "bvhtok/base/error.hpp"

namespace bvhtok {
inline namespace interchange {
namespace isolated_internal {

/// How the child is bounded.
struct ChildLimits {
  int seconds = 120;                                      ///< wall-clock time before the child is killed
  unsigned long long address_space_bytes = 8ull << 30;    ///< RLIMIT_AS of the child (not under ASan), and the resident
                                                          ///< memory past which the parent kills it
};

/// Runs `work` in a forked child and returns what it returned (its value bytes, or its Error). A child that is
/// killed by a signal, runs past `limits.seconds`, grows past `limits.address_space_bytes` of resident memory
/// or exits without a result gives an Error about `file` that says so, with `what` naming the work ("assimp"). The child leaves through _exit: no atexit handlers run.
Expected<std::string> run_isolated(const std::function<Expected<std::string>()>& work, const std::string& file, const std::string& what,
                                   const ChildLimits& limits = {});

}  // namespace isolated_internal
}  // namespace interchange
}  // namespace bvhtok
