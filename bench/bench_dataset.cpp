// bench_dataset: speed and memory of build_dataset (the library call behind `bvhtok dataset build`) on
// GENEA-shaped takes.
//
// The takes are written to a temporary folder (/tmp/bvhtok-bench-dataset-XXXXXX, removed at the end,
// also on failure and on SIGINT/SIGTERM/SIGHUP) in the GENEA layout DIR/trn/{bvh,tsv,wav}/NAME.*:
//   - BVH: the synthesised GENEA 2022 skeleton of bench_bvh (83 joints x 6 channels, 27 End Sites, the
//     real joint names, so the twh-upper preset applies), 30 fps ("Frame Time: 0.0333333"), smooth
//     random rotations (a different motion for every take, from a fixed seed);
//   - TSV: a word of ~0.3 s every ~0.45 s, but 10 s of silence every 40 s (30 s of speech, 10 s of
//     none), so that some windows have fewer than 2 words and are dropped; now and then a line of
//     two words or a non-word marker;
//   - WAV: as long as the motion, 44.1 kHz mono 16-bit (bvhtok::write_wav): three tones under a
//     syllable-rate envelope, silent where the transcript is, over a hum and noise.
// Generation is not measured. Every build runs in a fresh child process (this program re-executed
// through /proc/self/exe with the internal --build-only flag), as a one-shot `bvhtok dataset build`
// would, and reports its wall time, peak RSS (VmHWM), CPU time (user, sys) and minor page faults.
// Measured:
//   0. calibration: the cost of first touching a fresh 4 KiB page, with one thread and with two at
//      once in one process (in some VMs ~10 us, and then page faults dominate every build);
//   1. throughput: build_dataset over T takes of M minutes (default 6 x 10 min = 1 h of motion), with
//      the options of the seed paper (twh-upper, 20 fps, window 64, step 10, min_words 2), threads = 2
//      and threads = 1: wall time, hours of motion per minute (target >= 9, i.e. the 18 h GENEA 2022
//      training set in under 2 minutes), windows kept and dropped, bytes written, the speed-up;
//   2. where the time of one take goes: the stages of build_dataset's per-take work rebuilt from the
//      public API (read, resample, subset, 6D features, transcript, audio, windows, writing), one
//      thread, for the first take;
//   3. memory flatness: the peak RSS of build_dataset (threads = 2) over 10 and over 100 takes of one
//      minute (the 10-take folder links to the first 10 of the 100): peak(100) / peak(10) <= 1.25.
// The input files were just written, so they are read from the page cache; outputs go to the same
// disk (the dataset of a run is removed before the next, after a sync). Wall times depend on what
// else runs on the machine (the load average is printed); CPU times and fault counts less so.
//
//   cmake --build build --target bench_dataset && ./build/bench/bench_dataset
//   ./build/bench/bench_dataset --takes 2 --minutes 2 --skip-memory   # a quick run
#include <malloc.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "bvhtok/audio/audio.hpp"
#include "bvhtok/motion/dataset.hpp"
#include "bvhtok/motion/npy.hpp"
#include "bvhtok/motion/resample.hpp"
#include "bvhtok/motion/root.hpp"
#include "bvhtok/motion/transcript.hpp"
#include "bvhtok/motion/window.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/skeleton/bvh_writer.hpp"
#include "bvhtok/skeleton/joint_subset.hpp"
#include "bvhtok/skeleton/rotation.hpp"
#include "bench_support.hpp"

namespace {

using namespace bench;
namespace fs = std::filesystem;

constexpr std::uint64_t kSeed = 20220830;
constexpr const char* kFrameTime = "0.0333333";
constexpr double kFps = 30.0;
constexpr int kWavRate = 44100;
constexpr double kMB = 1e6;

constexpr unsigned kThreads = 2;                 // the throughput run; also the memory runs
constexpr double kTargetHoursPerMinute = 9.0;    // 18 h (GENEA 2022 trn) in 2 min
constexpr int kMemoryTakesFew = 10, kMemoryTakesMany = 100;
constexpr double kMemoryMinutes = 1.0;
constexpr double kTargetMemoryRatio = 1.25;

// Transcript timing (seconds).
constexpr double kWordLength = 0.3, kWordSpacing = 0.45;
constexpr double kSpeechPeriod = 40.0, kSpeechLength = 30.0;  // 10 s of silence every 40 s

// ---------------------------------------------------------------------------------------------
// Command line

struct Options {
  int takes = 6;
  double minutes = 10;
  bool skip_memory = false;
  bool skip_stages = false;
  // child mode: build_dataset `build_input` into `build_output` with `build_threads`, print key=value
  std::string build_input, build_output;
  unsigned build_threads = kThreads;
};

[[noreturn]] void usage(int code) {
  std::fprintf(code ? stderr : stdout,
               "usage: bench_dataset [--takes N] [--minutes M] [--skip-memory] [--skip-stages]\n"
               "  --takes N        takes of the throughput runs (default 6)\n"
               "  --minutes M      minutes of each of those takes (default 10: 6 x 10 min = 1 h of motion)\n"
               "  --skip-memory    leave out the peak-memory runs (10 and 100 takes of 1 min)\n"
               "  --skip-stages    leave out the per-stage timing of one take\n"
               "  --build-only IN OUT THREADS  (internal) build_dataset IN into OUT and print the wall time\n"
               "                   and VmHWM; used for every build, each in a fresh process\n");
  std::exit(code);
}

template <class T>
bool parse_number(const std::string& text, T& out) {
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), out);
  return ec == std::errc() && end == text.data() + text.size();
}

Options parse_args(int argc, char** argv) {
  Options options;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(2);
      return argv[++i];
    };
    if (arg == "--takes") {
      if (!parse_number(value(), options.takes) || options.takes < 1) usage(2);
    } else if (arg == "--minutes") {
      const std::string text = value();
      char* end = nullptr;
      options.minutes = std::strtod(text.c_str(), &end);
      // at least 0.1 min: 180 frames at 30 fps, 120 at 20 fps, room for one 64-frame window
      if (end != text.c_str() + text.size() || !(options.minutes >= 0.1) || options.minutes > 600) usage(2);
    } else if (arg == "--skip-memory") {
      options.skip_memory = true;
    } else if (arg == "--skip-stages") {
      options.skip_stages = true;
    } else if (arg == "--build-only") {
      options.build_input = value();
      options.build_output = value();
      if (!parse_number(value(), options.build_threads)) usage(2);
    } else if (arg == "--help" || arg == "-h") {
      usage(0);
    } else {
      std::fprintf(stderr, "bench_dataset: unknown argument '%s'\n", argv[i]);
      usage(2);
    }
  }
  return options;
}

void progress(const std::string& what) { std::fprintf(stderr, "bench_dataset: %s...\n", what.c_str()); }

std::string fixed(double value, int decimals) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", decimals, value);
  return text;
}

// The options of the benchmark (the seed paper's): twh-upper, 20 fps, 64-frame windows, step 10,
// at least 2 words, root kept, no mirror.
bvhtok::DatasetOptions dataset_options(unsigned threads) {
  bvhtok::DatasetOptions options;
  options.windows.fps = 20;
  options.windows.frames = 64;
  options.windows.step = 10;
  options.windows.min_words = 2;
  std::optional<bvhtok::JointSubset> joints = bvhtok::joint_subset_preset("twh-upper");
  if (!joints) die("internal: no twh-upper preset");
  options.joints = *joints;
  options.threads = threads;
  return options;
}

// ---------------------------------------------------------------------------------------------
// The takes

// The shared hierarchy of every take, with its parsed skeleton.
struct Hierarchy {
  std::string text;  // HIERARCHY ... MOTION\n
  bvhtok::Skeleton skeleton;
};

Hierarchy make_hierarchy() {
  Rng rng(kSeed);
  Hierarchy h;
  h.text = synthetic_hierarchy(rng);
  bvhtok::Expected<bvhtok::Bvh> header =
      bvhtok::parse_bvh(h.text + "Frames: 0\nFrame Time: " + kFrameTime + "\n", "hierarchy");
  if (!header) die(header.error().to_string());
  h.skeleton = header->skeleton;
  if (h.skeleton.joint_count() != kGeneaJointCount || h.skeleton.size() - h.skeleton.joint_count() != kGeneaEndSiteCount)
    die("internal: the synthesised skeleton is not 83 joints + 27 End Sites");
  return h;
}

// clang-format off
constexpr const char* kVocabulary[] = {
  "yeah", "so", "like", "i", "you", "the", "and", "it", "was", "that", "we", "they", "just", "really", "know",
  "think", "mean", "go", "went", "there", "here", "what", "when", "because", "but", "if", "then", "have", "had",
  "do", "did", "get", "got", "people", "thing", "things", "time", "day", "year", "back", "work", "school",
  "friend", "house", "car", "city", "music", "game", "movie", "book", "food", "dog", "cat", "summer", "winter",
  "travel", "trip", "beach", "mountain", "little", "big", "good", "great", "bad", "weird", "funny", "crazy",
  "actually", "basically", "probably", "maybe", "always", "never", "sometimes", "right", "okay", "well", "um",
  "uh", "oh", "wow", "very", "pretty", "kind", "of", "sort", "lot", "about", "with", "from", "into", "over",
  "something", "anything", "everything", "nothing", "someone", "everyone", "talk", "said", "say", "tell", "told",
  "remember", "forget", "love", "hate", "want", "need", "try", "tried", "play", "played", "watch", "watched",
  "it's", "don't", "i'm", "that's", "can't", "didn't", "you're", "they're",
};
// clang-format on
constexpr std::size_t kVocabularySize = sizeof kVocabulary / sizeof kVocabulary[0];

void append_time(std::string& out, double seconds) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f", seconds);
  out += text;
}

// GENEA TSV lines (start<TAB>end<TAB>text): a word of ~0.3 s every ~0.45 s in the first 30 s of
// every 40 s; one line in 20 holds two words, one in 50 is a marker ("...") that is not a word.
std::string make_transcript(double duration, Rng& rng) {
  std::string out;
  double t = rng.uniform(0.1, 0.3);
  for (int line = 0; t + kWordLength < duration; ++line) {
    const double period_start = std::floor(t / kSpeechPeriod) * kSpeechPeriod;
    if (t - period_start >= kSpeechLength) {  // silence: go to the next period
      t = period_start + kSpeechPeriod + rng.uniform(0.05, 0.3);
      continue;
    }
    const double start = std::round(t * 100) / 100;
    const double end = std::round((t + rng.uniform(kWordLength - 0.05, kWordLength + 0.05)) * 100) / 100;
    append_time(out, start);
    out += '\t';
    append_time(out, end);
    out += '\t';
    const std::uint64_t kind = rng.next() % 100;
    if (kind < 2) {
      out += "...";
    } else {
      out += kVocabulary[rng.next() % kVocabularySize];
      if (kind < 7) {
        out += ' ';
        out += kVocabulary[rng.next() % kVocabularySize];
        out += ',';
      }
    }
    out += '\n';
    t += rng.uniform(kWordSpacing - 0.05, kWordSpacing + 0.05);
  }
  return out;
}

// A unit phasor turned by a fixed angle each sample: sine waves without a sin() per sample.
struct Oscillator {
  double c = 1, s = 0, dc = 1, ds = 0;
  Oscillator(double hz, double phase) : c(std::cos(phase)), s(std::sin(phase)) {
    const double w = 2 * bvhtok::kPi * hz / kWavRate;
    dc = std::cos(w);
    ds = std::sin(w);
  }
  double next() {
    const double value = s;
    const double nc = c * dc - s * ds;
    s = c * ds + s * dc;
    c = nc;
    return value;
  }
  void normalise() {
    const double m = 1 / std::sqrt(c * c + s * s);
    c *= m;
    s *= m;
  }
};

// `duration` seconds at 44.1 kHz: three tones under a ~4 Hz syllable envelope while speaking (the
// transcript's 30 of every 40 s), a 50 Hz hum and white noise throughout.
std::vector<float> make_audio(double duration, Rng& rng) {
  const std::size_t n = static_cast<std::size_t>(std::llround(duration * kWavRate));
  const double two_pi = 2 * bvhtok::kPi;
  Oscillator tones[] = {{rng.uniform(100, 220), rng.uniform(0, two_pi)},
                        {rng.uniform(400, 900), rng.uniform(0, two_pi)},
                        {rng.uniform(1800, 3200), rng.uniform(0, two_pi)}};
  const double amplitudes[] = {0.30, 0.12, 0.05};
  Oscillator envelope(rng.uniform(3.5, 4.5) / 2, rng.uniform(0, two_pi));  // |sin| at twice this rate
  Oscillator hum(50, rng.uniform(0, two_pi));
  const std::size_t period = static_cast<std::size_t>(kSpeechPeriod * kWavRate);
  const std::size_t speech = static_cast<std::size_t>(kSpeechLength * kWavRate);
  std::vector<float> samples(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (i % 4096 == 0) {
      for (Oscillator& o : tones) o.normalise();
      envelope.normalise();
      hum.normalise();
    }
    double voice = 0;
    for (int k = 0; k < 3; ++k) voice += amplitudes[k] * tones[k].next();
    const double env = std::abs(envelope.next());
    const double v = (i % period < speech ? env * voice : 0.0) + 0.01 * hum.next() + 0.02 * (rng.uniform() - 0.5);
    samples[i] = static_cast<float>(v);
  }
  return samples;
}

struct LayoutBytes {
  std::uintmax_t bvh = 0, tsv = 0, wav = 0;
  void add(const LayoutBytes& o) {
    bvh += o.bvh;
    tsv += o.tsv;
    wav += o.wav;
  }
};

std::string take_name(int index) {
  char name[32];
  std::snprintf(name, sizeof name, "trn_2022_v1_%03d", index);
  return name;
}

// Writes take `index` (BVH, TSV, WAV) into the split folder `split` (which holds bvh/, tsv/, wav/).
LayoutBytes write_take(const Hierarchy& hierarchy, const std::string& split, int index, int frames,
                       std::uint64_t seed) {
  const std::string name = take_name(index);
  const double duration = frames / kFps;
  Rng rng(seed);
  LayoutBytes bytes;
  {
    std::string text = hierarchy.text;
    text += "Frames: " + std::to_string(frames) + "\nFrame Time: " + kFrameTime + "\n";
    text.reserve(text.size() + static_cast<std::size_t>(frames) * hierarchy.skeleton.channel_count() * 11);
    append_rows(text, channel_signals(hierarchy.skeleton, rng), frames, kFps, rng);
    write_text_file(split + "/bvh/" + name + ".bvh", text);
    bytes.bvh = text.size();
  }
  {
    const std::string text = make_transcript(duration, rng);
    write_text_file(split + "/tsv/" + name + ".tsv", text);
    bytes.tsv = text.size();
  }
  {
    bvhtok::Audio audio;
    audio.sample_rate = kWavRate;
    audio.samples = make_audio(duration, rng);
    const std::string path = split + "/wav/" + name + ".wav";
    if (bvhtok::Status s = bvhtok::write_wav(path, audio); !s) die(s.error().to_string());
    bytes.wav = 44 + 2 * audio.samples.size();
  }
  return bytes;
}

void make_split_folders(const std::string& root) {
  for (const char* sub : {"bvh", "tsv", "wav"}) {
    std::error_code ec;
    fs::create_directories(root + "/trn/" + sub, ec);
    if (ec) die("cannot create " + root + "/trn/" + sub + ": " + ec.message());
  }
}

// A GENEA layout `root`/trn/{bvh,tsv,wav} with `takes` takes of `frames` frames, written on all cores.
LayoutBytes make_layout(const Hierarchy& hierarchy, const std::string& root, int takes, int frames,
                        std::uint64_t seed) {
  make_split_folders(root);
  const std::string split = root + "/trn";
  std::atomic<int> next{0};
  std::mutex mutex;
  LayoutBytes total;
  std::exception_ptr failure;
  auto worker = [&] {
    for (int i; (i = next++) < takes;) {
      try {
        const LayoutBytes bytes = write_take(hierarchy, split, i, frames, seed + static_cast<std::uint64_t>(i));
        std::lock_guard<std::mutex> lock(mutex);
        total.add(bytes);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!failure) failure = std::current_exception();
        next = takes;
      }
    }
  };
  const unsigned threads = std::max(1u, std::min<unsigned>(std::thread::hardware_concurrency(), takes));
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < threads; ++t) pool.emplace_back(worker);
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  return total;
}

// A layout `root` whose files are symbolic links to the first `takes` takes of the layout `source`.
void link_layout(const std::string& source, const std::string& root, int takes) {
  make_split_folders(root);
  const std::pair<const char*, const char*> kinds[] = {{"bvh", ".bvh"}, {"tsv", ".tsv"}, {"wav", ".wav"}};
  for (int i = 0; i < takes; ++i)
    for (const auto& [sub, ext] : kinds) {
      const std::string file = std::string("/trn/") + sub + "/" + take_name(i) + ext;
      std::error_code ec;
      fs::create_symlink(source + file, root + file, ec);
      if (ec) die("cannot link " + root + file + ": " + ec.message());
    }
}

// ---------------------------------------------------------------------------------------------
// A build in a child process

// Child mode: find_takes + build_dataset, then the figures as key=value lines on stdout.
int run_build_only(const Options& options) {
  const long start_kb = vm_hwm_kb();
  const double t0 = now_seconds();
  bvhtok::Expected<std::vector<bvhtok::TakeFiles>> takes = bvhtok::find_takes(options.build_input);
  if (!takes) {
    std::fprintf(stderr, "%s\n", takes.error().to_string().c_str());
    return 1;
  }
  const double t1 = now_seconds();
  bvhtok::Expected<bvhtok::DatasetReport> report =
      bvhtok::build_dataset(*takes, options.build_output, dataset_options(options.build_threads));
  const double t2 = now_seconds();
  if (!report) {
    std::fprintf(stderr, "%s\n", report.error().to_string().c_str());
    return 1;
  }
  int ok = 0, warnings = 0;
  double motion = 0, audio = 0;
  for (const bvhtok::TakeReport& take : report->takes) {
    ok += take.ok ? 1 : 0;
    warnings += static_cast<int>(take.warnings.size());
    motion += take.motion_seconds;
    audio += take.audio_seconds;
    if (!take.ok) std::fprintf(stderr, "bench_dataset: take %s skipped: %s\n", take.name.c_str(), take.error.c_str());
    for (const std::string& w : take.warnings) std::fprintf(stderr, "bench_dataset: %s\n", w.c_str());
  }
  std::printf("find_seconds=%.9g\nbuild_seconds=%.9g\n", t1 - t0, t2 - t1);
  std::printf("takes=%zu\ntakes_ok=%d\nwarnings=%d\n", report->takes.size(), ok, warnings);
  std::printf("motion_seconds=%.9g\naudio_seconds=%.9g\n", motion, audio);
  std::printf("windows_kept=%zu\nwindows_dropped=%zu\nfeature_size=%d\n", report->windows_kept,
              report->windows_dropped, report->feature_size);
  std::printf("start_kb=%ld\nvmhwm_kb=%ld\n", start_kb, vm_hwm_kb());
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  auto seconds = [](const timeval& t) { return static_cast<double>(t.tv_sec) + t.tv_usec * 1e-6; };
  std::printf("user_seconds=%.6f\nsys_seconds=%.6f\nminor_faults=%ld\n", seconds(usage.ru_utime),
              seconds(usage.ru_stime), usage.ru_minflt);
  return 0;
}

struct BuildResult {
  double find_seconds = 0, seconds = 0;
  int takes = 0;
  double motion_seconds = 0;
  double windows_kept = 0, windows_dropped = 0;
  int feature_size = 0;
  double start_bytes = 0, peak_bytes = 0;  // RSS of the child before the build, and its peak
  double user_seconds = 0, sys_seconds = 0, minor_faults = 0;  // of the whole child
  std::uintmax_t bytes_written = 0;
  std::map<std::string, std::uintmax_t> file_bytes;  // top-level files of the dataset
  double hours() const { return motion_seconds / 3600.0; }
  double hours_per_minute() const { return hours() / (seconds / 60.0); }
};

double child_number(const std::map<std::string, std::string>& values, const std::string& key) {
  const auto it = values.find(key);
  if (it == values.end()) die("the build child printed no " + key);
  return std::atof(it->second.c_str());
}

// Runs build_dataset on `input` into `output` in a fresh process; measures the dataset, removes it.
BuildResult run_build(const std::string& input, const std::string& output, unsigned threads) {
  ::sync();  // the previous run's output is on disk, not in the way of this one
  const std::map<std::string, std::string> child =
      run_child("bench_dataset", {"--build-only", input, output, std::to_string(threads)});
  BuildResult r;
  r.find_seconds = child_number(child, "find_seconds");
  r.seconds = child_number(child, "build_seconds");
  r.takes = static_cast<int>(child_number(child, "takes"));
  if (child_number(child, "takes_ok") != r.takes) die("a generated take was skipped by build_dataset");
  if (child_number(child, "warnings") != 0) die("build_dataset warned about a generated take");
  r.motion_seconds = child_number(child, "motion_seconds");
  r.windows_kept = child_number(child, "windows_kept");
  r.windows_dropped = child_number(child, "windows_dropped");
  r.feature_size = static_cast<int>(child_number(child, "feature_size"));
  r.start_bytes = child_number(child, "start_kb") * 1024.0;
  r.peak_bytes = child_number(child, "vmhwm_kb") * 1024.0;
  r.user_seconds = child_number(child, "user_seconds");
  r.sys_seconds = child_number(child, "sys_seconds");
  r.minor_faults = child_number(child, "minor_faults");
  std::error_code ec;
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(output, ec))
    if (e.is_regular_file()) {
      r.bytes_written += e.file_size();
      if (e.path().parent_path() == fs::path(output)) r.file_bytes[e.path().filename().string()] = e.file_size();
    }
  if (ec) die("cannot list the dataset " + output + ": " + ec.message());
  fs::remove_all(output, ec);
  return r;
}

// ---------------------------------------------------------------------------------------------
// 0. What a fresh page of memory costs here, with one thread and with two at once in one process

// Microseconds per 4 KiB page for `threads` threads each first-touching its own fresh malloc'd
// 64 MiB block at the same time (wall time / all pages): build_dataset allocates every take's
// arrays afresh, so on a VM where a fault costs ~10 us this is a large part of its time; when the
// two-thread figure is no lower than the one-thread one, faults of one process do not run in parallel.
double first_touch_us_per_page(unsigned threads) {
  constexpr std::size_t bytes = std::size_t{64} << 20, page = 4096;
  double best = std::numeric_limits<double>::infinity();
  for (int run = 0; run < 3; ++run) {
    std::vector<char*> blocks(threads, nullptr);
    malloc_trim(0);
    const double start = now_seconds();
    std::vector<std::thread> pool;
    for (unsigned t = 0; t < threads; ++t)
      pool.emplace_back([&, t] {
        blocks[t] = static_cast<char*>(std::malloc(bytes));
        if (!blocks[t]) return;
        volatile char* p = blocks[t];
        for (std::size_t i = 0; i < bytes; i += page) p[i] = 1;
      });
    for (std::thread& t : pool) t.join();
    best = std::min(best, now_seconds() - start);
    for (char* b : blocks) {
      if (!b) die("out of memory");
      std::free(b);
    }
  }
  return best * 1e6 / static_cast<double>(threads * (bytes / page));
}

// ---------------------------------------------------------------------------------------------
// 2. The stages of one take, rebuilt from the public API as build_dataset runs them (process_take,
// then DatasetWriter::add), one thread

struct Stage {
  std::string key, label;
  Timing timing;
};

void bench_stages(const bvhtok::TakeFiles& take, const std::string& scratch, double build_seconds_per_take,
                  double fault_us, Report& report) {
  progress("per-stage timing of " + take.name + " (one thread)");
  const bvhtok::DatasetOptions options = dataset_options(1);
  std::vector<Stage> stages;
  auto timed = [&](const char* key, const char* label, auto&& run) {
    stages.push_back({key, label, best_of(1, run, [] {})});
  };

  std::optional<bvhtok::Expected<bvhtok::Bvh>> bvh;
  timed("read_bvh", "read_bvh", [&] { bvh.emplace(bvhtok::read_bvh(take.bvh)); });
  if (!*bvh) die((*bvh).error().to_string());
  std::optional<bvhtok::Expected<bvhtok::LocalPoses>> poses;
  timed("resample", "resample_to_poses (30 -> 20 fps, slerp)",
        [&] { poses.emplace(bvhtok::resample_to_poses(**bvh, options.windows.fps)); });
  if (!*poses) die((*poses).error().to_string());
  std::optional<bvhtok::Expected<bvhtok::PoseSubset>> subset;
  timed("subset", "select_joint_poses + apply_root_mode", [&] {
    subset.emplace(bvhtok::select_joint_poses((*bvh)->skeleton, **poses, options.joints, take.bvh));
    if (*subset) bvhtok::apply_root_mode(**subset, **poses, options.root);
  });
  if (!*subset) die((*subset).error().to_string());
  const int frames = (*subset)->poses.frames;
  poses.reset();
  bvh.reset();

  // take_features: a copy of the poses, then the 6D of every joint's local rotation, as float
  std::vector<float> features;
  int feature_size = 0;
  timed("features", "6D features (poses copy + sixd_from_matrix)", [&] {
    const bvhtok::PoseSubset& s = **subset;
    bvhtok::LocalPoses copy = s.poses;
    std::vector<int> joints;
    for (int n = 0; n < s.skeleton.size(); ++n)
      if (!s.skeleton.node(n).end_site) joints.push_back(n);
    feature_size = static_cast<int>(joints.size()) * 6;
    features.resize(static_cast<std::size_t>(copy.frames) * static_cast<std::size_t>(feature_size));
    float* dst = features.data();
    for (int f = 0; f < copy.frames; ++f)
      for (int n : joints) {
        const bvhtok::Vector6d v = bvhtok::sixd_from_matrix(copy.rotations[copy.at(f, n)].toRotationMatrix());
        for (int k = 0; k < 6; ++k) *dst++ = static_cast<float>(v[k]);
      }
  });
  bvhtok::Bvh skeleton;
  skeleton.skeleton = (*subset)->skeleton;
  skeleton.set_frame_time(1.0 / options.windows.fps);
  subset.reset();

  std::optional<bvhtok::Expected<bvhtok::Transcript>> transcript;
  timed("transcript", "read_transcript (TSV)", [&] { transcript.emplace(bvhtok::read_transcript(take.transcript)); });
  if (!*transcript) die((*transcript).error().to_string());
  std::optional<bvhtok::Expected<bvhtok::Audio>> audio;
  timed("read_audio", "read_audio (44.1 kHz WAV, libsndfile)", [&] { audio.emplace(bvhtok::read_audio(take.audio)); });
  if (!*audio) die((*audio).error().to_string());
  std::vector<float> pcm16k;
  timed("resample_audio", "resample_audio (44.1 -> 16 kHz, soxr HQ)", [&] {
    pcm16k = bvhtok::resample_audio((*audio)->samples, (*audio)->sample_rate, options.audio_rate);
  });
  audio.reset();
  std::vector<bvhtok::Window> windows;
  timed("cut_windows", "cut_windows + filter", [&] { windows = bvhtok::cut_windows(frames, **transcript, options.windows); });

  // DatasetWriter::add: the skeleton BVH, then per kept window its feature rows (and their sums for
  // mean/std), its audio as int16 and its word ids, streamed to three .npy files
  const fs::path dir = fs::path(scratch) / "stages";
  std::error_code ec;
  fs::create_directories(dir / "skeletons", ec);
  timed("write", "write the kept windows (npy x 3 + statistics)", [&] {
    const bvhtok::Transcript& t = **transcript;
    if (bvhtok::Status s = bvhtok::write_bvh((dir / "skeletons" / (take.name + ".bvh")).string(), skeleton); !s)
      die(s.error().to_string());
    const std::size_t window_frames = static_cast<std::size_t>(options.windows.frames);
    const std::size_t p = static_cast<std::size_t>(feature_size);
    const std::size_t samples = static_cast<std::size_t>(
        std::llround(options.windows.frames / options.windows.fps * options.audio_rate));
    bvhtok::NpyStreamWriter out_windows((dir / "windows.npy").string(), "<f4", {window_frames, p});
    bvhtok::NpyStreamWriter out_audio((dir / "audio.npy").string(), "<i2", {samples});
    bvhtok::NpyStreamWriter out_words((dir / "word_ids.npy").string(), "<i4", {window_frames});
    std::vector<double> sum(p, 0.0), sum_squares(p, 0.0);
    std::map<std::string, int> ids;
    std::vector<std::int16_t> pcm(samples);
    for (const bvhtok::Window& w : windows) {
      if (!w.kept) continue;
      const float* rows = features.data() + static_cast<std::size_t>(w.start_frame) * p;
      if (!out_windows.append(rows, 1)) die("cannot write windows.npy");
      for (std::size_t f = 0; f < window_frames; ++f)
        for (std::size_t i = 0; i < p; ++i) {
          const double v = rows[f * p + i];
          sum[i] += v;
          sum_squares[i] += v * v;
        }
      const long long first = std::llround(w.start_time * options.audio_rate);
      for (std::size_t i = 0; i < samples; ++i) {
        const long long s = first + static_cast<long long>(i);
        const float v = s >= 0 && s < static_cast<long long>(pcm16k.size()) ? pcm16k[static_cast<std::size_t>(s)] : 0.0f;
        pcm[i] = static_cast<std::int16_t>(std::lround(std::clamp(v, -1.0f, 1.0f) * 32767.0f));
      }
      if (!out_audio.append(pcm.data(), 1)) die("cannot write audio.npy");
      const std::vector<int> word_ids = bvhtok::frame_word_ids(w, t, options.windows, [&](int token) {
        return ids.emplace(t.tokens[static_cast<std::size_t>(token)].word, static_cast<int>(ids.size()) + 1)
            .first->second;
      });
      if (!out_words.append(word_ids.data(), 1)) die("cannot write word_ids.npy");
    }
    for (bvhtok::NpyStreamWriter* w : {&out_windows, &out_audio, &out_words})
      if (!w->finish()) die("cannot finish a .npy file");
  });
  fs::remove_all(dir, ec);

  double total = 0, faults = 0;
  for (const Stage& s : stages) {
    total += s.timing.seconds;
    faults += static_cast<double>(s.timing.faults);
  }
  for (const Stage& s : stages) {
    report.add({"stage_" + s.key + "_s", "  " + s.label, s.timing.seconds, "s"});
    report.fact("stage_" + s.key + "_share_percent", fixed(100 * s.timing.seconds / total, 1));
    report.fact("stage_" + s.key + "_faults", std::to_string(s.timing.faults));
  }
  report.add({"stages_total_s", "  sum of the stages (one take, one thread)", total, "s"});
  report.add({"stages_faults", "  minor page faults of the stages", faults, "faults"});
  report.add({"stages_fault_percent", "  est. time in page faults (faults x calib.)",
              100 * faults * fault_us * 1e-6 / total, "%"});
  report.add({"stages_vs_build", "  stages / build_dataset per take, 1 thread", total / build_seconds_per_take,
              "ratio"});
}

// ---------------------------------------------------------------------------------------------

struct Layouts {
  std::string throughput, few, many;
};

int run_benchmarks(const Options& options) {
  const double t_start = now_seconds();
  TempDir dir("/tmp/bvhtok-bench-dataset-XXXXXX");
  dir.remove_on_signal();
  Report report;

  const int frames = static_cast<int>(std::llround(options.minutes * 60 * kFps));
  const int memory_frames = static_cast<int>(std::llround(kMemoryMinutes * 60 * kFps));
  const Hierarchy hierarchy = make_hierarchy();
  Layouts layouts{dir.path() + "/throughput", dir.path() + "/memory" + std::to_string(kMemoryTakesFew),
                  dir.path() + "/memory" + std::to_string(kMemoryTakesMany)};

  progress("generating " + std::to_string(options.takes) + " takes of " + fixed(options.minutes, 1) + " min in " +
           dir.path());
  const LayoutBytes input = make_layout(hierarchy, layouts.throughput, options.takes, frames, kSeed + 1000);
  LayoutBytes memory_input;
  if (!options.skip_memory) {
    progress("generating " + std::to_string(kMemoryTakesMany) + " takes of " + fixed(kMemoryMinutes, 1) + " min");
    memory_input = make_layout(hierarchy, layouts.many, kMemoryTakesMany, memory_frames, kSeed + 5000);
    link_layout(layouts.many, layouts.few, kMemoryTakesFew);
  }
  const double generation_seconds = now_seconds() - t_start;

  const bvhtok::Skeleton& s = hierarchy.skeleton;
  const double motion_hours = options.takes * (frames / kFps) / 3600.0;
  std::printf("bench_dataset: %d takes x %s min (%.2f h of motion) of %d joints, %d End Sites, %d channels at %g fps, "
              "%.1f MB BVH + %.1f MB WAV (44.1 kHz mono 16-bit) + %.2f MB TSV\n",
              options.takes, fixed(options.minutes, 1).c_str(), motion_hours, s.joint_count(),
              s.size() - s.joint_count(), s.channel_count(), kFps, input.bvh / kMB, input.wav / kMB, input.tsv / kMB);
  const double load = load_average();
  std::printf("cpu: %s; %u hardware threads; load average %.2f%s; generated in %.1f s\n", cpu_name().c_str(),
              std::thread::hardware_concurrency(), load, load >= 1.0 ? " (other work running: figures may be noisy)" : "",
              generation_seconds);
  report.fact("takes", std::to_string(options.takes));
  report.fact("minutes_per_take", fixed(options.minutes, 3));
  report.fact("frames_per_take", std::to_string(frames));
  report.fact("motion_hours", fixed(motion_hours, 4));
  report.fact("input_bvh_bytes", std::to_string(input.bvh));
  report.fact("input_tsv_bytes", std::to_string(input.tsv));
  report.fact("input_wav_bytes", std::to_string(input.wav));
  report.fact("joints", std::to_string(s.joint_count()));
  report.fact("end_sites", std::to_string(s.size() - s.joint_count()));
  report.fact("channels", std::to_string(s.channel_count()));
  report.fact("options", "joints=twh-upper fps=20 window=64 step=10 min_words=2 root=keep");
  report.fact("seed", std::to_string(kSeed));
  report.fact("hardware_threads", std::to_string(std::thread::hardware_concurrency()));
  report.fact("load_average_1min", fixed(load, 2));
  report.fact("generation_s", fixed(generation_seconds, 2));

  // 0. Calibration
  progress("first touch of fresh pages (calibration)");
  const double touch_1 = first_touch_us_per_page(1), touch_2 = first_touch_us_per_page(2);
  report.add({"first_touch_us_per_page", "first touch of a fresh 4 KiB page, 1 thread", touch_1, "us/page"});
  report.add({"first_touch_2t_us_per_page", "  the same, 2 threads at once (wall / pages)", touch_2, "us/page"});

  // 1. Throughput
  progress("build_dataset, " + std::to_string(kThreads) + " threads (" + fixed(motion_hours, 2) + " h of motion)");
  const BuildResult multi = run_build(layouts.throughput, dir.path() + "/out-" + std::to_string(kThreads) + "t", kThreads);
  progress("build_dataset, 1 thread");
  const BuildResult single = run_build(layouts.throughput, dir.path() + "/out-1t", 1);
  if (multi.windows_kept != single.windows_kept || multi.windows_dropped != single.windows_dropped ||
      multi.bytes_written != single.bytes_written)
    die("the 1-thread and the " + std::to_string(kThreads) + "-thread builds differ");
  const std::string n = std::to_string(kThreads);
  report.add({"build_" + n + "t_s", "build_dataset wall time, " + n + " threads", multi.seconds, "s"});
  report.add({"hours_per_min_" + n + "t", "hours of motion per minute, " + n + " threads", multi.hours_per_minute(),
              "h/min", Goal::AtLeast, kTargetHoursPerMinute});
  report.add({"build_1t_s", "build_dataset wall time, 1 thread", single.seconds, "s"});
  report.add({"hours_per_min_1t", "hours of motion per minute, 1 thread", single.hours_per_minute(), "h/min"});
  report.add({"speedup_" + n + "t", "speed-up, " + n + " threads / 1 thread", single.seconds / multi.seconds, "x"});
  report.add({"genea_trn_18h_min", "18 h (GENEA 2022 trn) at that speed, " + n + " threads",
              18.0 / multi.hours_per_minute(), "min"});
  report.add({"find_takes_ms", "find_takes", multi.find_seconds * 1e3, "ms"});
  report.add({"windows_kept", "windows kept", multi.windows_kept, "windows"});
  report.add({"windows_dropped", "windows dropped (< 2 words)", multi.windows_dropped, "windows"});
  report.add({"dropped_percent", "share of windows dropped",
              100 * multi.windows_dropped / std::max(1.0, multi.windows_kept + multi.windows_dropped), "%"});
  report.add({"bytes_written_mb", "bytes written (the dataset folder)", multi.bytes_written / kMB, "MB"});
  report.add({"write_rate_mb_s", "bytes written per second of wall, " + n + " threads",
              multi.bytes_written / kMB / multi.seconds, "MB/s"});
  report.add({"build_peak_rss_mb", "peak RSS, " + n + " threads, " + fixed(options.minutes, 1) + "-min takes",
              multi.peak_bytes / kMB, "MB"});
  report.add({"build_cpu_" + n + "t_s", "CPU time user + sys, " + n + " threads", multi.user_seconds + multi.sys_seconds,
              "s"});
  report.add({"build_sys_percent_" + n + "t", "  of which in the kernel (sys), " + n + " threads",
              100 * multi.sys_seconds / (multi.user_seconds + multi.sys_seconds), "%"});
  report.add({"build_faults_" + n + "t", "minor page faults, " + n + " threads", multi.minor_faults, "faults"});
  report.add({"hours_per_cpu_min_" + n + "t", "hours of motion per CPU-minute, " + n + " threads",
              multi.hours() / ((multi.user_seconds + multi.sys_seconds) / 60), "h/min"});
  report.add({"build_cpu_1t_s", "CPU time user + sys, 1 thread", single.user_seconds + single.sys_seconds, "s"});
  report.add({"build_sys_percent_1t", "  of which in the kernel (sys), 1 thread",
              100 * single.sys_seconds / (single.user_seconds + single.sys_seconds), "%"});
  report.add({"build_faults_1t", "minor page faults, 1 thread", single.minor_faults, "faults"});
  report.add({"hours_per_cpu_min_1t", "hours of motion per CPU-minute, 1 thread",
              single.hours() / ((single.user_seconds + single.sys_seconds) / 60), "h/min"});
  report.add({"build_fault_percent_1t", "  est. time in page faults, 1 thread",
              100 * single.minor_faults * touch_1 * 1e-6 / single.seconds, "%"});
  report.add({"build_1t_peak_rss_mb", "peak RSS, 1 thread, " + fixed(options.minutes, 1) + "-min takes",
              single.peak_bytes / kMB, "MB"});
  report.fact("motion_seconds_built", fixed(multi.motion_seconds, 3));
  report.fact("feature_size", std::to_string(multi.feature_size));
  report.fact("bytes_written", std::to_string(multi.bytes_written));
  for (const auto& [file, bytes] : multi.file_bytes) report.fact("bytes_" + file, std::to_string(bytes));

  // 2. Stages
  if (!options.skip_stages) {
    bvhtok::Expected<std::vector<bvhtok::TakeFiles>> takes = bvhtok::find_takes(layouts.throughput);
    if (!takes) die(takes.error().to_string());
    malloc_trim(0);
    bench_stages(takes->front(), dir.path(), single.seconds / options.takes, touch_1, report);
  }

  // 3. Memory
  if (!options.skip_memory) {
    progress("peak memory of build_dataset, " + std::to_string(kMemoryTakesFew) + " takes (child process)");
    const BuildResult few = run_build(layouts.few, dir.path() + "/out-few", kThreads);
    progress("peak memory of build_dataset, " + std::to_string(kMemoryTakesMany) + " takes (child process)");
    const BuildResult many = run_build(layouts.many, dir.path() + "/out-many", kThreads);
    const std::string few_n = std::to_string(kMemoryTakesFew), many_n = std::to_string(kMemoryTakesMany);
    report.add({"mem_child_start_mb", "child RSS before build_dataset (program + libs)", few.start_bytes / kMB, "MB"});
    report.add({"mem_peak_" + few_n + "_mb", "peak RSS, " + few_n + " takes x 1 min (" + n + " threads)",
                few.peak_bytes / kMB, "MB"});
    report.add({"mem_peak_" + many_n + "_mb", "peak RSS, " + many_n + " takes x 1 min (" + n + " threads)",
                many.peak_bytes / kMB, "MB"});
    report.add({"mem_ratio", "peak(" + many_n + ") / peak(" + few_n + ")", many.peak_bytes / few.peak_bytes, "ratio",
                Goal::AtMost, kTargetMemoryRatio});
    report.add({"mem_" + many_n + "_hours_per_min", "hours of motion per minute, " + many_n + " x 1 min",
                many.hours_per_minute(), "h/min"});
    report.fact("mem_input_bvh_bytes", std::to_string(memory_input.bvh));
    report.fact("mem_input_wav_bytes", std::to_string(memory_input.wav));
    report.fact("mem_windows_kept_" + few_n, fixed(few.windows_kept, 0));
    report.fact("mem_windows_kept_" + many_n, fixed(many.windows_kept, 0));
    report.fact("mem_bytes_written_" + many_n, std::to_string(many.bytes_written));
  }

  report.add({"total_run_s", "total run time of this benchmark", now_seconds() - t_start, "s"});
  report.print();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const Options options = parse_args(argc, argv);
  if (!options.build_input.empty()) return run_build_only(options);
  try {
    return run_benchmarks(options);
  } catch (const std::exception& e) {  // caught here, so that the temporary folder is removed on the way
    std::fprintf(stderr, "bench_dataset: %s\n", e.what());
    return 1;
  }
}
