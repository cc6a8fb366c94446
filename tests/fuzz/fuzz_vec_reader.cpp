// libFuzzer harness for the word-vector reader (read_word_vectors, motion/src/word_vectors.cpp;
// format and rules in data-spec/word-vectors.md). Build and run with `scripts/fuzz.sh SECONDS vec`;
// seeds are in tests/fuzz/vec_seeds/, the dictionary in tests/fuzz/vec.dict.
//
// read_word_vectors only takes a path: each input is written to an anonymous memfd (memfd_create)
// and read as "/proc/self/fd/N". The vocabulary is fixed: words of the seeds in several spellings
// (exact and case-folded matches), a repeated word, an empty word and one no file has. Expect a
// few thousand executions per second: a small file is read in one small block.
//
// Per input:
//   1. read_word_vectors. On failure: the error names the path, has a message, a line >= 0 and a
//      column >= 0.
//   2. On success: dimension in [1, kMaxWordVectorDimension], at least one file word, values holds
//      vocabulary x dimension floats, all finite; found has one flag per word and found_count is
//      their sum; rows of words not found are zero; repeats of a word have the same flag and row;
//      words equal after ASCII lower-casing are all found or all not found (a file word matching
//      one matches the others at least by folding).
// Any violated check prints what differed and aborts, which libFuzzer reports as a crash.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "bvhtok/motion/word_vectors.hpp"
#include "fuzz_files.hpp"
#include "fuzz_check.hpp"

namespace {

using fuzz_check::fail;

const std::vector<std::string>& vocabulary() {
  static const std::vector<std::string> words = {"yeah", "Yeah", "like", "they", "the", "THE", "yeah", "",
                                                 "a",    "\xc3\xa9t\xc3\xa9", "zzz-not-in-any-file", "</s>"};
  return words;
}

std::string lower(const std::string& s) {
  std::string out = s;
  for (char& c : out)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return out;
}

std::string shape(const bvhtok::WordVectors& v) {
  return "dimension=" + std::to_string(v.dimension) + " values=" + std::to_string(v.values.size()) +
         " found=" + std::to_string(v.found.size()) + " found_count=" + std::to_string(v.found_count) +
         " file_words=" + std::to_string(v.file_words);
}

void check(const bvhtok::WordVectors& v) {
  const std::vector<std::string>& words = vocabulary();
  const std::size_t n = words.size();
  if (v.dimension < 1 || v.dimension > bvhtok::kMaxWordVectorDimension) fail("dimension out of range", shape(v));
  const std::size_t dim = static_cast<std::size_t>(v.dimension);
  if (v.file_words < 1) fail("success without a vector", shape(v));
  if (v.values.size() != n * dim) fail("values.size() != vocabulary x dimension", shape(v));
  if (v.found.size() != n) fail("found.size() != vocabulary size", shape(v));
  std::size_t count = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (v.found[k] > 1) fail("found flag not 0 or 1", shape(v));
    count += v.found[k];
  }
  if (count != v.found_count) fail("found_count is not the number of found flags", shape(v));
  if (v.found_count > v.file_words * n) fail("more words found than the file could match", shape(v));
  for (std::size_t i = 0; i < v.values.size(); ++i)
    if (!std::isfinite(v.values[i])) fail("a value is not finite", shape(v) + " at " + std::to_string(i));
  for (std::size_t k = 0; k < n; ++k) {
    const float* row = v.values.data() + k * dim;
    if (!v.found[k])
      for (std::size_t j = 0; j < dim; ++j)
        if (row[j] != 0.0f) fail("a word that was not found has a non-zero row", shape(v) + " word " + std::to_string(k));
    for (std::size_t m = 0; m < k; ++m) {
      if (words[m] == words[k] &&
          (v.found[m] != v.found[k] || std::memcmp(v.values.data() + m * dim, row, dim * sizeof(float)) != 0))
        fail("a repeated vocabulary word got another flag or row", shape(v) + " words " + std::to_string(m) + ", " + std::to_string(k));
      if (lower(words[m]) == lower(words[k]) && v.found[m] != v.found[k])
        fail("words equal after lower-casing differ in found", shape(v) + " words " + std::to_string(m) + ", " + std::to_string(k));
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static fuzz_files::MemFile file("bvhtok-fuzz-vec");
  file.write(data, size);
  const bvhtok::Expected<bvhtok::WordVectors> v = bvhtok::read_word_vectors(file.path(), vocabulary());
  if (!v) {
    fuzz_check::check_error(v.error(), file.path(), "read_word_vectors");
    return 0;
  }
  check(*v);
  return 0;
}
