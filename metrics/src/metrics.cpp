// Jerk, acceleration, speed histograms, Hellinger distance, seam jerk ratio, diversity.
#include "bvhtok/metrics/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "bvhtok/skeleton/forward_kinematics.hpp"

namespace bvhtok::metrics {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void check_order(int order) {
  if (order < 1 || order > 3) throw std::invalid_argument("difference order must be 1, 2 or 3");
}

// Norm of the forward difference of order `order` of joint j at sample t, times scale.
double difference_norm(const JointPositions& clip, int order, int t, int j, double scale) {
  Eigen::Vector3d d;
  switch (order) {
    case 1: d = clip.at(t + 1, j) - clip.at(t, j); break;
    case 2: d = clip.at(t + 2, j) - 2.0 * clip.at(t + 1, j) + clip.at(t, j); break;
    default: d = clip.at(t + 3, j) - 3.0 * clip.at(t + 2, j) + 3.0 * clip.at(t + 1, j) - clip.at(t, j); break;
  }
  return d.norm() * scale;
}

// Mean over joints of the jerk norm of each sample t (frames - 3 samples, or none).
std::vector<double> jerk_per_sample(const JointPositions& clip) {
  const int samples = std::max(0, clip.frames - 3);
  const double scale = clip.fps * clip.fps * clip.fps;
  std::vector<double> out(static_cast<std::size_t>(samples), 0.0);
  if (clip.joints == 0) return out;
  for (int t = 0; t < samples; ++t) {
    double sum = 0;
    for (int j = 0; j < clip.joints; ++j) sum += difference_norm(clip, 3, t, j, scale);
    out[static_cast<std::size_t>(t)] = sum / clip.joints;
  }
  return out;
}

}  // namespace

JointPositions joint_positions(const Bvh& bvh) {
  const WorldPoses world = forward_kinematics(bvh);
  JointPositions out;
  out.frames = bvh.frames;
  out.fps = bvh.fps();
  std::vector<int> kept;
  for (int n = 0; n < bvh.skeleton.size(); ++n) {
    if (bvh.skeleton.node(n).end_site) continue;
    kept.push_back(n);
    out.names.push_back(bvh.skeleton.node(n).name);
  }
  out.joints = static_cast<int>(kept.size());
  out.positions.resize(static_cast<std::size_t>(out.frames) * out.joints);
  for (int f = 0; f < out.frames; ++f)
    for (int j = 0; j < out.joints; ++j)
      out.positions[static_cast<std::size_t>(f) * out.joints + j] = world.positions[world.at(f, kept[j])];
  return out;
}

Expected<JointPositions> select_joint_positions(const JointPositions& clip, const std::vector<std::string>& names,
                                                const std::string& file, const std::string& source) {
  std::vector<int> index;
  for (const std::string& name : names) {
    const auto it = std::find(clip.names.begin(), clip.names.end(), name);
    if (it == clip.names.end()) return file_error(file, "has no joint named '" + name + "', one of " + source + "'s joints (" +
                                      std::to_string(names.size()) + ")");
    index.push_back(static_cast<int>(it - clip.names.begin()));
  }
  JointPositions out;
  out.frames = clip.frames;
  out.fps = clip.fps;
  out.names = names;
  out.joints = static_cast<int>(names.size());
  out.positions.reserve(static_cast<std::size_t>(out.frames) * names.size());
  for (int f = 0; f < out.frames; ++f)
    for (int j : index) out.positions.push_back(clip.at(f, j));
  return out;
}

DerivativeStats derivative_stats(const JointPositions& clip, int order) {
  check_order(order);
  DerivativeStats stats;
  stats.per_joint.assign(static_cast<std::size_t>(clip.joints), 0.0);
  stats.samples = std::max(0, clip.frames - order);
  if (stats.samples == 0 || clip.joints == 0) {
    stats.samples = 0;
    return stats;
  }
  const double scale = std::pow(clip.fps, order);
  for (int t = 0; t < stats.samples; ++t)
    for (int j = 0; j < clip.joints; ++j) stats.per_joint[static_cast<std::size_t>(j)] += difference_norm(clip, order, t, j, scale);
  double total = 0;
  for (double& v : stats.per_joint) {
    total += v;
    v /= stats.samples;
  }
  stats.mean = total / (static_cast<double>(stats.samples) * clip.joints);
  return stats;
}

DerivativeStats jerk(const JointPositions& clip) { return derivative_stats(clip, 3); }
DerivativeStats acceleration(const JointPositions& clip) { return derivative_stats(clip, 2); }

HistogramOptions default_velocity_bins() { return {50, 500.0}; }
HistogramOptions default_acceleration_bins() { return {50, 10000.0}; }

namespace {

// The smallest of 1, 2, 2.5, 5 times a power of ten that is >= x (x > 0).
double round_up_to_nice(double x) {
  const double power = std::pow(10.0, std::floor(std::log10(x)));
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (m * power >= x * (1 - 1e-12)) return m * power;
  return 10 * power;
}

}  // namespace

HistogramOptions bins_for_motion(const std::vector<const JointPositions*>& clips, int order, int bins, double quantile) {
  check_order(order);
  if (bins < 1) throw std::invalid_argument("a histogram needs at least one bin");
  if (!(quantile > 0 && quantile <= 1)) throw std::invalid_argument("a quantile must lie in (0, 1]");
  // Norms counted in log-spaced bins from 1e-9 to 1e12 (about 0.5 % wide); 0 and tinier in bin 0.
  constexpr int kLogBins = 10000;
  constexpr double kLowest = -9, kHighest = 12;
  std::vector<double> counts(kLogBins, 0.0);
  double total = 0;
  for (const JointPositions* clip : clips) {
    const int samples = clip->frames - order;
    const double scale = std::pow(clip->fps, order);
    for (int t = 0; t < samples; ++t)
      for (int j = 0; j < clip->joints; ++j) {
        const double v = difference_norm(*clip, order, t, j, scale);
        const double at = v > 0 ? (std::log10(v) - kLowest) / (kHighest - kLowest) * kLogBins : 0;
        counts[static_cast<std::size_t>(std::clamp(at, 0.0, kLogBins - 1.0))] += 1;
        total += 1;
      }
  }
  double seen = 0;
  for (int b = 0; b < kLogBins && total > 0; ++b) {
    seen += counts[static_cast<std::size_t>(b)];
    if (seen >= quantile * total) {
      if (b == 0) break;  // (almost) no motion
      const double upper_edge = std::pow(10.0, kLowest + (kHighest - kLowest) * (b + 1) / kLogBins);
      return {bins, round_up_to_nice(upper_edge)};
    }
  }
  return {bins, 1.0};
}

Histogram::Histogram(HistogramOptions options) : bins(options) {
  if (options.bins < 1) throw std::invalid_argument("a histogram needs at least one bin");
  if (!(options.max > 0)) throw std::invalid_argument("a histogram's upper edge must be > 0");
  counts.assign(static_cast<std::size_t>(options.bins), 0.0);
}

std::vector<double> Histogram::probabilities() const {
  double total = 0;
  for (double c : counts) total += c;
  std::vector<double> p(counts.size(), 0.0);
  if (total > 0)
    for (std::size_t i = 0; i < counts.size(); ++i) p[i] = counts[i] / total;
  return p;
}

void accumulate(Histogram& histogram, const JointPositions& clip, int order) {
  check_order(order);
  const int samples = clip.frames - order;
  if (samples <= 0) return;
  const double scale = std::pow(clip.fps, order);
  const double per_bin = histogram.bins.bins / histogram.bins.max;
  const int last = histogram.bins.bins - 1;
  for (int t = 0; t < samples; ++t)
    for (int j = 0; j < clip.joints; ++j) {
      const double v = difference_norm(clip, order, t, j, scale) * per_bin;
      const int bin = v >= last ? last : static_cast<int>(v);  // NaN-free: norms are >= 0
      histogram.counts[static_cast<std::size_t>(bin)] += 1.0;
    }
}

double hellinger_distance(const std::vector<double>& p, const std::vector<double>& q) {
  if (p.size() != q.size()) throw std::invalid_argument("Hellinger distance of histograms of different lengths");
  double sp = 0, sq = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    sp += p[i];
    sq += q[i];
  }
  if (!(sp > 0) || !(sq > 0)) return kNaN;
  double bc = 0;
  for (std::size_t i = 0; i < p.size(); ++i) bc += std::sqrt((p[i] / sp) * (q[i] / sq));
  const double d = 1.0 - bc;
  return d <= 1e-12 ? 0.0 : std::sqrt(d);  // round-off of identical histograms: exactly 0
}

SeamRatio seam_jerk_ratio_at(const JointPositions& clip, const std::vector<int>& seams) {
  const std::vector<double> jerks = jerk_per_sample(clip);
  std::vector<char> near(jerks.size(), 0);
  for (int s : seams)
    if (s > 0 && s < clip.frames)
      for (int t = std::max(0, s - 4); t <= s && t < static_cast<int>(jerks.size()); ++t) near[static_cast<std::size_t>(t)] = 1;
  SeamRatio out;
  double seam_sum = 0, other_sum = 0;
  for (std::size_t t = 0; t < jerks.size(); ++t) {
    if (near[t]) {
      seam_sum += jerks[t];
      ++out.seam_samples;
    } else {
      other_sum += jerks[t];
      ++out.other_samples;
    }
  }
  out.seam = out.seam_samples ? seam_sum / out.seam_samples : kNaN;
  out.elsewhere = out.other_samples ? other_sum / out.other_samples : kNaN;
  out.ratio = (out.seam_samples && out.other_samples && out.elsewhere > 0) ? out.seam / out.elsewhere : kNaN;
  return out;
}

SeamRatio seam_jerk_ratio(const JointPositions& clip, int spacing, int first) {
  if (spacing < 1) throw std::invalid_argument("seam spacing must be >= 1 frame");
  if (first < 0) throw std::invalid_argument("the first seam must be at frame >= 0");
  std::vector<int> seams;
  for (long s = first == 0 ? spacing : first; s < clip.frames; s += spacing) seams.push_back(static_cast<int>(s));
  return seam_jerk_ratio_at(clip, seams);
}

double diversity(const std::vector<const JointPositions*>& clips) {
  if (clips.size() < 2) return kNaN;
  double total = 0;
  int pairs = 0;
  for (std::size_t a = 0; a < clips.size(); ++a)
    for (std::size_t b = a + 1; b < clips.size(); ++b) {
      const JointPositions& x = *clips[a];
      const JointPositions& y = *clips[b];
      if (x.joints != y.joints) throw std::invalid_argument("diversity of clips with different joint counts");
      const int frames = std::min(x.frames, y.frames);
      double sum = 0;
      for (int f = 0; f < frames; ++f)
        for (int j = 0; j < x.joints; ++j) sum += (x.at(f, j) - y.at(f, j)).norm();
      const double count = static_cast<double>(frames) * x.joints;
      total += count > 0 ? sum / count : 0.0;
      ++pairs;
    }
  return total / pairs;
}

}  // namespace bvhtok::metrics
