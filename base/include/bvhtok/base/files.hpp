// Reading whole files, and writing output files so that a failure never leaves a half-written file:
// the content goes to a temporary file beside the target ("<dir>/.<name>.tmp-XXXXXX"), which is flushed
// and renamed over the target only when complete.
#pragma once

#include <string>
#include <string_view>

#include "bvhtok/base/error.hpp"

namespace bvhtok {
inline namespace base {

/// Reads a whole file into `out`; the error names the file and the reason (errno text).
Status read_file(const std::string& path, std::string& out);

/// Writes `content` to `path` atomically (temporary file + rename). On failure the target is
/// untouched, the temporary file is removed, and the error names the path and the reason.
Status write_file_atomically(const std::string& path, std::string_view content);

}  // namespace base
}  // namespace bvhtok
