// Windows, the words they overlap, the non-speech filter and per-frame word ids.
#include <doctest/doctest.h>

#include "bvhtok/motion/window.hpp"
#include "test_support.hpp"

using namespace bvhtok;

namespace {
TimedToken token(double start, double end, const char* word, bool is_word = true) {
  TimedToken t;
  t.start = start;
  t.end = end;
  t.raw = word;
  t.word = word;
  t.is_word = is_word;
  return t;
}
}  // namespace

TEST_CASE("windows of 64 frames with step 10 at 20 fps: count, spans, overlapping words, filter") {
  Transcript transcript;
  transcript.tokens = {token(0.10, 0.50, "so"), token(0.60, 0.90, "the"), token(1.0, 1.2, "###", false),
                       token(5.00, 5.40, "thing"), token(20.0, 20.4, "late"), token(20.5, 20.9, "words")};
  const WindowOptions options;  // 20 fps, 64, 10, min 2 words
  const std::vector<Window> windows = cut_windows(600, transcript, options);  // 30 s
  CHECK(windows.size() == (600 - 64) / 10 + 1);
  CHECK(windows[0].start_time == 0.0);
  CHECK(windows[0].end_time == doctest::Approx(3.2));
  CHECK(windows[0].tokens == std::vector<int>{0, 1, 2});
  CHECK(windows[0].word_count == 2);  // the marker is not a word
  CHECK(windows[0].kept);
  // Window 3 starts at 1.5 s: only "thing" (5.0 s) is beyond its end (4.7 s): no words.
  CHECK(windows[3].word_count == 0);
  CHECK_FALSE(windows[3].kept);
  // The window starting at 3.0 s holds only "thing" (5.0-5.4 s): one word, dropped.
  CHECK(windows[6].word_count == 1);
  CHECK_FALSE(windows[6].kept);
  int kept = 0;
  for (const Window& w : windows) kept += w.kept;
  // Kept: windows starting <= 0.5 s (frames 0..10 covering "so" and "the": starts 0, 10)
  // and windows covering 20.0-20.9 s: starts from 17.7 s to 20.0 s -> frames 360..400 (5 windows).
  CHECK(kept == 2 + 5);
  WindowOptions all = options;
  all.min_words = 0;
  for (const Window& w : cut_windows(600, transcript, all)) CHECK(w.kept);
  CHECK(cut_windows(63, transcript, options).empty());
  CHECK(cut_windows(64, transcript, options).size() == 1);
}

TEST_CASE("word ids per frame: floor(start*fps) to ceil(end*fps), 0 elsewhere and for markers") {
  Transcript transcript;
  transcript.tokens = {token(0.10, 0.50, "so"), token(0.52, 0.53, "a"), token(1.0, 1.2, "###", false)};
  Window w = cut_windows(64, transcript, WindowOptions{})[0];
  const std::vector<int> ids = frame_word_ids(w, transcript, WindowOptions{}, [](int t) { return t + 1; });
  REQUIRE(ids.size() == 64);
  CHECK(ids[1] == 0);  // 0.05 s
  for (int f = 2; f < 10; ++f) CHECK(ids[static_cast<std::size_t>(f)] == 1);  // 0.10 .. 0.50 s
  CHECK(ids[10] == 2);  // the short word "a" (0.52-0.53) still shows on frame 10, after "so"
  CHECK(ids[11] == 0);
  for (int f = 20; f < 24; ++f) CHECK(ids[static_cast<std::size_t>(f)] == 0);  // the marker
}

TEST_CASE("real GENEA transcript 009: windows inside its 10 s silences are dropped") {
  Expected<Transcript> transcript = read_transcript_tsv(test::shared_file("genea2023_tsv/trn_2023_v0_009_main-agent.tsv"));
  REQUIRE(transcript.ok());
  const WindowOptions options;
  const int frames = static_cast<int>(61.3 * options.fps);
  const std::vector<Window> windows = cut_windows(frames, *transcript, options);
  int inside = 0;
  for (const Window& w : windows) {
    const bool in_gap = (w.start_time >= 46.85 && w.end_time <= 57.13) || (w.start_time >= 23.96 && w.end_time <= 33.9);
    if (!in_gap) continue;
    ++inside;
    CHECK(w.word_count == 0);
    CHECK_FALSE(w.kept);
  }
  CHECK(inside >= 2 * 5);  // each gap holds several whole windows
}

TEST_CASE("window_at is the rule of cut_windows at any start, zero-length tokens included") {
  Transcript transcript;
  transcript.tokens = {token(0.10, 0.50, "so"), token(0.60, 0.60, "uh"), token(0.60, 0.90, "the"),
                       token(3.20, 3.20, "edge"), token(3.25, 3.60, "next"), token(5.00, 5.40, "thing")};
  WindowOptions options;  // 20 fps, 64 frames, step 10, min 2 words
  options.step = 1;
  const std::vector<Window> windows = cut_windows(140, transcript, options);
  REQUIRE(windows.size() == 140 - 64 + 1);
  for (const Window& expected : windows) {
    const Window w = window_at(expected.start_frame, transcript, options);
    CHECK(w.start_time == expected.start_time);
    CHECK(w.end_time == expected.end_time);
    CHECK(w.tokens == expected.tokens);
    CHECK(w.word_count == expected.word_count);
    CHECK(w.kept == expected.kept);
  }
  // A zero-length token at the window's end time is outside it; at its start, inside.
  CHECK(window_at(0, transcript, options).tokens == std::vector<int>{0, 1, 2});
  CHECK(window_at(64, transcript, options).tokens == std::vector<int>{3, 4, 5});
  // Beyond the transcript (as generation asks for the last windows): no tokens, not kept.
  const Window late = window_at(1000, transcript, options);
  CHECK(late.tokens.empty());
  CHECK_FALSE(late.kept);
}
