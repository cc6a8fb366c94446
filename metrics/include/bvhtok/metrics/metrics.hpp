// Objective gesture metrics over joint positions (forward kinematics of a BVH clip): average jerk
// and acceleration, speed histograms and the Hellinger distance between them, the seam jerk ratio,
// beat alignment with speech onsets (see beats.hpp) and the diversity of several clips. Positions
// are in file units (centimetres for GENEA), times in seconds, rates in frames per second; every
// exact definition is in data-spec/metrics.md.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "bvhtok/base/error.hpp"
#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok::metrics {

/// World positions of the ROOT and JOINT nodes (End Sites left out) of every frame of a clip.
struct JointPositions {
  int frames = 0;                          ///< number of frames
  int joints = 0;                          ///< number of joints per frame
  double fps = 0;                          ///< frames per second (1 / Frame Time)
  std::vector<std::string> names;          ///< joint names, file order
  std::vector<Eigen::Vector3d> positions;  ///< frame-major: positions[f * joints + j], file units
  /// Position of joint `j` in frame `f`.
  const Eigen::Vector3d& at(int f, int j) const { return positions[static_cast<std::size_t>(f) * joints + j]; }
};

/// Forward kinematics of `bvh`, keeping the joints (not the End Sites). fps = bvh.fps().
JointPositions joint_positions(const Bvh& bvh);

/// The joints of `clip` named in `names`, in that order; an error naming `file`, the first name the
/// clip lacks and where the names come from (`source`, e.g. "the genea2022 preset").
Expected<JointPositions> select_joint_positions(const JointPositions& clip, const std::vector<std::string>& names,
                                                const std::string& file, const std::string& source);

/// The mean norm of a finite difference of positions: overall and per joint.
struct DerivativeStats {
  double mean = 0;                ///< averaged over frames and joints; units/s^order (0 when too few frames)
  std::vector<double> per_joint;  ///< averaged over frames, one per joint; units/s^order
  int samples = 0;                ///< number of difference samples per joint (frames - order, or 0)
};

/// Mean norm of the forward difference of order `order` (1 velocity, 2 acceleration, 3 jerk) times
/// fps^order, e.g. jerk_t = (p[t+3] - 3 p[t+2] + 3 p[t+1] - p[t]) * fps^3 for t = 0 .. frames-4.
/// Throws std::invalid_argument for an order outside 1..3.
DerivativeStats derivative_stats(const JointPositions& clip, int order);
/// derivative_stats(clip, 3): units/s^3.
DerivativeStats jerk(const JointPositions& clip);
/// derivative_stats(clip, 2): units/s^2.
DerivativeStats acceleration(const JointPositions& clip);

/// Fixed, equal-width bins over [0, max]; values at or above max fall into the last bin.
struct HistogramOptions {
  int bins = 50;       ///< number of bins (>= 1)
  double max = 500.0;  ///< upper edge of the last bin, units/s^order
};
/// Default bins of the speed histogram: 50 bins over 0..500 units/s (5 m/s in centimetres).
HistogramOptions default_velocity_bins();
/// Default bins of the acceleration-magnitude histogram: 50 bins over 0..10000 units/s^2.
HistogramOptions default_acceleration_bins();

/// Bins suited to the motion of `clips` (pooled), for data of any units: `bins` bins whose upper edge
/// is the `quantile` (default 99th percentile) of the norms of the order-`order` differences times
/// fps^order (units/s^order), rounded up to 1, 2, 2.5 or 5 times a power of ten (the percentile is
/// found to within 1 % first). An edge of 1 when every norm is 0 or there is none. Throws
/// std::invalid_argument for an order outside 1..3, bins < 1 or a quantile outside (0, 1].
HistogramOptions bins_for_motion(const std::vector<const JointPositions*>& clips, int order, int bins = 50,
                                 double quantile = 0.99);

/// Counts of difference magnitudes in fixed bins.
struct Histogram {
  HistogramOptions bins;       ///< the bin layout
  std::vector<double> counts;  ///< one per bin
  /// An empty histogram with `options.bins` bins; throws std::invalid_argument when bins < 1 or max <= 0.
  explicit Histogram(HistogramOptions options);
  /// The counts divided by their sum (all zero when the histogram is empty).
  std::vector<double> probabilities() const;
};

/// Adds the norms of the order-`order` forward differences (times fps^order) of every joint and
/// frame of `clip` to `histogram` (several clips add up: a pooled histogram).
void accumulate(Histogram& histogram, const JointPositions& clip, int order);

/// Hellinger distance sqrt(1 - sum_i sqrt(p_i q_i)) of two histograms of the same length, each
/// normalised to sum 1 first; in [0, 1] (0 identical, 1 disjoint; 1 - sum <= 1e-12 gives 0). NaN when either is all zero.
/// Throws std::invalid_argument when the lengths differ.
double hellinger_distance(const std::vector<double>& p, const std::vector<double>& q);

/// The seam jerk ratio and its two means.
struct SeamRatio {
  double ratio = 0;      ///< seam / elsewhere; NaN when either set is empty or elsewhere is 0
  double seam = 0;       ///< mean jerk (over joints) of the samples near a seam, units/s^3
  double elsewhere = 0;  ///< mean jerk of the other samples, units/s^3
  int seam_samples = 0;  ///< number of jerk samples near a seam
  int other_samples = 0; ///< number of the other jerk samples
};

/// Seams lie before frames s = first + k * spacing (k >= 0, 0 < s < frames; first = 0 means first =
/// spacing), i.e. between frames s-1 and s. The jerk sample t (frames t..t+3, centre t + 1.5) is near
/// a seam when |t + 2 - s| <= 2, i.e. s-4 <= t <= s, for some seam s. Throws std::invalid_argument
/// when spacing < 1 or first < 0.
SeamRatio seam_jerk_ratio(const JointPositions& clip, int spacing, int first = 0);

/// The same for seams before the given frames (any order; those outside (0, frames) are ignored).
SeamRatio seam_jerk_ratio_at(const JointPositions& clip, const std::vector<int>& seams);

/// Mean over all pairs of clips of the mean over frames and joints of the Euclidean distance between
/// corresponding joint positions, each pair trimmed to its shorter clip; units. NaN for fewer than
/// two clips. Throws std::invalid_argument when the joint counts differ.
double diversity(const std::vector<const JointPositions*>& clips);

}  // namespace bvhtok::metrics
