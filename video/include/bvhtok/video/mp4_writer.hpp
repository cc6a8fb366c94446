// MP4 files through FFmpeg's libraries: H.264 video (libx264, yuv420p: plays in browsers and QuickTime) from
// RGB frames, and the speech as AAC, muxed with the index at the front (faststart). The file is built in
// memory and written atomically at the end (a temporary, then rename).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "bvhtok/base/error.hpp"

namespace bvhtok {
inline namespace video {

struct Mp4Settings {
  int width = 1280, height = 720;  ///< pixels, both even
  int fps = 30;                    ///< frames per second
  int audio_rate = 0;              ///< Hz of the mono speech; 0: no audio stream
  int crf = 20;                    ///< x264 quality (lower is better; 18..23 look alike on a mannequin)
};

/// Writes one MP4: add frames in order, then the audio, then finish().
class Mp4Writer {
 public:
  /// Sets up the encoders. Errors: no H.264 or AAC encoder in this FFmpeg, odd sizes.
  static Expected<Mp4Writer> create(const Mp4Settings& settings);
  Mp4Writer(Mp4Writer&&) noexcept;
  Mp4Writer& operator=(Mp4Writer&&) noexcept;
  ~Mp4Writer();

  /// Encodes one frame: width * height * 3 bytes of RGB, rows top to bottom.
  Status add_frame(const std::uint8_t* rgb);
  /// Encodes the speech (mono, [-1, 1], settings.audio_rate Hz) after the last frame was added.
  Status add_audio(const std::vector<float>& samples);
  /// Flushes the encoders and writes the file to `path` atomically.
  Status finish(const std::string& path);

 private:
  struct State;
  explicit Mp4Writer(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace video
}  // namespace bvhtok
