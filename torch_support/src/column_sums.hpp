// The column sums of a row-major matrix of float32 or bfloat16 values, as float32 (internal to
// torch_support: the bias gradients of the training convolutions, onednn_products.cpp), apart from
// torch so that the loops vectorise.
#pragma once

#include <cstdint>

namespace bvhtok::torch_support {

/// sums[c] = sum over r < rows of x[r * columns + c], for c < columns, in float32: x float32, or
/// bfloat16 as its raw 16 bits (`bfloat16_input`); rows added in blocks of 32 whose sums are then
/// added in order (the same result on every call, and less round-off than one running sum).
void sum_columns(const void* x, bool bfloat16_input, std::int64_t rows, std::int64_t columns, float* sums);

}  // namespace bvhtok::torch_support
