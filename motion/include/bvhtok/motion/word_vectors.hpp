// Word vectors from FastText / word2vec `.vec` text files: an optional "COUNT DIM" header, then one
// `word v1 ... vDIM` line per word. The file is streamed line by line and only the vectors of a
// given vocabulary are kept, so multi-GB files need little memory. Format, the matching rules and
// every rejection: data-spec/word-vectors.md.
//
//   std::vector<std::string> vocabulary = {"yeah", "like", "they"};
//   bvhtok::Expected<bvhtok::WordVectors> v = bvhtok::read_word_vectors("crawl-300d-2M.vec", vocabulary);
//   if (!v) { std::cerr << v.error().to_string() << '\n'; return 1; }  // file:line:column: error: ...
//   const float* row = v->values.data() + k * v->dimension;  // vocabulary[k]'s vector (zeros when !v->found[k])
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "bvhtok/base/error.hpp"

namespace bvhtok {
inline namespace motion {

/// Word vectors for a vocabulary, read from a .vec file.
struct WordVectors {
  int dimension = 0;                 ///< values per word
  std::vector<float> values;         ///< vocabulary.size() x dimension, row k for vocabulary[k]; 0 where not found
  std::vector<std::uint8_t> found;   ///< per vocabulary word: 1 when the file has a vector for it
  std::size_t found_count = 0;       ///< vocabulary words (entries, duplicates included) with found == 1
  std::size_t file_words = 0;        ///< vectors the file holds
};

/// Largest dimension accepted (from the header or the first vector line).
inline constexpr int kMaxWordVectorDimension = 100000;
/// Longest line accepted, in bytes without the line break.
inline constexpr std::size_t kMaxWordVectorLineBytes = std::size_t{16} << 20;

/// Reads `path` and keeps only the vectors of `vocabulary`: vocabulary[k] gets the vector of the
/// first file line whose word equals it exactly, or, when there is none, of the first line whose word
/// equals it after ASCII lower-casing of both. Every line is still checked (value count, finite floats).
/// Errors name `path` and the 1-based line (and column) of the problem; a file without vectors is one.
Expected<WordVectors> read_word_vectors(const std::string& path, const std::vector<std::string>& vocabulary);

}  // namespace motion
}  // namespace bvhtok
