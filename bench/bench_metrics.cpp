// bench_metrics: the gesture metrics of `bvhtok eval` over one hour of motion at 20 fps (72000 frames)
// of the synthesised GENEA 2022 skeleton (83 joints, smooth SYNTHETIC motion from a fixed seed), on
// one thread, best of 3: average jerk and acceleration (overall and per joint) plus the speed and
// acceleration histograms and their Hellinger distance. Forward kinematics (joint_positions) is
// timed separately (info). Target: the metrics in < 5 s.
//
//   cmake --build build --target bench_metrics && ./build/bench/bench_metrics
//   ./build/bench/bench_metrics --seconds 600   # other clip lengths
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "bench_support.hpp"
#include "bvhtok/metrics/metrics.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"

namespace {

using namespace bench;

constexpr std::uint64_t kSeed = 20221212;
constexpr double kFps = 20.0;

double parse_seconds(int argc, char** argv) {
  double seconds = 3600;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--seconds" && i + 1 < argc && std::atof(argv[i + 1]) > 0) {
      seconds = std::atof(argv[++i]);
    } else {
      std::fprintf(stderr, "usage: bench_metrics [--seconds S]\n");
      std::exit(2);
    }
  }
  return seconds;
}

int run_benchmarks(double seconds) {
  Report report;
  Rng rng(kSeed);
  const int frames = static_cast<int>(seconds * kFps + 0.5);
  const bvhtok::Bvh bvh = synthetic_clip(rng, frames, kFps);

  const double load = load_average();
  std::printf("bench_metrics: synthetic GENEA skeleton (%d joints), %d frames (%.0f s at %g fps); cpu: %s; "
              "single-threaded; load average %.2f%s\n",
              kGeneaJointCount, frames, frames / kFps, kFps, cpu_name().c_str(), load,
              load >= 1.0 ? " (other work running: figures may be noisy)" : "");
  report.fact("frames", std::to_string(frames));
  report.fact("fps", "20");
  report.fact("joints", std::to_string(kGeneaJointCount));
  report.fact("seed", std::to_string(kSeed));

  std::fprintf(stderr, "bench_metrics: forward kinematics (best of 3)...\n");
  bvhtok::metrics::JointPositions clip;
  const Timing fk = best_of(3, [&] { clip = bvhtok::metrics::joint_positions(bvh); },
                            [&] { clip = bvhtok::metrics::JointPositions{}; });
  report.add({"fk_seconds", "joint positions (FK) of the hour", fk.seconds, "s", Goal::Info, 0}, &fk);

  std::fprintf(stderr, "bench_metrics: jerk, acceleration, histograms (best of 3)...\n");
  double checksum = 0;
  const Timing metrics = best_of(
      3,
      [&] {
        const bvhtok::metrics::DerivativeStats j = bvhtok::metrics::jerk(clip);
        const bvhtok::metrics::DerivativeStats a = bvhtok::metrics::acceleration(clip);
        bvhtok::metrics::Histogram v(bvhtok::metrics::default_velocity_bins());
        bvhtok::metrics::Histogram acc(bvhtok::metrics::default_acceleration_bins());
        bvhtok::metrics::accumulate(v, clip, 1);
        bvhtok::metrics::accumulate(acc, clip, 2);
        checksum = j.mean + a.mean + bvhtok::metrics::hellinger_distance(v.counts, acc.counts);
      },
      [] {});
  report.add({"metrics_seconds", "jerk + acceleration + 2 histograms of one hour", metrics.seconds, "s", Goal::AtMost, 5},
             &metrics);
  report.add({"frames_per_second", "frames evaluated per second", frames / metrics.seconds, "frames/s", Goal::Info, 0});
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.6g", checksum);
  report.fact("checksum", buffer);
  report.print();
  return report.all_pass() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = parse_seconds(argc, argv);
  try {
    return run_benchmarks(seconds);
  } catch (const BenchError& e) {
    std::fprintf(stderr, "bench_metrics: %s\n", e.what());
    return 1;
  }
}
