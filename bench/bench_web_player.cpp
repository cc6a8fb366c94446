// bench_web_player: `bvhtok view`'s page for a 60 s clip of the synthesised GENEA 2022 skeleton (83 joints,
// 30 fps, smooth SYNTHETIC motion from a fixed seed) with 60 s of SYNTHETIC speech-like audio (16 kHz mono):
// the time to build and write the page (best of 3), its size (three.js, the clip's GLB, the speech), and its
// load time in headless Chromium (Debian's chromium: SwiftShader WebGL, --dump-dom): the page's own
// `readyMs` (from navigation to every clip loaded, posed and framed; data-spec/web-player.md), the median of
// 3 loads, beside the same page without the speech and a page of a 1 s clip (the fixed cost: three.js and the
// mannequin). Temporary files in /tmp/bvhtok-bench-XXXXXX, removed at the end.
//
//   cmake --build build --target bench_web_player && ./build/bench/bench_web_player [--seconds N]
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <regex>
#include <string>
#include <vector>

#include "bench_support.hpp"
#include "bvhtok/webplayer/web_player.hpp"
#include "synthetic_speech.hpp"

namespace {

using namespace bench;

constexpr std::uint64_t kSeed = 20221221;
constexpr double kFps = 30.0;
constexpr int kAudioRate = 16000;
constexpr int kLoads = 3;

// The page's readyMs after loading it in headless Chromium; dies when the page does not get ready.
double chromium_ready_ms(const std::string& page, const std::string& profile) {
  const std::string command = "timeout 120 chromium --headless --no-sandbox --disable-gpu --no-first-run --disable-dev-shm-usage "
                              "--enable-unsafe-swiftshader --use-angle=swiftshader --timeout=15000 --user-data-dir=" + profile +
                              " --dump-dom 'file://" + page + "' 2>/dev/null";
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) die("cannot run chromium");
  std::string dom;
  char buffer[65536];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) dom.append(buffer, n);
  const int status = pclose(pipe);
  std::smatch ready;
  if (status != 0 || !std::regex_search(dom, ready, std::regex("data-ready-ms=\"([0-9.]+)\"")))
    die("chromium did not get " + page + " ready (exit " + std::to_string(status) + "; is chromium installed?)");
  return std::stod(ready[1].str());
}

double median_ready_ms(const std::string& page, const std::string& profile) {
  std::vector<double> loads;
  for (int i = 0; i < kLoads; ++i) loads.push_back(chromium_ready_ms(page, profile));
  std::sort(loads.begin(), loads.end());
  return loads[kLoads / 2];
}

int run_benchmark(int seconds) {
  TempDir dir;
  dir.remove_on_signal();
  Rng rng(kSeed);
  const int frames = static_cast<int>(seconds * kFps);
  const std::vector<bvhtok::WebPlayerClip> clips{{"synthetic.bvh", synthetic_clip(rng, frames, kFps)}};
  bvhtok::WebPlayerOptions with_speech;
  with_speech.audio = synthetic_speech(rng, seconds, kAudioRate);
  const double load_before = load_average();
  std::printf("bench_web_player: synthetic GENEA skeleton (%d joints), %d frames (%d s at %g fps) + %d s of synthetic speech "
              "(%d Hz mono); cpu: %s; load average %.2f\n",
              kGeneaJointCount, frames, seconds, kFps, seconds, kAudioRate, cpu_name().c_str(), load_before);

  const std::string page = dir.path() + "/page.html";
  bvhtok::WebPlayerReport made;
  const Timing write = best_of(
      3,
      [&] {
        bvhtok::Expected<bvhtok::WebPlayerReport> written = bvhtok::write_web_player(page, clips, with_speech);
        if (!written) die(written.error().to_string());
        made = *written;
      },
      [] {});
  const std::string silent = dir.path() + "/silent.html", short_page = dir.path() + "/short.html";
  bvhtok::Expected<bvhtok::WebPlayerReport> silent_made = bvhtok::write_web_player(silent, clips, {});
  Rng short_rng(kSeed);
  bvhtok::Expected<bvhtok::WebPlayerReport> short_made =
      bvhtok::write_web_player(short_page, {{"short.bvh", synthetic_clip(short_rng, static_cast<int>(kFps), kFps)}}, {});
  if (!silent_made || !short_made) die("cannot write the comparison pages");

  std::fprintf(stderr, "bench_web_player: loading each page %d times in headless Chromium...\n", kLoads);
  const std::string profile = dir.path() + "/profile";
  const double ready = median_ready_ms(page, profile);
  const double silent_ready = median_ready_ms(silent, profile);
  const double short_ready = median_ready_ms(short_page, profile);
  const double load_after = load_average();

  Report report;
  report.fact("frames", std::to_string(frames));
  report.fact("seed", std::to_string(kSeed));
  report.load_facts(load_before, load_after);
  report.add({"page_write_seconds", "build and write the page (best of 3)", write.seconds, "s"}, &write);
  report.add({"page_bytes", "page size, " + std::to_string(seconds) + " s clip with speech", static_cast<double>(made.bytes) / 1e6, "MB"});
  report.add({"page_motion_bytes", "  of which the clip's GLB (base64)", static_cast<double>(made.motion_bytes) / 1e6, "MB"});
  report.add({"page_audio_bytes", "  of which the speech (base64 WAV)", static_cast<double>(made.audio_bytes) / 1e6, "MB"});
  report.add({"page_ready_ms", "load in Chromium until ready (median of 3)", ready, "ms"});
  report.add({"page_ready_ms_without_speech", "the same page without the speech", silent_ready, "ms"});
  report.add({"page_ready_ms_1s_clip", "a 1 s clip (three.js and the mannequin)", short_ready, "ms"});
  report.add({"page_bytes_1s_clip", "its size", static_cast<double>(short_made->bytes) / 1e6, "MB"});
  report.print();
  return report.all_pass() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  int seconds = 60;
  if (argc == 3 && std::string(argv[1]) == "--seconds") seconds = std::atoi(argv[2]);
  if ((argc != 1 && argc != 3) || seconds < 1 || seconds > 3600) {
    std::fprintf(stderr, "usage: bench_web_player [--seconds N]\n");
    return 2;
  }
  try {
    return run_benchmark(seconds);
  } catch (const BenchError& e) {
    std::fprintf(stderr, "bench_web_player: %s\n", e.what());
    return 1;
  }
}
