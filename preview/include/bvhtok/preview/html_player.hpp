// A motion player in one self-contained HTML file: the clips' world joint positions (float32,
// base64) and a small script drawing them as stick figures on a canvas, with play/pause, a
// timeline scrubber, playback speed and an orbit camera (drag to turn, wheel to zoom). No network
// access is needed to open it. See data-spec/render.md.
#pragma once

#include <string>
#include <vector>

#include "bvhtok/preview/render.hpp"

namespace bvhtok::preview {

/// The HTML page for `clips` (several play side by side, each captioned with its name), titled
/// `title`. Positions are in file units, the clips' frame rate is the first clip's.
std::string html_player(const std::vector<Clip>& clips, const std::string& title);

/// html_player written atomically (temporary file + rename).
Status write_html_player(const std::string& path, const std::vector<Clip>& clips, const std::string& title);

}  // namespace bvhtok::preview
