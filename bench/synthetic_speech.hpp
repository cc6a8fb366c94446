// SYNTHETIC speech-like audio for the benchmarks that need speech (bench_video, bench_web_player).
#pragma once

#include "bench_support.hpp"
#include "bvhtok/audio/audio.hpp"

namespace bench {

// White noise shaped into syllables (4 to 7 a second, 80 to 250 ms each, raised cosine envelopes) in phrases of
// 1 to 3 s separated by 200 to 700 ms pauses, smoothed by a one-pole low-pass so that it sounds more voiced than
// hiss; `seconds` long at `rate` Hz, mono. Deterministic from `rng`. Not real speech.
bvhtok::Audio synthetic_speech(Rng& rng, double seconds, int rate);

}  // namespace bench
