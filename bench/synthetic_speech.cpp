#include "synthetic_speech.hpp"

#include <algorithm>
#include <cmath>

namespace bench {

bvhtok::Audio synthetic_speech(Rng& rng, double seconds, int rate) {
  bvhtok::Audio audio;
  audio.sample_rate = rate;
  const std::size_t n = static_cast<std::size_t>(std::llround(seconds * rate));
  audio.samples.assign(n, 0.0f);
  double t = 0;
  while (t < seconds) {
    const double phrase_end = std::min(seconds, t + rng.uniform(1.0, 3.0));
    while (t < phrase_end) {
      const double length = rng.uniform(0.08, 0.25), gain = rng.uniform(0.2, 0.6);
      const std::size_t from = static_cast<std::size_t>(t * rate);
      const std::size_t to = std::min(n, static_cast<std::size_t>((t + length) * rate));
      double low = 0;
      for (std::size_t i = from; i < to; ++i) {
        const double phase = static_cast<double>(i - from) / static_cast<double>(to - from);
        const double envelope = 0.5 - 0.5 * std::cos(2 * M_PI * phase);
        low += 0.35 * (rng.uniform(-1.0, 1.0) - low);
        audio.samples[i] = static_cast<float>(gain * envelope * low * 2.0);
      }
      t += 1.0 / rng.uniform(4.0, 7.0);
    }
    t += rng.uniform(0.2, 0.7);
  }
  return audio;
}

}  // namespace bench
