// The sizes bvhtok accepts, checked before anything is allocated, so that a valid-looking number (a
// frame time of 1e6 s, --fps 1e7, a 1 Hz WAV resampled to 16 kHz, a 4096x4096 contact sheet of 100
// poses) is refused with an error naming the file and the limit instead of exhausting memory.
// Documented in data-spec/limits.md.
#pragma once

#include <cstdint>
#include <string>

#include "bvhtok/base/error.hpp"

namespace bvhtok {
inline namespace base {

/// Frames in one clip: 10^7 (about 23 hours at 120 fps, 139 hours at 20 fps).
inline constexpr std::int64_t kMaxClipFrames = 10'000'000;
/// Values (frames x channels) in one clip: 2^27, 1 GiB as doubles (74 minutes of an 83-joint skeleton
/// at 120 fps; the cleaning steps hold several copies, so this bounds a command to a few GiB).
inline constexpr std::int64_t kMaxClipValues = std::int64_t{1} << 27;
/// Audio samples in one clip: 2^31 - 1 (37 hours at 16 kHz; 8 GiB as floats).
inline constexpr std::int64_t kMaxAudioSamples = (std::int64_t{1} << 31) - 1;
/// Frame rates, in frames per second: 10^-3 .. 10^5 (a BVH frame time of 10 us .. 1000 s).
inline constexpr double kMinFrameRate = 1e-3, kMaxFrameRate = 1e5;
/// Audio sample rates, in Hz: 1000 .. 768000.
inline constexpr int kMinAudioRate = 1000, kMaxAudioRate = 768000;
/// Pixels in one picture: 2^26 (8192 x 8192; 192 MiB as RGB); each side at most 32768.
inline constexpr std::int64_t kMaxImagePixels = std::int64_t{1} << 26;
inline constexpr int kMaxImageSide = 32768;

/// Refuses `count` (a real number: it may come from a product of rates and durations) of `what`
/// ("frames", "audio samples", ...) above `limit` or not finite; the error names `file`.
Status check_count(double count, std::int64_t limit, const std::string& what, const std::string& file);

/// Refuses a frame rate outside kMinFrameRate .. kMaxFrameRate (or not finite); `what` names its origin.
Status check_frame_rate(double fps, const std::string& what, const std::string& file = {});

}  // namespace base
}  // namespace bvhtok
