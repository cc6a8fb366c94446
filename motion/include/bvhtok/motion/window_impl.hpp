// Template definitions for window.hpp; not a public header on its own.
#pragma once

#include <algorithm>
#include <cmath>

namespace bvhtok {
inline namespace motion {

template <class WordId>
std::vector<int> frame_word_ids(const Window& window, const Transcript& transcript, const WindowOptions& options,
                                WordId word_id) {
  std::vector<int> ids(static_cast<std::size_t>(options.frames), 0);
  for (int t : window.tokens) {
    const TimedToken& token = transcript.tokens[static_cast<std::size_t>(t)];
    if (!token.is_word) continue;
    const int first = static_cast<int>(std::floor(token.start * options.fps));
    const int last = std::max(static_cast<int>(std::ceil(token.end * options.fps)), first + 1);  // exclusive
    const int id = word_id(t);
    for (int f = std::max(first, window.start_frame); f < std::min(last, window.start_frame + options.frames); ++f)
      ids[static_cast<std::size_t>(f - window.start_frame)] = id;
  }
  return ids;
}

}  // namespace motion
}  // namespace bvhtok
