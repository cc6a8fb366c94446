// Reading a decimal number from text, exactly as std::from_chars does, but faster on the numbers
// motion files are made of ("-12.345678": a sign, a few digits, a point, a few more).
//
// Such a number is m / 10^k with an integer m of at most 53 bits and k <= 22. Both m and 10^k are
// exact doubles then, and IEEE division rounds their quotient correctly, so the result is the
// correctly rounded value, bit for bit what std::from_chars returns (Clinger's fast path, as in
// fast_float). Anything else (an exponent, more than 19 digits, inf, nan, a malformed token) goes to
// std::from_chars itself.
#pragma once

#include <charconv>
#include <cstdint>
#include <system_error>

namespace bvhtok {
inline namespace base {

namespace detail {
// 10^0 .. 10^22: the powers of ten a double holds exactly.
inline constexpr double kExactPowersOfTen[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                                 1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                                 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
inline bool is_decimal_digit(char c) { return static_cast<unsigned char>(c - '0') <= 9; }
}  // namespace detail

// Parses a double from [first, last) with std::from_chars's grammar and result (chars_format::general:
// an optional '-', digits with an optional '.', an optional exponent; "inf" and "nan"). Returns what
// std::from_chars returns: the end of the number and errc() on success, first and errc::invalid_argument
// when no number starts at first, errc::result_out_of_range when it overflows.
inline std::from_chars_result parse_decimal(const char* first, const char* last, double& value) {
  const char* p = first;
  const bool negative = p < last && *p == '-';
  if (negative) ++p;
  std::uint64_t mantissa = 0;
  const char* const int_begin = p;
  while (p < last && detail::is_decimal_digit(*p)) mantissa = mantissa * 10 + static_cast<unsigned>(*p++ - '0');
  const long int_digits = p - int_begin;
  long fraction_digits = 0;
  if (p < last && *p == '.') {
    const char* const fraction_begin = ++p;
    while (p < last && detail::is_decimal_digit(*p)) mantissa = mantissa * 10 + static_cast<unsigned>(*p++ - '0');
    fraction_digits = p - fraction_begin;
  }
  const long digits = int_digits + fraction_digits;
  const bool exponent = p < last && (*p == 'e' || *p == 'E');
  // 19 digits cannot overflow the 64-bit mantissa; 2^53 keeps it an exact double.
  if (digits == 0 || digits > 19 || fraction_digits > 22 || exponent || mantissa > (std::uint64_t{1} << 53))
    return std::from_chars(first, last, value);
  const double magnitude = static_cast<double>(mantissa) / detail::kExactPowersOfTen[fraction_digits];
  value = negative ? -magnitude : magnitude;
  return {p, std::errc()};
}

}  // namespace base
}  // namespace bvhtok
