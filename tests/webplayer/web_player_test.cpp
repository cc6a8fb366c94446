// bvhtok view (webplayer/web_player.hpp): one self-contained page holding three.js, the clips as GLB, the speech
// as WAV and the caption cues; played in headless Chromium (Debian's chromium, test-only): screenshots show
// every body inside the canvas at the first and a late frame, the speech's clock drives the motion after play,
// after a scrub and at another speed (and the motion stops where the sound stops), captions show the words spoken; bad input leaves no page.
#include "bvhtok/webplayer/web_player.hpp"

#include <doctest/doctest.h>
#include <stb/stb_image.h>

#include <cmath>
#include <cctype>
#include <cstring>
#include <map>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <regex>

#include "bvhtok/base/files.hpp"
#include "bvhtok/motion/captions.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "test_support.hpp"

using namespace bvhtok;
namespace fs = std::filesystem;

namespace {

test::CliRun run(const std::string& args) { return test::run_bvhtok("", args); }

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

const std::string kTake = std::string(BVHTOK_REPO_DATA) + "/takes/trn/bvh/demo_000.bvh";  // 200 frames at 20 fps
const std::string kTakeWords = std::string(BVHTOK_REPO_DATA) + "/takes/trn/tsv/demo_000.tsv";

// 6 s of a 440 Hz tone at 16 kHz.
void write_tone(const std::string& path, double seconds) {
  Audio audio;
  audio.sample_rate = 16000;
  for (int i = 0; i < static_cast<int>(seconds * audio.sample_rate); ++i)
    audio.samples.push_back(0.3f * static_cast<float>(std::sin(2 * 3.14159265 * 440.0 * i / audio.sample_rate)));
  REQUIRE(write_wav(path, audio).ok());
}

std::string read_text(const std::string& path) {
  std::string text;
  REQUIRE(read_file(path, text).ok());
  return text;
}

std::string base64_decode(const std::string& text) {
  std::string out;
  std::uint32_t group = 0;
  int bits = 0;
  for (char c : text) {
    const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    const char* at = c == '=' ? nullptr : std::strchr(digits, c);
    if (!at || !c) continue;
    group = (group << 6) | static_cast<std::uint32_t>(at - digits);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>((group >> bits) & 0xFF);
    }
  }
  return out;
}

// The page's #bvhtok-data JSON.
nlohmann::json page_data(const std::string& page) {
  const std::string open = "<script type=\"application/json\" id=\"bvhtok-data\">";
  const std::size_t begin = page.find(open);
  REQUIRE(begin != std::string::npos);
  const std::size_t from = begin + open.size(), end = page.find("</script>", from);
  return nlohmann::json::parse(page.substr(from, end - from));
}

// Headless Chromium on `page` with `hash`; WebGL through SwiftShader, sound allowed to start without a click. (No
// host-resolver rules to cut the network: they end --virtual-time-budget early. That the page needs no network is
// checked on its markup.)
std::string chromium(const test::TempDir& dir, const std::string& page, const std::string& hash, const std::string& what) {
  REQUIRE_MESSAGE(test::run_shell("command -v chromium").code == 0, "chromium is not installed: run scripts/install-deps.sh");
  const std::string command = "timeout 120 chromium --headless --no-sandbox --disable-gpu --no-first-run --disable-dev-shm-usage "
                              "--enable-unsafe-swiftshader --use-angle=swiftshader --autoplay-policy=no-user-gesture-required "
                              "--user-data-dir=" + dir.file("profile") + " " + what +
                              " 'file://" + page + hash + "' 2>/dev/null";
  const test::CliRun r = test::run_shell(command);
  REQUIRE_MESSAGE(r.code == 0, command);
  return r.output;
}

// The page's state (document.body's data-* attributes, names as in HTML: audio-time) once `condition` (JavaScript)
// holds on it, by tests/webplayer/drive_page.js (the DevTools protocol; it polls every 50 ms, for up to a minute,
// so a slow start on a busy machine only waits longer). The default condition: loaded and drawn once.
std::map<std::string, std::string> page_state(const test::TempDir& dir, const std::string& page, const std::string& hash,
                                              const std::string& condition = "document.body.dataset.frame !== undefined") {
  const std::string command = "NODE_PATH= node " + std::string(BVHTOK_TEST_SOURCE) + "/webplayer/drive_page.js 'file://" + page + hash +
                              "' \"document.body.dataset.ready && (" + condition + ")\" 60000 " + dir.file("driver-profile") + " 2>&1";
  const test::CliRun r = test::run_shell(command);
  REQUIRE_MESSAGE(r.code == 0, command << ": " << r.output);
  const nlohmann::json data = nlohmann::json::parse(r.output);
  std::map<std::string, std::string> state;
  for (const auto& [key, value] : data.items()) {
    std::string name;  // camelCase -> data-attribute-case
    for (char c : key) name += std::isupper(static_cast<unsigned char>(c)) ? std::string("-") + static_cast<char>(std::tolower(c)) : std::string(1, c);
    state[name] = value.get<std::string>();
  }
  REQUIRE(state["ready"].rfind("clips=", 0) == 0);
  return state;
}

struct Png {
  int width = 0, height = 0;
  std::vector<unsigned char> rgb;
  const unsigned char* at(int x, int y) const { return rgb.data() + 3 * (static_cast<std::size_t>(y) * width + x); }
};

Png screenshot(const test::TempDir& dir, const std::string& page, const std::string& hash, const std::string& name) {
  chromium(dir, page, hash, "--window-size=960,600 --virtual-time-budget=8000 --screenshot=" + dir.file(name));
  int w = 0, h = 0, n = 0;
  unsigned char* data = stbi_load(dir.file(name).c_str(), &w, &h, &n, 3);
  REQUIRE_MESSAGE(data != nullptr, "cannot read " << name);
  Png png{w, h, std::vector<unsigned char>(data, data + static_cast<std::size_t>(w) * h * 3)};
  stbi_image_free(data);
  return png;
}

// The mannequin's left/right tints (interchange/mannequin.hpp) after shading.
bool tinted(const unsigned char* p) { return (p[0] > p[2] + 25 && p[0] > 90) || (p[2] > p[0] + 25 && p[2] > 90); }

}  // namespace

TEST_CASE("bvhtok view: one self-contained page: three.js, every clip as a GLB, the speech as WAV, the caption cues") {
  const test::TempDir dir;
  write_tone(dir.file("speech.wav"), 6.0);
  const std::string trinity = test::shared_file("naogestures_trinity/rand_21.bvh");
  const test::CliRun made = run("view " + kTake + " " + trinity + " --audio " + dir.file("speech.wav") + " --transcript " + kTakeWords +
                                " -o " + dir.file("p.html"));
  REQUIRE_MESSAGE(made.code == 0, made.output);
  CHECK(contains(made.output, "2 clip(s)"));
  CHECK(contains(made.output, "with the speech and captions"));
  const std::string page = read_text(dir.file("p.html"));
  // Offline: outside the scripts nothing refers to another file; the one src is the speech's data URI.
  std::string markup = page;
  for (std::size_t a = markup.find("<script"); a != std::string::npos; a = markup.find("<script", a + 1))
    markup.erase(a, markup.find("</script>", a) + 9 - a);
  CHECK(!contains(markup, "<link"));
  CHECK(!contains(markup, "<img"));
  CHECK(!contains(markup, "http"));
  std::smatch src;
  const std::regex any_src("src=\"([a-z]*:?)");
  int sources = 0;
  for (auto it = std::sregex_iterator(markup.begin(), markup.end(), any_src); it != std::sregex_iterator(); ++it, ++sources)
    CHECK((*it)[1].str() == "data:");
  CHECK(sources == 1);
  CHECK(contains(page, "THREE.GLTFLoader"));
  CHECK(contains(page, "THREE.OrbitControls"));
  // The data: each clip a GLB (magic "glTF", its stated length), placed; the captions are caption_cues'.
  const nlohmann::json data = page_data(page);
  REQUIRE(data["clips"].size() == 2);
  CHECK(data["clips"][0]["label"] == "demo_000.bvh");
  CHECK(data["fps"].get<double>() == doctest::Approx(20));
  for (const auto& clip : data["clips"]) {
    const std::string glb = base64_decode(clip["glb"].get<std::string>());
    REQUIRE(glb.size() > 20);
    CHECK(glb.substr(0, 4) == "glTF");
    std::uint32_t length = 0;
    std::memcpy(&length, glb.data() + 8, 4);
    CHECK(length == glb.size());
  }
  CHECK(data["clips"][0]["offset"][0].get<double>() < data["clips"][1]["offset"][0].get<double>() + 1e-9);  // left to right
  CHECK(data["low"][1].get<double>() > -0.1);  // standing on the floor (the box reaches 4 % of the height below the feet), not sunk 0.9 m below it
  Expected<Transcript> words = read_transcript(kTakeWords);
  REQUIRE(words.ok());
  const std::vector<CaptionCue> cues = caption_cues(*words);
  REQUIRE(data["captions"].size() == cues.size());
  CHECK(cues.size() > 4);
  for (std::size_t i = 0; i < cues.size(); ++i) {
    CHECK(data["captions"][i][0].get<double>() == doctest::Approx(cues[i].start));
    CHECK(data["captions"][i][1].get<std::string>() == cues[i].text);
  }
  // The speech: the WAV bvhtok writes for the audio read.
  const std::size_t at = page.find("data:audio/wav;base64,") + 22;
  const std::string wav = base64_decode(page.substr(at, page.find('"', at) - at));
  Expected<Audio> audio = read_audio(dir.file("speech.wav"));
  REQUIRE(audio.ok());
  Expected<std::string> expected = wav_bytes(*audio, "speech");
  REQUIRE(expected.ok());
  CHECK(wav == *expected);
  CHECK(data["seconds"].get<double>() == doctest::Approx(9.95).epsilon(0.01));  // the Trinity clip: 199 frames at 20 fps
  CHECK(contains(made.output, "note: the speech (6 s) ends before the motion"));
}

TEST_CASE("web_player_page: labels and titles cannot break out of the page; no clip or an empty clip is an error") {
  Expected<Bvh> take = read_bvh(kTake);
  REQUIRE(take.ok());
  WebPlayerOptions options;
  options.title = "a </script> <b>title</b>";
  WebPlayerReport report;
  Expected<std::string> page = web_player_page({WebPlayerClip{"</script><b>x", *take}}, options, &report);
  REQUIRE(page.ok());
  CHECK(!contains(*page, "</script><b>x"));
  CHECK(contains(*page, "<title>a &lt;/script&gt; &lt;b&gt;title&lt;/b&gt;</title>"));
  CHECK(report.bytes == page->size());
  CHECK(report.motion_bytes > 100000);
  CHECK(report.audio_bytes == 0);
  CHECK(!web_player_page({}, options).ok());
  Bvh empty = *take;
  empty.frames = 0;
  Expected<std::string> refused = web_player_page({WebPlayerClip{"empty.bvh", empty}}, options);
  REQUIRE(!refused.ok());
  CHECK(contains(refused.error().to_string(), "empty.bvh"));
}

TEST_CASE("bvhtok view in headless Chromium: every body inside the canvas, side by side, at the first and a late frame") {
  const test::TempDir dir;
  const std::string cmu = test::shared_file("assimp_cmu/01_01.bvh");  // walks across the room
  REQUIRE(run("view " + kTake + " " + cmu + " -o " + dir.file("p.html")).code == 0);
  const std::string page = dir.file("p.html");
  const std::map<std::string, std::string> late_state = page_state(dir, page, "#frame=150");
  CHECK(late_state.at("frame") == "150");
  for (const auto& [hash, name] : {std::pair<std::string, std::string>{"#frame=0", "first.png"}, {"#frame=150", "late.png"}}) {
    CAPTURE(hash);
    const Png shot = screenshot(dir, page, hash, name);
    REQUIRE(shot.width == 960);
    const int canvas_bottom = shot.height - 45;  // the control bar is the last 44 pixels
    int left = 0, right = 0, edge = 0;
    for (int y = 0; y < canvas_bottom; ++y)
      for (int x = 0; x < shot.width; ++x) {
        if (!tinted(shot.at(x, y))) continue;
        (x < shot.width / 2 ? left : right) += 1;
        if (x < 4 || x >= shot.width - 4 || y < 4 || y >= canvas_bottom - 4) ++edge;
      }
    MESSAGE(hash << ": " << left << " tinted pixels left, " << right << " right, " << edge << " at the canvas's edges");
    CHECK(left > 1500);
    CHECK(right > 1500);
    CHECK(edge == 0);
  }
  const Png first = screenshot(dir, page, "#frame=0", "first.png"), late = screenshot(dir, page, "#frame=150", "late.png");
  int differing = 0;
  for (std::size_t i = 0; i < first.rgb.size(); i += 3)
    differing += std::abs(first.rgb[i] - late.rgb[i]) + std::abs(first.rgb[i + 2] - late.rgb[i + 2]) > 60;
  CHECK(differing > 2000);  // the figures moved
}

TEST_CASE("bvhtok view in headless Chromium: the speech's clock drives the motion after play, after a scrub, at half speed") {
  const test::TempDir dir;
  write_tone(dir.file("speech.wav"), 9.0);
  REQUIRE(run("view " + kTake + " --audio " + dir.file("speech.wav") + " -o " + dir.file("p.html")).code == 0);
  const std::string page = dir.file("p.html");
  const double fps = 20;
  // Played until `until` (the page pauses there; #until): the speech played to it, and the motion stopped where the
  // sound stopped.
  auto check_played = [&](const std::string& hash, double from, double until) {
    CAPTURE(hash);
    std::map<std::string, std::string> state = page_state(dir, page, hash + "&until=" + std::to_string(until), "document.body.dataset.playing === 'no'");
    CAPTURE(state["time"]);
    CAPTURE(state["audio-time"]);
    CHECK(state["playing"] == "no");
    const double audio_time = std::stod(state["audio-time"]), time = std::stod(state["time"]);
    CHECK(audio_time >= until);  // it played from `from` to `until`
    CHECK(audio_time < until + 0.5);
    CHECK(std::abs(audio_time - time) <= 1e-3);  // the motion is where the speech is
    CHECK(std::abs(std::stoi(state["frame"]) - std::round(time * fps)) <= 1);
    CHECK(from < until);
    return state;
  };
  check_played("#play", 0, 1.0);
  check_played("#frame=80&play", 80 / fps, 5.0);  // scrubbed to 4 s, then played to 5 s
  // Scrubbed and paused: the speech waits exactly there.
  std::map<std::string, std::string> paused = page_state(dir, page, "#frame=120");
  CHECK(paused["playing"] == "no");
  CHECK(std::stod(paused["audio-time"]) == doctest::Approx(120 / fps).epsilon(1e-3));
  CHECK(paused["frame"] == "120");
  std::map<std::string, std::string> slow = check_played("#speed=0.5&play", 0, 0.5);
  CHECK(slow["audio-rate"] == "0.5");
  CHECK(slow["rate"] == "0.5");
}

TEST_CASE("bvhtok view --transcript in headless Chromium: the words spoken show as the caption") {
  const test::TempDir dir;
  REQUIRE(run("view " + kTake + " --transcript " + kTakeWords + " -o " + dir.file("p.html")).code == 0);
  Expected<Transcript> words = read_transcript(kTakeWords);
  REQUIRE(words.ok());
  double spoken = -1;
  for (const TimedToken& token : words->tokens)
    if (token.is_word && spoken < 0) spoken = (token.start + token.end) / 2;
  REQUIRE(spoken >= 0);
  const std::string expected = caption_at(*words, std::round(spoken * 20) / 20);
  REQUIRE(!expected.empty());
  const std::string hash = "#frame=" + std::to_string(static_cast<int>(std::round(spoken * 20)));
  std::map<std::string, std::string> state = page_state(dir, dir.file("p.html"), hash);
  CHECK(state["caption"] == expected);
  const std::string dom = chromium(dir, dir.file("p.html"), hash, "--virtual-time-budget=8000 --dump-dom");
  CHECK(contains(dom, "<div id=\"caption\">" + expected + "</div>"));
  CHECK(page_state(dir, dir.file("p.html"), "#t=0")["caption"] == caption_at(*words, 0));
}

TEST_CASE("bvhtok view: bad input is a clear error and leaves no page") {
  const test::TempDir dir;
  REQUIRE(write_file_atomically(dir.file("noise.wav"), "RIFF....WAVEnot really audio").ok());
  const test::CliRun not_audio = run("view " + kTake + " --audio " + dir.file("noise.wav") + " -o " + dir.file("a.html"));
  CHECK(not_audio.code == 1);
  CHECK(contains(not_audio.output, dir.file("noise.wav")));
  CHECK_FALSE(fs::exists(dir.file("a.html")));
  REQUIRE(write_file_atomically(dir.file("bad.bvh"), "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 x\n}\n").ok());
  const test::CliRun broken = run("view " + dir.file("bad.bvh") + " -o " + dir.file("b.html"));
  CHECK(broken.code == 1);
  CHECK(contains(broken.output, dir.file("bad.bvh") + ":4:"));
  CHECK_FALSE(fs::exists(dir.file("b.html")));
  CHECK(run("view " + kTake + " -o " + dir.file("no/such/dir/x.html")).code == 3);
  const test::CliRun not_html = run("view " + kTake + " -o " + dir.file("x.mp4"));
  CHECK(not_html.code == 2);
  CHECK(contains(not_html.output, "OUT.html"));
  CHECK_FALSE(fs::exists(dir.file("x.mp4")));
  const test::CliRun help = run("view --help");
  CHECK(help.code == 0);
  CHECK(contains(help.output, "--audio"));
  CHECK(contains(help.output, "#frame=120"));
}
