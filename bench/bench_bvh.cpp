// bench_bvh: single-threaded speed and memory of the BVH pipeline on a GENEA-sized clip.
//
// The clip: 83 joints with 6 channels each (498 values a row), 27 End Sites, 18000 frames (10 min at
// 30 fps), text shaped like GENEA's (position channels = OFFSETs with 6 significant digits, smooth
// rotations with 6 decimals, now and then a -3.55271e-15). It is built in memory from a fixed seed and
// also written to a temporary folder (/tmp/bvhtok-bench-XXXXXX, removed at the end). Measured:
//   1. parse_bvh on the in-memory text (best of 5), against a bare std::from_chars pass over the
//      same MOTION rows; reading the file (std::string reader, FileBytes reader, an mmap for
//      reference) and read_bvh from the file;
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
#include <fcntl.h>
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "bvhtok/base/files.hpp"
#include "bvhtok/motion/convert.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/skeleton/bvh_writer.hpp"
#include "bvhtok/skeleton/forward_kinematics.hpp"
#include "bvhtok/skeleton/joint_subset.hpp"
#include "bvhtok/skeleton/pose.hpp"
#include "bench_support.hpp"

namespace {

using namespace bench;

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

// ---------------------------------------------------------------------------------------------
// The clip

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
  append_rows(clip.text, channel_signals(clip.skeleton, rng), options.frames, kFps, rng);
  return clip;
}

void progress(const char* what) {
  std::fprintf(stderr, "bench_bvh: %s...\n", what);
}

constexpr double kMB = 1e6;

// ---------------------------------------------------------------------------------------------
// 0. The machine: how busy it is, and what a fresh page of memory costs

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
              Goal::AtLeast, 0.9});  // issue 20
  char sum_text[64];
  std::snprintf(sum_text, sizeof sum_text, "%.17g", checksum);
  report.fact("from_chars_checksum", sum_text);
  return bvh;
}

// ---------------------------------------------------------------------------------------------
// 1b. Reading the file: the plain std::string reader (fopen + fread), read_file into FileBytes
// (read(2) onto huge pages, what read_bvh uses), and for reference a MAP_POPULATE mapping of the page
// cache (not used by bvhtok: a mapped file that another program truncates raises SIGBUS); then
// read_bvh as a whole (read + parse).

void bench_read(const std::string& path, std::size_t file_bytes, Report& report) {
  progress("reading the file (best of 5 each)");
  const double mb = static_cast<double>(file_bytes) / kMB;
  std::string text;
  const Timing plain = best_of(5, [&] {
    if (!bvhtok::read_file(path, text)) die("read_file failed");
  }, [&] { std::string().swap(text); });
  if (text.size() != file_bytes) die("read_file: wrong size");
  std::string().swap(text);
  bvhtok::FileBytes bytes;
  const Timing huge = best_of(5, [&] {
    if (!bvhtok::read_file(path, bytes)) die("read_file (FileBytes) failed");
  }, [&] { bytes = bvhtok::FileBytes(); });
  if (bytes.size() != file_bytes) die("read_file (FileBytes): wrong size");
  bytes = bvhtok::FileBytes();
  std::size_t sum = 0;
  const Timing mapped = best_of(5, [&] {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) die("open failed");
    void* p = ::mmap(nullptr, file_bytes, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
    ::close(fd);
    if (p == MAP_FAILED) die("mmap failed");
    const char* c = static_cast<const char*>(p);
    for (std::size_t i = 0; i < file_bytes; i += 4096) sum += static_cast<unsigned char>(c[i]);
    ::munmap(p, file_bytes);
  }, [] {});
  std::optional<bvhtok::Expected<bvhtok::Bvh>> parsed;
  const Timing read_bvh = best_of(5, [&] { parsed.emplace(bvhtok::read_bvh(path)); }, [&] { parsed.reset(); });
  if (!*parsed) die(parsed->error().to_string());
  parsed.reset();
  report.add({"read_string_mb_s", "read_file into std::string (fopen + fread)", mb / plain.seconds, "MB/s"}, &plain);
  report.add({"read_bytes_mb_s", "read_file into FileBytes (read(2), huge pages)", mb / huge.seconds, "MB/s"}, &huge);
  report.add({"mmap_populate_mb_s", "mmap MAP_POPULATE + touch (reference, unused)", mb / mapped.seconds, "MB/s"},
             &mapped);
  report.add({"read_bvh_mb_s", "read_bvh from the file (read + parse)", mb / read_bvh.seconds, "MB/s"}, &read_bvh);
  report.fact("mmap_checksum", std::to_string(sum));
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

void bench_peak_memory(const std::string& path, std::size_t file_bytes, Report& report) {
  progress("peak memory of read_bvh (child process)");
  std::map<std::string, std::string> child = run_child("bench_bvh", {"--parse-only", path});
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

int run_benchmarks(const Options& options) {
  TempDir dir;
  Report report;
  progress("generating the clip");
  Clip clip = make_clip(options);
  describe_clip(clip, options, report);
  const std::string input = dir.path() + "/input.bvh";
  write_text_file(input, clip.text);

  bench_first_touch(report);
  bench_read(input, clip.text.size(), report);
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
