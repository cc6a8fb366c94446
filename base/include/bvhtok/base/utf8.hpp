// Text that is not UTF-8. Inputs come from everywhere (a transcript saved as Latin-1, a joint name
// typed in Windows-1252, a file name from an old archive), and every JSON file bvhtok writes must be
// UTF-8. The rule (data-spec/text.md): names and words read from files are made UTF-8 where they are
// read, each byte that is not part of a valid UTF-8 sequence taken as a Latin-1 character (0xE9 ->
// "é"); a string written to JSON that is still not UTF-8 (a file name) has such bytes replaced by
// U+FFFD. Nothing aborts.
#pragma once

#include <string>
#include <string_view>

namespace bvhtok {
inline namespace base {

/// True when `text` is well-formed UTF-8 (no overlong forms, surrogates or code points past U+10FFFF).
bool is_utf8(std::string_view text);

/// `text` with each byte that is not part of a well-formed UTF-8 sequence read as Latin-1 and encoded
/// as UTF-8; valid UTF-8 is kept as it is (so the function is idempotent).
std::string utf8_from_mixed(std::string_view text);

/// UTF-16 `bytes` (big- or little-endian, without the byte-order mark) as UTF-8. An unpaired
/// surrogate, or a last odd byte, becomes U+FFFD.
std::string utf8_from_utf16(std::string_view bytes, bool big_endian);

/// Appends code point `c` (at most U+10FFFF, not a surrogate) to `out` as UTF-8.
void append_utf8(std::string& out, char32_t c);

/// `text` with the ASCII letters A-Z made lower case; every other byte (UTF-8 included) unchanged.
std::string ascii_lower(std::string_view text);

}  // namespace base
}  // namespace bvhtok
