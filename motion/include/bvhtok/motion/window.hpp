// Cutting a take into fixed-length windows (the paper: 64 frames at 20 fps, step 10) with the words
// that overlap each, and the non-speech filter (drop windows with fewer than 2 words).
// Frames and steps are counted in frames of the clip; times in seconds. See data-spec/dataset.md.
#pragma once

#include <vector>

#include "bvhtok/motion/transcript.hpp"

namespace bvhtok {
inline namespace motion {

struct WindowOptions {
  double fps = 20;    ///< frame rate of the clip the windows are cut from
  int frames = 64;    ///< window length in frames (the paper's T)
  int step = 10;      ///< frames between window starts
  int min_words = 2;  ///< windows with fewer overlapping words are dropped (0 keeps all)
};

/// One window: frames [start_frame, start_frame + frames), time [start_time, end_time).
struct Window {
  int start_frame = 0;
  double start_time = 0;        ///< start_frame / fps
  double end_time = 0;          ///< (start_frame + frames) / fps
  std::vector<int> tokens;      ///< indices of transcript tokens overlapping the span (markers included)
  int word_count = 0;           ///< how many of them are words
  bool kept = false;            ///< word_count >= min_words
};

/// The window of `options.frames` frames that starts at frame `start_frame`, with the tokens of
/// `transcript` (in time order) that overlap it: a token overlaps when token.start < end_time and
/// token.end > start_time (a zero-length token at t overlaps when start_time <= t < end_time);
/// `kept` applies `options.min_words`. The one window rule of datasets and of generation.
Window window_at(int start_frame, const Transcript& transcript, const WindowOptions& options);

/// Every window that fits in `total_frames` frames: window_at(0), window_at(step), window_at(2 step), ...
/// while start + frames <= total_frames. Empty when frames, step or fps is not positive.
std::vector<Window> cut_windows(int total_frames, const Transcript& transcript, const WindowOptions& options);

/// The word id spoken at each of the window's frames (0: none). Frame f of the clip, at time f / fps,
/// shows token w when floor(w.start * fps) <= f < max(ceil(w.end * fps), floor(w.start * fps) + 1);
/// a later token wins where two meet. `word_id(token_index)` maps a word token to its id (> 0);
/// markers are not words and give 0.
template <class WordId>
std::vector<int> frame_word_ids(const Window& window, const Transcript& transcript, const WindowOptions& options,
                                WordId word_id);

}  // namespace motion
}  // namespace bvhtok

#include "bvhtok/motion/window_impl.hpp"
