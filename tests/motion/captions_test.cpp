// Captions (motion/captions.hpp): which words show when, for the video and the web player.
#include "bvhtok/motion/captions.hpp"

#include <doctest/doctest.h>

#include <tuple>

using namespace bvhtok;

namespace {

Transcript three_words() {
  Transcript t;
  for (const auto& [start, end, word] : std::vector<std::tuple<double, double, std::string>>{{0.2, 0.4, "Hello"}, {0.5, 0.9, "there,"},
                                                                                          {5.0, 5.5, "again"}}) {
    TimedToken token;
    token.start = start;
    token.end = end;
    token.raw = word;
    token.word = word;
    token.is_word = true;
    t.tokens.push_back(token);
  }
  TimedToken marker;  // not a word: never shown
  marker.start = 3.0;
  marker.end = 3.2;
  marker.raw = "###";
  t.tokens.push_back(marker);
  return t;
}

}  // namespace

TEST_CASE("caption_at: the words spoken in the last 1.5 s, in order; nothing in silence") {
  const Transcript t = three_words();
  CHECK(caption_at(t, 0.1) == "");
  CHECK(caption_at(t, 0.3) == "Hello");
  CHECK(caption_at(t, 0.6) == "Hello there,");
  CHECK(caption_at(t, 2.0) == "there,");
  CHECK(caption_at(t, 3.1) == "");
  CHECK(caption_at(t, 5.2) == "again");
}

TEST_CASE("caption_cues: the last cue at or before t holds caption_at(t), at every time") {
  const Transcript t = three_words();
  const std::vector<CaptionCue> cues = caption_cues(t);
  REQUIRE(!cues.empty());
  CHECK(cues.front().start == 0.0);
  CHECK(cues.front().text == "");
  for (std::size_t i = 1; i < cues.size(); ++i) {
    CHECK(cues[i].start > cues[i - 1].start);
    CHECK(cues[i].text != cues[i - 1].text);  // only changes
  }
  CHECK(cues.size() == 7);  // "", Hello, Hello there,, there,, "", again, ""
  for (double time = 0; time < 8; time += 0.01) {
    std::size_t k = 0;
    while (k + 1 < cues.size() && cues[k + 1].start <= time) ++k;
    CAPTURE(time);
    CHECK(cues[k].text == caption_at(t, time));
  }
  CHECK(caption_cues(Transcript{}).size() == 1);
}
