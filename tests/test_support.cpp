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

namespace {

const std::vector<Channel> kZxy = {Channel::Zrotation, Channel::Xrotation, Channel::Yrotation};

int add_joint(Skeleton& s, const std::string& name, int parent, double x, double y, double z) {
  Joint j;
  j.name = name;
  j.parent = parent;
  j.offset = Eigen::Vector3d(x, y, z);
  j.channels = kZxy;
  return s.add(j);
}

void add_end_site(Skeleton& s, int parent, double x, double y, double z) {
  Joint j;
  j.name = s.node(parent).name + "_End";
  j.parent = parent;
  j.offset = Eigen::Vector3d(x, y, z);
  j.end_site = true;
  s.add(j);
}

// A chain of joints below `parent`, each offset along x by the given lengths (times `sign`), with
// a sideways (z) shift on the first; an End Site after the last.
void add_finger(Skeleton& s, int parent, const std::vector<std::string>& names, const std::vector<double>& lengths,
                double sign, double z) {
  int at = parent;
  for (std::size_t k = 0; k < names.size(); ++k) at = add_joint(s, names[k], at, sign * lengths[k], 0, k == 0 ? z : 0);
  add_end_site(s, at, sign * 1.5, 0, 0);
}

void add_arm(Skeleton& s, int spine3, const std::string& side, double sign) {
  int at = add_joint(s, side + "Shoulder", spine3, sign * 4, 8, 0);
  at = add_joint(s, side + "Arm", at, sign * 13, 0, 0);
  at = add_joint(s, side + "Arm1", at, sign * 27, 0, 0);
  const int hand = add_joint(s, side + "Hand", at, sign * 25, 0, 0);
  const std::string h = side + "Hand";
  add_finger(s, hand, {h + "M1", h + "M2", h + "M3", h + "M4"}, {9, 4.5, 3, 2.5}, sign, 0);
  add_finger(s, hand, {h + "R", h + "R1", h + "R2", h + "R3", h + "R4"}, {4, 4.5, 4, 2.8, 2.3}, sign, -1);
  add_finger(s, hand, {h + "P", h + "P1", h + "P2", h + "P3", h + "P4"}, {3.5, 4, 3.2, 2.2, 2}, sign, -2);
  add_finger(s, hand, {h + "I", h + "I1", h + "I2", h + "I3", h + "I4"}, {4, 5, 4, 2.5, 2.2}, sign, 1);
  add_finger(s, hand, {h + "T1", h + "T2", h + "T3", h + "T4"}, {2, 3, 3, 2.5}, sign, 3);
}

void add_leg(Skeleton& s, int hips, const std::string& side, double sign) {
  int at = add_joint(s, side + "UpLeg", hips, sign * 9, -2, 0);
  at = add_joint(s, side + "Leg", at, 0, -43, 0);
  at = add_joint(s, side + "Foot", at, 0, -42, 0);
  at = add_joint(s, side + "FootF", at, 0, -6, 5);
  at = add_joint(s, side + "ToeBase", at, 0, -2, 8);
  at = add_joint(s, side + "ToeBaseEnd", at, 0, 0, 6);
  add_end_site(s, at, 0, 0, 2);
}

}  // namespace

Bvh beat_like_skeleton() {
  Bvh bvh;
  Skeleton& s = bvh.skeleton;
  Joint hips;
  hips.name = "Hips";
  hips.offset = Eigen::Vector3d(0, 95, 0);
  hips.channels = {Channel::Xposition, Channel::Yposition, Channel::Zposition, Channel::Zrotation, Channel::Xrotation,
                   Channel::Yrotation};
  const int root = s.add(hips);
  int at = add_joint(s, "Spine", root, 0, 10, 0);
  at = add_joint(s, "Spine1", at, 0, 9, 0);
  at = add_joint(s, "Spine2", at, 0, 9, 0);
  const int spine3 = add_joint(s, "Spine3", at, 0, 9, 0);
  at = add_joint(s, "Neck", spine3, 0, 12, 1);
  at = add_joint(s, "Neck1", at, 0, 5, 0);
  at = add_joint(s, "Head", at, 0, 5, 0);
  at = add_joint(s, "HeadEnd", at, 0, 18, 0);
  add_end_site(s, at, 0, 2, 0);
  add_arm(s, spine3, "R", -1);  // facing +Z, the right side is -X
  add_arm(s, spine3, "L", 1);
  add_leg(s, root, "R", -1);
  add_leg(s, root, "L", 1);
  bvh.set_frame_time(1.0 / 120);
  return bvh;
}

}  // namespace bvhtok::test
