// Captions from a transcript: the words shown at each moment while they are spoken, for videos and the web
// player (one rule for both).
#pragma once

#include <string>
#include <vector>

#include "bvhtok/motion/transcript.hpp"

namespace bvhtok {
inline namespace motion {

/// How long (seconds) a word stays in the caption after it ends.
inline constexpr double kCaptionLingerSeconds = 1.5;

/// The caption at `seconds`: the words (as written) of `transcript` spoken in the last 1.5 s up to `seconds`
/// (a word counts from its start to 1.5 s after its end), in time order, joined by spaces; empty in silence.
std::string caption_at(const Transcript& transcript, double seconds);

/// A change of caption: from `start` (seconds) until the next cue's start, the caption is `text`.
struct CaptionCue {
  double start = 0;
  std::string text;
};

/// Every change of caption_at over the transcript, in time order, starting with the caption at 0 s: the
/// caption at time t is the text of the last cue whose start <= t (ties at a word's start or end resolve as
/// caption_at does: a word shows from its start, and still at exactly 1.5 s after its end).
std::vector<CaptionCue> caption_cues(const Transcript& transcript);

}  // namespace motion
}  // namespace bvhtok
