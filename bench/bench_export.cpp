// bench_export: glTF 2.0 export speed on one thread, best of 3, of a 60 s clip of the synthesised
// GENEA 2022 skeleton (83 joints, 27 End Sites, 30 fps, smooth SYNTHETIC motion from a fixed seed) with
// the mannequin (the default options): (a) gltf_bytes to an in-memory GLB, (b) write_gltf to a .glb in
// a temporary folder (/tmp/bvhtok-bench-XXXXXX, removed at the end). Goal: under 1 s each.
//
// --blender-check DIR writes, for bench/blender_gltf_check.py (driven by bench/bench_gltf_blender.sh),
// DIR/clip.glb of a real clip (--clip PATH, default data/takes/trn/bvh/demo_000.bvh) and
// DIR/expected.json: the clip's fps and, for frames 0, N/3, 2N/3 and N-1, the world position of every
// node (End Sites included) from bvhtok's FK, in glTF scene coordinates (metres, Y up):
//   {"fps": F, "frame_time": T, "frames": [0, ...], "positions": {"0": {"Hips": [x, y, z], ...}, ...}}
//
//   cmake --build build --target bench_export && ./build/bench/bench_export
//   ./build/bench/bench_export --blender-check DIR [--clip CLIP.bvh]
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "bench_support.hpp"
#include "bvhtok/base/error.hpp"
#include "bvhtok/interchange/gltf_export.hpp"
#include "bvhtok/interchange/scene_units.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/skeleton/forward_kinematics.hpp"

namespace {

using namespace bench;

constexpr std::uint64_t kSeed = 20221219;
constexpr double kFps = 30.0;
constexpr int kSeconds = 60;

struct Options {
  std::string blender_check_dir;  // non-empty: write clip.glb and expected.json there instead of timing
  std::string clip_path = std::string(BVHTOK_REPO_DATA) + "/takes/trn/bvh/demo_000.bvh";
};

Options parse_args(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--blender-check" && i + 1 < argc) o.blender_check_dir = argv[++i];
    else if (a == "--clip" && i + 1 < argc) o.clip_path = argv[++i];
    else {
      std::fprintf(stderr, "usage: bench_export [--blender-check DIR [--clip CLIP.bvh]]\n");
      std::exit(2);
    }
  }
  return o;
}

int run_benchmarks() {
  TempDir dir;
  dir.remove_on_signal();
  Report report;
  Rng rng(kSeed);
  const int frames = static_cast<int>(kSeconds * kFps);
  const bvhtok::Bvh clip = synthetic_clip(rng, frames, kFps);
  const double load = load_average();
  std::printf("bench_export: synthetic GENEA skeleton (%d joints, %d End Sites), %d frames (%d s at %g fps) -> GLB with "
              "the mannequin; cpu: %s; single-threaded; load average %.2f%s\n",
              kGeneaJointCount, kGeneaEndSiteCount, frames, kSeconds, kFps, cpu_name().c_str(), load,
              load >= 1.0 ? " (other work running: figures may be noisy)" : "");
  report.fact("frames", std::to_string(frames));
  report.fact("seed", std::to_string(kSeed));

  std::fprintf(stderr, "bench_export: gltf_bytes, GLB in memory (best of 3)...\n");
  std::string glb;
  bvhtok::GltfExportReport in_memory;
  const Timing bytes_timing = best_of(
      3,
      [&] {
        bvhtok::Expected<std::string> out = bvhtok::gltf_bytes(clip, true, {}, &in_memory);
        if (!out) die(out.error().to_string());
        glb = std::move(out).value();
      },
      [&] { glb = std::string(); });
  report.add({"gltf_bytes_seconds", "gltf_bytes: 60 s, 83 joints, mannequin -> GLB", bytes_timing.seconds, "s",
              Goal::AtMost, 1.0},
             &bytes_timing);

  std::fprintf(stderr, "bench_export: write_gltf to a .glb file (best of 3)...\n");
  const std::string glb_path = dir.path() + "/clip.glb";
  bvhtok::GltfExportReport written;
  const Timing write_timing = best_of(
      3,
      [&] {
        bvhtok::Expected<bvhtok::GltfExportReport> out = bvhtok::write_gltf(glb_path, clip);
        if (!out) die(out.error().to_string());
        written = *out;
      },
      [&] {
        std::error_code ec;
        std::filesystem::remove(glb_path, ec);  // every run writes a fresh file
      });
  report.add({"write_gltf_seconds", "write_gltf: the same to a .glb file", write_timing.seconds, "s", Goal::AtMost, 1.0},
             &write_timing);
  if (written.bytes != in_memory.bytes || std::filesystem::file_size(glb_path) != in_memory.bytes)
    die("write_gltf wrote " + std::to_string(std::filesystem::file_size(glb_path)) + " bytes, gltf_bytes made " +
        std::to_string(in_memory.bytes));

  report.fact("glb_bytes", std::to_string(in_memory.bytes));
  report.fact("mesh_vertices", std::to_string(in_memory.mesh_vertices));
  report.fact("animation_frames", std::to_string(in_memory.frames));
  report.fact("joint_nodes", std::to_string(in_memory.joint_nodes));
  report.fact("metres_per_unit", bvhtok::shortest_decimal(in_memory.units.metres_per_unit));
  report.fact("units_chosen_from", in_memory.units.chosen_from);
  report.print();
  return report.all_pass() ? 0 : 1;
}

// ---------------------------------------------------------------------------------------------
// --blender-check

// A JSON string literal: quotes, backslashes and control characters escaped, other bytes (UTF-8) kept.
std::string json_string(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char escape[8];
      std::snprintf(escape, sizeof escape, "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
      out += escape;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

// Shortest text that reads back as the same double.
void append_exact(std::string& out, double value) {
  char buffer[32];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, end);
}

int write_blender_check(const Options& options) {
  bvhtok::Expected<bvhtok::Bvh> read = bvhtok::read_bvh(options.clip_path);
  if (!read) die(read.error().to_string());
  const bvhtok::Bvh& clip = *read;
  if (clip.frames < 1) die(options.clip_path + " has no frames to check");
  std::error_code ec;
  std::filesystem::create_directories(options.blender_check_dir, ec);
  const std::string glb_path = options.blender_check_dir + "/clip.glb";
  bvhtok::Expected<bvhtok::GltfExportReport> exported = bvhtok::write_gltf(glb_path, clip);
  if (!exported) die(exported.error().to_string());
  const bvhtok::SceneUnits& units = exported->units;

  const std::set<int> checked_frames = {0, clip.frames / 3, 2 * clip.frames / 3, clip.frames - 1};
  const bvhtok::WorldPoses world = bvhtok::forward_kinematics(clip);
  const Eigen::Quaterniond up = bvhtok::up_rotation(units.up);
  std::string json = "{\"fps\": ";
  append_exact(json, clip.fps());
  json += ", \"frame_time\": ";
  append_exact(json, clip.frame_time);
  json += ", \"metres_per_unit\": ";
  append_exact(json, units.metres_per_unit);
  json += ", \"frames\": [";
  for (const int f : checked_frames) json += (f == *checked_frames.begin() ? "" : ", ") + std::to_string(f);
  json += "],\n \"positions\": {";
  for (const int f : checked_frames) {
    json += (f == *checked_frames.begin() ? "\n  \"" : ",\n  \"") + std::to_string(f) + "\": {";
    for (int n = 0; n < clip.skeleton.size(); ++n) {
      const Eigen::Vector3d p = units.metres_per_unit * (up * world.positions[world.at(f, n)]);
      json += (n == 0 ? "\n   " : ",\n   ") + json_string(clip.skeleton.node(n).name) + ": [";
      for (int c = 0; c < 3; ++c) {
        if (c > 0) json += ", ";
        append_exact(json, p[c]);
      }
      json += "]";
    }
    json += "}";
  }
  json += "}}\n";
  write_text_file(options.blender_check_dir + "/expected.json", json);
  std::printf("bench_export: %s -> %s (%zu bytes, %d nodes, %d frames at %g fps, %g m per unit from %s), "
              "expected.json with %zu frames\n",
              options.clip_path.c_str(), glb_path.c_str(), exported->bytes, exported->joint_nodes, exported->frames,
              clip.fps(), units.metres_per_unit, units.chosen_from.c_str(), checked_frames.size());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const Options options = parse_args(argc, argv);
  try {
    return options.blender_check_dir.empty() ? run_benchmarks() : write_blender_check(options);
  } catch (const BenchError& e) {
    std::fprintf(stderr, "bench_export: %s\n", e.what());
    return 1;
  }
}
