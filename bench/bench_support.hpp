// Shared pieces of the benchmarks in bench/: deterministic random numbers, the synthesised GENEA 2022
// skeleton and its MOTION rows, timing (best of N with freed memory handed back), the results table
// with its key=value block, peak RSS (VmHWM) of a re-executed child, and a self-removing /tmp folder.
#pragma once

#include <malloc.h>

#include <array>
#include <cstdint>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "bvhtok/skeleton/skeleton.hpp"

namespace bench {

// A failure that stops the benchmark; thrown so that the temporary folder is still removed.
struct BenchError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

[[noreturn]] void die(const std::string& message);

// The whole number `value` of command-line flag `flag`, which must lie in [min, max]; dies otherwise
// (so that a bad flag is an error message, not a tensor of negative size).
long count_flag(const std::string& flag, const std::string& value, long min, long max);

// For the torch benches' main(): re-executes this program once with OMP_WAIT_POLICY=PASSIVE unless the
// environment already sets a policy (libgomp reads it when it is loaded, before main), and with
// `openblas_timeout` also OPENBLAS_THREAD_TIMEOUT=4 unless set, as bvhtok's plugin loading sets both
// (plugins/src/registry.cpp). Returns only when no re-execution was needed (or it failed).
void reexec_with_passive_openmp(char** argv, bool openblas_timeout);

// run(argc, argv), with an exception reported as "NAME: error: WHAT" and exit status 2.
int run_reporting_errors(const char* name, int (*run)(int, char**), int argc, char** argv);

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
void append_g6(std::string& out, double value);
// Fixed point with 6 decimals ("-12.500000").
void append_fixed6(std::string& out, double value);

// ---------------------------------------------------------------------------------------------
// The synthesised GENEA 2022 (Talking With Hands) skeleton: its 83 joint names and parent links in
// file order, 6 channels each (Xposition Yposition Zposition Zrotation Xrotation Yrotation); every
// joint without children ends in an End Site (27). OFFSETs are made up from the body part.

constexpr int kGeneaJointCount = 83;
constexpr int kGeneaEndSiteCount = 27;

// HIERARCHY ... MOTION (with its line break) of the synthesised skeleton; draws the OFFSETs from `rng`.
std::string synthetic_hierarchy(Rng& rng);

// One channel's signal: constant text for positions; for rotations a slow and a fast sine (degrees).
struct ChannelSignal {
  std::string constant;  // non-empty: a position channel, always this text
  double mean = 0, a1 = 0, w1 = 0, p1 = 0, a2 = 0, w2 = 0, p2 = 0;
};

// A signal for every channel of `skeleton`: positions hold the OFFSET, rotations move smoothly.
std::vector<ChannelSignal> channel_signals(const bvhtok::Skeleton& skeleton, Rng& rng);

// A clip of the synthesised skeleton (OFFSETs and signals drawn from `rng`) with `frames` frames at
// `fps`, its values computed from the signals directly (no text round trip).
bvhtok::Bvh synthetic_clip(Rng& rng, int frames, double fps);

// `frames` MOTION rows at `fps` (one line each), GENEA-shaped: rotations with 6 decimals and now
// and then an exporter's round-off zero ("-3.55271e-15").
void append_rows(std::string& out, const std::vector<ChannelSignal>& signals, int frames, double fps, Rng& rng);

// ---------------------------------------------------------------------------------------------
// Timing

double now_seconds();  // steady clock
long minor_faults();   // of this process so far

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

// ---------------------------------------------------------------------------------------------
// Results: a table (figure, value, unit, [faults,] target, PASS/FAIL/info), then key=value lines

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

std::string format_number(double v);
std::string target_text(const Figure& f);

struct Report {
  std::vector<std::pair<std::string, std::string>> context;  // key=value facts about the run
  std::vector<Figure> figures;

  void fact(const std::string& key, const std::string& value) { context.emplace_back(key, value); }
  // load_average_before / load_average_after, two decimals (the machine's 1-minute load around the run).
  void load_facts(double before, double after);
  void add(Figure f, const Timing* timing = nullptr) {
    if (timing) f.faults = timing->faults;
    figures.push_back(std::move(f));
  }
  bool all_pass() const;
  // The table, then "# machine-readable results" and the key=value lines, ending in all_targets_pass.
  // The faults column (and its footnote) is shown when some figure has a fault count.
  void print() const;
};

// ---------------------------------------------------------------------------------------------
// The machine and the process

double load_average();    // 1-minute load average, -1 when unknown
std::string cpu_name();   // "model name" of /proc/cpuinfo
long vm_hwm_kb();         // peak RSS of this process (VmHWM), -1 when unknown

// Runs this program again (/proc/self/exe, argv[0] = `program`) with `args`, its stdout captured;
// returns the key=value lines it printed. A child that fails is an error "the ARGS[0] child failed".
// While it runs, its pid is in current_child_pid() (for a signal handler to stop it).
std::map<std::string, std::string> run_child(const char* program, const std::vector<std::string>& args);
int current_child_pid();  // 0 when none

void write_text_file(const std::string& path, const std::string& text);

// A fresh folder made from `pattern` (mkdtemp, ending in XXXXXX), removed with everything in it when
// this goes out of scope.
class TempDir {
 public:
  explicit TempDir(const char* pattern = "/tmp/bvhtok-bench-XXXXXX");
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  // Also remove the folder when SIGINT, SIGTERM or SIGHUP ends the program (a running child is
  // killed first); the signal then ends the program as it would have.
  void remove_on_signal() const;

 private:
  std::string path_;
};

}  // namespace bench
