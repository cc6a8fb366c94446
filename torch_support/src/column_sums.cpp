#include "column_sums.hpp"

#include <algorithm>
#include <vector>

#include "bvhtok/base/bfloat16.hpp"
#include "bvhtok/base/cpu_features.hpp"

namespace bvhtok::torch_support {

namespace {

constexpr std::int64_t kBlockRows = 32;

inline float value_as_float(float v) { return v; }
inline float value_as_float(std::uint16_t bits) { return float_from_bfloat16(bits); }

// block[c] = sum of the rows [begin, end) of x at column c; inlined into each cloned caller below
// so that it vectorises for that caller's target.
template <typename Value>
__attribute__((always_inline)) inline void sum_rows(const Value* __restrict x, std::int64_t begin, std::int64_t end,
                                                    std::int64_t columns, float* __restrict block) {
  for (std::int64_t c = 0; c < columns; ++c) block[c] = value_as_float(x[begin * columns + c]);
  for (std::int64_t r = begin + 1; r < end; ++r) {
    const Value* __restrict row = x + r * columns;
    for (std::int64_t c = 0; c < columns; ++c) block[c] += value_as_float(row[c]);
  }
}

BVHTOK_VECTOR_CLONES void sum_float_rows(const float* __restrict x, std::int64_t begin, std::int64_t end, std::int64_t columns,
                                         float* __restrict block) {
  sum_rows(x, begin, end, columns, block);
}

// The same for bfloat16 rows (their raw bits).
BVHTOK_VECTOR_CLONES void sum_bfloat16_rows(const std::uint16_t* __restrict x, std::int64_t begin, std::int64_t end,
                                            std::int64_t columns, float* __restrict block) {
  sum_rows(x, begin, end, columns, block);
}

BVHTOK_VECTOR_CLONES void add_block(const float* __restrict block, std::int64_t columns, float* __restrict sums) {
  for (std::int64_t c = 0; c < columns; ++c) sums[c] += block[c];
}

}  // namespace

void sum_columns(const void* x, bool bfloat16_input, std::int64_t rows, std::int64_t columns, float* sums) {
  std::fill_n(sums, columns, 0.0f);
  std::vector<float> block(static_cast<std::size_t>(columns));
  for (std::int64_t begin = 0; begin < rows; begin += kBlockRows) {
    const std::int64_t end = std::min(rows, begin + kBlockRows);
    if (bfloat16_input) sum_bfloat16_rows(static_cast<const std::uint16_t*>(x), begin, end, columns, block.data());
    else sum_float_rows(static_cast<const float*>(x), begin, end, columns, block.data());
    add_block(block.data(), columns, sums);
  }
}

}  // namespace bvhtok::torch_support
