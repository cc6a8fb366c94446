// Base64 (RFC 4648, standard alphabet, '=' padding), for binary data embedded in text files (data: URIs,
// JSON in HTML pages).
#pragma once

#include <string>
#include <string_view>

namespace bvhtok {
inline namespace base {

/// `bytes` as base64: 4 characters per 3 bytes, the last group padded with '='.
std::string base64_encode(std::string_view bytes);

}  // namespace base
}  // namespace bvhtok
