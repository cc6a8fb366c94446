// The container shared by model files and prior files: an 8-byte magic, a u32 version, then
// length-prefixed sections (u64 byte count + bytes), then a CRC-32 of everything before it; all
// integers little-endian. Reading checks every length against what remains, so a truncated or
// corrupted file is an error naming the file, never a crash.
#pragma once

#include <cstdint>
#include <string>

#include "bvhtok/base/error.hpp"

namespace bvhtok {
inline namespace pipeline {
namespace detail {

/// Builds a container in memory, then writes it atomically.
class SectionWriter {
 public:
  SectionWriter(const char (&magic)[8], std::uint32_t version);
  void section(const std::string& bytes);
  /// Appends the checksum and writes the file (temporary file + rename).
  Status write(const std::string& path);

 private:
  std::string bytes_;
};

/// Reads a container's sections in order.
class SectionReader {
 public:
  /// Reads `path` and checks the magic (`kind` names the file kind in messages: "model file"), the
  /// version (1..max_version) and the checksum.
  static Expected<SectionReader> open(const std::string& path, const char (&magic)[8], std::uint32_t max_version,
                                      const std::string& kind);
  std::uint32_t version() const { return version_; }
  /// The next section; `what` names it in the error when the file ends inside it.
  Status section(std::string& out, const char* what);
  /// An error unless every section has been read.
  Status finish() const;
  const std::string& path() const { return path_; }

 private:
  std::string bytes_, path_;
  std::size_t pos_ = 0, end_ = 0;
  std::uint32_t version_ = 0;
};

/// CRC-32 (zlib's) of `bytes`.
std::uint32_t crc32_of(const std::string& bytes);

}  // namespace detail
}  // namespace pipeline
}  // namespace bvhtok
