// Helpers shared by the test suites: paths of test data, temporary folders, synthetic motion.
#pragma once

#include <doctest/doctest.h>

#include <filesystem>
#include <string>

#include "bvhtok/skeleton/bvh_reader.hpp"

namespace bvhtok::test {

/// Path of a file in ../shared/data (fails the test when it is missing).
inline std::string shared_file(const std::string& relative) {
  const std::string path = std::string(BVHTOK_SHARED_DATA) + "/" + relative;
  REQUIRE_MESSAGE(std::filesystem::exists(path), "missing shared test file " << path);
  return path;
}

/// A BVH file of ../shared/data, read (fails the test when it is missing or unreadable).
inline Bvh read_shared_bvh(const std::string& relative) {
  Expected<Bvh> bvh = read_bvh(shared_file(relative));
  REQUIRE_MESSAGE(bvh.ok(), (bvh.ok() ? "" : bvh.error().to_string()));
  return std::move(bvh).value();
}

/// The GENEA 2022 skeleton (83 joints x 6 channels, 27 End Sites) with one rest-pose frame.
inline Bvh genea_skeleton() { return read_shared_bvh("genea2022_skeleton/genea2022_baseline_pipe_skeleton_restpose_1frame.bvh"); }

/// What one run of the bvhtok program printed (stdout and stderr together) and its exit code.
struct CliRun {
  int code = -1;
  std::string output;
};

/// Runs `ENV bvhtok ARGS` through the shell (env: variable assignments such as "LD_DEBUG=libs", or "").
CliRun run_bvhtok(const std::string& env, const std::string& args);
/// Runs `command` with /bin/sh; its exit status and standard output.
CliRun run_shell(const std::string& command);

/// A fresh, empty temporary directory, removed when the object goes away.
struct TempDir {
  std::filesystem::path path;
  TempDir() {
    char pattern[] = "/tmp/bvhtok-test-XXXXXX";
    path = mkdtemp(pattern);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
  std::string file(const std::string& name) const { return (path / name).string(); }
};

/// Replaces `bvh`'s frames by `frames` frames of smooth synthetic motion (SYNTHETIC, not captured):
/// every rotation channel follows a sine of its own phase and frequency with an amplitude of up to
/// `amplitude_degrees`; position channels keep their frame-0 value plus, on the first root, a slow drift.
void synthesise_smooth_motion(Bvh& bvh, int frames, double amplitude_degrees, unsigned seed = 1);

/// A SYNTHETIC skeleton with BEAT (v1)'s 75 joint names, hierarchy and channel layout (ROOT Hips with 6
/// channels, every other joint `Zrotation Xrotation Yrotation`; 228 channels), Y up, facing +Z, in a
/// T-pose with made-up offsets in centimetres (not measured from any BEAT file). 0 frames, 120 fps.
Bvh beat_like_skeleton();

}  // namespace bvhtok::test
