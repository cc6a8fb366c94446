// Checks shared by the libFuzzer harnesses (tests/fuzz/fuzz_*_reader.cpp). A failed check prints the
// harness's name, what failed and the detail, and aborts: libFuzzer reports that as a crash and saves
// the input.
#pragma once

#include <errno.h>  // program_invocation_short_name (GNU)

#include <cstdio>
#include <cstdlib>
#include <string>

#include "bvhtok/base/error.hpp"

namespace fuzz_check {

/// Reports a violated check (`what`, with `detail`: the values that differed) and aborts.
[[noreturn]] inline void fail(const char* what, const std::string& detail) {
  std::fprintf(stderr, "%s: check failed: %s\n%s\n", program_invocation_short_name, what, detail.c_str());
  std::fflush(stderr);
  std::abort();
}

/// What every reader's error must be: a message, the file it was asked to read (`file`), and a line
/// and column that are not negative. `reader` names the function, for the report.
inline void check_error(const bvhtok::Error& e, const std::string& file, const char* reader) {
  if (e.message.empty()) fail("error without a message", std::string(reader) + ": " + e.to_string());
  if (e.file != file) fail("error does not name the file", std::string(reader) + ": " + e.to_string() + " (expected " + file + ")");
  if (e.line < 0 || e.column < 0) fail("error position out of range", std::string(reader) + ": " + e.to_string());
}

}  // namespace fuzz_check
