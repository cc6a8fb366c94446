// torch_support::Dropout: libtorch's dropout with masks from the innermost DropoutSeed of the thread,
// so that training ranks that are threads draw masks of their own, by seed and rank, not by timing.
#include <torch/torch.h>
#undef CHECK

#include <doctest/doctest.h>

#include <set>
#include <thread>

#include "bvhtok/torch_support/dropout.hpp"

using bvhtok::torch_support::Dropout;
using bvhtok::torch_support::DropoutSeed;
using bvhtok::torch_support::rank_dropout_seed;

namespace {
torch::Tensor dropped(Dropout& dropout, std::uint64_t seed) {
  const DropoutSeed scope(seed);
  return dropout->forward(torch::ones({64, 256}));
}
}  // namespace

TEST_CASE("dropout: the masks follow the scope's seed; zeros with probability p, the rest scaled by 1 / (1 - p)") {
  Dropout dropout(0.25);
  dropout->train();
  const torch::Tensor a = dropped(dropout, 7), b = dropped(dropout, 7), c = dropped(dropout, 8);
  CHECK(torch::equal(a, b));
  CHECK(!torch::equal(a, c));
  const double zeros = (a == 0).to(torch::kDouble).mean().item<double>();
  CHECK(zeros == doctest::Approx(0.25).epsilon(0.1));  // 16384 draws: within 10 % of p
  CHECK(torch::equal(a.masked_select(a != 0), torch::full({(a != 0).sum().item<std::int64_t>()}, 1 / 0.75f)));

  // Nested scopes: the inner one draws, the outer one resumes where it was.
  torch::Tensor outer_first, inner, outer_second;
  {
    const DropoutSeed outer(7);
    outer_first = dropout->forward(torch::ones({64, 256}));
    inner = dropped(dropout, 8);
    outer_second = dropout->forward(torch::ones({64, 256}));
  }
  CHECK(torch::equal(outer_first, a));
  CHECK(torch::equal(inner, c));
  CHECK(!torch::equal(outer_second, a));  // the same generator, further on

  // Another thread's scope does not touch this one's.
  torch::Tensor other;
  {
    const DropoutSeed mine(7);
    std::thread t([&] { other = dropped(dropout, 8); });
    t.join();
    CHECK(torch::equal(dropout->forward(torch::ones({64, 256})), a));
  }
  CHECK(torch::equal(other, c));

  // Gradients flow through the kept elements only, with the same scale.
  const torch::Tensor x = torch::ones({64, 256}, torch::requires_grad());
  torch::Tensor y;
  {
    const DropoutSeed scope(7);
    y = dropout->forward(x);
  }
  y.sum().backward();
  CHECK(torch::equal(x.grad(), a));

  // Eval mode and p = 0: the identity, no draw.
  dropout->eval();
  const torch::Tensor ones = torch::ones({4, 4});
  CHECK(dropout->forward(ones).data_ptr() == ones.data_ptr());
  Dropout none(0.0);
  none->train();
  CHECK(none->forward(ones).data_ptr() == ones.data_ptr());
}

TEST_CASE("dropout: every rank of a step gets its own seed") {
  std::set<std::uint64_t> seeds;
  for (std::uint64_t step_seed : {0ull, 1ull, 0x123456789abcdefull})
    for (int rank = 0; rank < 64; ++rank) seeds.insert(rank_dropout_seed(step_seed, rank));
  CHECK(seeds.size() == 3 * 64);
  CHECK(rank_dropout_seed(5, 1) == rank_dropout_seed(5, 1));
}
