// NumPy .npy files (format version 1.0 written; 1.0, 2.0 and 3.0 read): little-endian float32
// ('<f4') in C order, the layout `numpy.load` opens with no options. See data-spec/features.md.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "bvhtok/base/error.hpp"
#include "bvhtok/base/files.hpp"

namespace bvhtok {
inline namespace motion {

/// An n-dimensional float32 array in C (row-major) order.
struct NpyArray {
  std::vector<std::size_t> shape;
  std::vector<float> data;  ///< product(shape) values
};

/// Writes `data` (product(shape) floats, C order) to `path` atomically.
Status write_npy(const std::string& path, const std::vector<std::size_t>& shape, const float* data);

/// Writes a .npy file row by row when the number of rows is not known in advance (datasets built
/// take by take): the header is written with room to spare and rewritten with the final row count
/// by finish(). The file appears under `path` only when finish() succeeds (temporary + rename).
class NpyStreamWriter {
 public:
  /// `descr`: "<f4" (float32), "<i2" (int16) or "<i4" (int32); `row_shape`: the shape of one row.
  NpyStreamWriter(std::string path, std::string descr, std::vector<std::size_t> row_shape);
  ~NpyStreamWriter();
  NpyStreamWriter(const NpyStreamWriter&) = delete;
  NpyStreamWriter& operator=(const NpyStreamWriter&) = delete;

  /// Appends `rows` rows of raw little-endian values (rows * row size * item size bytes).
  Status append(const void* data, std::size_t rows);
  /// Rewrites the header with the row count, closes and renames the file into place.
  Status finish();
  std::size_t rows() const { return rows_; }

 private:
  Status flush();
  std::string path_, descr_;
  std::vector<std::size_t> row_shape_;
  std::size_t item_size_ = 0, row_bytes_ = 0, rows_ = 0;
  std::optional<OutputFile> file_;
  std::string pending_;  // bytes not yet handed to file_
  bool failed_ = false;
};

/// Reads a '<f4' or '<f8' (converted to float) C-order array. Errors name the file and the problem
/// (bad magic, unsupported dtype, Fortran order, size mismatch, truncation).
Expected<NpyArray> read_npy(const std::string& path);

/// Reads only the rows (indices along the first axis) of a '<f4' array for which `keep(row)` is
/// true, without reading the others (a rank's shard of a dataset): shape[0] is the number kept.
/// The header is checked as by read_npy; `total_rows` (when given) receives the file's row count.
Expected<NpyArray> read_npy_rows(const std::string& path, const std::function<bool(std::size_t row)>& keep,
                                 std::size_t* total_rows = nullptr);

/// An n-dimensional integer array in C order.
template <class T>
struct NpyIntArray {
  std::vector<std::size_t> shape;
  std::vector<T> data;  ///< product(shape) values
};

/// Reads a '<i2' (int16: dataset audio) or '<i4' (int32: word ids, tokens) C-order array; another
/// dtype is an error naming the file and both dtypes, as are read_npy's errors.
Expected<NpyIntArray<std::int16_t>> read_npy_int16(const std::string& path);
Expected<NpyIntArray<std::int32_t>> read_npy_int32(const std::string& path);
/// read_npy_rows for '<i2' and '<i4' arrays.
Expected<NpyIntArray<std::int16_t>> read_npy_int16_rows(const std::string& path, const std::function<bool(std::size_t row)>& keep,
                                                        std::size_t* total_rows = nullptr);
Expected<NpyIntArray<std::int32_t>> read_npy_int32_rows(const std::string& path, const std::function<bool(std::size_t row)>& keep,
                                                        std::size_t* total_rows = nullptr);

}  // namespace motion
}  // namespace bvhtok
