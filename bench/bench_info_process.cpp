// bench_info_process: `bvhtok info FILE` as a whole process on a GENEA-sized file (8.7 MB by default:
// the synthesised 83-joint GENEA skeleton at 30 fps), against PyMO's BVHParser().parse(FILE) as a
// process, and optionally against another bvhtok binary (an A/B of two builds in one run).
//
// Every command runs as a child (fork + exec, stdout to /dev/null) and is timed by wall clock; its
// minor page faults and CPU time (user + sys, less sensitive to other work on the machine than the
// wall clock) come from wait4's rusage. Start-up is taken off: `bvhtok --version` for bvhtok,
// and python with the same imports (sys.path, numpy, pandas, pymo.parsers) for PyMO. The commands run
// interleaved, round after round, and each figure is the best round (so that a busy moment of the
// machine hits every command alike); the 1-minute load average is printed before and after.
//
//   cmake --build build --target bench_info_process bvhtok
//   ./build/bench/bench_info_process --pymo /tmp/pymo [--reference /tmp/bvhtok-main] [--runs 9] [--mb 8.7]
// (PyMO: git clone https://github.com/omimo/PyMO /tmp/pymo; it needs python3-numpy and python3-pandas.)
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bench_support.hpp"

namespace {

using namespace bench;

constexpr std::uint64_t kSeed = 20220830;

struct Options {
  double mb = 8.7;
  int runs = 9;
  std::string pymo;       // folder of a PyMO checkout (holds pymo/parsers.py); empty: no PyMO figures
  std::string reference;  // another bvhtok binary to compare with; empty: none
  std::string python = "/usr/bin/python3";
  std::string write_only;  // write the file here and exit (to time other tools on it by hand)
};

[[noreturn]] void usage(int code) {
  std::fprintf(code ? stderr : stdout,
               "usage: bench_info_process [--mb MB] [--runs N] [--pymo DIR] [--reference BVHTOK] [--python PY]\n"
               "       bench_info_process [--mb MB] --write FILE.bvh   (only write the generated file)\n");
  std::exit(code);
}

Options parse_args(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(2);
      return argv[++i];
    };
    if (arg == "--mb") o.mb = std::atof(value().c_str());
    else if (arg == "--runs") o.runs = std::atoi(value().c_str());
    else if (arg == "--pymo") o.pymo = value();
    else if (arg == "--reference") o.reference = value();
    else if (arg == "--python") o.python = value();
    else if (arg == "--write") o.write_only = value();
    else if (arg == "--help" || arg == "-h") usage(0);
    else usage(2);
  }
  if (o.mb <= 0 || o.runs < 1) usage(2);
  return o;
}

// A GENEA-shaped BVH file of about `mb` MB (whole rows).
std::string make_text(double mb, int& frames) {
  Rng probe_rng(kSeed);
  std::string header = synthetic_hierarchy(probe_rng);
  const bvhtok::Expected<bvhtok::Bvh> parsed = bvhtok::parse_bvh(header + "Frames: 0\nFrame Time: 0.0333333\n", "h");
  if (!parsed) die(parsed.error().to_string());
  std::string sample;
  append_rows(sample, channel_signals(parsed->skeleton, probe_rng), 200, 30.0, probe_rng);
  const double per_row = static_cast<double>(sample.size()) / 200;
  frames = std::max(1, static_cast<int>((mb * 1e6 - static_cast<double>(header.size())) / per_row));
  Rng rng(kSeed);
  std::string text = synthetic_hierarchy(rng);
  text += "Frames: " + std::to_string(frames) + "\nFrame Time: 0.0333333\n";
  append_rows(text, channel_signals(parsed->skeleton, rng), frames, 30.0, rng);
  return text;
}

struct Sample {
  double seconds = 1e300;  // wall clock
  double cpu = 1e300;      // user + system time of the child (less sensitive to other work on the machine)
  long faults = 0;
  int status = 0;
};

// Runs `argv` with stdout (and stdin) on /dev/null; wall time, minor faults of the child, exit status.
Sample run_once(const std::vector<std::string>& argv) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const double start = now_seconds();
  const pid_t pid = ::fork();
  if (pid < 0) die("fork failed");
  if (pid == 0) {
    const int null = ::open("/dev/null", O_RDWR);
    ::dup2(null, 0);
    ::dup2(null, 1);
    ::execv(args[0], args.data());
    std::perror(args[0]);
    ::_exit(127);
  }
  int status = 0;
  struct rusage usage {};
  if (::wait4(pid, &status, 0, &usage) != pid) die("wait4 failed");
  Sample s;
  s.seconds = now_seconds() - start;
  s.faults = usage.ru_minflt;
  s.cpu = static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
          static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec) * 1e-6;
  s.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return s;
}

struct Command {
  std::string key;
  std::vector<std::string> argv;
  Sample best;
  double best_cpu = 1e300;  // the least CPU time of any round (not necessarily the best wall round)
};

}  // namespace

int main(int argc, char** argv) {
  const Options options = parse_args(argc, argv);
  try {
    int frames = 0;
    const std::string text = make_text(options.mb, frames);
    if (!options.write_only.empty()) {
      write_text_file(options.write_only, text);
      return 0;
    }
    TempDir dir;
    dir.remove_on_signal();
    const std::string file = dir.path() + "/genea_sized.bvh";
    write_text_file(file, text);
    Report report;
    const double load_before = load_average();
    std::printf("bench_info_process: %s, %zu bytes, %d frames (83 joints, 498 channels, 30 fps); cpu: %s\n",
                file.c_str(), text.size(), frames, cpu_name().c_str());
    std::printf("load average (1 min) before: %.2f\n", load_before);

    std::vector<Command> commands;
    commands.push_back({"bvhtok_version", {BVHTOK_CLI, "--version"}, {}});
    commands.push_back({"bvhtok_info", {BVHTOK_CLI, "info", file}, {}});
    if (!options.reference.empty()) {
      commands.push_back({"reference_version", {options.reference, "--version"}, {}});
      commands.push_back({"reference_info", {options.reference, "info", file}, {}});
    }
    bool pymo = false;
    if (!options.pymo.empty()) {
      struct stat st {};
      if (::stat((options.pymo + "/pymo/parsers.py").c_str(), &st) != 0) die(options.pymo + ": no pymo/parsers.py");
      const std::string imports = "import sys; sys.path.insert(0, '" + options.pymo +
                                  "'); import numpy, pandas; from pymo.parsers import BVHParser";
      commands.push_back({"python_imports", {options.python, "-c", imports}, {}});
      commands.push_back({"pymo_parse", {options.python, "-c", imports + "; BVHParser().parse('" + file + "')"}, {}});
      pymo = true;
    }
    for (Command& c : commands) run_once(c.argv);  // warm the page cache and the binaries
    for (int r = 0; r < options.runs; ++r) {
      std::fprintf(stderr, "bench_info_process: round %d of %d\n", r + 1, options.runs);
      for (Command& c : commands) {
        const Sample s = run_once(c.argv);
        if (s.status != 0) die(c.key + " failed with status " + std::to_string(s.status));
        if (s.seconds < c.best.seconds) c.best = s;
        c.best_cpu = std::min(c.best_cpu, s.cpu);
      }
    }
    const double load_after = load_average();
    auto find = [&](const std::string& key) -> const Sample& {
      for (const Command& c : commands)
        if (c.key == key) return c.best;
      die("internal: no command " + key);
    };
    auto add_time = [&](const std::string& key, const std::string& label) {
      const Sample& s = find(key);
      Timing t{s.seconds, s.faults};
      report.add({key + "_s", label, s.seconds, "s"}, &t);
    };
    add_time("bvhtok_version", "bvhtok --version (start-up)");
    add_time("bvhtok_info", "bvhtok info FILE");
    const Sample& version = find("bvhtok_version");
    const Sample& info = find("bvhtok_info");
    const double info_beyond = info.seconds - version.seconds;
    Timing info_t{info_beyond, info.faults - version.faults};
    report.add({"info_beyond_startup_s", "bvhtok info beyond start-up", info_beyond, "s"}, &info_t);
    if (!options.reference.empty()) {
      add_time("reference_version", "reference --version (start-up)");
      add_time("reference_info", "reference info FILE");
      const Sample& rv = find("reference_version");
      const Sample& ri = find("reference_info");
      Timing ref_t{ri.seconds - rv.seconds, ri.faults - rv.faults};
      report.add({"reference_info_beyond_startup_s", "reference info beyond start-up", ref_t.seconds, "s"}, &ref_t);
      report.add({"speedup_vs_reference", "reference / bvhtok, info beyond start-up", ref_t.seconds / info_beyond, "ratio"});
      report.fact("reference", options.reference);
    }
    if (pymo) {
      add_time("python_imports", "python + numpy, pandas, pymo imports (start-up)");
      add_time("pymo_parse", "PyMO BVHParser().parse(FILE)");
      const Sample& pi = find("python_imports");
      const Sample& pp = find("pymo_parse");
      Timing pymo_t{pp.seconds - pi.seconds, pp.faults - pi.faults};
      report.add({"pymo_beyond_startup_s", "PyMO parse beyond start-up", pymo_t.seconds, "s"}, &pymo_t);
      report.add({"info_vs_pymo", "PyMO / bvhtok info, beyond start-up", pymo_t.seconds / info_beyond, "ratio",
                  Goal::AtLeast, 55});
      report.fact("pymo", options.pymo);
    }
    auto cpu_of = [&](const std::string& key) {
      for (const Command& c : commands)
        if (c.key == key) return c.best_cpu;
      die("internal: no command " + key);
    };
    const double info_cpu = cpu_of("bvhtok_info") - cpu_of("bvhtok_version");
    report.add({"info_cpu_beyond_startup_s", "bvhtok info beyond start-up, CPU (user + sys)", info_cpu, "s"});
    if (!options.reference.empty()) {
      const double ref_cpu = cpu_of("reference_info") - cpu_of("reference_version");
      report.add({"reference_info_cpu_beyond_startup_s", "reference info beyond start-up, CPU", ref_cpu, "s"});
      report.add({"cpu_speedup_vs_reference", "reference / bvhtok, CPU beyond start-up", ref_cpu / info_cpu, "ratio"});
    }
    if (pymo) {
      const double pymo_cpu = cpu_of("pymo_parse") - cpu_of("python_imports");
      report.add({"pymo_cpu_beyond_startup_s", "PyMO parse beyond start-up, CPU", pymo_cpu, "s"});
      report.add({"info_vs_pymo_cpu", "PyMO / bvhtok info, CPU beyond start-up", pymo_cpu / info_cpu, "ratio"});
    }
    char load_text[64];
    std::snprintf(load_text, sizeof load_text, "%.2f %.2f", load_before, load_after);
    report.fact("load_average_1min_before_after", load_text);
    report.fact("file_bytes", std::to_string(text.size()));
    report.fact("frames", std::to_string(frames));
    report.fact("runs", std::to_string(options.runs));
    std::printf("load average (1 min) after: %.2f\n", load_after);
    report.print();
    return 0;
  } catch (const BenchError& e) {
    std::fprintf(stderr, "bench_info_process: %s\n", e.what());
    return 1;
  }
}
