#include "bvhtok/motion/npy.hpp"

#include <algorithm>
#include <fstream>
#include <functional>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <limits>
#include <utility>

#include "bvhtok/base/files.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"

namespace bvhtok {
inline namespace motion {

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

namespace {
// The full header (magic .. '\n') for `descr` and `shape`, padded to a multiple of 64 bytes and to
// at least `min_size` bytes.
std::string npy_header(const std::string& descr, const std::vector<std::size_t>& shape, std::size_t min_size = 0) {
  std::string dict = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': " + shape_text(shape) + ", }";
  std::size_t total = kMagicSize + 4 + dict.size() + 1;
  std::size_t padded = std::max((total + 63) / 64 * 64, (min_size + 63) / 64 * 64);
  dict.append(padded - total, ' ');
  dict += '\n';
  std::string out(kMagic, kMagicSize);
  out += '\x01';
  out += '\x00';
  out += static_cast<char>(dict.size() & 0xff);
  out += static_cast<char>((dict.size() >> 8) & 0xff);
  return out + dict;
}
constexpr std::size_t kStreamHeaderSize = 192;  // room for any row count
}  // namespace

NpyStreamWriter::NpyStreamWriter(std::string path, std::string descr, std::vector<std::size_t> row_shape)
    : path_(std::move(path)), descr_(std::move(descr)), row_shape_(std::move(row_shape)) {
  item_size_ = descr_ == "<i2" ? 2 : 4;
  row_bytes_ = item_size_;
  for (std::size_t d : row_shape_) row_bytes_ *= d;
}

NpyStreamWriter::~NpyStreamWriter() = default;  // an unfinished file_ removes its temporary

Status NpyStreamWriter::flush() {
  Status s = file_->write(pending_);
  pending_.clear();
  if (!s) failed_ = true;
  return s;
}

Status NpyStreamWriter::append(const void* data, std::size_t rows) {
  if (failed_) return file_error(path_, "write failed earlier");
  if (!file_) {
    Expected<OutputFile> file = OutputFile::create(path_);
    if (!file) {
      failed_ = true;
      return file.error();
    }
    file_.emplace(std::move(file).value());
    pending_.assign(kStreamHeaderSize, ' ');
  }
  pending_.append(static_cast<const char*>(data), rows * row_bytes_);
  rows_ += rows;
  return pending_.size() >= (1u << 20) ? flush() : Status{};
}

Status NpyStreamWriter::finish() {
  if (!file_)
    if (Status s = append(nullptr, 0); !s) return s;
  if (failed_) return file_error(path_, "write failed earlier");
  std::vector<std::size_t> shape = {rows_};
  shape.insert(shape.end(), row_shape_.begin(), row_shape_.end());
  const std::string header = npy_header(descr_, shape, kStreamHeaderSize);
  if (header.size() != kStreamHeaderSize) return file_error(path_, "header too long");
  if (Status s = flush(); !s) return s;
  if (Status s = file_->write_at(0, header); !s) return s;
  Status s = file_->commit();
  file_.reset();
  return s;
}

Status write_npy(const std::string& path, const std::vector<std::size_t>& shape, const float* data) {
  std::size_t count = 1;
  for (std::size_t d : shape) count *= d;
  std::string out = npy_header("<f4", shape);
  static_assert(sizeof(float) == 4, "float32 expected");
  out.append(reinterpret_cast<const char*>(data), count * sizeof(float));  // x86/ARM: little-endian
  return write_file_atomically(path, out);
}

namespace {

// A .npy file's shape, dtype and data bytes, checked against each other.
struct RawNpy {
  std::vector<std::size_t> shape;
  std::string descr;  // "<f4", ...
  std::size_t count = 0, item = 0;
  FileBytes bytes;  // the whole file, read(2) onto huge pages (see read_file); empty for headers only
  std::size_t data_offset = 0;
};

// Where the header text starts and how long it is, from the first 10 (format 1) or 12 bytes
// (formats 2, 3) of a .npy file whose magic has been checked.
std::pair<std::size_t, std::size_t> header_extent(std::string_view bytes) {
  auto byte = [&](std::size_t i) { return static_cast<std::size_t>(static_cast<unsigned char>(bytes[i])); };
  if (bytes[6] == 1) return {10, byte(8) | byte(9) << 8};
  std::size_t length = 0;
  for (std::size_t i = 0; i < 4; ++i) length |= byte(8 + i) << (8 * i);
  return {12, length};
}

// Parses the header at the start of `bytes` (at least the whole header) of a file of `file_size`
// bytes: shape, dtype and where the data starts, checked against the file size.
Status parse_npy_header(const std::string& path, std::string_view bytes, std::size_t file_size, RawNpy& raw) {
  auto fail = [&](const std::string& why) -> Status { return file_error(path, why); };
  if (bytes.size() < 10 || bytes.compare(0, kMagicSize, std::string_view(kMagic, kMagicSize)) != 0)
    return fail("not a .npy file (bad magic)");
  const int major = static_cast<unsigned char>(bytes[6]);
  if (major != 1 && major != 2 && major != 3) return fail("unsupported .npy format version " + std::to_string(major));
  if (major != 1 && bytes.size() < 12) return fail("truncated .npy header");
  const auto [offset, header_len] = header_extent(bytes);
  if (bytes.size() < offset + header_len) return fail("truncated .npy header");
  const std::string_view header(bytes.data() + offset, header_len);
  const std::string_view descr = dict_value(header, "descr");
  if (descr == "'<f4'" || descr == "'<i4'") raw.item = 4;
  else if (descr == "'<f8'") raw.item = 8;
  else if (descr == "'<i2'") raw.item = 2;
  else return fail("unsupported dtype " + std::string(descr) + ": expected '<f4', '<f8', '<i2' or '<i4'");
  raw.descr = std::string(descr.substr(1, descr.size() - 2));
  if (dict_value(header, "fortran_order") != "False") return fail("Fortran-order arrays are not supported");
  std::string_view shape = dict_value(header, "shape");
  if (shape.size() < 2) return fail("no shape in the .npy header");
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
    raw.shape.push_back(value);
  }
  const std::size_t body = file_size - offset - header_len;
  if (count > body / raw.item || body != count * raw.item)
    return fail("data size " + std::to_string(body) + " bytes does not match shape " + std::string(shape) + " of " +
                std::to_string(raw.item) + "-byte values");
  raw.count = count;
  raw.data_offset = offset + header_len;
  return {};
}

Expected<RawNpy> read_raw_npy(const std::string& path) {
  RawNpy raw;
  if (Status s = read_file(path, raw.bytes); !s) return s.error();
  if (Status s = parse_npy_header(path, raw.bytes.view(), raw.bytes.size(), raw); !s) return s.error();
  return raw;
}

template <class T>
Expected<NpyIntArray<T>> read_npy_integers(const std::string& path, const char* descr) {
  Expected<RawNpy> raw = read_raw_npy(path);
  if (!raw) return raw.error();
  if (raw->descr != descr)
    return file_error(path, "dtype '" + raw->descr + "': expected '" + descr + "'");
  NpyIntArray<T> array;
  array.shape = raw->shape;
  array.data.resize(raw->count);
  std::memcpy(array.data.data(), raw->bytes.data() + raw->data_offset, raw->count * sizeof(T));
  return array;
}

}  // namespace

Expected<NpyArray> read_npy(const std::string& path) {
  Expected<RawNpy> raw = read_raw_npy(path);
  if (!raw) return raw.error();
  if (raw->descr != "<f4" && raw->descr != "<f8")
    return file_error(path, "unsupported dtype '" + raw->descr + "': expected float32 ('<f4') or float64 ('<f8')");
  NpyArray array;
  array.shape = raw->shape;
  array.data.resize(raw->count);
  const char* p = raw->bytes.data() + raw->data_offset;
  if (raw->item == 4) {
    std::memcpy(array.data.data(), p, raw->count * 4);
  } else {
    for (std::size_t i = 0; i < raw->count; ++i) {
      double v;
      std::memcpy(&v, p + 8 * i, 8);
      array.data[i] = static_cast<float>(v);
    }
  }
  return array;
}

Expected<NpyIntArray<std::int16_t>> read_npy_int16(const std::string& path) {
  return read_npy_integers<std::int16_t>(path, "<i2");
}
Expected<NpyIntArray<std::int32_t>> read_npy_int32(const std::string& path) {
  return read_npy_integers<std::int32_t>(path, "<i4");
}

namespace {
// The rows `keep` selects of a C-order array of dtype `descr` (bytes, row after row), its shape with
// shape[0] = rows kept, and the file's row count; only those rows are read.
struct SelectedRows {
  std::vector<std::size_t> shape;
  std::vector<char> bytes;
  std::size_t total_rows = 0;
};

Expected<SelectedRows> read_selected_rows(const std::string& path, const std::function<bool(std::size_t)>& keep,
                                          const char* descr) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return file_error(path, "cannot open for reading");
  remember_input(path);
  in.seekg(0, std::ios::end);
  const std::size_t file_size = static_cast<std::size_t>(in.tellg());
  in.seekg(0);
  std::string prefix(std::min<std::size_t>(file_size, 12), '\0');
  in.read(prefix.data(), static_cast<std::streamsize>(prefix.size()));
  if (prefix.size() >= 12 && prefix.compare(0, kMagicSize, std::string(kMagic, kMagicSize)) == 0) {
    const auto [offset, header_len] = header_extent(prefix);  // then read the whole header
    prefix.resize(std::min(file_size, offset + header_len));
    in.seekg(0);
    in.read(prefix.data(), static_cast<std::streamsize>(prefix.size()));
  }
  RawNpy raw;
  if (Status s = parse_npy_header(path, prefix, file_size, raw); !s) return s.error();
  if (raw.descr != descr) return file_error(path, "dtype '" + raw.descr + "': expected '" + descr + "'");
  if (raw.shape.empty()) return file_error(path, "a 0-dimensional array has no rows");
  SelectedRows out;
  out.total_rows = raw.shape[0];
  out.shape = raw.shape;
  out.shape[0] = 0;
  const std::size_t row_bytes = out.total_rows > 0 ? raw.count / out.total_rows * raw.item : 0;
  std::size_t position = static_cast<std::size_t>(-1);  // where the stream is; consecutive rows need no seek
  for (std::size_t r = 0; r < out.total_rows; ++r) {
    if (!keep(r)) continue;
    const std::size_t at = out.bytes.size(), offset = raw.data_offset + r * row_bytes;
    out.bytes.resize(at + row_bytes);
    if (offset != position) in.seekg(static_cast<std::streamoff>(offset));
    position = offset + row_bytes;
    in.read(out.bytes.data() + at, static_cast<std::streamsize>(row_bytes));
    if (!in) return file_error(path, "read error at row " + std::to_string(r));
    ++out.shape[0];
  }
  return out;
}

template <class Array>
Expected<Array> rows_as(Expected<SelectedRows> rows, std::size_t* total_rows) {
  if (!rows) return rows.error();
  if (total_rows) *total_rows = rows->total_rows;
  Array array;
  array.shape = rows->shape;
  array.data.resize(rows->bytes.size() / sizeof(array.data[0]));
  std::memcpy(array.data.data(), rows->bytes.data(), rows->bytes.size());
  return array;
}
}  // namespace

Expected<NpyArray> read_npy_rows(const std::string& path, const std::function<bool(std::size_t row)>& keep,
                                 std::size_t* total_rows) {
  return rows_as<NpyArray>(read_selected_rows(path, keep, "<f4"), total_rows);
}

Expected<NpyIntArray<std::int16_t>> read_npy_int16_rows(const std::string& path, const std::function<bool(std::size_t row)>& keep,
                                                        std::size_t* total_rows) {
  return rows_as<NpyIntArray<std::int16_t>>(read_selected_rows(path, keep, "<i2"), total_rows);
}

Expected<NpyIntArray<std::int32_t>> read_npy_int32_rows(const std::string& path, const std::function<bool(std::size_t row)>& keep,
                                                        std::size_t* total_rows) {
  return rows_as<NpyIntArray<std::int32_t>>(read_selected_rows(path, keep, "<i4"), total_rows);
}

}  // namespace motion
}  // namespace bvhtok
