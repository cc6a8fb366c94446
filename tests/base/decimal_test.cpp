// parse_decimal gives exactly what std::from_chars gives: the same bits, the same end, the same error,
// on hand-picked edge cases, on random decimals around the fast path's limits, and on every token of
// the real BVH files.
#include <doctest/doctest.h>

#include <charconv>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "bvhtok/base/decimal.hpp"
#include "test_support.hpp"

using namespace bvhtok;

namespace {

std::uint64_t bits_of(double v) {
  std::uint64_t b = 0;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

std::string exact(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

// True when parse_decimal and std::from_chars agree on `text` in every respect; reports the first
// disagreement.
bool agrees_with_from_chars(const std::string& text) {
  const char* first = text.data();
  const char* last = first + text.size();
  double ours = 12345.0, theirs = 12345.0;  // the same value left in place when parsing fails
  const auto a = parse_decimal(first, last, ours);
  const auto b = std::from_chars(first, last, theirs);
  const bool same = a.ptr == b.ptr && a.ec == b.ec && bits_of(ours) == bits_of(theirs);
  if (!same)
    MESSAGE("'" << text << "': parse_decimal gives " << exact(ours) << " ending at " << (a.ptr - first)
                << ", from_chars " << exact(theirs) << " ending at " << (b.ptr - first));
  return same;
}

}  // namespace

TEST_CASE("parse_decimal agrees with from_chars on edge cases") {
  const char* cases[] = {
      "0", "-0", "0.0", "-0.000", "5.", "-5.", ".5", "-.5", ".", "-.", "-", "", "+1", "--1", "1.2.3", "1.5x",
      "1e5", "1.5e-3", "1.5E+3", "1.5e", "1e400", "-1e400", "1e-400", "inf", "-inf", "nan", "infinity", "0x1p3",
      "123456789", "9007199254740992", "9007199254740993", "18446744073709551615", "18446744073709551616",
      "1234567890123456789", "12345678901234567890", "0.1", "0.2", "0.3", "2.2250738585072014e-308",
      "0.0000000000000000000001", "0.00000000000000000000001", "1.7976931348623157e308", "1.00000000000000011102",
      "0.1234567890123456789", "00000000000000000001.5", "-12.345678", "179.99999999999997", "  1", "1 2", "1\n",
  };
  for (const char* c : cases) CHECK(agrees_with_from_chars(c));
}

TEST_CASE("parse_decimal agrees with from_chars on random decimals around the fast path's limits") {
  std::mt19937_64 rng(20261223);
  std::uniform_int_distribution<int> digit(0, 9), length(0, 21), coin(0, 3);
  int disagreements = 0;
  for (int n = 0; n < 200000; ++n) {
    std::string text;
    if (coin(rng) == 0) text += '-';
    const int whole = length(rng), fraction = length(rng);
    for (int i = 0; i < whole; ++i) text += static_cast<char>('0' + digit(rng));
    if (coin(rng) != 0) {
      text += '.';
      for (int i = 0; i < fraction; ++i) text += static_cast<char>('0' + digit(rng));
    }
    if (coin(rng) == 0) text += "e" + std::to_string(digit(rng) - 5);
    if (coin(rng) == 0) text += ' ';
    if (!agrees_with_from_chars(text) && ++disagreements > 5) break;
  }
  CHECK(disagreements == 0);
}

TEST_CASE("parse_decimal agrees with from_chars on every token of the real BVH files") {
  std::vector<std::string> files;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(BVHTOK_SHARED_DATA))
    if (entry.path().extension() == ".bvh") files.push_back(entry.path().string());
  REQUIRE(files.size() >= 6);
  std::size_t tokens = 0, disagreements = 0;
  for (const std::string& path : files) {
    std::ifstream in(path, std::ios::binary);
    REQUIRE(in);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::size_t pos = 0;
    while (pos < text.size()) {
      const std::size_t start = text.find_first_not_of(" \t\r\n", pos);
      if (start == std::string::npos) break;
      pos = text.find_first_of(" \t\r\n", start);
      if (pos == std::string::npos) pos = text.size();
      ++tokens;
      if (!agrees_with_from_chars(text.substr(start, pos - start))) ++disagreements;
    }
  }
  MESSAGE(tokens << " tokens of " << files.size() << " files");
  CHECK(tokens > 100000);
  CHECK(disagreements == 0);
}
