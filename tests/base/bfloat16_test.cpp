// bfloat16 rounding (base/bfloat16.hpp): the scalar rule on hand-picked cases, and round_to_bfloat16
// (AVX512_BF16's conversion where the processor has it) giving the scalar rule's bits on every value.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "bvhtok/base/bfloat16.hpp"

using namespace bvhtok;

namespace {
float from_bits(std::uint32_t bits) {
  float value;
  std::memcpy(&value, &bits, sizeof value);
  return value;
}
}  // namespace

TEST_CASE("bfloat16_from_float rounds to nearest even, keeps NaN a NaN and makes subnormals zero of their sign") {
  CHECK(bfloat16_from_float(1.f) == 0x3f80);
  CHECK(bfloat16_from_float(-2.f) == 0xc000);
  CHECK(bfloat16_from_float(from_bits(0x3f808000u)) == 0x3f80);  // a tie, down to the even 0x3f80
  CHECK(bfloat16_from_float(from_bits(0x3f818000u)) == 0x3f82);  // a tie, up to the even 0x3f82
  CHECK(bfloat16_from_float(from_bits(0x3f808001u)) == 0x3f81);  // just above the tie
  CHECK(bfloat16_from_float(std::numeric_limits<float>::infinity()) == 0x7f80);
  CHECK(bfloat16_from_float(std::numeric_limits<float>::max()) == 0x7f80);  // rounds up to infinity
  CHECK(bfloat16_from_float(from_bits(0x7f7f7fffu)) == 0x7f7f);           // the largest finite bfloat16
  CHECK(bfloat16_from_float(std::numeric_limits<float>::denorm_min()) == 0x0000);
  CHECK(bfloat16_from_float(-std::numeric_limits<float>::denorm_min()) == 0x8000);
  const std::uint16_t nan = bfloat16_from_float(from_bits(0x7f800001u));  // a NaN that plain rounding would make infinite
  CHECK((nan & 0x7f80) == 0x7f80);
  CHECK((nan & 0x007f) != 0);
  for (float v : {1.f, -0.375f, std::ldexp(1.f, -100), 65536.f, -160.f}) CHECK(float_from_bfloat16(bfloat16_from_float(v)) == v);  // exact in bfloat16
}

TEST_CASE("round_to_bfloat16 gives bfloat16_from_float's bits for every value, in the vector part and in the tail") {
  std::mt19937 random(31);
  std::vector<float> values(10007);
  for (float& v : values) v = from_bits(static_cast<std::uint32_t>(random()));  // every exponent, NaNs and subnormals too
  const float specials[] = {0.f, -0.f, from_bits(0x3f808000u), from_bits(0x3f818000u), from_bits(0x7f800001u),
                            std::numeric_limits<float>::infinity(), std::numeric_limits<float>::denorm_min()};
  std::memcpy(values.data() + 5, specials, sizeof specials);                        // inside the first 32
  std::memcpy(values.data() + values.size() - 7, specials, sizeof specials);       // in the tail
  std::vector<std::uint16_t> got(values.size());
  round_to_bfloat16(values.data(), static_cast<std::int64_t>(values.size()), got.data());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < values.size(); ++i) {
    const std::uint16_t expected = bfloat16_from_float(values[i]);
    const bool both_nan = std::isnan(values[i]) && (got[i] & 0x7fff) > 0x7f80 && (expected & 0x7fff) > 0x7f80;
    if (got[i] != expected && !both_nan) ++differ;
  }
  CHECK(differ == 0);
  CHECK(std::count_if(values.begin(), values.end(), [](float v) { return std::isnan(v); }) > 10);
}

TEST_CASE("round_to_bfloat16 writes exactly `count` values for every count, the masked tail included") {
  std::mt19937 random(7);
  std::vector<float> values(80);
  for (float& v : values) v = std::ldexp(static_cast<float>(random() % 20001) - 10000.0f, -7);
  for (std::int64_t count = 0; count <= 72; ++count) {
    CAPTURE(count);
    std::vector<std::uint16_t> got(static_cast<std::size_t>(count) + 8, 0xabcd);
    round_to_bfloat16(values.data(), count, got.data());
    std::int64_t wrong = 0, overwritten = 0;
    for (std::int64_t i = 0; i < count; ++i) wrong += got[i] != bfloat16_from_float(values[i]);
    for (std::size_t i = static_cast<std::size_t>(count); i < got.size(); ++i) overwritten += got[i] != 0xabcd;
    CHECK(wrong == 0);
    CHECK(overwritten == 0);
  }
}
