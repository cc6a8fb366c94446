#include "test_support.hpp"

#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <random>

namespace bvhtok::test {

CliRun run_bvhtok(const std::string& env, const std::string& args) {
  return run_shell(env + " " + BVHTOK_CLI + " " + args + " 2>&1");
}

CliRun run_shell(const std::string& command) {
  CliRun r;
  FILE* pipe = popen(command.c_str(), "r");
  REQUIRE(pipe != nullptr);
  char buffer[4096];
  std::size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) r.output.append(buffer, n);
  const int status = pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

void synthesise_smooth_motion(Bvh& bvh, int frames, double amplitude_degrees, unsigned seed) {
  const Skeleton& s = bvh.skeleton;
  const int channels = s.channel_count();
  std::vector<double> first(static_cast<std::size_t>(channels), 0.0);
  if (bvh.frames > 0) first.assign(bvh.frame(0), bvh.frame(0) + channels);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  bvh.frames = frames;
  bvh.values.assign(static_cast<std::size_t>(frames) * channels, 0.0);
  for (int n = 0; n < s.size(); ++n) {
    const Joint& j = s.node(n);
    for (std::size_t c = 0; c < j.channels.size(); ++c) {
      const int column = j.first_channel + static_cast<int>(c);
      const double amplitude = amplitude_degrees * (0.3 + 0.7 * unit(rng));
      const double frequency = 0.2 + 1.3 * unit(rng);  // Hz
      const double phase = 6.283185307179586 * unit(rng);
      const double drift = 5.0 * (unit(rng) - 0.5);    // cm per second, root only
      for (int f = 0; f < frames; ++f) {
        const double t = f * bvh.frame_time;
        double& v = bvh.values[static_cast<std::size_t>(f) * channels + column];
        if (is_rotation(j.channels[c])) v = amplitude * std::sin(6.283185307179586 * frequency * t + phase);
        else v = first[static_cast<std::size_t>(column)] + (j.parent < 0 ? drift * t : 0.0);
      }
    }
  }
}

}  // namespace bvhtok::test
