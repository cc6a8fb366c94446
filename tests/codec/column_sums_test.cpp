// The column sums behind the training convolutions' bias gradients (torch_support/src/column_sums.hpp,
// onednn_products.hpp's column_sums): float32 and bfloat16 rows, row counts on and off the 32-row
// blocks, a strided input, against sums in double.
// libtorch defines a CHECK macro of its own: include it first and let doctest define CHECK last.
#include <torch/torch.h>
#undef CHECK
#include <doctest/doctest.h>

#include "column_sums.hpp"      // torch_support/src
#include "onednn_products.hpp"  // torch_support/src

using namespace bvhtok;

TEST_CASE("column sums: float32 and bfloat16 rows, any row count, as sums in double") {
  torch::manual_seed(5);
  for (torch::ScalarType type : {torch::kFloat, torch::kBFloat16})
    for (std::int64_t rows : {1, 31, 32, 33, 100, 1024})
      for (std::int64_t columns : {1, 17, 256}) {
        CAPTURE(rows);
        CAPTURE(columns);
        const torch::Tensor x = (torch::randn({rows, columns}) * 3 + 1).to(type);
        const torch::Tensor want = x.to(torch::kDouble).sum(0);
        const torch::Tensor got = torch_support::column_sums(x);
        REQUIRE(bool(got.scalar_type() == torch::kFloat));
        REQUIRE(got.numel() == columns);
        // float32 sums of at most 32 rows then of the blocks: a few ulps of the sum of magnitudes.
        const double scale = x.to(torch::kDouble).abs().sum(0).max().item<double>();
        CHECK((got.to(torch::kDouble) - want).abs().max().item<double>() <= 1e-6 * scale);
      }
}

TEST_CASE("column sums: a transposed (strided) matrix is summed by its logical columns") {
  const torch::Tensor x = torch::arange(12, torch::kFloat).reshape({3, 4}).t();  // (4, 3), strides (1, 4)
  const torch::Tensor got = torch_support::column_sums(x);
  CHECK(torch::equal(got, torch::tensor({6.0f, 22.0f, 38.0f})));
  CHECK_THROWS_AS(torch_support::column_sums(x.to(torch::kDouble)), std::invalid_argument);  // not read as float32
}

TEST_CASE("column sums: the kernel adds exactly where the values are exact in float32") {
  // Integers below 2^24: any order of float32 additions gives the exact sum, so a lost row or a
  // row added twice (a block boundary off by one) shows as a wrong integer.
  const std::int64_t rows = 65, columns = 3;
  std::vector<float> x(rows * columns);
  for (std::int64_t r = 0; r < rows; ++r)
    for (std::int64_t c = 0; c < columns; ++c) x[r * columns + c] = static_cast<float>((r + 1) * (c + 1));
  std::vector<float> sums(columns, -1.0f);
  torch_support::sum_columns(x.data(), false, rows, columns, sums.data());
  for (std::int64_t c = 0; c < columns; ++c) CHECK(sums[c] == static_cast<float>(rows * (rows + 1) / 2 * (c + 1)));
  torch_support::sum_columns(x.data(), false, 0, columns, sums.data());
  for (std::int64_t c = 0; c < columns; ++c) CHECK(sums[c] == 0.0f);
}
