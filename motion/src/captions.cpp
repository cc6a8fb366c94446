#include "bvhtok/motion/captions.hpp"

#include <algorithm>
#include <cmath>

namespace bvhtok {
inline namespace motion {

std::string caption_at(const Transcript& transcript, double seconds) {
  std::string caption;
  for (const TimedToken& token : transcript.tokens) {
    if (!token.is_word || token.start > seconds || token.end + kCaptionLingerSeconds < seconds) continue;
    caption += (caption.empty() ? "" : " ") + token.raw;
  }
  return caption;
}

std::vector<CaptionCue> caption_cues(const Transcript& transcript) {
  // The caption only changes at a word's start (it appears) or just after its end + linger (it goes).
  std::vector<double> changes = {0.0};
  for (const TimedToken& token : transcript.tokens) {
    if (!token.is_word) continue;
    changes.push_back(std::max(0.0, token.start));
    changes.push_back(std::nextafter(token.end + kCaptionLingerSeconds, INFINITY));
  }
  std::sort(changes.begin(), changes.end());
  changes.erase(std::unique(changes.begin(), changes.end()), changes.end());
  std::vector<CaptionCue> cues;
  for (double t : changes) {
    std::string text = caption_at(transcript, t);
    if (!cues.empty() && cues.back().text == text) continue;
    cues.push_back({t, std::move(text)});
  }
  return cues;
}

}  // namespace motion
}  // namespace bvhtok
