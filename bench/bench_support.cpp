#include "bench_support.hpp"

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>

#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/skeleton/rotation.hpp"

namespace bench {

void die(const std::string& message) { throw BenchError(message); }

long count_flag(const std::string& flag, const std::string& value, long min, long max) {
  long n = 0;
  const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), n);
  if (ec != std::errc() || end != value.data() + value.size() || n < min || n > max)
    die(flag + " wants a whole number from " + std::to_string(min) + " to " + std::to_string(max) + ", got '" + value + "'");
  return n;
}

void reexec_with_passive_openmp(char** argv, bool openblas_timeout) {
  if (std::getenv("OMP_WAIT_POLICY")) return;
  setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
  if (openblas_timeout) setenv("OPENBLAS_THREAD_TIMEOUT", "4", 0);
  execv("/proc/self/exe", argv);
}

int run_reporting_errors(const char* name, int (*run)(int, char**), int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", name, e.what());
    return 2;
  }
}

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
// The synthesised hierarchy

namespace {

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

}  // namespace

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

// ---------------------------------------------------------------------------------------------
// The MOTION rows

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

bvhtok::Bvh synthetic_clip(Rng& rng, int frames, double fps) {
  char frame_time[64];
  std::snprintf(frame_time, sizeof frame_time, "Frames: 0\nFrame Time: %.7f\n", 1.0 / fps);
  bvhtok::Expected<bvhtok::Bvh> header = bvhtok::parse_bvh(synthetic_hierarchy(rng) + frame_time, "hierarchy");
  if (!header) die(header.error().to_string());
  bvhtok::Bvh bvh = std::move(header).value();
  const std::vector<ChannelSignal> signals = channel_signals(bvh.skeleton, rng);
  const int channels = bvh.skeleton.channel_count();
  bvh.frames = frames;
  bvh.values.resize(static_cast<std::size_t>(frames) * channels);
  for (int f = 0; f < frames; ++f) {
    const double t = f / fps;
    double* row = bvh.frame(f);
    for (int c = 0; c < channels; ++c) {
      const ChannelSignal& s = signals[static_cast<std::size_t>(c)];
      row[c] = !s.constant.empty() ? std::atof(s.constant.c_str())
                                   : s.mean + s.a1 * std::sin(s.w1 * t + s.p1) + s.a2 * std::sin(s.w2 * t + s.p2);
    }
  }
  return bvh;
}

void append_rows(std::string& out, const std::vector<ChannelSignal>& signals, int frames, double fps, Rng& rng) {
  for (int f = 0; f < frames; ++f) {
    const double t = f / fps;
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

void Report::load_facts(double before, double after) {
  char text[64];
  std::snprintf(text, sizeof text, "%.2f", before);
  fact("load_average_before", text);
  std::snprintf(text, sizeof text, "%.2f", after);
  fact("load_average_after", text);
}

bool Report::all_pass() const {
  return std::all_of(figures.begin(), figures.end(), [](const Figure& f) { return f.passes(); });
}

void Report::print() const {
  const bool faults = std::any_of(figures.begin(), figures.end(), [](const Figure& f) { return f.faults >= 0; });
  if (faults) {
    std::printf("\n%-48s %12s  %-9s %8s  %-10s %s\n", "figure", "value", "unit", "faults", "target", "result");
    std::printf("%s\n", std::string(100, '-').c_str());
  } else {
    std::printf("\n%-48s %12s  %-9s  %-10s %s\n", "figure", "value", "unit", "target", "result");
    std::printf("%s\n", std::string(91, '-').c_str());
  }
  for (const Figure& f : figures) {
    if (faults)
      std::printf("%-48s %12s  %-9s %8s  %-10s %s\n", f.label.c_str(), format_number(f.value).c_str(), f.unit.c_str(),
                  f.faults < 0 ? "" : std::to_string(f.faults).c_str(), target_text(f).c_str(), f.status());
    else
      std::printf("%-48s %12s  %-9s  %-10s %s\n", f.label.c_str(), format_number(f.value).c_str(), f.unit.c_str(),
                  target_text(f).c_str(), f.status());
  }
  if (faults) std::printf("(faults: minor page faults of the timed run, i.e. first touches of fresh 4 KiB pages)\n");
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

// ---------------------------------------------------------------------------------------------
// The machine and the process

double load_average() {
  double load = -1;
  if (FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &load) != 1) load = -1;
    std::fclose(f);
  }
  return load;
}

std::string cpu_name() {
  std::ifstream cpuinfo("/proc/cpuinfo");
  for (std::string line; std::getline(cpuinfo, line);)
    if (line.rfind("model name", 0) == 0 && line.find(':') != std::string::npos) return line.substr(line.find(':') + 2);
  return "unknown";
}

long vm_hwm_kb() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::strtol(line.c_str() + 6, nullptr, 10);
  return -1;
}

namespace {
volatile sig_atomic_t g_child_pid = 0;
}

int current_child_pid() { return g_child_pid; }

std::map<std::string, std::string> run_child(const char* program, const std::vector<std::string>& args) {
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(program));
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  int fds[2];
  if (pipe(fds) != 0) die("pipe failed");
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) die("fork failed");
  if (pid == 0) {
    dup2(fds[1], STDOUT_FILENO);
    close(fds[0]);
    close(fds[1]);
    execv("/proc/self/exe", argv.data());
    _exit(127);
  }
  g_child_pid = pid;
  close(fds[1]);
  std::string out;
  char buffer[4096];
  for (ssize_t n; (n = read(fds[0], buffer, sizeof buffer)) > 0;) out.append(buffer, static_cast<std::size_t>(n));
  close(fds[0]);
  int wstatus = 0;
  waitpid(pid, &wstatus, 0);
  g_child_pid = 0;
  if (!WIFEXITED(wstatus) || WEXITSTATUS(wstatus) != 0)
    die("the " + (args.empty() ? std::string(program) : args[0]) + " child failed");
  std::map<std::string, std::string> values;
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);)
    if (const std::size_t eq = line.find('='); eq != std::string::npos)
      values[line.substr(0, eq)] = line.substr(eq + 1);
  return values;
}

void write_text_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  if (!out.flush()) die("cannot write " + path);
}

// ---------------------------------------------------------------------------------------------
// The temporary folder

namespace {

char g_signal_dir[4096];  // the folder the signal handler removes; empty: none

// Only async-signal-safe calls: stop the child, run `rm -rf` on the folder, then die of the signal.
void remove_dir_and_reraise(int sig) {
  if (const pid_t child = g_child_pid; child > 0) {
    kill(child, SIGKILL);
    waitpid(child, nullptr, 0);
  }
  if (g_signal_dir[0] != '\0') {
    const pid_t rm = fork();
    if (rm == 0) {
      execl("/bin/rm", "rm", "-rf", "--", g_signal_dir, static_cast<char*>(nullptr));
      _exit(127);
    }
    if (rm > 0) waitpid(rm, nullptr, 0);
  }
  signal(sig, SIG_DFL);
  raise(sig);
}

}  // namespace

TempDir::TempDir(const char* pattern) {
  std::string name = pattern;
  if (!mkdtemp(name.data()))
    die("cannot create a temporary folder in " + std::filesystem::path(name).parent_path().string());
  path_ = name;
}

TempDir::~TempDir() {
  if (path_ == g_signal_dir) g_signal_dir[0] = '\0';
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

void TempDir::remove_on_signal() const {
  if (path_.size() >= sizeof g_signal_dir) return;
  std::memcpy(g_signal_dir, path_.c_str(), path_.size() + 1);
  struct sigaction action {};
  action.sa_handler = remove_dir_and_reraise;
  sigemptyset(&action.sa_mask);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaction(sig, &action, nullptr);
}

}  // namespace bench
