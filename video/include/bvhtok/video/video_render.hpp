// `bvhtok video`: clips played by the shaded mannequin, side by side, with the speech, as an H.264/AAC MP4 (or
// numbered PNG frames). Specified in data-spec/video.md.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "bvhtok/audio/audio.hpp"
#include "bvhtok/base/error.hpp"
#include "bvhtok/motion/captions.hpp"
#include "bvhtok/motion/transcript.hpp"
#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok {
inline namespace video {

/// Where the camera looks from.
enum class CameraView {
  Front,         ///< from the figures' front (+Z), a little above
  Side,          ///< from their left (+X)
  ThreeQuarter,  ///< 35 degrees round from the front, a little above
  Upper,         ///< the front, framed from the knees up (GENEA's upper-body framing)
};

struct VideoOptions {
  int width = 1280, height = 720;  ///< pixels (even)
  int fps = 30;                    ///< video frames per second; the motion is resampled by time to it
  CameraView view = CameraView::Front;
  std::optional<double> yaw_degrees;    ///< overrides the view's yaw (0: from +Z, 90: from +X)
  std::optional<double> pitch_degrees;  ///< overrides the view's pitch (above the horizontal)
  double distance_scale = 1;            ///< > 1 moves the camera back from the automatic framing
  bool hold_lower_body = false;         ///< hips (root) and legs keep their first-frame pose (GENEA's upper-body mode)
  std::optional<Audio> audio;           ///< the speech, mono
  std::optional<Transcript> transcript; ///< the words, shown as captions at the bottom while spoken (motion/captions.hpp)
};

/// One clip to show, with its label.
struct VideoClip {
  std::string label;
  Bvh clip;
};

struct VideoReport {
  int frames = 0;              ///< video frames written
  double seconds = 0;          ///< frames / fps
  std::string renderer;        ///< the OpenGL renderer ("llvmpipe ...")
  std::vector<std::string> notes;  ///< e.g. "the audio (9.5 s) is padded with silence to the motion's 10 s"
};

/// Called after each frame with (frames done, frames in all).
using VideoProgress = std::function<void(int, int)>;

/// Renders `clips` to `output`: an .mp4 (H.264 yuv420p + AAC when there is audio), or, when the name holds a
/// printf pattern such as `frames/%05d.png`, one PNG per frame (numbered from 0). The video lasts as long as the
/// longest clip or the audio, whichever is longer: a shorter clip holds its last pose, shorter audio is padded
/// with silence (both noted). Errors: no clip, an empty clip, no OpenGL through EGL, encoder failures.
Expected<VideoReport> write_video(const std::string& output, const std::vector<VideoClip>& clips, const VideoOptions& options,
                                  const VideoProgress& progress = {});

/// True when `output` names numbered PNG frames (it holds a '%').
bool is_frame_pattern(const std::string& output);
/// Refuses a frame pattern unless it holds exactly one `%d` (optionally `%0Nd`, N of at most two digits) and
/// otherwise only `%%`, and ends in `.png` (so no frame can replace a BVH, WAV or other input): the name is used
/// as a printf format.
Status check_frame_pattern(const std::string& pattern);

}  // namespace video
}  // namespace bvhtok
