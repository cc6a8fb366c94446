// NumPy .npy files (format version 1.0 written; 1.0, 2.0 and 3.0 read): little-endian float32
// ('<f4') in C order, the layout `numpy.load` opens with no options. See data-spec/features.md.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "bvhtok/skeleton/error.hpp"

namespace bvhtok {

/// An n-dimensional float32 array in C (row-major) order.
struct NpyArray {
  std::vector<std::size_t> shape;
  std::vector<float> data;  ///< product(shape) values
};

/// Writes `data` (product(shape) floats, C order) to `path` atomically.
Status write_npy(const std::string& path, const std::vector<std::size_t>& shape, const float* data);

/// Reads a '<f4' or '<f8' (converted to float) C-order array. Errors name the file and the problem
/// (bad magic, unsupported dtype, Fortran order, size mismatch, truncation).
Expected<NpyArray> read_npy(const std::string& path);

}  // namespace bvhtok
