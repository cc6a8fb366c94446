#include "bvhtok/motion/npy.hpp"

#include <cstdint>
#include <cstring>
#include <limits>

#include "bvhtok/skeleton/atomic_file.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"

namespace bvhtok {

namespace {
constexpr char kMagic[] = "\x93NUMPY";
constexpr std::size_t kMagicSize = 6;

std::string shape_text(const std::vector<std::size_t>& shape) {  // numpy's repr: "(5,)", "(2, 3)"
  std::string out = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) out += (i > 0 ? ", " : "") + std::to_string(shape[i]);
  if (shape.size() == 1) out += ",";
  return out + ")";
}

// The value that follows 'key': in the header dict, or an empty view.
std::string_view dict_value(std::string_view header, std::string_view key) {
  const std::string quoted = "'" + std::string(key) + "'";
  std::size_t at = header.find(quoted);
  if (at == std::string_view::npos) return {};
  at = header.find(':', at + quoted.size());
  if (at == std::string_view::npos) return {};
  ++at;
  while (at < header.size() && header[at] == ' ') ++at;
  std::size_t end = at;
  if (at < header.size() && header[at] == '(') end = header.find(')', at) + 1;
  else if (at < header.size() && header[at] == '\'') end = header.find('\'', at + 1) + 1;
  else while (end < header.size() && header[end] != ',' && header[end] != '}') ++end;
  if (end == 0 || end > header.size()) return {};
  return header.substr(at, end - at);
}
}  // namespace

Status write_npy(const std::string& path, const std::vector<std::size_t>& shape, const float* data) {
  std::size_t count = 1;
  for (std::size_t d : shape) count *= d;
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': " + shape_text(shape) + ", }";
  const std::size_t unpadded = kMagicSize + 2 + 2 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header += '\n';
  std::string out(kMagic, kMagicSize);
  out += '\x01';
  out += '\x00';
  out += static_cast<char>(header.size() & 0xff);
  out += static_cast<char>((header.size() >> 8) & 0xff);
  out += header;
  static_assert(sizeof(float) == 4, "float32 expected");
  out.append(reinterpret_cast<const char*>(data), count * sizeof(float));  // x86/ARM: little-endian
  return write_file_atomically(path, out);
}

Expected<NpyArray> read_npy(const std::string& path) {
  std::string bytes;
  if (Status s = read_file(path, bytes); !s) return s.error();
  auto fail = [&](const std::string& why) { return Error{path, 0, 0, why}; };
  if (bytes.size() < 10 || bytes.compare(0, kMagicSize, kMagic, kMagicSize) != 0)
    return fail("not a .npy file (bad magic)");
  const int major = static_cast<unsigned char>(bytes[6]);
  std::size_t header_len = 0, offset = 0;
  if (major == 1) {
    header_len = static_cast<unsigned char>(bytes[8]) | (static_cast<std::size_t>(static_cast<unsigned char>(bytes[9])) << 8);
    offset = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) return fail("truncated .npy header");
    for (int i = 0; i < 4; ++i) header_len |= static_cast<std::size_t>(static_cast<unsigned char>(bytes[8 + i])) << (8 * i);
    offset = 12;
  } else {
    return fail("unsupported .npy format version " + std::to_string(major));
  }
  if (bytes.size() < offset + header_len) return fail("truncated .npy header");
  const std::string_view header(bytes.data() + offset, header_len);
  const std::string_view descr = dict_value(header, "descr");
  std::size_t item = 0;
  if (descr == "'<f4'") item = 4;
  else if (descr == "'<f8'") item = 8;
  else return fail("unsupported dtype " + std::string(descr) + ": expected float32 ('<f4') or float64 ('<f8')");
  if (dict_value(header, "fortran_order") != "False") return fail("Fortran-order arrays are not supported");
  std::string_view shape = dict_value(header, "shape");
  if (shape.size() < 2) return fail("no shape in the .npy header");
  NpyArray array;
  std::size_t count = 1;
  for (std::size_t i = 1; i + 1 < shape.size();) {
    while (i + 1 < shape.size() && (shape[i] == ' ' || shape[i] == ',')) ++i;
    if (i + 1 >= shape.size()) break;
    std::size_t value = 0, digits = 0;
    while (i + 1 < shape.size() && shape[i] >= '0' && shape[i] <= '9') {
      if (value > (std::numeric_limits<std::size_t>::max() - 9) / 10) return fail("shape too large");
      value = value * 10 + static_cast<std::size_t>(shape[i++] - '0');
      ++digits;
    }
    if (digits == 0) return fail("malformed shape " + std::string(shape));
    if (value != 0 && count > std::numeric_limits<std::size_t>::max() / value) return fail("shape too large");
    count *= value;
    array.shape.push_back(value);
  }
  const std::size_t body = bytes.size() - offset - header_len;
  if (count > body / item || body != count * item)
    return fail("data size " + std::to_string(body) + " bytes does not match shape " + std::string(shape) + " of " +
                std::to_string(item) + "-byte values");
  array.data.resize(count);
  const char* p = bytes.data() + offset + header_len;
  if (item == 4) {
    std::memcpy(array.data.data(), p, count * 4);
  } else {
    for (std::size_t i = 0; i < count; ++i) {
      double v;
      std::memcpy(&v, p + 8 * i, 8);
      array.data[i] = static_cast<float>(v);
    }
  }
  return array;
}

}  // namespace bvhtok
