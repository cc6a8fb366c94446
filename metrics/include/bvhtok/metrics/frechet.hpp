// The Frechet distance between two sets of feature vectors, each summarised by a Gaussian (mean
// and covariance), as the Frechet Gesture Distance (FGD) uses it; and the chunks of joint positions
// its feature extractor reads. Exact definitions: data-spec/metrics.md.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "bvhtok/metrics/metrics.hpp"

namespace bvhtok::metrics {

/// Mean and covariance of a set of feature vectors.
struct GaussianStats {
  Eigen::VectorXd mean;        ///< D
  Eigen::MatrixXd covariance;  ///< D x D, divided by N - 1 (all zero for N = 1)
  int samples = 0;             ///< N
};

/// The statistics of the rows of `features` (N x D). Throws std::invalid_argument when N = 0.
GaussianStats gaussian_stats(const Eigen::MatrixXd& features);

/// The Frechet distance between two Gaussians of the same dimension, in squared feature units:
/// |m1 - m2|^2 + tr(C1) + tr(C2) - 2 tr((C1 C2)^(1/2)). The last trace is the sum of the square roots
/// of the eigenvalues of the symmetric C1^(1/2) C2 C1^(1/2), which has those of C1 C2 (negative
/// round-off clipped to 0); a negative total from round-off is returned as 0. Throws
/// std::invalid_argument when the dimensions differ.
double frechet_distance(const GaussianStats& a, const GaussianStats& b);

/// Chunks of joint positions for a feature extractor: `values` holds float32 (count, frames, channels)
/// in C order, channels = 3 x joints (x, y, z of each joint in the order asked for).
struct PositionChunks {
  int count = 0, frames = 0, channels = 0;
  std::vector<float> values;
};

/// Appends to `chunks` the chunks of `frames` frames starting at frames 0, stride, 2 stride, ...
/// (while start + frames <= clip.frames) of the joints `joints` (indices into `clip`). Each chunk is
/// made translation-free: the mean position over the chunk of its first listed joint is subtracted
/// from every position; then every coordinate is divided by `scale` (file units per scaled unit).
/// A clip shorter than `frames` adds nothing. Throws std::invalid_argument for frames < 1, stride < 1,
/// scale <= 0, no joints, a joint index out of range, or chunks whose frames or channels differ
/// from those already in `chunks`.
void append_position_chunks(PositionChunks& chunks, const JointPositions& clip, const std::vector<int>& joints,
                            int frames, int stride, double scale = 1.0);

/// The root mean square of the values of `chunks` (0 when empty): with scale = 1, the natural scale
/// of translation-free positions, in file units.
double root_mean_square(const PositionChunks& chunks);

}  // namespace bvhtok::metrics
