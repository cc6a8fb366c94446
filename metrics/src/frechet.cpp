#include "bvhtok/metrics/frechet.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <stdexcept>
#include <string>

namespace bvhtok::metrics {

GaussianStats gaussian_stats(const Eigen::MatrixXd& features) {
  if (features.rows() == 0) throw std::invalid_argument("gaussian_stats: no feature vectors");
  GaussianStats out;
  out.samples = static_cast<int>(features.rows());
  out.mean = features.colwise().mean().transpose();
  const Eigen::MatrixXd centred = features.rowwise() - out.mean.transpose();
  out.covariance = out.samples > 1 ? Eigen::MatrixXd(centred.transpose() * centred / (out.samples - 1))
                                   : Eigen::MatrixXd::Zero(features.cols(), features.cols());
  return out;
}

namespace {
// The symmetric square root of a symmetric positive semi-definite matrix (negative eigenvalues from
// round-off count as 0).
Eigen::MatrixXd symmetric_sqrt(const Eigen::MatrixXd& m) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(m);
  const Eigen::VectorXd roots = eigen.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return eigen.eigenvectors() * roots.asDiagonal() * eigen.eigenvectors().transpose();
}
}  // namespace

double frechet_distance(const GaussianStats& a, const GaussianStats& b) {
  if (a.mean.size() != b.mean.size() || a.covariance.rows() != a.mean.size() || b.covariance.rows() != b.mean.size())
    throw std::invalid_argument("frechet_distance: feature dimensions differ (" + std::to_string(a.mean.size()) + " and " +
                                std::to_string(b.mean.size()) + ")");
  const Eigen::MatrixXd root_a = symmetric_sqrt(a.covariance);
  const Eigen::MatrixXd product = root_a * b.covariance * root_a;
  const Eigen::MatrixXd symmetric = 0.5 * (product + product.transpose());
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(symmetric, Eigen::EigenvaluesOnly);
  const double trace_root = eigen.eigenvalues().cwiseMax(0.0).cwiseSqrt().sum();
  const double distance =
      (a.mean - b.mean).squaredNorm() + a.covariance.trace() + b.covariance.trace() - 2.0 * trace_root;
  return std::max(0.0, distance);
}

void append_position_chunks(PositionChunks& chunks, const JointPositions& clip, const std::vector<int>& joints,
                            int frames, int stride, double scale) {
  if (frames < 1 || stride < 1 || !(scale > 0))
    throw std::invalid_argument("append_position_chunks: frames and stride must be >= 1 and scale > 0");
  if (joints.empty()) throw std::invalid_argument("append_position_chunks: no joints");
  for (int j : joints)
    if (j < 0 || j >= clip.joints) throw std::invalid_argument("append_position_chunks: joint index " + std::to_string(j) + " out of range");
  const int channels = 3 * static_cast<int>(joints.size());
  if (chunks.count > 0 && (chunks.frames != frames || chunks.channels != channels))
    throw std::invalid_argument("append_position_chunks: chunks of another length or joint count");
  chunks.frames = frames;
  chunks.channels = channels;
  for (int start = 0; start + frames <= clip.frames; start += stride) {
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();
    for (int t = 0; t < frames; ++t) origin += clip.at(start + t, joints[0]);
    origin /= frames;
    for (int t = 0; t < frames; ++t)
      for (int j : joints) {
        const Eigen::Vector3d p = (clip.at(start + t, j) - origin) / scale;
        chunks.values.insert(chunks.values.end(), {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())});
      }
    ++chunks.count;
  }
}

double root_mean_square(const PositionChunks& chunks) {
  if (chunks.values.empty()) return 0;
  double sum = 0;
  for (float v : chunks.values) sum += static_cast<double>(v) * v;
  return std::sqrt(sum / static_cast<double>(chunks.values.size()));
}

}  // namespace bvhtok::metrics
