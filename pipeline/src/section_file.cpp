#include "section_file.hpp"

#include <zlib.h>

#include <algorithm>
#include <cstring>

#include "bvhtok/base/files.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"

namespace bvhtok {
inline namespace pipeline {
namespace detail {

namespace {

constexpr std::uint64_t kMaxSection = std::uint64_t(1) << 36;  // 64 GiB: any larger length is corruption

void put_integer(std::string& out, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out += static_cast<char>((v >> (8 * i)) & 0xff);
}

std::uint64_t get_integer(const std::string& bytes, std::size_t at, int size) {
  std::uint64_t v = 0;
  for (int i = 0; i < size; ++i) v |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes[at + static_cast<std::size_t>(i)])) << (8 * i);
  return v;
}

std::uint32_t crc32_prefix(const std::string& bytes, std::size_t length) {
  uLong crc = crc32(0L, Z_NULL, 0);
  std::size_t done = 0;
  while (done < length) {  // zlib takes uInt lengths
    const uInt chunk = static_cast<uInt>(std::min<std::size_t>(length - done, 1u << 30));
    crc = crc32(crc, reinterpret_cast<const Bytef*>(bytes.data() + done), chunk);
    done += chunk;
  }
  return static_cast<std::uint32_t>(crc);
}

}  // namespace

std::uint32_t crc32_of(const std::string& bytes) { return crc32_prefix(bytes, bytes.size()); }

SectionWriter::SectionWriter(const char (&magic)[8], std::uint32_t version) : bytes_(magic, sizeof magic) {
  put_integer(bytes_, version, 4);
}

void SectionWriter::section(const std::string& bytes) {
  put_integer(bytes_, bytes.size(), 8);
  bytes_ += bytes;
}

Status SectionWriter::write(const std::string& path) {
  put_integer(bytes_, crc32_of(bytes_), 4);
  return write_file_atomically(path, bytes_);
}

Expected<SectionReader> SectionReader::open(const std::string& path, const char (&magic)[8], std::uint32_t max_version,
                                            const std::string& kind) {
  SectionReader r;
  r.path_ = path;
  if (Status s = read_file(path, r.bytes_); !s) return s.error();
  auto fail = [&](std::string why) { return file_error(path, std::move(why)); };
  if (r.bytes_.size() < sizeof magic || std::memcmp(r.bytes_.data(), magic, sizeof magic) != 0)
    return fail("not a bvhtok " + kind + " (it does not start with " + std::string(magic, sizeof magic) + ")");
  if (r.bytes_.size() < sizeof magic + 4 + 4) return fail("truncated: too short for a " + kind);
  // Version first (so a newer file is named as such), then the checksum over everything before it.
  r.version_ = static_cast<std::uint32_t>(get_integer(r.bytes_, sizeof magic, 4));
  if (r.version_ > max_version)
    return fail(kind + " version " + std::to_string(r.version_) + " is newer than this bvhtok reads (" +
                std::to_string(max_version) + ")");
  if (r.version_ == 0) return fail("corrupted: " + kind + " version 0");
  r.end_ = r.bytes_.size() - 4;
  if (get_integer(r.bytes_, r.end_, 4) != crc32_prefix(r.bytes_, r.end_))
    return fail("corrupted or truncated: the CRC-32 checksum does not match the content");
  r.pos_ = sizeof magic + 4;
  return r;
}

Status SectionReader::section(std::string& out, const char* what) {
  if (end_ - pos_ < 8) return file_error(path_, std::string("truncated: the file ends inside the ") + what);
  const std::uint64_t length = get_integer(bytes_, pos_, 8);
  pos_ += 8;
  if (length > kMaxSection || length > end_ - pos_)
    return file_error(path_, std::string("truncated or corrupted: the ") + what + " claims " + std::to_string(length) +
                                  " bytes, " + std::to_string(end_ - pos_) + " remain");
  out.assign(bytes_.data() + pos_, static_cast<std::size_t>(length));
  pos_ += static_cast<std::size_t>(length);
  return {};
}

Status SectionReader::finish() const {
  if (pos_ != end_) return file_error(path_, "corrupted: unexpected bytes after the last section");
  return {};
}

}  // namespace detail
}  // namespace pipeline
}  // namespace bvhtok
