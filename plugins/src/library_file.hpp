// Checks of a plugin library file before dlopen(): the dynamic loader maps a file without checking that
// it is whole, so a truncated library ends the process with SIGBUS when its missing pages are touched.
#pragma once

#include <string>

#include "bvhtok/base/error.hpp"

namespace bvhtok {
inline namespace plugins {
namespace detail {

/// Refuses a file that is not a complete shared library for this machine: not ELF, another word
/// size, byte order or architecture, not a shared object, or shorter than its headers and loadable
/// segments say. The error names the file and what was wrong.
Status check_library_file(const std::string& path);

}  // namespace detail
}  // namespace plugins
}  // namespace bvhtok
