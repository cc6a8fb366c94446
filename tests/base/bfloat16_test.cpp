// bfloat16 rounding (base/bfloat16.hpp): the scalar rule on hand-picked cases, and round_to_bfloat16
// (AVX512_BF16's conversion where the processor has it) giving the scalar rule's bits on every value.
// Stochastic rounding: unbiased over its noise, its noise uniform, the vector loop the scalar rule.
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

TEST_CASE("bfloat16_from_float_stochastic: exact values stay, others round up with probability their fraction") {
  // 1 + 3/8 of an ulp (bfloat16's ulp at 1 is 2^-7): up for noise >= 5/8 of 65536, down below.
  const float value = from_bits(0x3f806000u);
  CHECK(bfloat16_from_float_stochastic(value, 0) == 0x3f80);
  CHECK(bfloat16_from_float_stochastic(value, 0x9fff) == 0x3f80);
  CHECK(bfloat16_from_float_stochastic(value, 0xa000) == 0x3f81);
  CHECK(bfloat16_from_float_stochastic(value, 0xffff) == 0x3f81);
  CHECK(bfloat16_from_float_stochastic(-value, 0xa000) == 0xbf81);  // away from zero, as for a positive value
  for (std::uint32_t noise : {0u, 1u, 0x8000u, 0xffffu}) {
    CHECK(bfloat16_from_float_stochastic(1.f, noise) == 0x3f80);  // exact in bfloat16: never moved
    CHECK(bfloat16_from_float_stochastic(std::numeric_limits<float>::infinity(), noise) == 0x7f80);
    CHECK(bfloat16_from_float_stochastic(-std::numeric_limits<float>::denorm_min(), noise) == 0x8000);
    const std::uint16_t nan = bfloat16_from_float_stochastic(from_bits(0x7f800001u), noise);
    CHECK((nan & 0x7f80) == 0x7f80);
    CHECK((nan & 0x007f) != 0);
  }
  // Over every noise value the mean is the value itself, exactly: the rounding has no bias.
  std::mt19937 random(3);
  for (int trial = 0; trial < 20; ++trial) {
    const float v = std::ldexp(static_cast<float>(random() % 1000000) - 500000.f, -static_cast<int>(random() % 40));
    double sum = 0;
    for (std::uint32_t noise = 0; noise < 65536; ++noise) sum += float_from_bfloat16(bfloat16_from_float_stochastic(v, noise));
    CAPTURE(v);
    CHECK(sum / 65536 == doctest::Approx(static_cast<double>(v)).epsilon(1e-12));
  }
}

TEST_CASE("rounding_noise: 16 uniform bits, repeatable, unrelated between streams and neighbouring indices") {
  CHECK(rounding_noise(5, 123) == rounding_noise(5, 123));
  std::vector<int> histogram(16, 0);
  std::int64_t same_stream_neighbours = 0, other_stream_same = 0;
  const int n = 1 << 16;
  for (int i = 0; i < n; ++i) {
    const std::uint32_t r = rounding_noise(42, static_cast<std::uint64_t>(i));
    REQUIRE(r <= 0xffffu);
    ++histogram[r >> 12];
    same_stream_neighbours += r == rounding_noise(42, static_cast<std::uint64_t>(i) + 1);
    other_stream_same += r == rounding_noise(43, static_cast<std::uint64_t>(i));
  }
  for (int count : histogram) CHECK(std::abs(count - n / 16) < 5 * 64);  // 4096 each, sd 62
  CHECK(same_stream_neighbours < 10);  // 1 expected by chance
  CHECK(other_stream_same < 10);
}

TEST_CASE("round_to_bfloat16_stochastic: the scalar rule with rounding_noise at first_index + i, the same in pieces") {
  std::mt19937 random(11);
  std::vector<float> values(1003);
  for (float& v : values) v = from_bits(static_cast<std::uint32_t>(random()));  // every exponent, NaNs and subnormals too
  std::vector<std::uint16_t> whole(values.size()), pieces(values.size());
  const std::uint64_t stream = 0xfeedfacecafebeefull;
  round_to_bfloat16_stochastic(values.data(), static_cast<std::int64_t>(values.size()), whole.data(), stream, 0);
  std::int64_t wrong = 0;
  for (std::size_t i = 0; i < values.size(); ++i) wrong += whole[i] != bfloat16_from_float_stochastic(values[i], rounding_noise(stream, i));
  CHECK(wrong == 0);
  round_to_bfloat16_stochastic(values.data(), 17, pieces.data(), stream, 0);
  round_to_bfloat16_stochastic(values.data() + 17, 500, pieces.data() + 17, stream, 17);
  round_to_bfloat16_stochastic(values.data() + 517, static_cast<std::int64_t>(values.size()) - 517, pieces.data() + 517, stream, 517);
  CHECK(pieces == whole);
}
