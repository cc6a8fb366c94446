// bench_render: `bvhtok render` speed on one thread: a 60 s clip at 20 fps (1200 frames) of the
// synthesised GENEA 2022 skeleton (83 joints, 27 End Sites, smooth SYNTHETIC motion from a fixed
// seed) rendered to an animated GIF, every frame, 320x320 pixels, front view (best of 3), into a
// temporary folder (/tmp/bvhtok-bench-XXXXXX, removed at the end). Also: forward kinematics plus
// drawing only, without the GIF encoding, and a contact sheet PNG. Target: the GIF in < 10 s.
//
//   cmake --build build --target bench_render && ./build/bench/bench_render
//   ./build/bench/bench_render --seconds 10 --size 480x480   # other clip lengths and panel sizes
#include <cstdio>
#include <cstdlib>
#include <string>

#include "bvhtok/preview/render.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bench_support.hpp"

namespace {

using namespace bench;

constexpr std::uint64_t kSeed = 20221212;
constexpr double kFps = 20.0;

struct Options {
  double seconds = 60;
  int width = 320, height = 320;
};

Options parse_args(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--seconds" && i + 1 < argc) o.seconds = std::atof(argv[++i]);
    else if (a == "--size" && i + 1 < argc && std::sscanf(argv[++i], "%dx%d", &o.width, &o.height) == 2) {}
    else {
      std::fprintf(stderr, "usage: bench_render [--seconds S] [--size WxH]\n");
      std::exit(2);
    }
  }
  return o;
}

int run_benchmarks(const Options& options) {
  TempDir dir;
  dir.remove_on_signal();
  Report report;
  Rng rng(kSeed);
  const int frames = static_cast<int>(options.seconds * kFps + 0.5);
  std::string text = synthetic_hierarchy(rng);
  bvhtok::Expected<bvhtok::Bvh> header = bvhtok::parse_bvh(text + "Frames: 0\nFrame Time: 0.05\n", "hierarchy");
  if (!header) die(header.error().to_string());
  text += "Frames: " + std::to_string(frames) + "\nFrame Time: 0.05\n";
  append_rows(text, channel_signals(header->skeleton, rng), frames, kFps, rng);
  bvhtok::Expected<bvhtok::Bvh> bvh = bvhtok::parse_bvh(text, "synthetic.bvh");
  if (!bvh) die(bvh.error().to_string());

  const double load = load_average();
  std::printf("bench_render: synthetic GENEA skeleton, %d frames (%.1f s at %g fps), %dx%d panel; cpu: %s; "
              "single-threaded; load average %.2f%s\n",
              frames, frames / kFps, kFps, options.width, options.height, cpu_name().c_str(), load,
              load >= 1.0 ? " (other work running: figures may be noisy)" : "");
  report.fact("frames", std::to_string(frames));
  report.fact("fps", "20");
  report.fact("panel", std::to_string(options.width) + "x" + std::to_string(options.height));
  report.fact("seed", std::to_string(kSeed));

  bvhtok::preview::RenderOptions render;
  render.panel_width = options.width;
  render.panel_height = options.height;
  const std::string gif = dir.path() + "/clip.gif";
  std::vector<bvhtok::preview::Clip> clips;

  std::fprintf(stderr, "bench_render: FK + drawing only (best of 3)...\n");
  long checksum = 0;
  const Timing draw = best_of(
      3,
      [&] {
        const std::vector<bvhtok::preview::Clip> c = {bvhtok::preview::make_clip(*bvh, "clip.bvh")};
        const bvhtok::preview::Scene scene = bvhtok::preview::make_scene(c, render);
        const bvhtok::preview::Animation plan = bvhtok::preview::plan_animation(c, render);
        bvhtok::preview::Image image;
        for (std::size_t i = 0; i < plan.frames.size(); ++i) {
          bvhtok::preview::draw_animation_frame(image, scene, c, plan, static_cast<int>(i), render);
          checksum += image.pixels[image.pixels.size() / 2];
        }
      },
      [] {});
  report.add({"draw_seconds", "FK + drawing of every frame, no encoding", draw.seconds, "s", Goal::Info, 0}, &draw);

  std::fprintf(stderr, "bench_render: animated GIF, FK included (best of 3)...\n");
  const Timing animation = best_of(
      3,
      [&] {
        clips = {bvhtok::preview::make_clip(*bvh, "clip.bvh")};
        const bvhtok::Status s = bvhtok::preview::write_animation(gif, clips, render);
        if (!s) die(s.error().to_string());
      },
      [&] { clips.clear(); });
  report.add({"gif_seconds", "60 s clip at 20 fps -> animated GIF", animation.seconds, "s", Goal::AtMost, 10},
             &animation);
  std::FILE* f = std::fopen(gif.c_str(), "rb");
  long bytes = -1;
  if (f && std::fseek(f, 0, SEEK_END) == 0) bytes = std::ftell(f);
  if (f) std::fclose(f);
  report.add({"gif_mb", "GIF file size", bytes / 1e6, "MB", Goal::Info, 0});
  report.add({"gif_frames_per_second", "GIF frames rendered and encoded per second", frames / animation.seconds,
              "frames/s", Goal::Info, 0});

  std::fprintf(stderr, "bench_render: contact sheet PNG (best of 3)...\n");
  const std::string png = dir.path() + "/sheet.png";
  const Timing sheet = best_of(
      3,
      [&] {
        const bvhtok::Status s = bvhtok::preview::write_contact_sheet(png, clips, render);
        if (!s) die(s.error().to_string());
      },
      [] {});
  report.add({"png_seconds", "contact sheet of 8 poses -> PNG (FK excluded)", sheet.seconds, "s", Goal::Info, 0},
             &sheet);
  report.fact("draw_checksum", std::to_string(checksum));
  report.print();
  return report.all_pass() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const Options options = parse_args(argc, argv);
  try {
    return run_benchmarks(options);
  } catch (const BenchError& e) {
    std::fprintf(stderr, "bench_render: %s\n", e.what());
    return 1;
  }
}
