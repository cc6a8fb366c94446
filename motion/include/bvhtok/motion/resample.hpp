// Changing the frame rate of a clip by time.
//
// Timing: input frame i is at i / r_in, where r_in is Bvh::nominal_fps() (a header frame time of
// 0.0333333 is 30 fps exactly: the header text is a rounded 1/30). Output frame k is at exactly k / fps,
// for k = 0 .. K-1 with K = floor((N - 1) * fps / r_in) + 1: the output never extends past the last
// input frame (30 -> 20 fps: N frames give floor((N - 1) * 2 / 3) + 1).
// Interpolation: rotations by quaternion slerp along the shorter arc, translations linearly; the
// result is written back in each joint's own Euler order, continuous from frame to frame.
#pragma once

#include "bvhtok/base/error.hpp"
#include "bvhtok/skeleton/pose.hpp"
#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok {
inline namespace motion {

enum class ResampleMethod {
  Interpolate,  ///< slerp / linear interpolation at the output times (any ratio)
  Decimate,     ///< keep every r-th frame; only for an integer ratio r = r_in / fps (values copied exactly)
};

/// Number of output frames for `frames` input frames, `source_fps` -> `target_fps` (see above).
int resampled_frame_count(int frames, double source_fps, double target_fps);

/// True when `fps` is the clip's rate (Bvh::nominal_fps()) already.
bool same_rate(const Bvh& bvh, double fps);

/// The local poses of the clip at `fps` (same rules as resample_to_fps), without converting them
/// back to channels: for pipelines that go on with poses (joint selection, features).
Expected<LocalPoses> resample_to_poses(const Bvh& bvh, double fps, ResampleMethod method = ResampleMethod::Interpolate);

/// The clip at `fps` frames per second. A clip already at that rate is returned unchanged (its frame
/// time text kept). Errors for fps <= 0 and for Decimate with a non-integer ratio.
Expected<Bvh> resample_to_fps(const Bvh& bvh, double fps, ResampleMethod method = ResampleMethod::Interpolate);

}  // namespace motion
}  // namespace bvhtok
