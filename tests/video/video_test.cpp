// bvhtok video: the MP4 as ffprobe and ffmpeg see it (streams, duration, frames that decode), pixels where the
// camera puts known poses, two clips in their halves, sound and motion in sync, bad input refused.
#include <doctest/doctest.h>
#define STB_IMAGE_IMPLEMENTATION
#include <stb/stb_image.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <cstring>
#include <sstream>
#include <tuple>

#include "bvhtok/audio/audio.hpp"
#include "bvhtok/base/files.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/skeleton/bvh_writer.hpp"
#include "bvhtok/video/video_render.hpp"
#include "test_support.hpp"

using namespace bvhtok;
namespace fs = std::filesystem;

namespace {

// A SYNTHETIC stick figure in centimetres, Y up, facing +Z, arms out to the sides (T-pose) at rest. The
// right arm (toward -X) is raised straight up from frame `raise_from` on (Zrotation -90 on RightArm), when >= 0.
Bvh t_pose_clip(int frames, double fps, int raise_from = -1) {
  std::ostringstream text;
  text << "HIERARCHY\nROOT Hips\n{\n OFFSET 0 95 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
          " JOINT Spine\n {\n  OFFSET 0 25 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n"
          "  JOINT Neck\n  {\n   OFFSET 0 25 0\n   CHANNELS 3 Zrotation Xrotation Yrotation\n"
          "   JOINT Head\n   {\n    OFFSET 0 12 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n    End Site\n    {\n     OFFSET 0 18 0\n    }\n   }\n"
          "   JOINT LeftArm\n   {\n    OFFSET 18 -5 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
          "    JOINT LeftHand\n    {\n     OFFSET 55 0 0\n     CHANNELS 3 Zrotation Xrotation Yrotation\n     End Site\n     {\n      OFFSET 15 0 0\n     }\n    }\n   }\n"
          "   JOINT RightArm\n   {\n    OFFSET -18 -5 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
          "    JOINT RightHand\n    {\n     OFFSET -55 0 0\n     CHANNELS 3 Zrotation Xrotation Yrotation\n     End Site\n     {\n      OFFSET -15 0 0\n     }\n    }\n   }\n"
          "  }\n }\n"
          " JOINT LeftUpLeg\n {\n  OFFSET 10 0 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n  End Site\n  {\n   OFFSET 0 -92 0\n  }\n }\n"
          " JOINT RightUpLeg\n {\n  OFFSET -10 0 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n  End Site\n  {\n   OFFSET 0 -92 0\n  }\n }\n"
          "}\nMOTION\nFrames: " << frames << "\nFrame Time: " << 1.0 / fps << "\n";
  // Channel columns: Hips 6, Spine 3, Neck 3, Head 3, LeftArm 3, LeftHand 3, RightArm 3 (columns 21..23), ...
  for (int f = 0; f < frames; ++f) {
    for (int c = 0; c < 6 + 3 * 9; ++c) {
      double v = c == 1 ? 95 : 0;
      if (c == 21 && raise_from >= 0 && f >= raise_from) v = -90;  // RightArm Zrotation: the arm points up
      text << v << (c + 1 < 6 + 3 * 9 ? " " : "\n");
    }
  }
  Expected<Bvh> bvh = parse_bvh(text.str(), "t_pose.bvh");
  REQUIRE_MESSAGE(bvh.ok(), (bvh.ok() ? "" : bvh.error().to_string()));
  return std::move(bvh).value();
}

test::CliRun run(const std::string& args) { return test::run_bvhtok("", args); }

struct Png {
  int width = 0, height = 0;
  std::vector<unsigned char> rgb;
  const unsigned char* at(int x, int y) const { return rgb.data() + 3 * (static_cast<std::size_t>(y) * width + x); }
};

Png load_png(const std::string& path) {
  int w = 0, h = 0, n = 0;
  unsigned char* data = stbi_load(path.c_str(), &w, &h, &n, 3);
  REQUIRE_MESSAGE(data != nullptr, "cannot read " << path);
  Png png{w, h, std::vector<unsigned char>(data, data + static_cast<std::size_t>(w) * h * 3)};
  stbi_image_free(data);
  return png;
}

// The mannequin's tints: reddish for the right side, bluish for the left (video/src/figure.cpp), after shading.
bool reddish(const unsigned char* p) { return p[0] > p[2] + 25 && p[0] > 90; }
bool bluish(const unsigned char* p) { return p[2] > p[0] + 25 && p[2] > 90; }

int count_in(const Png& png, int x0, int y0, int x1, int y1, bool (*test)(const unsigned char*)) {
  int n = 0;
  for (int y = std::max(0, y0); y < std::min(png.height, y1); ++y)
    for (int x = std::max(0, x0); x < std::min(png.width, x1); ++x) n += test(png.at(x, y));
  return n;
}

// The first row (from the top) holding a pixel that passes `test`; the height when none does.
int highest_row(const Png& png, bool (*test)(const unsigned char*)) {
  for (int y = 0; y < png.height; ++y)
    for (int x = 0; x < png.width; ++x)
      if (test(png.at(x, y))) return y;
  return png.height;
}

void write_click_wav(const std::string& path, double seconds, double click_at, int rate) {
  Audio audio;
  audio.sample_rate = rate;
  audio.samples.assign(static_cast<std::size_t>(seconds * rate), 0.0f);
  const std::size_t at = static_cast<std::size_t>(click_at * rate);
  for (std::size_t i = 0; i < static_cast<std::size_t>(rate / 100); ++i)  // a 10 ms burst
    audio.samples[at + i] = static_cast<float>(0.9 * std::sin(2 * 3.14159265 * 1000.0 * static_cast<double>(i) / rate));
  REQUIRE(write_wav(path, audio).ok());
}

}  // namespace

TEST_CASE("bvhtok video: an H.264 + AAC MP4 that ffprobe reads, as long as the audio, every frame decoding") {
  const test::TempDir dir;
  const std::string take = std::string(BVHTOK_REPO_DATA) + "/takes/trn/bvh/demo_000.bvh";
  const std::string wav = std::string(BVHTOK_REPO_DATA) + "/takes/trn/wav/demo_000.wav";
  const test::CliRun made = run("video " + take + " --audio " + wav + " -o " + dir.file("v.mp4") + " --size 320x180");
  REQUIRE_MESSAGE(made.code == 0, made.output);
  CHECK(made.output.find("300 frames (10.000 s at 30 fps), 320x180, 1 clip(s) with the speech") != std::string::npos);
  const test::CliRun probe = test::run_shell("ffprobe -v error -show_streams -show_format -of json " + dir.file("v.mp4"));
  REQUIRE_MESSAGE(probe.code == 0, "ffprobe (Debian's ffmpeg, test-only) failed: " << probe.output);
  const nlohmann::json info = nlohmann::json::parse(probe.output);
  REQUIRE(info["streams"].size() == 2);
  const nlohmann::json& video = info["streams"][0]["codec_type"] == "video" ? info["streams"][0] : info["streams"][1];
  const nlohmann::json& sound = info["streams"][0]["codec_type"] == "audio" ? info["streams"][0] : info["streams"][1];
  CHECK(video["codec_name"] == "h264");
  CHECK(video["pix_fmt"] == "yuv420p");
  CHECK(video["width"] == 320);
  CHECK(video["nb_frames"] == "300");
  CHECK(sound["codec_name"] == "aac");
  Expected<Audio> speech = read_audio(wav);
  REQUIRE(speech.ok());
  CHECK(std::abs(std::stod(video["duration"].get<std::string>()) + 1.0 / 30 - speech->duration()) <= 1.0 / 30 + 1e-6);
  CHECK(std::abs(std::stod(sound["duration"].get<std::string>()) - speech->duration()) <= 1.0 / 30);
  const test::CliRun decode = test::run_shell("ffmpeg -v error -i " + dir.file("v.mp4") + " -f null - 2>&1");
  CHECK(decode.code == 0);
  CHECK_MESSAGE(decode.output.empty(), decode.output);
}

TEST_CASE("bvhtok video frames: a T-pose's arms where the front camera puts them; a raised right arm lights the upper left") {
  const test::TempDir dir;
  REQUIRE(write_bvh(dir.file("t.bvh"), t_pose_clip(3, 30)).ok());
  REQUIRE(write_bvh(dir.file("raised.bvh"), t_pose_clip(3, 30, 0)).ok());
  fs::create_directory(dir.file("t"));
  fs::create_directory(dir.file("r"));
  const test::CliRun t = run("video " + dir.file("t.bvh") + " -o " + dir.file("t/%03d.png") + " --size 320x240");
  REQUIRE_MESSAGE(t.code == 0, t.output);
  const test::CliRun r = run("video " + dir.file("raised.bvh") + " -o " + dir.file("r/%03d.png") + " --size 320x240");
  REQUIRE_MESSAGE(r.code == 0, r.output);
  CHECK(fs::exists(dir.file("t/002.png")));
  const Png pose = load_png(dir.file("t/000.png"));
  REQUIRE(pose.width == 320);
  // Seen from the front the figure's right arm (reddish) is on the image's left, its left arm (bluish) on the right,
  // both at shoulder height (the upper half), none of either on the other side.
  const int left_half_red = count_in(pose, 0, 0, 150, 120, reddish), right_half_blue = count_in(pose, 170, 0, 320, 120, bluish);
  MESSAGE("T-pose: " << left_half_red << " reddish pixels left, " << right_half_blue << " bluish right");
  CHECK(left_half_red > 150);
  CHECK(right_half_blue > 150);
  CHECK(count_in(pose, 0, 0, 150, 240, bluish) < 20);
  CHECK(count_in(pose, 170, 0, 320, 240, reddish) < 20);
  // The raised right arm: reddish pixels above the head's height on the image's left of centre, none far out left.
  const Png raised = load_png(dir.file("r/000.png"));
  const int highest_red = highest_row(raised, reddish), highest_pose_red = highest_row(pose, reddish);
  MESSAGE("highest reddish row: raised " << highest_red << ", T-pose " << highest_pose_red);
  CHECK(highest_red + 20 < highest_pose_red);
  CHECK(count_in(raised, 0, 0, 60, 240, reddish) < count_in(pose, 0, 0, 60, 240, reddish));
}

TEST_CASE("bvhtok video: a figure whose root sits at the origin (its feet below it) stands on the floor like one whose feet touch it") {
  const test::TempDir dir;
  Bvh sunk = t_pose_clip(2, 30);
  for (int f = 0; f < sunk.frames; ++f) sunk.frame(f)[1] = 0;  // the Hips' Yposition: feet at y = -92
  REQUIRE(write_bvh(dir.file("standing.bvh"), t_pose_clip(2, 30)).ok());
  REQUIRE(write_bvh(dir.file("sunk.bvh"), sunk).ok());
  int lowest[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    const std::string name = k == 0 ? "standing" : "sunk";
    const test::CliRun r = run("video " + dir.file(name + ".bvh") + " -o " + dir.file(name + "%d.png") + " --size 320x240");
    REQUIRE_MESSAGE(r.code == 0, r.output);
    const Png png = load_png(dir.file(name + "0.png"));
    for (int y = 0; y < png.height; ++y)
      if (count_in(png, 0, y, png.width, y + 1, [](const unsigned char* p) { return reddish(p) || bluish(p); }) > 0) lowest[k] = y;
  }
  MESSAGE("lowest leg row: standing " << lowest[0] << ", root at the origin " << lowest[1]);
  CHECK(lowest[0] > 120);
  CHECK(std::abs(lowest[0] - lowest[1]) <= 1);
}

TEST_CASE("bvhtok video: two clips side by side stay in their halves") {
  const test::TempDir dir;
  REQUIRE(write_bvh(dir.file("a.bvh"), t_pose_clip(2, 30)).ok());
  fs::create_directory(dir.file("f"));
  const test::CliRun two = run("video " + dir.file("a.bvh") + " " + dir.file("a.bvh") + " -o " + dir.file("f/%d.png") + " --size 480x240");
  REQUIRE_MESSAGE(two.code == 0, two.output);
  const Png png = load_png(dir.file("f/0.png"));
  const auto tinted = [](const unsigned char* p) { return reddish(p) || bluish(p); };
  const int left = count_in(png, 0, 0, 230, 240, tinted), right = count_in(png, 250, 0, 480, 240, tinted),
            middle = count_in(png, 236, 0, 244, 240, tinted);
  MESSAGE("two clips: " << left << " tinted pixels left, " << right << " right, " << middle << " on the centre line");
  CHECK(left > 300);
  CHECK(right > 300);
  CHECK(std::abs(left - right) < left / 3);  // the same figure, seen a little from its right and from its left (the thick legs hide each other differently)
  CHECK(middle == 0);
}

TEST_CASE("bvhtok video: sound and motion in sync: a click and the raised arm land on the same frame in the MP4") {
  const test::TempDir dir;
  const double fps = 30, raise_at = 1.5;
  REQUIRE(write_bvh(dir.file("raise.bvh"), t_pose_clip(90, fps, static_cast<int>(raise_at * fps))).ok());
  write_click_wav(dir.file("click.wav"), 3.0, raise_at, 16000);
  const test::CliRun made =
      run("video " + dir.file("raise.bvh") + " --audio " + dir.file("click.wav") + " -o " + dir.file("s.mp4") + " --size 160x120");
  REQUIRE_MESSAGE(made.code == 0, made.output);
  // The frames and the sound as ffmpeg decodes them from the MP4.
  fs::create_directory(dir.file("frames"));
  REQUIRE(test::run_shell("ffmpeg -v error -i " + dir.file("s.mp4") + " " + dir.file("frames/%03d.png")).code == 0);
  REQUIRE(test::run_shell("ffmpeg -v error -i " + dir.file("s.mp4") + " -f f32le -ac 1 -ar 16000 " + dir.file("s.raw")).code == 0);
  // The arm is up from the first frame whose top quarter differs from the first frame's (by luminance: the
  // thin arm's tint does not survive H.264's chroma subsampling at this size).
  const auto frame_file = [&](int f) {
    char name[32];
    std::snprintf(name, sizeof name, "frames/%03d.png", f);  // ffmpeg numbers from 1
    return dir.file(name);
  };
  const Png first = load_png(frame_file(1));
  int raised_frame = -1;
  for (int f = 2; raised_frame < 0 && fs::exists(frame_file(f)); ++f) {
    const Png png = load_png(frame_file(f));
    int changed = 0;
    for (int y = 0; y < png.height / 4; ++y)
      for (int x = 0; x < png.width; ++x) {
        const unsigned char *a = png.at(x, y), *b = first.at(x, y);
        changed += std::abs((a[0] + a[1] + a[2]) - (b[0] + b[1] + b[2])) > 90;
      }
    if (changed > 20) raised_frame = f - 1;
  }
  std::vector<float> samples;
  {
    std::string bytes;
    REQUIRE(read_file(dir.file("s.raw"), bytes).ok());
    samples.resize(bytes.size() / sizeof(float));
    std::memcpy(samples.data(), bytes.data(), samples.size() * sizeof(float));
  }
  std::size_t click = 0;
  for (std::size_t i = 0; i < samples.size(); ++i)
    if (std::abs(samples[i]) > 0.3f) {
      click = i;
      break;
    }
  const double click_seconds = static_cast<double>(click) / 16000, frame_seconds = raised_frame / fps;
  MESSAGE("click at " << click_seconds << " s, raised arm from frame " << raised_frame << " (" << frame_seconds << " s)");
  REQUIRE(raised_frame >= 0);
  CHECK(click > 0);
  CHECK(std::abs(click_seconds - frame_seconds) <= 1.0 / fps + 1e-6);
  CHECK(std::abs(click_seconds - raise_at) <= 1.0 / fps);
}

TEST_CASE("bvhtok video --target: the clip retargeted onto another skeleton before it is drawn") {
  const test::TempDir dir;
  const std::string take = std::string(BVHTOK_REPO_DATA) + "/takes/trn/bvh/demo_000.bvh";
  const std::string cmu = std::string(BVHTOK_REPO_DATA) + "/skeletons/cmu_01_01_rest.bvh";
  fs::create_directory(dir.file("mine"));
  fs::create_directory(dir.file("cmu"));
  REQUIRE(run("video " + take + " -o " + dir.file("mine/%d.png") + " --size 160x120 --fps 2").code == 0);
  const test::CliRun onto = run("video " + take + " -o " + dir.file("cmu/%d.png") + " --size 160x120 --fps 2 --target " + cmu);
  REQUIRE_MESSAGE(onto.code == 0, onto.output);
  CHECK(onto.output.find("20 frames") != std::string::npos);
  // Another skeleton, another mannequin: the pictures differ, and the CMU one still shows a whole figure.
  const Png own = load_png(dir.file("mine/5.png")), retargeted = load_png(dir.file("cmu/5.png"));
  int differing = 0, figure = 0;
  for (int y = 0; y < own.height; ++y)
    for (int x = 0; x < own.width; ++x) {
      differing += std::abs(own.at(x, y)[0] - retargeted.at(x, y)[0]) > 40;
      figure += reddish(retargeted.at(x, y)) || bluish(retargeted.at(x, y));
    }
  CHECK(differing > 100);
  CHECK(figure > 100);
  CHECK(run("video " + take + " -o " + dir.file("x.mp4") + " --target " + dir.file("missing.glb")).code == 1);
}

TEST_CASE("bvhtok video --transcript: the words appear at the bottom while spoken, not in the silence") {
  const test::TempDir dir;
  REQUIRE(write_bvh(dir.file("t.bvh"), t_pose_clip(90, 30)).ok());
  REQUIRE(write_file_atomically(dir.file("t.tsv"), "0.2\t0.4\tHELLO\n0.4\t0.6\tWORLD\n").ok());
  fs::create_directory(dir.file("c"));
  const test::CliRun made = run("video " + dir.file("t.bvh") + " --transcript " + dir.file("t.tsv") + " -o " + dir.file("c/%d.png") +
                                " --size 320x240 --fps 5");
  REQUIRE_MESSAGE(made.code == 0, made.output);
  const auto dark_in_bottom_band = [](const Png& png) {
    int n = 0;
    for (int y = png.height - 30; y < png.height; ++y)
      for (int x = 0; x < png.width; ++x) n += png.at(x, y)[0] < 80 && png.at(x, y)[1] < 80 && png.at(x, y)[2] < 90;
    return n;
  };
  const int spoken = dark_in_bottom_band(load_png(dir.file("c/3.png")));   // 0.6 s
  const int silent = dark_in_bottom_band(load_png(dir.file("c/12.png")));  // 2.4 s
  MESSAGE("caption pixels: " << spoken << " while spoken, " << silent << " in silence");
  CHECK(spoken > 50);
  CHECK(silent == 0);
}

TEST_CASE("bvhtok video refuses bad input with a clear error and leaves no file") {
  const test::TempDir dir;
  const std::string take = std::string(BVHTOK_REPO_DATA) + "/takes/trn/bvh/demo_000.bvh";
  REQUIRE(write_file_atomically(dir.file("noise.wav"), "RIFF....WAVEjunk that is not audio").ok());
  const test::CliRun noise = run("video " + take + " --audio " + dir.file("noise.wav") + " -o " + dir.file("a.mp4"));
  CHECK(noise.code == 1);
  CHECK(noise.output.find(dir.file("noise.wav")) != std::string::npos);
  REQUIRE(write_file_atomically(dir.file("bad.bvh"), "HIERARCHY\nROOT Hips\n{\n").ok());
  const test::CliRun bad = run("video " + dir.file("bad.bvh") + " -o " + dir.file("a.mp4"));
  CHECK(bad.code == 1);
  CHECK(bad.output.find(dir.file("bad.bvh") + ":") != std::string::npos);
  CHECK(run("video " + take + " -o " + dir.file("no/such/dir/a.mp4")).code == 3);
  CHECK(run("video " + take + " -o " + dir.file("a.avi")).code == 2);
  CHECK(run("video " + take + " -o " + dir.file("%s.png")).code == 2);
  CHECK(run("video " + take + " -o " + dir.file("%d%d.png")).code == 2);
  CHECK(run("video " + take + " -o " + dir.file("demo_%d.bvh")).code == 2);  // frames never named like an input
  CHECK(run("video " + take + " -o " + dir.file("a.mp4") + " --size 321x240").code == 2);
  CHECK(run("video " + take + " -o " + take).code == 2);
  CHECK_FALSE(fs::exists(dir.file("a.mp4")));
  CHECK(run("video --help").output.find("Example") != std::string::npos);
}
