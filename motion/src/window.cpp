#include "bvhtok/motion/window.hpp"

#include <algorithm>

namespace bvhtok {

std::vector<Window> cut_windows(int total_frames, const Transcript& transcript, const WindowOptions& options) {
  std::vector<Window> windows;
  if (options.frames <= 0 || options.step <= 0 || options.fps <= 0) return windows;
  const auto& tokens = transcript.tokens;
  std::size_t first_candidate = 0;  // tokens are sorted by start; skip those that ended before the window
  for (int start = 0; start + options.frames <= total_frames; start += options.step) {
    Window w;
    w.start_frame = start;
    w.start_time = start / options.fps;
    w.end_time = (start + options.frames) / options.fps;
    while (first_candidate < tokens.size() && tokens[first_candidate].end < w.start_time &&
           tokens[first_candidate].start < w.start_time)
      ++first_candidate;
    for (std::size_t t = first_candidate; t < tokens.size() && tokens[t].start < w.end_time; ++t) {
      const TimedToken& token = tokens[t];
      const bool overlaps = token.end > token.start ? token.end > w.start_time : token.start >= w.start_time;
      if (!overlaps) continue;
      w.tokens.push_back(static_cast<int>(t));
      w.word_count += token.is_word ? 1 : 0;
    }
    w.kept = w.word_count >= options.min_words;
    windows.push_back(std::move(w));
  }
  return windows;
}

}  // namespace bvhtok
