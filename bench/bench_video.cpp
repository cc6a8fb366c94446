// bench_video: `bvhtok video` speed, one run (it is long): write_video of a 60 s clip of the synthesised
// GENEA 2022 skeleton (83 joints, 30 fps, smooth SYNTHETIC motion from a fixed seed) with 60 s of
// SYNTHETIC speech-like audio (16 kHz mono noise bursts at a syllable rate, with pauses; no real speech) to a
// 1280x720 30 fps H.264 + AAC MP4 in a temporary folder (/tmp/bvhtok-bench-XXXXXX, removed at the end).
// Reports the wall time, the frames, the real-time factor (video seconds / wall seconds; goal at least 1),
// seconds per frame, the CPU time of all threads (llvmpipe's and libx264's) and CPU / wall (on a busy machine
// that shows how much of the cores the run got), the OpenGL renderer, the MP4's bytes and the load average
// before and after.
//
// --seconds N shortens the clip and the audio (quick checks; bench/bench_video_blender.sh uses 10).
// --write-clip DIR also writes the clip and the audio it used, DIR/clip.bvh and DIR/clip.wav (untimed, before
// the run), for bench/blender_video_render.py.
//
//   cmake --build build --target bench_video && ./build/bench/bench_video [--seconds N] [--write-clip DIR]
#include <sys/resource.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "bench_support.hpp"
#include "synthetic_speech.hpp"
#include "bvhtok/audio/audio.hpp"
#include "bvhtok/base/error.hpp"
#include "bvhtok/skeleton/bvh_writer.hpp"
#include "bvhtok/video/video_render.hpp"

namespace {

using namespace bench;

constexpr std::uint64_t kSeed = 20221221;
constexpr double kFps = 30.0;  // the clip's rate and the video's
constexpr int kWidth = 1280, kHeight = 720;
constexpr int kAudioRate = 16000;

struct Options {
  int seconds = 60;
  std::string write_clip_dir;  // non-empty: also write clip.bvh and clip.wav there
};

[[noreturn]] void usage() {
  std::fprintf(stderr, "usage: bench_video [--seconds N] [--write-clip DIR]\n");
  std::exit(2);
}

Options parse_args(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--seconds" && i + 1 < argc) {
      char* end = nullptr;
      const long n = std::strtol(argv[++i], &end, 10);
      if (*end != '\0' || n < 1 || n > 3600) usage();
      o.seconds = static_cast<int>(n);
    } else if (a == "--write-clip" && i + 1 < argc) {
      o.write_clip_dir = argv[++i];
    } else {
      usage();
    }
  }
  return o;
}

// User + system CPU seconds of this process so far, all its threads (llvmpipe's and libx264's included).
double cpu_seconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
         static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec) * 1e-6;
}

void write_clip(const std::string& dir, const bvhtok::Bvh& clip, const bvhtok::Audio& audio) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (bvhtok::Status s = bvhtok::write_bvh(dir + "/clip.bvh", clip); !s) die(s.error().to_string());
  if (bvhtok::Status s = bvhtok::write_wav(dir + "/clip.wav", audio); !s) die(s.error().to_string());
  std::fprintf(stderr, "bench_video: wrote %s/clip.bvh (%d frames at %g fps) and %s/clip.wav (%.1f s at %d Hz)\n", dir.c_str(),
               clip.frames, clip.fps(), dir.c_str(), audio.duration(), audio.sample_rate);
}

int run_benchmark(const Options& options) {
  TempDir dir;
  dir.remove_on_signal();
  Report report;
  Rng rng(kSeed);
  const int frames = static_cast<int>(options.seconds * kFps);
  std::vector<bvhtok::VideoClip> clips{{"synthetic", synthetic_clip(rng, frames, kFps)}};
  bvhtok::VideoOptions video;
  video.width = kWidth;
  video.height = kHeight;
  video.fps = static_cast<int>(kFps);
  video.audio = synthetic_speech(rng, options.seconds, kAudioRate);
  if (!options.write_clip_dir.empty()) write_clip(options.write_clip_dir, clips[0].clip, *video.audio);

  const double load_before = load_average();
  std::printf("bench_video: synthetic GENEA skeleton (%d joints), %d frames (%d s at %g fps) + %d s of synthetic speech-like "
              "audio (%d Hz noise bursts) -> %dx%d %g fps H.264/AAC MP4; cpu: %s; one run; load average %.2f%s\n",
              kGeneaJointCount, frames, options.seconds, kFps, options.seconds, kAudioRate, kWidth, kHeight, kFps,
              cpu_name().c_str(), load_before, load_before >= 1.0 ? " (other work running: figures may be noisy)" : "");

  const std::string mp4 = dir.path() + "/clip.mp4";
  const int step = std::max(1, frames / 10);
  const bvhtok::VideoProgress progress = [step](int done, int all) {
    if (done % step == 0 || done == all) std::fprintf(stderr, "bench_video: %d / %d frames\n", done, all);
  };
  std::fprintf(stderr, "bench_video: write_video (one run)...\n");
  const double cpu_start = cpu_seconds();
  const double start = now_seconds();
  bvhtok::Expected<bvhtok::VideoReport> written = bvhtok::write_video(mp4, clips, video, progress);
  const double seconds = now_seconds() - start;
  const double cpu = cpu_seconds() - cpu_start;
  if (!written) die(written.error().to_string());
  const double load_after = load_average();
  const auto bytes = std::filesystem::file_size(mp4);
  if (written->frames != frames)
    die("write_video wrote " + std::to_string(written->frames) + " frames, the clip has " + std::to_string(frames));

  report.fact("frames", std::to_string(written->frames));
  report.fact("video_seconds", std::to_string(options.seconds));
  report.fact("size", std::to_string(kWidth) + "x" + std::to_string(kHeight));
  report.fact("renderer", "\"" + written->renderer + "\"");
  report.fact("mp4_bytes", std::to_string(bytes));
  report.fact("seed", std::to_string(kSeed));
  report.load_facts(load_before, load_after);
  for (const std::string& note : written->notes) std::fprintf(stderr, "bench_video: note: %s\n", note.c_str());

  report.add({"video_seconds_wall", "write_video: " + std::to_string(options.seconds) + " s, 83 joints, 1280x720 MP4", seconds, "s"});
  report.add({"video_realtime_factor", "real-time factor (video s / wall s)", options.seconds / seconds, "x", Goal::AtLeast, 1.0});
  report.add({"video_seconds_per_frame", "wall time per video frame", seconds / written->frames, "s"});
  report.add({"video_cpu_seconds", "CPU time, all threads (user + system)", cpu, "s"});
  report.add({"video_cpu_per_wall", "CPU time / wall time (cores kept busy)", cpu / seconds, "x"});
  std::printf("renderer: %s; MP4 %.1f MB; load average %.2f before, %.2f after\n", written->renderer.c_str(), bytes / 1e6,
              load_before, load_after);
  report.print();
  return report.all_pass() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const Options options = parse_args(argc, argv);
  try {
    return run_benchmark(options);
  } catch (const BenchError& e) {
    std::fprintf(stderr, "bench_video: %s\n", e.what());
    return 1;
  }
}
