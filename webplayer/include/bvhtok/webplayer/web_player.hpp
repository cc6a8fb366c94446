// `bvhtok view`: a 3D motion player in one self-contained HTML file. Each clip is played by the shaded
// mannequin (interchange/mannequin.hpp, as a GLB from gltf_export.hpp) in three.js (Debian's libjs-three,
// inlined), side by side with labels, under an orbit camera framed on every body; with the speech
// embedded (played in sync: play, pause, scrub and speed move it too) and the transcript's words as
// captions. Opens offline in any browser. Specified in data-spec/web-player.md.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "bvhtok/audio/audio.hpp"
#include "bvhtok/base/error.hpp"
#include "bvhtok/motion/transcript.hpp"
#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok {
inline namespace webplayer {

/// One clip to play, with its label.
struct WebPlayerClip {
  std::string label;
  Bvh clip;
};

struct WebPlayerOptions {
  std::string title;                     ///< the page's title; empty: the labels joined by " | "
  std::optional<Audio> audio;            ///< the speech, mono; embedded as 16-bit PCM WAV
  std::optional<Transcript> transcript;  ///< the words, shown as captions while spoken (motion/captions.hpp)
  double yaw_degrees = 0;                ///< the camera's start: 0 from the front (+Z), 90 from +X
  double pitch_degrees = 8;              ///< above the horizontal
};

/// What a page holds.
struct WebPlayerReport {
  std::size_t bytes = 0;        ///< the page's size
  std::size_t motion_bytes = 0; ///< of which the clips' GLB files (base64)
  std::size_t audio_bytes = 0;  ///< of which the speech (base64 WAV)
  double seconds = 0;           ///< how long it plays: the longest clip or the audio
  std::vector<std::string> notes;  ///< e.g. "a.bvh (4 s) is shorter than the speech (6 s): it holds its last pose"
};

/// The page for `clips`. Errors: no clip, a clip without frames, a clip glTF cannot hold (gltf_bytes's errors),
/// audio that cannot be written as WAV.
Expected<std::string> web_player_page(const std::vector<WebPlayerClip>& clips, const WebPlayerOptions& options,
                                      WebPlayerReport* report = nullptr);

/// web_player_page written to `path` atomically (a temporary file, then rename).
Expected<WebPlayerReport> write_web_player(const std::string& path, const std::vector<WebPlayerClip>& clips,
                                           const WebPlayerOptions& options);

}  // namespace webplayer
}  // namespace bvhtok
