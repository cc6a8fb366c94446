// The Frechet distance of FGD features and the position chunks its extractor reads, on constructed
// data whose answers are known.
#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <stdexcept>

#include "bvhtok/metrics/frechet.hpp"
#include "test_support.hpp"

namespace {

using namespace bvhtok::metrics;

// N samples of D dimensions from a Gaussian with mean `mean` and covariance L L^T (L random).
Eigen::MatrixXd gaussian_samples(int n, int d, unsigned seed, double spread = 1.0) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd mix(d, d);
  for (int i = 0; i < d; ++i)
    for (int j = 0; j < d; ++j) mix(i, j) = spread * normal(rng) / std::sqrt(d);
  Eigen::MatrixXd x(n, d);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < d; ++j) x(i, j) = normal(rng);
  return x * mix.transpose();
}

JointPositions walking_clip(int frames, Eigen::Vector3d offset) {
  JointPositions clip;
  clip.frames = frames;
  clip.joints = 2;
  clip.fps = 20;
  clip.names = {"root", "hand"};
  for (int f = 0; f < frames; ++f) {
    clip.positions.push_back(offset + Eigen::Vector3d(0.5 * f, 100, 0));
    clip.positions.push_back(offset + Eigen::Vector3d(0.5 * f + 30 * std::sin(0.3 * f), 120, 10 * std::cos(0.2 * f)));
  }
  return clip;
}

}  // namespace

TEST_CASE("gaussian_stats: mean and the N - 1 covariance") {
  Eigen::MatrixXd x(3, 2);
  x << 1, 2, 3, 6, 5, 10;
  const GaussianStats s = gaussian_stats(x);
  CHECK(s.samples == 3);
  CHECK(s.mean(0) == doctest::Approx(3));
  CHECK(s.mean(1) == doctest::Approx(6));
  CHECK(s.covariance(0, 0) == doctest::Approx(4));   // (4 + 0 + 4) / 2
  CHECK(s.covariance(1, 1) == doctest::Approx(16));  // (16 + 0 + 16) / 2
  CHECK(s.covariance(0, 1) == doctest::Approx(8));
  CHECK(gaussian_stats(x.topRows(1)).covariance.isZero());
  CHECK_THROWS_AS(gaussian_stats(Eigen::MatrixXd(0, 2)), std::invalid_argument);
}

TEST_CASE("Frechet distance: identical sets 0, a shifted set its squared shift") {
  const Eigen::MatrixXd a = gaussian_samples(500, 32, 1);
  const GaussianStats sa = gaussian_stats(a);
  CHECK(frechet_distance(sa, sa) < 1e-9 * sa.covariance.trace());
  CHECK(frechet_distance(sa, sa) >= 0);

  Eigen::RowVectorXd shift(32);
  for (int i = 0; i < 32; ++i) shift(i) = 0.1 * i - 1.0;
  const GaussianStats shifted = gaussian_stats(a.rowwise() + shift);
  CHECK(frechet_distance(sa, shifted) == doctest::Approx(shift.squaredNorm()).epsilon(1e-9));
  CHECK(frechet_distance(shifted, sa) == doctest::Approx(shift.squaredNorm()).epsilon(1e-9));

  // Another set from another distribution is farther than round-off, and the distance is symmetric.
  const GaussianStats sb = gaussian_stats(gaussian_samples(500, 32, 2, 2.0));
  CHECK(frechet_distance(sa, sb) > 1.0);
  CHECK(frechet_distance(sa, sb) == doctest::Approx(frechet_distance(sb, sa)).epsilon(1e-9));
}

TEST_CASE("Frechet distance of two Gaussians with known covariances") {
  // Diagonal covariances: sum over dimensions of (sigma_a - sigma_b)^2 plus the squared mean shift.
  GaussianStats a, b;
  a.mean = Eigen::Vector3d(0, 0, 0);
  b.mean = Eigen::Vector3d(1, 2, 0);
  a.covariance = Eigen::Vector3d(1, 4, 9).asDiagonal();
  b.covariance = Eigen::Vector3d(4, 4, 1).asDiagonal();
  CHECK(frechet_distance(a, b) == doctest::Approx(5 + 1 + 0 + 4));
  // A rotated pair: the distance is invariant under the same rotation of both.
  const Eigen::Matrix3d r = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  GaussianStats ra{r * a.mean, r * a.covariance * r.transpose(), 0}, rb{r * b.mean, r * b.covariance * r.transpose(), 0};
  CHECK(frechet_distance(ra, rb) == doctest::Approx(10).epsilon(1e-9));
  b.mean = Eigen::Vector2d(0, 0);
  b.covariance = Eigen::Matrix2d::Identity();
  CHECK_THROWS_AS(frechet_distance(a, b), std::invalid_argument);
}

TEST_CASE("position chunks: count and stride, translation-free, scaled") {
  const JointPositions clip = walking_clip(100, Eigen::Vector3d::Zero());
  PositionChunks chunks;
  append_position_chunks(chunks, clip, {0, 1}, 30, 15);
  CHECK(chunks.count == 5);  // starts 0, 15, 30, 45, 60 (75 + 30 > 100)
  CHECK(chunks.frames == 30);
  CHECK(chunks.channels == 6);
  REQUIRE(chunks.values.size() == 5u * 30 * 6);
  // The first joint's mean over each chunk is the origin.
  for (int c = 0; c < chunks.count; ++c)
    for (int axis = 0; axis < 3; ++axis) {
      double mean = 0;
      for (int t = 0; t < 30; ++t) mean += chunks.values[(static_cast<std::size_t>(c) * 30 + t) * 6 + axis];
      CHECK(std::abs(mean / 30) < 1e-4);
    }
  // The same motion elsewhere in the world gives the same chunks.
  PositionChunks moved;
  append_position_chunks(moved, walking_clip(100, Eigen::Vector3d(500, -20, 300)), {0, 1}, 30, 15);
  REQUIRE(moved.values.size() == chunks.values.size());
  double largest = 0;
  for (std::size_t i = 0; i < chunks.values.size(); ++i) largest = std::max(largest, double(std::abs(moved.values[i] - chunks.values[i])));
  CHECK(largest < 1e-4);
  // The scale divides; clips add up.
  PositionChunks scaled;
  append_position_chunks(scaled, clip, {0, 1}, 30, 15, 10.0);
  for (std::size_t i = 0; i < chunks.values.size(); i += 97) CHECK(scaled.values[i] == doctest::Approx(chunks.values[i] / 10.0));
  append_position_chunks(scaled, clip, {0, 1}, 30, 15, 10.0);
  CHECK(scaled.count == 10);
  CHECK(root_mean_square(scaled) == doctest::Approx(root_mean_square(chunks) / 10.0));
  // Joints come in the order asked for, and the first one listed is the origin.
  PositionChunks reordered;
  append_position_chunks(reordered, clip, {1, 0}, 30, 15);
  double hand_mean = 0, root_mean = 0;
  for (int t = 0; t < 30; ++t) {
    hand_mean += reordered.values[static_cast<std::size_t>(t) * 6] / 30.0;
    root_mean += reordered.values[static_cast<std::size_t>(t) * 6 + 3] / 30.0;
  }
  CHECK(std::abs(hand_mean) < 1e-4);
  CHECK(std::abs(root_mean) > 1.0);
  // Too short: nothing; bad arguments throw.
  PositionChunks none;
  append_position_chunks(none, walking_clip(20, Eigen::Vector3d::Zero()), {0, 1}, 30, 15);
  CHECK(none.count == 0);
  CHECK(root_mean_square(none) == 0);
  CHECK_THROWS_AS(append_position_chunks(none, clip, {0, 2}, 30, 15), std::invalid_argument);
  CHECK_THROWS_AS(append_position_chunks(none, clip, {}, 30, 15), std::invalid_argument);
  CHECK_THROWS_AS(append_position_chunks(none, clip, {0}, 30, 0), std::invalid_argument);
  CHECK_THROWS_AS(append_position_chunks(chunks, clip, {0, 1}, 20, 10), std::invalid_argument);
}
