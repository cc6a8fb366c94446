// The stick-figure renderer (bvhtok::preview) and `bvhtok render`: projection, colours, PNG and GIF
// files read back, side-by-side layout, exit codes.
#include <doctest/doctest.h>
#include <gif_lib.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wunused-but-set-variable"
#endif
#include <stb/stb_image.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

#include "bvhtok/preview/plot.hpp"
#include "bvhtok/preview/render.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "test_support.hpp"

using namespace bvhtok;
using namespace bvhtok::preview;
namespace fs = std::filesystem;

namespace {

// Hips at the origin, Spine 20 up (+Y), LeftArm 5 to +X of the spine top (its End Site 15 further),
// RightArm 5 to -X (End Site 15 further). One frame, no rotation.
const char* kTinyBvh =
    "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    " JOINT Spine\n {\n  OFFSET 0 20 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "  JOINT LeftArm\n  {\n   OFFSET 5 0 0\n   CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "   End Site\n   {\n    OFFSET 15 0 0\n   }\n  }\n"
    "  JOINT RightArm\n  {\n   OFFSET -5 0 0\n   CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "   End Site\n   {\n    OFFSET -15 0 0\n   }\n  }\n }\n}\n"
    "MOTION\nFrames: 2\nFrame Time: 0.05\n"
    "0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n";

Clip tiny_clip() {
  Expected<Bvh> bvh = parse_bvh(kTinyBvh, "tiny.bvh");
  REQUIRE_MESSAGE(bvh.ok(), (bvh.ok() ? "" : bvh.error().to_string()));
  return make_clip(*bvh, "tiny.bvh");
}

Clip real_clip(const std::string& path) {
  Expected<Bvh> bvh = read_bvh(path);
  REQUIRE_MESSAGE(bvh.ok(), (bvh.ok() ? "" : bvh.error().to_string()));
  return make_clip(*bvh, fs::path(path).filename().string());
}

using Run = test::CliRun;
Run run_cli(const std::string& args) { return test::run_bvhtok("", args); }

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

struct GifInfo {
  int frames = -1, width = 0, height = 0;
  long total_delay_cs = 0;
  bool loops = false;
};

GifInfo read_gif(const std::string& path) {
  GifInfo info;
  int error = 0;
  GifFileType* gif = DGifOpenFileName(path.c_str(), &error);
  REQUIRE(gif != nullptr);
  REQUIRE(DGifSlurp(gif) == GIF_OK);
  info.frames = gif->ImageCount;
  info.width = gif->SWidth;
  info.height = gif->SHeight;
  for (int i = 0; i < gif->ImageCount; ++i) {
    GraphicsControlBlock gcb;
    if (DGifSavedExtensionToGCB(gif, i, &gcb) == GIF_OK) info.total_delay_cs += gcb.DelayTime;
  }
  // giflib keeps the extensions before the first image with that image.
  const auto find_loop = [&info](int count, const ExtensionBlock* blocks) {
    for (int e = 0; e < count; ++e)
      if (blocks[e].Function == APPLICATION_EXT_FUNC_CODE && blocks[e].ByteCount == 11 &&
          std::string(reinterpret_cast<const char*>(blocks[e].Bytes), 11) == "NETSCAPE2.0")
        info.loops = true;
  };
  find_loop(gif->ExtensionBlockCount, gif->ExtensionBlocks);
  if (gif->ImageCount > 0) find_loop(gif->SavedImages[0].ExtensionBlockCount, gif->SavedImages[0].ExtensionBlocks);
  DGifCloseFile(gif, &error);
  return info;
}

}  // namespace

TEST_CASE("side_of_name follows the mirroring spellings") {
  CHECK(side_of_name("LeftArm") == Side::Left);
  CHECK(side_of_name("RightUpLeg") == Side::Right);
  CHECK(side_of_name("b_l_shoulder") == Side::Left);
  CHECK(side_of_name("b_r_wrist") == Side::Right);
  CHECK(side_of_name("l_hip") == Side::Left);
  CHECK(side_of_name("Hand_R") == Side::Right);
  CHECK(side_of_name("Spine1") == Side::Centre);
  CHECK(side_of_name("b_head") == Side::Centre);
}

TEST_CASE("the camera: front keeps +X right and +Y up, side and top turn the axes") {
  const std::vector<Eigen::Vector3d> box = {{-10, 0, -10}, {10, 20, 10}};
  const Camera front = frame_points(box, view_angles(View::Front), 200, 200);
  const Eigen::Vector2d o = front.project({0, 10, 0});
  CHECK(o.x() == doctest::Approx(100).epsilon(1e-9));
  CHECK(o.y() == doctest::Approx(100).epsilon(1e-9));
  CHECK(front.project({5, 10, 0}).x() > o.x() + 10);
  CHECK(front.project({0, 15, 0}).y() < o.y() - 10);
  CHECK(front.project({0, 10, 5}).x() == doctest::Approx(o.x()));  // depth does not move a point
  const Camera side = frame_points(box, view_angles(View::Side), 200, 200);
  CHECK(side.project({0, 10, 5}).x() < side.project({0, 10, 0}).x() - 10);  // from +X: +Z to the left
  CHECK(side.project({5, 10, 0}).x() == doctest::Approx(side.project({0, 10, 0}).x()));
  const Camera top = frame_points(box, view_angles(View::Top), 200, 200);
  CHECK(top.project({0, 10, 5}).y() > top.project({0, 10, 0}).y() + 10);  // the front at the bottom
  CHECK(top.project({5, 10, 0}).x() > top.project({0, 10, 0}).x() + 10);
  // Every framed point lies inside the image, with the margin.
  for (const Eigen::Vector3d& p : box) {
    const Eigen::Vector2d q = front.project(p);
    CHECK(q.x() >= 0);
    CHECK(q.x() <= 200);
    CHECK(q.y() >= 0);
    CHECK(q.y() <= 200);
  }
}

TEST_CASE("a known pose: the spine is a vertical centre-coloured line, left arm on the image's right") {
  const std::vector<Clip> clips = {tiny_clip()};
  RenderOptions options;
  options.panel_width = 200;
  options.panel_height = 240;
  const Scene scene = make_scene(clips, options);
  CHECK(scene.ground_y == doctest::Approx(0));
  CHECK(scene.caption_height == 0);
  Image image(options.panel_width, options.panel_height);
  draw_panel(image, 0, 0, scene, clips[0], 0, options);
  const Colours& c = options.colours;
  const auto pixel = [&](const Eigen::Vector3d& world) {
    const Eigen::Vector2d p = scene.camera.project(world);
    return image.at(static_cast<int>(p.x()), static_cast<int>(p.y()));
  };
  const Eigen::Vector2d bottom = scene.camera.project({0, 0, 0}), top = scene.camera.project({0, 20, 0});
  CHECK(bottom.x() == doctest::Approx(top.x()));
  CHECK(top.y() < bottom.y() - 50);
  for (double y : {6.0, 10.0, 14.0}) {
    CAPTURE(y);
    CHECK(pixel({0, y, 0}) == c.centre);
    const Eigen::Vector2d p = scene.camera.project({0, y, 0});
    CHECK(image.at(static_cast<int>(p.x()) + 6, static_cast<int>(p.y())) == c.background);
    CHECK(image.at(static_cast<int>(p.x()) - 6, static_cast<int>(p.y())) == c.background);
  }
  const Eigen::Vector2d left = scene.camera.project({12.5, 20, 0}), right = scene.camera.project({-12.5, 20, 0});
  CHECK(left.x() > top.x() + 20);   // front view: the character's left on the image's right
  CHECK(right.x() < top.x() - 20);
  CHECK(pixel({12.5, 20, 0}) == c.left);
  CHECK(pixel({-12.5, 20, 0}) == c.right);
  // The label band holds text pixels; the area above the drawing does not.
  bool text = false;
  for (int y = scene.camera.height; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) text = text || image.at(x, y) == c.text;
  CHECK(text);
}

TEST_CASE("contact sheet of a real clip: a PNG that decodes to the expected size") {
  const test::TempDir dir;
  const std::vector<Clip> clips = {real_clip(test::shared_file("naogestures_trinity/rand_21.bvh"))};
  RenderOptions options;
  options.panel_width = 160;
  options.panel_height = 180;
  const std::vector<int> frames = contact_frames(clips[0].world.frames, 8);
  REQUIRE(frames.size() == 8);
  CHECK(frames.front() == 0);
  CHECK(frames.back() == clips[0].world.frames - 1);
  const std::string path = dir.file("sheet.png");
  REQUIRE(write_contact_sheet(path, clips, options).ok());
  int w = 0, h = 0, n = 0;
  unsigned char* data = stbi_load(path.c_str(), &w, &h, &n, 3);
  REQUIRE(data != nullptr);
  CHECK(w == 3 * 160);  // 8 poses: 3 columns, 3 rows
  CHECK(h == 3 * 180);
  int lefts = 0, rights = 0;
  for (int i = 0; i < w * h; ++i) {
    const Rgb p{data[3 * i], data[3 * i + 1], data[3 * i + 2]};
    lefts += p == options.colours.left;
    rights += p == options.colours.right;
  }
  stbi_image_free(data);
  CHECK(lefts > 100);
  CHECK(rights > 100);
}

TEST_CASE("animation of a real take: a looping GIF with one image per k-th frame at the clip's rate") {
  const test::TempDir dir;
  const std::vector<Clip> clips = {real_clip(std::string(BVHTOK_REPO_DATA) + "/takes/trn/bvh/demo_000.bvh")};
  RenderOptions options;
  options.panel_width = 96;
  options.panel_height = 120;
  options.every = 10;
  const int frames = clips[0].world.frames;
  REQUIRE(frames > 20);
  const Animation plan = plan_animation(clips, options);
  CHECK(plan.frames.size() == static_cast<std::size_t>((frames - 1) / 10 + 1));
  const std::string path = dir.file("take.gif");
  REQUIRE(write_animation(path, clips, options).ok());
  const GifInfo gif = read_gif(path);
  CHECK(gif.frames == static_cast<int>(plan.frames.size()));
  CHECK(gif.width == 96);
  CHECK(gif.height == 120);
  CHECK(gif.loops);
  const double seconds = plan.frames.size() * 10 * clips[0].frame_time;
  CHECK(gif.total_delay_cs == doctest::Approx(seconds * 100).epsilon(0.01));
}

TEST_CASE("several clips side by side: width = panels x panel width, one camera") {
  const test::TempDir dir;
  const std::vector<Clip> clips = {real_clip(test::shared_file("naogestures_trinity/rand_21.bvh")),
                                   real_clip(test::shared_file("naogestures_trinity/sampled_3_temp100_0k_2.bvh"))};
  RenderOptions options;
  options.panel_width = 120;
  options.panel_height = 150;
  options.poses = 3;
  const Image sheet = render_contact_sheet(clips, options);
  CHECK(sheet.width == 2 * 120);
  CHECK(sheet.height == 3 * 150);
  CHECK(make_scene(clips, options).caption_height > 0);
  options.every = 50;
  const Animation plan = plan_animation(clips, options);
  CHECK(plan.width == 2 * 120);
  const std::string path = dir.file("cmp.gif");
  REQUIRE(write_animation(path, clips, options).ok());
  const GifInfo gif = read_gif(path);
  CHECK(gif.width == 2 * 120);
  CHECK(gif.frames == static_cast<int>(plan.frames.size()));
}

TEST_CASE("bvhtok render: outputs, and exit codes 1 (file:line), 2 and 3 (nothing left behind)") {
  const test::TempDir dir;
  const std::string clip = test::shared_file("naogestures_trinity/rand_21.bvh");
  const Run help = run_cli("render --help");
  CHECK(help.code == 0);
  CHECK(contains(help.output, "Example"));

  const Run png = run_cli(clip + " -o " + dir.file("a.png"));
  CHECK(png.code == 2);  // no subcommand
  const Run sheet = run_cli("render " + clip + " " + clip + " -o " + dir.file("cmp.png") + " --size 100x120 --poses 2");
  CHECK(sheet.code == 0);
  int w = 0, h = 0, n = 0;
  unsigned char* data = stbi_load(dir.file("cmp.png").c_str(), &w, &h, &n, 3);
  REQUIRE(data != nullptr);
  stbi_image_free(data);
  CHECK(w == 200);
  CHECK(h == 240);
  const Run gif = run_cli("render " + clip + " -o " + dir.file("a.gif") + " --size 64x80 --every 25 --yaw 30 --pitch 10");
  CHECK(gif.code == 0);
  CHECK(read_gif(dir.file("a.gif")).frames > 1);

  const std::string bad = dir.file("bad.bvh");
  std::ofstream(bad) << "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 x\n}\n";
  const Run broken = run_cli("render " + bad + " -o " + dir.file("bad.png"));
  CHECK(broken.code == 1);
  CHECK(contains(broken.output, bad + ":4:"));
  CHECK_FALSE(fs::exists(dir.file("bad.png")));

  const Run missing = run_cli("render " + dir.file("missing.bvh") + " -o " + dir.file("m.png"));
  CHECK(missing.code == 1);
  CHECK(contains(missing.output, dir.file("missing.bvh")));
  CHECK_FALSE(fs::exists(dir.file("m.png")));

  CHECK(run_cli("render " + clip + " -o " + dir.file("x.jpg")).code == 2);
  CHECK(run_cli("render " + clip + " -o " + dir.file("x.png") + " --size big").code == 2);
  CHECK(run_cli("render " + clip + " -o " + dir.file("x.png") + " --view back").code == 2);

  fs::create_directory(dir.file("out"));
  const Run unwritable = run_cli("render " + clip + " -o " + dir.file("out/missing/x.gif") + " --every 50");
  CHECK(unwritable.code == 3);
  CHECK(contains(unwritable.output, "out/missing/x.gif"));
  CHECK(fs::is_empty(dir.file("out")));
}


TEST_CASE("plot_charts: histogram lines and bars at the heights their values give, one colour per series") {
  Chart bars;
  bars.kind = Chart::Kind::Bars;
  bars.title = "BARS";
  bars.categories = {"a", "b"};
  bars.series = {{"one", {1.0, 0.5}}};
  Chart histogram;
  histogram.title = "HISTOGRAM";
  histogram.x_max = 10;
  histogram.series = {{"one", {0, 1, 0, 0}}, {"two", {0, 0, 0, 3}}};
  const Image image = plot_charts({histogram, bars}, 400, 200);
  CHECK(image.width == 400);
  CHECK(image.height == 400);
  auto count = [&](Rgb c, int y0, int y1) {
    int n = 0;
    for (int y = y0; y < y1; ++y)
      for (int x = 0; x < image.width; ++x) n += image.at(x, y) == c;
    return n;
  };
  CHECK(count(series_colour(0), 0, 200) > 50);   // the first histogram's step line
  CHECK(count(series_colour(1), 0, 200) > 50);   // the second's
  CHECK(count(series_colour(1), 200, 400) == 0); // the bars have one series
  // Bar heights: the first category's bar is twice the second's (the plot area is y 234..304).
  auto column_height = [&](int x) {
    int n = 0;
    for (int y = 200; y < 400; ++y) n += image.at(x, y) == series_colour(0);
    return n;
  };
  const int first = column_height(70 + 1 + 20), second = column_height(70 + (400 - 70 - 20) / 2 + 1 + 20);
  CHECK(first > 0);
  CHECK(std::abs(first - 2 * second) <= 2);
}

TEST_CASE("bvhtok eval --plot writes the histograms and per-joint jerk as a PNG") {
  const test::TempDir dir;
  const std::string clip = test::shared_file("naogestures_trinity/rand_21.bvh");
  const std::string other = test::shared_file("naogestures_trinity/sampled_3_temp100_0k_2.bvh");
  const Run eval = run_cli("eval " + clip + " --reference " + other + " --plot " + dir.file("e.png"));
  REQUIRE_MESSAGE(eval.code == 0, eval.output);
  int w = 0, h = 0, n = 0;
  unsigned char* data = stbi_load(dir.file("e.png").c_str(), &w, &h, &n, 3);
  REQUIRE(data != nullptr);
  int input = 0, reference = 0;
  for (int i = 0; i < w * h; ++i) {
    const Rgb p{data[3 * i], data[3 * i + 1], data[3 * i + 2]};
    input += p == series_colour(0);
    reference += p == series_colour(1);
  }
  stbi_image_free(data);
  CHECK(w == 960);
  CHECK(h == 3 * 280);
  CHECK(input > 500);
  CHECK(reference > 100);
  CHECK(run_cli("eval " + clip + " --plot " + dir.file("no/dir/e.png")).code == 3);
}
