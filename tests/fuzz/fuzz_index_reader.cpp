// libFuzzer harness for the dataset index reader (read_dataset_index, motion/src/dataset_index.cpp;
// index.json in data-spec/dataset.md). Build and run with `scripts/fuzz.sh SECONDS index`; seeds are
// in tests/fuzz/index_seeds/, the dictionary in tests/fuzz/index.dict.
//
// read_dataset_index takes a dataset folder and reads DIR/index.json: each input is written as
// index.json into a per-process temporary folder (/dev/shm/bvhtok-fuzz-XXXXXX, removed at exit).
//
// Per input:
//   1. read_dataset_index. On failure: the error names DIR/index.json and has a message.
//   2. On success, what the header promises: path == DIR/index.json, version <= kDatasetFormatVersion,
//      fps > 0, window_frames > 0, every window's take an index of `takes`; options is JSON text
//      (compact: no line break); validation_windows() has one flag per window, set exactly for
//      the windows of takes in split "val".
// Any violated check prints what differed and aborts, which libFuzzer reports as a crash.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bvhtok/motion/dataset.hpp"
#include "bvhtok/motion/dataset_index.hpp"
#include "fuzz_files.hpp"
#include "fuzz_check.hpp"

namespace {

using fuzz_check::fail;

std::string shape(const bvhtok::DatasetIndex& d) {
  char buffer[256];
  std::snprintf(buffer, sizeof buffer, "version=%d fps=%.17g window=%d takes=%zu windows=%zu word_counts=%zu", d.version,
                d.fps, d.window_frames, d.takes.size(), d.window_take.size(), d.window_word_count.size());
  return buffer;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static fuzz_files::TempDir dir;
  dir.write("index.json", data, size);
  const std::string index_path = dir.file("index.json");

  const bvhtok::Expected<bvhtok::DatasetIndex> index = bvhtok::read_dataset_index(dir.path());
  if (!index) {
    fuzz_check::check_error(index.error(), index_path, "read_dataset_index");
    return 0;
  }
  const bvhtok::DatasetIndex& d = *index;
  if (d.path != index_path) fail("path is not DIR/index.json", d.path);
  if (d.version > bvhtok::kDatasetFormatVersion) fail("a newer format version was accepted", shape(d));
  if (!(d.fps > 0) || d.window_frames <= 0) fail("fps or window not positive", shape(d));
  if (d.options.find('\n') != std::string::npos) fail("options is not compact JSON text", d.options.substr(0, 200));
  for (std::size_t w = 0; w < d.window_take.size(); ++w)
    if (d.window_take[w] < 0 || static_cast<std::size_t>(d.window_take[w]) >= d.takes.size())
      fail("a window of a take that is not listed", shape(d) + " window " + std::to_string(w));
  const std::vector<bool> validation = d.validation_windows();
  if (validation.size() != d.window_take.size()) fail("validation_windows() has the wrong size", shape(d));
  for (std::size_t w = 0; w < validation.size(); ++w)
    if (validation[w] != (d.takes[static_cast<std::size_t>(d.window_take[w])].split == "val"))
      fail("validation_windows() disagrees with the take's split", shape(d) + " window " + std::to_string(w));
  return 0;
}
