#include "bvhtok/motion/window.hpp"

#include <algorithm>

namespace bvhtok {
inline namespace motion {

namespace {

// window_at from token `first` on: tokens before it ended (and started) before the window's start.
Window window_from(int start_frame, const Transcript& transcript, const WindowOptions& options, std::size_t first) {
  Window w;
  w.start_frame = start_frame;
  w.start_time = start_frame / options.fps;
  w.end_time = (static_cast<double>(start_frame) + options.frames) / options.fps;
  const auto& tokens = transcript.tokens;
  for (std::size_t t = first; t < tokens.size() && tokens[t].start < w.end_time; ++t) {
    const TimedToken& token = tokens[t];
    const bool overlaps = token.end > token.start ? token.end > w.start_time : token.start >= w.start_time;
    if (!overlaps) continue;
    w.tokens.push_back(static_cast<int>(t));
    w.word_count += token.is_word ? 1 : 0;
  }
  w.kept = w.word_count >= options.min_words;
  return w;
}

}  // namespace

Window window_at(int start_frame, const Transcript& transcript, const WindowOptions& options) {
  return window_from(start_frame, transcript, options, 0);
}

std::vector<Window> cut_windows(int total_frames, const Transcript& transcript, const WindowOptions& options) {
  std::vector<Window> windows;
  if (options.frames <= 0 || options.step <= 0 || options.fps <= 0) return windows;
  const auto& tokens = transcript.tokens;
  std::size_t first_candidate = 0;  // tokens are in time order: skip those that ended before the window
  for (long long start = 0; start + options.frames <= total_frames; start += options.step) {
    const double start_time = start / options.fps;
    while (first_candidate < tokens.size() && tokens[first_candidate].end < start_time &&
           tokens[first_candidate].start < start_time)
      ++first_candidate;
    windows.push_back(window_from(static_cast<int>(start), transcript, options, first_candidate));
  }
  return windows;
}

}  // namespace motion
}  // namespace bvhtok
