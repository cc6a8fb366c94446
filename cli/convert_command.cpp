// `bvhtok convert IN -o OUT`: resample, select joints, write BVH and features; files or directories.
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <thread>

#include "bvhtok/motion/convert.hpp"
#include "commands.hpp"
#include "progress.hpp"

namespace bvhtok::cli {

namespace fs = std::filesystem;

namespace {

struct ConvertFlags {
  std::string input, output, features, joints, method = "interpolate";
  double fps = 0;
  bool strict = false, root_positions = false;
  unsigned jobs = 0;
};

int run_convert(const ConvertFlags& flags) {
  ConvertOptions options;
  if (flags.fps > 0) options.fps = flags.fps;
  options.method = flags.method == "decimate" ? ResampleMethod::Decimate : ResampleMethod::Interpolate;
  options.root_positions = flags.root_positions;
  options.read.strict = flags.strict;
  std::mutex log;  // warnings come from the converting threads
  options.read.on_warning = [&log](const Error& w) {
    std::lock_guard<std::mutex> lock(log);
    std::cerr << w.to_string("warning") << '\n';
  };
  if (!flags.joints.empty()) {
    JointSubset subset;
    if (!value_or_report(resolve_joint_subset(flags.joints), subset)) return kExitUsage;
    options.joints = subset;
  }

  const bool directory = fs::is_directory(flags.input);
  std::vector<ConvertJob> jobs;
  if (directory) {
    if (fs::exists(flags.output) && !fs::is_directory(flags.output)) {
      std::cerr << flags.output << ": error: the input is a directory, so -o must be a directory too\n";
      return kExitUsage;
    }
    // An output folder inside the input folder would mix the converted files with the takes (and make
    // them inputs of the next run).
    const auto folder = [](const std::string& path) {
      std::error_code ec;
      fs::path p = fs::weakly_canonical(path, ec).lexically_normal();
      return p.has_filename() ? p : p.parent_path();  // "takes/" -> "takes"
    };
    const fs::path in = folder(flags.input);
    for (const std::string& out_dir : {flags.output, flags.features}) {
      if (out_dir.empty()) continue;
      const fs::path out = folder(out_dir);
      if (std::mismatch(in.begin(), in.end(), out.begin(), out.end()).first == in.end()) {
        std::cerr << out_dir << ": error: lies inside the input folder " << flags.input << ": choose an output folder outside it\n";
        return kExitOutputError;
      }
    }
    jobs = convert_jobs_for_directory(flags.input, flags.output, flags.features);
    if (jobs.empty()) {
      std::cerr << flags.input << ": error: no .bvh files in this directory\n";
      return kExitInputError;
    }
  } else {
    jobs.push_back({flags.input, flags.output, flags.features});
  }
  std::error_code ec;
  for (const ConvertJob& job : jobs)
    for (const std::string& out : {job.output, job.features}) {
      const fs::path parent = fs::path(out).parent_path();
      if (!out.empty() && !parent.empty() && !fs::create_directories(parent, ec) && ec) {
        std::cerr << parent.string() << ": error: cannot create directory: " << ec.message() << '\n';
        return kExitOutputError;
      }
    }
  for (const ConvertJob& job : jobs) {
    if (!job.features.empty() && fs::weakly_canonical(job.features, ec) == fs::weakly_canonical(job.output, ec)) {
      std::cerr << job.output << ": error: -o and --features name the same file\n";
      return kExitOutputError;
    }
    if (!outputs_writable({job.output, job.features}, {job.input})) return kExitOutputError;
  }

  ProgressLine progress("convert", static_cast<int>(jobs.size()), "files");
  int input_errors = 0, output_errors = 0;
  const unsigned threads = flags.jobs > 0 ? flags.jobs : std::max(1u, std::thread::hardware_concurrency());
  convert_files(jobs, options, threads, [&](std::size_t i, const Status& s) {
    if (!s) {
      (jobs[i].is_output_error(s.error()) ? output_errors : input_errors)++;
      std::lock_guard<std::mutex> lock(log);
      std::cerr << (directory ? "\n" : "") << s.error().to_string() << '\n';
    }
    if (directory) progress.step();
  });
  if (directory) {
    progress.finish();
    const int failed = input_errors + output_errors;
    if (failed > 0) std::cerr << "convert: " << failed << " of " << jobs.size() << " files failed\n";
  }
  if (input_errors > 0) return kExitInputError;
  if (output_errors > 0) return kExitOutputError;
  return kExitOk;
}

}  // namespace

void add_convert_command(CLI::App& app, Runner& run) {
  auto flags = std::make_shared<ConvertFlags>();
  CLI::App* cmd = app.add_subcommand(
      "convert",
      "Resample a BVH clip to a new frame rate, keep a subset of its joints, and write the BVH and its "
      "6D-rotation feature file. IN may be a directory: every .bvh below it is converted, in parallel, to the "
      "same relative path under OUT (and under the --features directory).");
  cmd->footer(
      "Resampling is by time: rotations by quaternion slerp, positions linearly; output frame k is at k/fps and\n"
      "the output never runs past the last input frame (30 -> 20 fps: N frames give floor((N-1)*2/3)+1).\n"
      "Joint subsets keep every kept joint's world transform: removed in-between joints are folded into\n"
      "their kept children, removed leaf chains become End Sites (see `bvhtok subsets`).\n\n"
      "Examples:\n"
      "  bvhtok convert take.bvh -o take20.bvh --fps 20\n"
      "  bvhtok convert take.bvh -o upper.bvh --fps 20 --joints twh-upper --features upper.npy\n"
      "  bvhtok convert trn/bvh -o clean/bvh --fps 20 --joints my_subset.yaml --features clean/npy --jobs 2");
  cmd->add_option("input", flags->input, "Input BVH file or directory")->required()->check(kInputPath);
  cmd->add_option("-o,--output", flags->output, "Output BVH file (or directory when the input is one)")->required();
  cmd->add_option("--fps", flags->fps, "Target frame rate in frames per second (default: keep the input's)")
      ->check(kFrameRate);
  cmd->add_option("--resample", flags->method,
                  "interpolate (slerp, any ratio; default) or decimate (every n-th frame, integer ratios only)")
      ->check(CLI::IsMember({"interpolate", "decimate"}));
  cmd->add_option("--joints", flags->joints,
                  "Joint subset: a preset (" + joint_preset_list() + ") or a YAML file");
  cmd->add_option("--features", flags->features,
                  "Also write the T x J x 6 float32 .npy feature file here (a directory for directory input)");
  cmd->add_flag("--root-position", flags->root_positions,
                "With --features, also write the root position (T x 3, file units) to NAME.root.npy");
  cmd->add_flag("--strict", flags->strict, "Treat a 'Frames:' count that disagrees with the data rows as an error");
  cmd->add_option("-j,--jobs", flags->jobs, "Files converted in parallel (default: one per core)");
  cmd->callback([&run, flags] { run = [flags] { return run_convert(*flags); }; });
}

}  // namespace bvhtok::cli
