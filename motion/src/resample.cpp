#include "bvhtok/motion/resample.hpp"

#include "bvhtok/base/limits.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "bvhtok/skeleton/pose.hpp"

namespace bvhtok {
inline namespace motion {

namespace {
constexpr double kTimeEpsilon = 1e-9;  // in frames: guards floor() against 11999.9999999 for 12000

std::string rate_text(double fps) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", fps);
  return text;
}

LocalPoses decimate(const Bvh& bvh, int ratio) {
  const int frames = bvh.frames == 0 ? 0 : (bvh.frames - 1) / ratio + 1;
  LocalPoses poses(frames, bvh.skeleton.size());
  for (int k = 0; k < frames; ++k)
    local_pose_from_row(bvh.skeleton, bvh.frame(k * ratio), &poses.rotations[poses.at(k, 0)],
                        &poses.translations[poses.at(k, 0)]);
  return poses;
}

LocalPoses interpolate(const Bvh& bvh, double fps) {
  const double source_fps = bvh.nominal_fps();
  const int frames = resampled_frame_count(bvh.frames, source_fps, fps);
  const int nodes = bvh.skeleton.size();
  std::vector<Eigen::Quaterniond> qa(static_cast<std::size_t>(nodes)), qb(qa);
  std::vector<Eigen::Vector3d> ta(static_cast<std::size_t>(nodes)), tb(ta);
  LocalPoses poses(frames, nodes);
  int loaded_a = -1, loaded_b = -1;  // input frames held in (qa, ta) and (qb, tb)
  for (int k = 0; k < frames; ++k) {
    const double u = k * source_fps / fps;  // position in input frames
    int i = static_cast<int>(std::floor(u + kTimeEpsilon));
    double a = u - i;
    if (i >= bvh.frames - 1) {
      i = bvh.frames - 1;
      a = 0;
    }
    if (std::abs(a) < kTimeEpsilon) a = 0;
    if (loaded_a != i) {
      if (loaded_b == i) {
        std::swap(qa, qb);
        std::swap(ta, tb);
        std::swap(loaded_a, loaded_b);
      } else {
        local_pose_from_row(bvh.skeleton, bvh.frame(i), qa.data(), ta.data());
        loaded_a = i;
      }
    }
    const bool blend = a > 0;
    if (blend && loaded_b != i + 1) {
      local_pose_from_row(bvh.skeleton, bvh.frame(i + 1), qb.data(), tb.data());
      loaded_b = i + 1;
    }
    for (int n = 0; n < nodes; ++n) {
      const std::size_t s = static_cast<std::size_t>(n);
      poses.rotations[poses.at(k, n)] = blend ? qa[s].slerp(a, qb[s]) : qa[s];
      poses.translations[poses.at(k, n)] = blend ? Eigen::Vector3d((1 - a) * ta[s] + a * tb[s]) : ta[s];
    }
  }
  return poses;
}

}  // namespace

int resampled_frame_count(int frames, double source_fps, double target_fps) {
  if (frames <= 0) return 0;
  return static_cast<int>(std::floor((frames - 1) * target_fps / source_fps + kTimeEpsilon)) + 1;
}

bool same_rate(const Bvh& bvh, double fps) { return std::abs(bvh.nominal_fps() - fps) <= 1e-9 * fps; }

namespace {
// r_in / fps when it is a whole number, else the error that says so.
Expected<int> decimation_ratio(const Bvh& bvh, double fps) {
  const double source_fps = bvh.nominal_fps();
  const double ratio = source_fps / fps;
  const double rounded = std::round(ratio);
  if (rounded < 1 || std::abs(ratio - rounded) > 1e-6)
    return general_error("decimation needs an integer ratio, but " + rate_text(source_fps) + " fps to " +
                               rate_text(fps) + " fps is " + rate_text(ratio) + ": use interpolation instead");
  return static_cast<int>(rounded);
}

Error bad_rate(double fps) { return general_error("target frame rate must be a positive number, got " + rate_text(fps)); }

// The target rate is in range and the resampled clip within the frame and value limits (checked
// before anything is allocated).
Status check_resample(const Bvh& bvh, double fps) {
  if (!(fps > 0) || !std::isfinite(fps)) return bad_rate(fps);
  if (Status s = check_frame_rate(fps, "target frame rate"); !s) return s;
  const double frames = bvh.frames <= 0 ? 0 : (bvh.frames - 1) * fps / bvh.nominal_fps() + 1;
  if (Status s = check_count(frames, kMaxClipFrames, "frames at " + rate_text(fps) + " fps", ""); !s) return s;
  return check_count(frames * std::max(1, bvh.skeleton.channel_count()), kMaxClipValues, "values at " + rate_text(fps) + " fps", "");
}
}  // namespace

Expected<LocalPoses> resample_to_poses(const Bvh& bvh, double fps, ResampleMethod method) {
  if (Status s = check_resample(bvh, fps); !s) return s.error();
  if (same_rate(bvh, fps)) return local_poses_from_channels(bvh);
  if (method == ResampleMethod::Decimate) {
    Expected<int> ratio = decimation_ratio(bvh, fps);
    if (!ratio) return ratio.error();
    return decimate(bvh, *ratio);
  }
  return interpolate(bvh, fps);
}

Expected<Bvh> resample_to_fps(const Bvh& bvh, double fps, ResampleMethod method) {
  if (Status s = check_resample(bvh, fps); !s) return s.error();
  if (same_rate(bvh, fps)) return bvh;
  Bvh out;
  out.skeleton = bvh.skeleton;
  out.set_frame_time(1.0 / fps);
  if (method == ResampleMethod::Decimate) {  // rows copied exactly
    Expected<int> ratio = decimation_ratio(bvh, fps);
    if (!ratio) return ratio.error();
    out.frames = bvh.frames == 0 ? 0 : (bvh.frames - 1) / *ratio + 1;
    const std::size_t channels = static_cast<std::size_t>(bvh.skeleton.channel_count());
    out.values.resize(static_cast<std::size_t>(out.frames) * channels);
    for (int k = 0; k < out.frames; ++k) std::copy(bvh.frame(k * *ratio), bvh.frame(k * *ratio) + channels, out.frame(k));
    return out;
  }
  const LocalPoses poses = interpolate(bvh, fps);
  out.frames = poses.frames;
  out.values = channels_from_local_poses(out.skeleton, poses, bvh.frames > 0 ? bvh.frame(0) : nullptr);
  return out;
}

}  // namespace motion
}  // namespace bvhtok
