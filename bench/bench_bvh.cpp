// bench_bvh: single-threaded speed and memory of the BVH pipeline on a GENEA-sized clip.
//
// The clip: 83 joints with 6 channels each (498 values a row), 27 End Sites, 18000 frames (10 min at
// 30 fps), text shaped like GENEA's (position channels = OFFSETs with 6 significant digits, smooth
// rotations with 6 decimals, now and then a -3.55271e-15). It is built in memory from a fixed seed and
// also written to a temporary folder (/tmp/bvhtok-bench-XXXXXX, removed at the end). Measured:
//   1. parse_bvh on the in-memory text (best of 5), against a bare std::from_chars pass over the
//      same MOTION rows;
//   2. format_bvh (best of 5) and write_bvh to a file (best of 3);
//   3. local_poses_from_channels, forward_kinematics and both together (best of 3);
//   4. convert_file to 20 fps and the twh-upper joints, BVH + .npy output (best of 3);
//   5. the peak RSS (VmHWM) of a child process that only runs read_bvh on the file.
// Every timed run starts with freed memory handed back to the kernel, as in a one-shot process, and
// its minor page faults are shown beside it; a calibration figure gives the cost of one such fault
// on this machine (in some VMs it is ~10 us and dominates every call that allocates a big result;
// GLIBC_TUNABLES=glibc.malloc.hugetlb=1 shows the figures with transparent huge pages instead).
// Each figure is printed with its target and PASS/FAIL, then again as key=value lines.
//
//   cmake --build build --target bench_bvh && ./build/bench/bench_bvh
//   ./build/bench/bench_bvh --frames 3000              # a quick run
//   ./build/bench/bench_bvh --skeleton take.bvh        # the hierarchy of a real file instead
#include <malloc.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "bvhtok/motion/convert.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/skeleton/bvh_writer.hpp"
#include "bvhtok/skeleton/forward_kinematics.hpp"
#include "bvhtok/skeleton/joint_subset.hpp"
#include "bvhtok/skeleton/pose.hpp"

namespace {

constexpr std::uint64_t kSeed = 20220830;
constexpr const char* kFrameTime = "0.0333333";
constexpr double kFps = 30.0;

// ---------------------------------------------------------------------------------------------
// Command line

struct Options {
  int frames = 18000;
  std::string skeleton_path;  // empty: the synthesised GENEA-shaped hierarchy
  std::string parse_only;     // child mode: read_bvh this file and report VmHWM
};

[[noreturn]] void usage(int code) {
  std::fprintf(code ? stderr : stdout,
               "usage: bench_bvh [--frames N] [--skeleton FILE.bvh]\n"
               "  --frames N         number of frames of the generated clip (default 18000 = 10 min at 30 fps)\n"
               "  --skeleton FILE    take the HIERARCHY from FILE instead of the synthesised GENEA-shaped one\n"
               "  --parse-only FILE  (internal) read_bvh FILE and print VmHWM; used for the peak-memory figure\n");
  std::exit(code);
}

Options parse_args(int argc, char** argv) {
  Options options;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(2);
      return argv[++i];
    };
    if (arg == "--frames") {
      const std::string text = value();
      auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), options.frames);
      if (ec != std::errc() || end != text.data() + text.size() || options.frames < 1) usage(2);
    } else if (arg == "--skeleton") {
      options.skeleton_path = value();
    } else if (arg == "--parse-only") {
      options.parse_only = value();
    } else if (arg == "--help" || arg == "-h") {
      usage(0);
    } else {
      std::fprintf(stderr, "bench_bvh: unknown argument '%s'\n", argv[i]);
      usage(2);
    }
  }
  return options;
}

// A failure that stops the benchmark; thrown so that the temporary folder is still removed.
struct BenchError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

[[noreturn]] void die(const std::string& message) { throw BenchError(message); }

// ---------------------------------------------------------------------------------------------
// Deterministic random numbers (splitmix64: the same stream on every platform and library)

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

 private:
  std::uint64_t state_;
};

// Shortest text with up to 6 significant digits, as %g prints it ("92.1", "-0.0161005", "0").
void append_g6(std::string& out, double value) {
  char buffer[32];
  auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::general, 6);
  out.append(buffer, end);
}

void append_fixed6(std::string& out, double value) {
  char buffer[64];
  auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::fixed, 6);
  out.append(buffer, end);
}

// ---------------------------------------------------------------------------------------------
// The synthesised hierarchy: the joint names and parent links of the GENEA 2022 (Talking With Hands)
// skeleton in file order, 83 joints; every joint without children ends in an End Site (27). The
// OFFSETs are made up from the body part (legs down, arms and fingers sideways, the rest up).

struct JointSpec {
  const char* name;
  const char* parent;  // "" for the ROOT
};

// clang-format off
constexpr JointSpec kGeneaJoints[] = {
  {"body_world", ""}, {"b_root", "body_world"},
  {"b_spine0", "b_root"}, {"b_spine1", "b_spine0"}, {"b_spine2", "b_spine1"}, {"b_spine3", "b_spine2"},
  {"b_neck0", "b_spine3"}, {"b_head", "b_neck0"}, {"b_head_null", "b_head"},
  {"b_l_eye", "b_head"}, {"b_r_eye", "b_head"},
  {"b_jaw", "b_head"}, {"b_jaw_null", "b_jaw"}, {"b_teeth", "b_jaw"},
  {"b_tongue0", "b_jaw"}, {"b_tongue1", "b_tongue0"}, {"b_tongue2", "b_tongue1"}, {"b_tongue3", "b_tongue2"},
  {"b_tongue4", "b_tongue3"}, {"b_l_tongue4_1", "b_tongue4"}, {"b_r_tongue4_1", "b_tongue4"},
  {"b_l_tongue3_1", "b_tongue3"}, {"b_r_tongue3_1", "b_tongue3"},
  {"b_l_tongue2_1", "b_tongue2"}, {"b_r_tongue2_1", "b_tongue2"},
  {"b_r_tongue1_1", "b_tongue1"}, {"b_l_tongue1_1", "b_tongue1"},
  {"b_r_shoulder", "b_spine3"}, {"p_r_scap", "b_r_shoulder"}, {"b_r_arm", "p_r_scap"},
  {"b_r_arm_twist", "b_r_arm"}, {"b_r_forearm", "b_r_arm_twist"}, {"b_r_wrist_twist", "b_r_forearm"},
  {"b_r_wrist", "b_r_wrist_twist"},
  {"b_r_index1", "b_r_wrist"}, {"b_r_index2", "b_r_index1"}, {"b_r_index3", "b_r_index2"},
  {"b_r_ring1", "b_r_wrist"}, {"b_r_ring2", "b_r_ring1"}, {"b_r_ring3", "b_r_ring2"},
  {"b_r_middle1", "b_r_wrist"}, {"b_r_middle2", "b_r_middle1"}, {"b_r_middle3", "b_r_middle2"},
  {"b_r_pinky1", "b_r_wrist"}, {"b_r_pinky2", "b_r_pinky1"}, {"b_r_pinky3", "b_r_pinky2"},
  {"b_r_thumb0", "b_r_wrist"}, {"b_r_thumb1", "b_r_thumb0"}, {"b_r_thumb2", "b_r_thumb1"},
  {"b_r_thumb3", "b_r_thumb2"},
  {"b_l_shoulder", "b_spine3"}, {"p_l_delt", "b_l_shoulder"}, {"p_l_scap", "b_l_shoulder"},
  {"b_l_arm", "p_l_scap"}, {"b_l_arm_twist", "b_l_arm"}, {"b_l_forearm", "b_l_arm_twist"},
  {"b_l_wrist_twist", "b_l_forearm"}, {"b_l_wrist", "b_l_wrist_twist"},
  {"b_l_thumb0", "b_l_wrist"}, {"b_l_thumb1", "b_l_thumb0"}, {"b_l_thumb2", "b_l_thumb1"},
  {"b_l_thumb3", "b_l_thumb2"},
  {"b_l_index1", "b_l_wrist"}, {"b_l_index2", "b_l_index1"}, {"b_l_index3", "b_l_index2"},
  {"b_l_middle1", "b_l_wrist"}, {"b_l_middle2", "b_l_middle1"}, {"b_l_middle3", "b_l_middle2"},
  {"b_l_ring1", "b_l_wrist"}, {"b_l_ring2", "b_l_ring1"}, {"b_l_ring3", "b_l_ring2"},
  {"b_l_pinky1", "b_l_wrist"}, {"b_l_pinky2", "b_l_pinky1"}, {"b_l_pinky3", "b_l_pinky2"},
  {"p_navel", "b_spine2"},
  {"b_r_upleg", "b_root"}, {"b_r_leg", "b_r_upleg"}, {"b_r_foot_twist", "b_r_leg"}, {"b_r_foot", "b_r_foot_twist"},
  {"b_l_upleg", "b_root"}, {"b_l_leg", "b_l_upleg"}, {"b_l_foot_twist", "b_l_leg"}, {"b_l_foot", "b_l_foot_twist"},
};
// clang-format on
constexpr int kGeneaJointCount = 83;
constexpr int kGeneaEndSiteCount = 27;
static_assert(sizeof kGeneaJoints / sizeof kGeneaJoints[0] == kGeneaJointCount, "GENEA 2022 has 83 joints");

constexpr const char* kGeneaChannels = "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation";

bool contains(std::string_view text, std::string_view part) { return text.find(part) != std::string_view::npos; }

bool contains_any(std::string_view text, std::initializer_list<std::string_view> parts) {
  return std::any_of(parts.begin(), parts.end(), [&](std::string_view p) { return contains(text, p); });
}

// A plausible OFFSET for a joint (or, with `end_site`, for the End Site below it), in centimetres.
std::array<double, 3> synthetic_offset(std::string_view name, bool end_site, Rng& rng) {
  const int side = contains(name, "_l_") ? 1 : contains(name, "_r_") ? -1 : 0;
  const bool leg = contains_any(name, {"upleg", "_leg", "foot"});
  const bool head_part = contains_any(name, {"tongue", "eye", "jaw", "teeth", "head", "neck", "spine", "navel"});
  const bool small = end_site || contains_any(name, {"index", "middle", "ring", "pinky", "thumb", "tongue", "eye",
                                                     "teeth", "null", "delt"});
  const double length = small ? rng.uniform(0.5, 5.0) : rng.uniform(3.0, 30.0);
  std::array<double, 3> offset{};
  int along = 1;     // the axis the bone points along: Y (up or, for legs, down) or X (sideways)
  double sign = 1;
  if (leg) {
    sign = -1;
  } else if (side != 0 && !head_part) {
    along = 0;
    sign = side;
  }
  for (int axis = 0; axis < 3; ++axis)
    offset[axis] = axis == along ? sign * length : rng.uniform(-0.1, 0.1) * length;
  if (side == 0) offset[0] = 0;  // the midline stays on the midline, as in the real file
  return offset;
}

void append_offset_line(std::string& out, int depth, const std::array<double, 3>& offset) {
  out.append(static_cast<std::size_t>(depth), '\t');
  out += "OFFSET";
  for (double v : offset) {
    out += ' ';
    append_g6(out, v);
  }
  out += '\n';
}

void append_synthetic_joint(std::string& out, int index, int depth, const std::vector<std::vector<int>>& children,
                            Rng& rng) {
  const std::string_view name = kGeneaJoints[index].name;
  const auto tabs = [&](int d) { out.append(static_cast<std::size_t>(d), '\t'); };
  tabs(depth);
  out += depth == 0 ? "ROOT " : "JOINT ";
  out += name;
  out += '\n';
  tabs(depth);
  out += "{\n";
  append_offset_line(out, depth + 1, synthetic_offset(name, false, rng));
  tabs(depth + 1);
  out += kGeneaChannels;
  out += '\n';
  const std::vector<int>& kids = children[static_cast<std::size_t>(index)];
  for (int child : kids) append_synthetic_joint(out, child, depth + 1, children, rng);
  if (kids.empty()) {
    tabs(depth + 1);
    out += "End Site\n";
    tabs(depth + 1);
    out += "{\n";
    append_offset_line(out, depth + 2, synthetic_offset(name, true, rng));
    tabs(depth + 1);
    out += "}\n";
  }
  tabs(depth);
  out += "}\n";
}

// HIERARCHY ... MOTION (with its line break) of the synthesised skeleton.
std::string synthetic_hierarchy(Rng& rng) {
  std::vector<std::vector<int>> children(kGeneaJointCount);
  for (int i = 1; i < kGeneaJointCount; ++i) {
    int parent = -1;
    for (int p = 0; p < i; ++p)
      if (std::strcmp(kGeneaJoints[p].name, kGeneaJoints[i].parent) == 0) parent = p;
    if (parent < 0) die(std::string("internal: no parent for ") + kGeneaJoints[i].name);
    children[static_cast<std::size_t>(parent)].push_back(i);
  }
  std::string out = "HIERARCHY\n";
  append_synthetic_joint(out, 0, 0, children, rng);
  out += "MOTION\n";
  return out;
}

// The text of `path` up to and including its MOTION line.
std::string hierarchy_from_file(const std::string& path) {
  std::string text;
  if (bvhtok::Status s = bvhtok::read_file(path, text); !s) die(s.error().to_string());
  std::size_t at = 0;
  for (;; ++at) {
    at = text.find("MOTION", at);
    if (at == std::string::npos) die(path + ": no MOTION line");
    if (at == 0 || text[at - 1] == '\n') break;
  }
  const std::size_t nl = text.find('\n', at);
  if (nl == std::string::npos) return text + '\n';
  return text.substr(0, nl + 1);
}

// ---------------------------------------------------------------------------------------------
// The MOTION rows

// One channel's signal: constant text for positions; for rotations a slow and a fast sine (degrees).
struct ChannelSignal {
  std::string constant;  // non-empty: a position channel, always this text
  double mean = 0, a1 = 0, w1 = 0, p1 = 0, a2 = 0, w2 = 0, p2 = 0;
};

std::vector<ChannelSignal> channel_signals(const bvhtok::Skeleton& skeleton, Rng& rng) {
  constexpr double two_pi = 2 * bvhtok::kPi;
  std::vector<ChannelSignal> signals;
  for (const bvhtok::Joint& joint : skeleton.nodes())
    for (bvhtok::Channel c : joint.channels) {
      ChannelSignal s;
      if (!bvhtok::is_rotation(c)) {
        append_g6(s.constant, joint.offset[bvhtok::axis_of(c)]);
      } else {
        const bool root = joint.parent < 0;
        s.mean = rng.uniform(-1, 1) * (root ? 170.0 : 60.0);
        s.a1 = rng.uniform(2.0, root ? 90.0 : 35.0);
        s.w1 = two_pi * rng.uniform(0.03, 0.4);
        s.p1 = rng.uniform(0, two_pi);
        s.a2 = rng.uniform(0.2, 4.0);
        s.w2 = two_pi * rng.uniform(0.5, 2.5);
        s.p2 = rng.uniform(0, two_pi);
      }
      signals.push_back(std::move(s));
    }
  return signals;
}

void append_rows(std::string& out, const std::vector<ChannelSignal>& signals, int frames, Rng& rng) {
  for (int f = 0; f < frames; ++f) {
    const double t = f / kFps;
    for (std::size_t c = 0; c < signals.size(); ++c) {
      if (c > 0) out += ' ';
      const ChannelSignal& s = signals[c];
      if (!s.constant.empty()) {
        out += s.constant;
      } else if (rng.next() % 500 == 0) {  // an exporter's round-off zero: "-3.55271e-15"
        const double ulp_ish = 1.7763568394002505e-15 * static_cast<double>(1 + rng.next() % 4);
        append_g6(out, rng.next() % 2 ? ulp_ish : -ulp_ish);
      } else {
        append_fixed6(out, s.mean + s.a1 * std::sin(s.w1 * t + s.p1) + s.a2 * std::sin(s.w2 * t + s.p2));
      }
    }
    out += '\n';
  }
}

struct Clip {
  std::string text;          // the whole BVH file
  std::size_t rows_at = 0;   // offset of the first MOTION row
  bvhtok::Skeleton skeleton;
  int frames = 0;
};

Clip make_clip(const Options& options) {
  Rng rng(kSeed);
  Clip clip;
  clip.text = options.skeleton_path.empty() ? synthetic_hierarchy(rng) : hierarchy_from_file(options.skeleton_path);
  const std::string header_end = std::string("Frames: 0\nFrame Time: ") + kFrameTime + "\n";
  bvhtok::Expected<bvhtok::Bvh> header = bvhtok::parse_bvh(clip.text + header_end, "hierarchy");
  if (!header) die(header.error().to_string());
  clip.skeleton = header->skeleton;
  clip.frames = options.frames;
  clip.text += "Frames: " + std::to_string(options.frames) + "\nFrame Time: " + kFrameTime + "\n";
  clip.rows_at = clip.text.size();
  clip.text.reserve(clip.text.size() + static_cast<std::size_t>(options.frames) * clip.skeleton.channel_count() * 11);
  append_rows(clip.text, channel_signals(clip.skeleton, rng), options.frames, rng);
  return clip;
}

// ---------------------------------------------------------------------------------------------
// Timing and results

double now_seconds() {
  using clock = std::chrono::steady_clock;
  return std::chrono::duration<double>(clock::now().time_since_epoch()).count();
}

long minor_faults() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_minflt;
}

// The best of several runs: its wall time and its minor page faults (first touches of fresh memory).
struct Timing {
  double seconds = std::numeric_limits<double>::infinity();
  long faults = 0;
};

// Best of `runs` calls of run(); reset() runs untimed before each call (it drops the previous
// result, so that freeing it is not counted). malloc_trim then hands the freed memory back to the
// kernel, so that every run pays for fresh pages as a one-shot process does (otherwise the later
// runs of a small clip reuse the heap of the first and look faster than any real use).
template <class Run, class Reset>
Timing best_of(int runs, Run&& run, Reset&& reset) {
  Timing best;
  for (int r = 0; r < runs; ++r) {
    reset();
    malloc_trim(0);
    const long faults = minor_faults();
    const double start = now_seconds();
    run();
    const double seconds = now_seconds() - start;
    if (seconds < best.seconds) best = {seconds, minor_faults() - faults};
  }
  return best;
}

enum class Goal { Info, AtLeast, AtMost };

struct Figure {
  std::string key;    // machine-readable name
  std::string label;  // what the table shows
  double value = 0;
  std::string unit;
  Goal goal = Goal::Info;
  double target = 0;
  long faults = -1;  // minor page faults of the timed run; -1: not a timing

  bool passes() const {
    if (goal == Goal::AtLeast) return value >= target;
    if (goal == Goal::AtMost) return value <= target;
    return true;
  }
  const char* status() const { return goal == Goal::Info ? "info" : passes() ? "PASS" : "FAIL"; }
};

std::string format_number(double v) {
  char text[64];
  if (!std::isfinite(v)) return "n/a";
  const double a = std::abs(v);
  std::snprintf(text, sizeof text, a >= 10000 ? "%.0f" : a >= 100 ? "%.1f" : a >= 1 ? "%.3f" : "%.4f", v);
  return text;
}

std::string target_text(const Figure& f) {
  if (f.goal == Goal::Info) return "-";
  return std::string(f.goal == Goal::AtLeast ? ">= " : "<= ") + format_number(f.target);
}

struct Report {
  std::vector<std::pair<std::string, std::string>> context;  // key=value facts about the run
  std::vector<Figure> figures;

  void fact(const std::string& key, const std::string& value) { context.emplace_back(key, value); }
  void add(Figure f, const Timing* timing = nullptr) {
    if (timing) f.faults = timing->faults;
    figures.push_back(std::move(f));
  }

  void print() const {
    std::printf("\n%-48s %12s  %-9s %8s  %-10s %s\n", "figure", "value", "unit", "faults", "target", "result");
    std::printf("%s\n", std::string(100, '-').c_str());
    for (const Figure& f : figures)
      std::printf("%-48s %12s  %-9s %8s  %-10s %s\n", f.label.c_str(), format_number(f.value).c_str(), f.unit.c_str(),
                  f.faults < 0 ? "" : std::to_string(f.faults).c_str(), target_text(f).c_str(), f.status());
    std::printf("(faults: minor page faults of the timed run, i.e. first touches of fresh 4 KiB pages)\n");
    std::printf("\n# machine-readable results\n");
    for (const auto& [key, value] : context) std::printf("%s=%s\n", key.c_str(), value.c_str());
    bool all = true;
    for (const Figure& f : figures) {
      std::printf(std::abs(f.value) >= 1e5 ? "%s=%.0f\n" : "%s=%.6g\n", f.key.c_str(), f.value);
      if (f.faults >= 0) std::printf("%s_faults=%ld\n", f.key.c_str(), f.faults);
      if (f.goal != Goal::Info) {
        std::printf("%s_target=%s%.6g\n", f.key.c_str(), f.goal == Goal::AtLeast ? ">=" : "<=", f.target);
        std::printf("%s_status=%s\n", f.key.c_str(), f.status());
        all = all && f.passes();
      }
    }
    std::printf("all_targets_pass=%d\n", all ? 1 : 0);
  }
};

void progress(const char* what) {
  std::fprintf(stderr, "bench_bvh: %s...\n", what);
}

constexpr double kMB = 1e6;

// ---------------------------------------------------------------------------------------------
// 0. The machine: how busy it is, and what a fresh page of memory costs

double load_average() {
  double load = -1;
  if (FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &load) != 1) load = -1;
    std::fclose(f);
  }
  return load;
}

// Microseconds to first touch one 4 KiB page of a fresh malloc'd 64 MiB block (always mmapped):
// what every big buffer the library allocates pays once per page. Some tenths of a microsecond on
// bare metal; in some VMs far more, and then it dominates the figures of the calls that allocate.
void bench_first_touch(Report& report) {
  constexpr std::size_t bytes = std::size_t{64} << 20, page = 4096;
  char* block = nullptr;
  const Timing touch = best_of(3, [&] {
    block = static_cast<char*>(std::malloc(bytes));
    if (!block) die("out of memory");
    volatile char* p = block;
    for (std::size_t i = 0; i < bytes; i += page) p[i] = 1;
  }, [&] { std::free(block); block = nullptr; });
  std::free(block);
  report.add({"first_touch_us_per_page", "first touch of a fresh 4 KiB page (calibration)",
              touch.seconds * 1e6 / (bytes / page), "us/page"}, &touch);
}

// ---------------------------------------------------------------------------------------------
// 1. Parsing

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

// The baseline: every number of the MOTION rows through std::from_chars, nothing else.
double from_chars_pass(std::string_view text, std::size_t rows_at, std::size_t& count) {
  const char* p = text.data() + rows_at;
  const char* const end = text.data() + text.size();
  double sum = 0;
  count = 0;
  for (;;) {
    while (p < end && is_space(*p)) ++p;
    if (p == end) break;
    double v = 0;
    auto [next, ec] = std::from_chars(p, end, v);
    if (ec != std::errc()) die("from_chars baseline: bad number in the generated text");
    sum += v;
    ++count;
    p = next;
  }
  return sum;
}

double sum_of(const bvhtok::LargeVector<double>& values) {
  double sum = 0;
  for (double v : values) sum += v;
  return sum;
}

bvhtok::Bvh bench_parse(const Clip& clip, Report& report) {
  progress("parse_bvh (best of 5)");
  std::optional<bvhtok::Expected<bvhtok::Bvh>> parsed;
  const Timing parse = best_of(5, [&] { parsed.emplace(bvhtok::parse_bvh(clip.text, "bench.bvh")); },
                               [&] { parsed.reset(); });
  if (!*parsed) die(parsed->error().to_string());
  bvhtok::Bvh bvh = std::move(**parsed);
  if (bvh.frames != clip.frames) die("parse_bvh returned a wrong frame count");

  progress("from_chars baseline (best of 5)");
  std::size_t count = 0;
  double checksum = 0;
  const Timing base = best_of(5, [&] { checksum = from_chars_pass(clip.text, clip.rows_at, count); }, [] {});
  if (count != bvh.values.size() || checksum != sum_of(bvh.values))
    die("parse_bvh values differ from the from_chars baseline");

  const double mb = static_cast<double>(clip.text.size()) / kMB;
  report.add({"parse_mb_s", "parse_bvh throughput", mb / parse.seconds, "MB/s"}, &parse);
  report.add({"parse_frames_s", "parse_bvh frames", clip.frames / parse.seconds, "frames/s"});
  report.add({"from_chars_mb_s", "from_chars baseline throughput", mb / base.seconds, "MB/s"}, &base);
  report.add({"parse_vs_from_chars", "parse_bvh speed / from_chars speed", base.seconds / parse.seconds, "ratio",
              Goal::AtLeast, 0.8});
  char sum_text[64];
  std::snprintf(sum_text, sizeof sum_text, "%.17g", checksum);
  report.fact("from_chars_checksum", sum_text);
  return bvh;
}

// ---------------------------------------------------------------------------------------------
// 2. Writing

void bench_write(const bvhtok::Bvh& bvh, const std::string& dir, Report& report) {
  progress("format_bvh (best of 5)");
  std::string text;
  const Timing format = best_of(5, [&] { text = bvhtok::format_bvh(bvh); }, [&] { std::string().swap(text); });
  const double mb = static_cast<double>(text.size()) / kMB;
  report.add({"format_mb_s", "format_bvh throughput (output bytes)", mb / format.seconds, "MB/s", Goal::AtLeast, 150},
             &format);

  progress("write_bvh (best of 3)");
  const std::string path = dir + "/written.bvh";
  bool ok = true;
  const Timing write = best_of(3, [&] { ok = ok && bvhtok::write_bvh(path, bvh).ok(); }, [] {});
  if (!ok) die("write_bvh failed for " + path);
  report.add({"write_bvh_mb_s", "write_bvh to a file (format + write + rename)", mb / write.seconds, "MB/s"}, &write);
  report.fact("format_bytes", std::to_string(text.size()));
}

// ---------------------------------------------------------------------------------------------
// 3. Forward kinematics

void bench_fk(const bvhtok::Bvh& bvh, Report& report) {
  const double frames = bvh.frames;
  const std::vector<int> parents = bvh.skeleton.parents();

  progress("local_poses_from_channels (best of 3)");
  bvhtok::LocalPoses local;
  const Timing local_t = best_of(3, [&] { local = bvhtok::local_poses_from_channels(bvh); },
                                [&] { local = bvhtok::LocalPoses(); });

  progress("forward_kinematics (best of 3)");
  bvhtok::WorldPoses world;
  const Timing fk = best_of(3, [&] { world = bvhtok::forward_kinematics(parents, local); },
                           [&] { world = bvhtok::WorldPoses(); });

  // The same FK loop into output that is already allocated and touched: the share of allocation.
  const Timing loop = best_of(3, [&] {
    for (int f = 0; f < local.frames; ++f) {
      const std::size_t i = local.at(f, 0);
      bvhtok::forward_kinematics_frame(parents, &local.rotations[i], &local.translations[i], &world.rotations[i],
                                       &world.positions[i]);
    }
  }, [] {});

  progress("channels -> world, forward_kinematics(bvh) (best of 3)");
  const Timing both = best_of(3, [&] { world = bvhtok::forward_kinematics(bvh); },
                             [&] { world = bvhtok::WorldPoses(); });

  const std::string nodes = std::to_string(bvh.skeleton.size());
  report.add({"local_poses_frames_s", "local_poses_from_channels (Euler -> quat)", frames / local_t.seconds,
              "frames/s"}, &local_t);
  report.add({"fk_frames_s", "forward_kinematics (" + nodes + " nodes)", frames / fk.seconds, "frames/s",
              Goal::AtLeast, 200000}, &fk);
  report.add({"fk_preallocated_frames_s", "forward_kinematics_frame loop, output reused", frames / loop.seconds,
              "frames/s"}, &loop);
  report.add({"channels_to_world_frames_s", "channels -> world (forward_kinematics(bvh))", frames / both.seconds,
              "frames/s"}, &both);
}

// ---------------------------------------------------------------------------------------------
// 4. The convert pipeline

void bench_convert(const std::string& input, const std::string& dir, Report& report) {
  progress("convert_file --fps 20 --joints twh-upper (best of 3)");
  bvhtok::ConvertOptions options;
  options.fps = 20;
  options.joints = *bvhtok::joint_subset_preset("twh-upper");
  const std::string out_bvh = dir + "/converted.bvh", out_npy = dir + "/converted.npy";
  bvhtok::Status status;
  const Timing convert = best_of(3, [&] { status = bvhtok::convert_file(input, out_bvh, out_npy, options); }, [] {});
  double seconds = convert.seconds;
  if (!status) {
    std::fprintf(stderr, "bench_bvh: convert_file failed: %s\n", status.error().to_string().c_str());
    seconds = std::numeric_limits<double>::quiet_NaN();
  } else if (bvhtok::Expected<bvhtok::Bvh> out = bvhtok::read_bvh(out_bvh); out) {
    report.fact("convert_output_frames", std::to_string(out->frames));
    report.fact("convert_output_joints", std::to_string(out->skeleton.joint_count()));
  }
  report.add({"convert_s", "convert_file (20 fps, twh-upper, bvh + npy)", seconds, "s", Goal::AtMost, 1.0}, &convert);
}

// ---------------------------------------------------------------------------------------------
// 5. Peak memory of read_bvh, in a child process so that nothing else is counted

long vm_hwm_kb() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::strtol(line.c_str() + 6, nullptr, 10);
  return -1;
}

int run_parse_only(const std::string& path) {
  const long start_kb = vm_hwm_kb();
  bvhtok::Expected<bvhtok::Bvh> bvh = bvhtok::read_bvh(path);
  if (!bvh) {
    std::fprintf(stderr, "%s\n", bvh.error().to_string().c_str());
    return 1;
  }
  std::printf("frames=%d\nchannels=%d\n", bvh->frames, bvh->skeleton.channel_count());
  std::printf("start_kb=%ld\nvmhwm_kb=%ld\n", start_kb, vm_hwm_kb());
  return 0;
}

// Runs this program again with --parse-only `path`; returns its key=value output.
std::map<std::string, std::string> run_child(const std::string& path) {
  int fds[2];
  if (pipe(fds) != 0) die("pipe failed");
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) die("fork failed");
  if (pid == 0) {
    dup2(fds[1], STDOUT_FILENO);
    close(fds[0]);
    close(fds[1]);
    execl("/proc/self/exe", "bench_bvh", "--parse-only", path.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  close(fds[1]);
  std::string out;
  char buffer[4096];
  for (ssize_t n; (n = read(fds[0], buffer, sizeof buffer)) > 0;) out.append(buffer, static_cast<std::size_t>(n));
  close(fds[0]);
  int wstatus = 0;
  waitpid(pid, &wstatus, 0);
  if (!WIFEXITED(wstatus) || WEXITSTATUS(wstatus) != 0) die("the --parse-only child failed");
  std::map<std::string, std::string> values;
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);)
    if (const std::size_t eq = line.find('='); eq != std::string::npos)
      values[line.substr(0, eq)] = line.substr(eq + 1);
  return values;
}

void bench_peak_memory(const std::string& path, std::size_t file_bytes, Report& report) {
  progress("peak memory of read_bvh (child process)");
  std::map<std::string, std::string> child = run_child(path);
  const double peak = std::atof(child["vmhwm_kb"].c_str()) * 1024.0;
  const double decoded = std::atof(child["frames"].c_str()) * std::atof(child["channels"].c_str()) * 8.0;
  const double file = static_cast<double>(file_bytes);
  report.add({"child_start_rss_mb", "child RSS before read_bvh (program + libs)",
              std::atof(child["start_kb"].c_str()) * 1024.0 / kMB, "MB"});
  report.add({"peak_rss_mb", "read_bvh peak RSS (VmHWM of the child)", peak / kMB, "MB"});
  report.add({"file_mb", "file size", file / kMB, "MB"});
  report.add({"decoded_mb", "decoded values (frames x channels x 8)", decoded / kMB, "MB"});
  report.add({"peak_ratio", "peak / (1.5 x file + decoded)", peak / (1.5 * file + decoded), "ratio", Goal::AtMost,
              1.0});
}

// ---------------------------------------------------------------------------------------------

// A fresh folder under /tmp, removed with everything in it when this goes out of scope.
class TempDir {
 public:
  TempDir() {
    char name[] = "/tmp/bvhtok-bench-XXXXXX";
    if (!mkdtemp(name)) die("cannot create a temporary folder in /tmp");
    path_ = name;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

std::string cpu_name() {
  std::ifstream cpuinfo("/proc/cpuinfo");
  for (std::string line; std::getline(cpuinfo, line);)
    if (line.rfind("model name", 0) == 0 && line.find(':') != std::string::npos) return line.substr(line.find(':') + 2);
  return "unknown";
}

void describe_clip(const Clip& clip, const Options& options, Report& report) {
  const bvhtok::Skeleton& s = clip.skeleton;
  const std::string source = options.skeleton_path.empty() ? "synthetic" : options.skeleton_path;
  std::printf("bench_bvh: %d joints, %d End Sites, %d channels, %d frames (%.1f s at %g fps), %.1f MB of text\n",
              s.joint_count(), s.size() - s.joint_count(), s.channel_count(), clip.frames, clip.frames / kFps, kFps,
              static_cast<double>(clip.text.size()) / kMB);
  const double load = load_average();
  std::printf("skeleton: %s; cpu: %s; single-threaded; load average %.2f%s\n", source.c_str(), cpu_name().c_str(),
              load, load >= 1.0 ? " (other work running: figures may be noisy)" : "");
  if (options.skeleton_path.empty() &&
      (s.joint_count() != kGeneaJointCount || s.size() - s.joint_count() != kGeneaEndSiteCount))
    die("internal: the synthesised skeleton is not 83 joints + 27 End Sites");
  report.fact("skeleton", source);
  report.fact("joints", std::to_string(s.joint_count()));
  report.fact("end_sites", std::to_string(s.size() - s.joint_count()));
  report.fact("channels", std::to_string(s.channel_count()));
  report.fact("frames", std::to_string(clip.frames));
  report.fact("text_bytes", std::to_string(clip.text.size()));
  report.fact("seed", std::to_string(kSeed));
  char load_text[32];
  std::snprintf(load_text, sizeof load_text, "%.2f", load);
  report.fact("load_average_1min", load_text);
}

void write_text_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  if (!out.flush()) die("cannot write " + path);
}

int run_benchmarks(const Options& options) {
  TempDir dir;
  Report report;
  progress("generating the clip");
  Clip clip = make_clip(options);
  describe_clip(clip, options, report);
  const std::string input = dir.path() + "/input.bvh";
  write_text_file(input, clip.text);

  bench_first_touch(report);
  {
    const bvhtok::Bvh bvh = bench_parse(clip, report);
    bench_write(bvh, dir.path(), report);
    bench_fk(bvh, report);
  }
  const std::size_t file_bytes = clip.text.size();
  std::string().swap(clip.text);  // free the text before the convert and peak-memory runs
  bench_convert(input, dir.path(), report);
  bench_peak_memory(input, file_bytes, report);
  report.print();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const Options options = parse_args(argc, argv);
  if (!options.parse_only.empty()) return run_parse_only(options.parse_only);
  try {
    return run_benchmarks(options);
  } catch (const BenchError& e) {
    std::fprintf(stderr, "bench_bvh: %s\n", e.what());
    return 1;
  }
}
