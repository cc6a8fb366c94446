// libFuzzer harness for the token file reader (read_token_file, pipeline/src/tokens.cpp; format in
// data-spec/tokens.md). Build and run with `scripts/fuzz.sh SECONDS tokens`; seeds are in
// tests/fuzz/tokens_seeds/, the dictionary in tests/fuzz/tokens.dict.
//
// read_token_file only takes a path: each input is written to an anonymous memfd (memfd_create)
// and read as "/proc/self/fd/N".
//
// Per input:
//   1. read_token_file. On failure: the error names the path and has a message.
//   2. On success, what decode_tokens relies on: at least one window, window, tokens_per_window and
//      fps positive (fps finite), frames == the last window's end, every window inside [0, frames),
//      tokens.size() == windows x tokens_per_window.
//   3. On success (with bounded size): write_token_file into a per-process temporary folder, read it
//      back; every field must be the same.
// Any violated check prints what differed and aborts, which libFuzzer reports as a crash.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "bvhtok/pipeline/tokens.hpp"
#include "fuzz_files.hpp"
#include "fuzz_check.hpp"

namespace {

// Tokens above which the write/read round trip is skipped.
constexpr std::size_t kMaxRoundTripTokens = 100000;

using fuzz_check::fail;

std::string shape(const bvhtok::TokenFile& t) {
  char buffer[256];
  std::snprintf(buffer, sizeof buffer, "windows=%zu tokens=%zu tokens_per_window=%d window=%d step=%d frames=%d fps=%.17g",
                t.start_frames.size(), t.tokens.size(), t.tokens_per_window, t.window, t.step, t.frames, t.fps);
  return buffer;
}

bool same(const bvhtok::TokenFile& a, const bvhtok::TokenFile& b) {
  return a.source == b.source && a.codec == b.codec && a.model_crc == b.model_crc && a.fps == b.fps &&
         a.window == b.window && a.step == b.step && a.frames == b.frames && a.tokens_per_window == b.tokens_per_window &&
         a.start_frames == b.start_frames && a.tokens == b.tokens;
}

void check(const bvhtok::TokenFile& t) {
  if (t.start_frames.empty()) fail("no windows", shape(t));
  if (t.window <= 0 || t.tokens_per_window <= 0 || !(t.fps > 0) || !std::isfinite(t.fps))
    fail("window, tokens per window or fps not positive", shape(t));
  const long long last = *std::max_element(t.start_frames.begin(), t.start_frames.end());
  if (static_cast<long long>(t.frames) != last + t.window) fail("frames is not the end of the last window", shape(t));
  for (std::size_t w = 0; w < t.start_frames.size(); ++w)
    if (t.start_frames[w] < 0 || static_cast<long long>(t.start_frames[w]) + t.window > t.frames)
      fail("a window lies outside the clip", shape(t) + "\nwindow " + std::to_string(w) + " starts at " +
                                                 std::to_string(t.start_frames[w]));
  if (t.tokens.size() != t.start_frames.size() * static_cast<std::size_t>(t.tokens_per_window))
    fail("tokens.size() != windows x tokens_per_window", shape(t));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static fuzz_files::MemFile file("bvhtok-fuzz-tokens");
  static fuzz_files::TempDir dir;
  file.write(data, size);

  const bvhtok::Expected<bvhtok::TokenFile> tokens = bvhtok::read_token_file(file.path());
  if (!tokens) {
    fuzz_check::check_error(tokens.error(), file.path(), "read_token_file");
    return 0;
  }
  check(*tokens);
  if (tokens->tokens.size() > kMaxRoundTripTokens) return 0;

  const std::string copy = dir.file("round-trip.tokens");
  if (bvhtok::Status s = bvhtok::write_token_file(copy, *tokens); !s)
    fail("write_token_file failed on what read_token_file returned", s.error().to_string());
  const bvhtok::Expected<bvhtok::TokenFile> again = bvhtok::read_token_file(copy);
  dir.remove("round-trip.tokens");
  if (!again) fail("the written token file does not read back", again.error().to_string() + "\n" + shape(*tokens));
  if (!same(*tokens, *again)) fail("the token file reads back different", shape(*tokens) + "\nvs\n" + shape(*again));
  return 0;
}
