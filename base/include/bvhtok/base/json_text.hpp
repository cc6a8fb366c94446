// JSON in bvhtok's files. Writing: strings that are still not UTF-8 (a file name from an old archive)
// have their stray bytes written as U+FFFD instead of aborting (see utf8.hpp). Reading: whole numbers
// read strictly, never converted with rounding or wrapping (1.5, 1e30 or 2^31 into an int). Header-only;
// the modules that read and write JSON link nlohmann-json themselves.
#pragma once

#include <nlohmann/json.hpp>
#include <algorithm>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace bvhtok {
inline namespace base {

/// `value` as JSON text, `indent` spaces per level (-1: on one line), never throwing on bad UTF-8.
inline std::string json_text(const nlohmann::json& value, int indent = -1) {
  return value.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

/// True when `value` is a JSON integer (not 1.5, not 1e30, not a string) from `low` to `high`.
inline bool is_whole_number(const nlohmann::json& value, long long low, long long high) {
  if (value.is_number_unsigned()) {
    const auto u = value.get<unsigned long long>();
    return u <= static_cast<unsigned long long>(std::numeric_limits<long long>::max()) && static_cast<long long>(u) >= low &&
           static_cast<long long>(u) <= high;
  }
  if (!value.is_number_integer()) return false;
  const long long v = value.get<long long>();
  return v >= low && v <= high;
}

/// `value` as a T when it is a whole number from `low` to `high` (by default T's range, at most that of
/// long long); anything else throws nlohmann's out_of_range, which the readers report as a malformed file.
template <class T = int>
T whole_number(const nlohmann::json& value, long long low = std::numeric_limits<T>::min(),
               long long high = static_cast<long long>(std::min<unsigned long long>(std::numeric_limits<T>::max(),
                                                                                  std::numeric_limits<long long>::max()))) {
  if (!is_whole_number(value, low, high))
    throw nlohmann::json::out_of_range::create(406, "expected a whole number from " + std::to_string(low) + " to " + std::to_string(high) +
                                                        ", found " + json_text(value), &value);
  return static_cast<T>(value.is_number_unsigned() ? static_cast<long long>(value.get<unsigned long long>()) : value.get<long long>());
}

/// `value` as an unsigned 64-bit number (a hash, a byte count: all of 0 .. 2^64-1), when it is a JSON
/// integer that is not negative; anything else throws as whole_number does.
inline std::uint64_t unsigned_number(const nlohmann::json& value) {
  if (value.is_number_unsigned()) return value.get<std::uint64_t>();
  if (value.is_number_integer() && value.get<long long>() >= 0) return static_cast<std::uint64_t>(value.get<long long>());
  throw nlohmann::json::out_of_range::create(406, "expected a whole number from 0 to 2^64-1, found " + json_text(value), &value);
}

/// Every element of the JSON array `values` as whole_number<T>.
template <class T = int>
std::vector<T> whole_numbers(const nlohmann::json& values) {
  if (!values.is_array()) throw nlohmann::json::out_of_range::create(406, "expected an array of whole numbers", &values);
  std::vector<T> out;
  out.reserve(values.size());
  for (const nlohmann::json& v : values) out.push_back(whole_number<T>(v));
  return out;
}

}  // namespace base
}  // namespace bvhtok
