// `bvhtok clean IN.bvh --transcript IN.tsv -o OUT.bvh`: one take cleaned to BVH, with the spans that a
// dataset build would keep and drop.
#include <cstdio>
#include <iostream>

#include "bvhtok/motion/dataset.hpp"
#include "bvhtok/skeleton/bvh_writer.hpp"
#include "commands.hpp"
#include "transcript_flags.hpp"

namespace bvhtok::cli {

namespace {

struct CleanFlags {
  std::string input, transcript, output, joints, root = "keep";
  double fps = 20;
  int window = 64, step = 10, min_words = 2;
  TranscriptFlags transcript_flags;
};

int run_clean(const CleanFlags& flags) {
  if (!outputs_writable({flags.output}, {flags.input, flags.transcript, flags.joints})) return kExitOutputError;
  DatasetOptions options;
  options.windows = {flags.fps, flags.window, flags.step, flags.transcript.empty() ? 0 : flags.min_words};
  options.root = *parse_root_mode(flags.root);
  options.transcript = transcript_read_options(flags.transcript_flags);
  if (!flags.joints.empty()) {
    if (!value_or_report(resolve_joint_subset(flags.joints), options.joints)) return kExitUsage;
  }
  std::vector<std::string> warnings;
  Expected<CleanedTake> take = options.joints.joints.empty()
                                   ? Expected<CleanedTake>(file_error(flags.input, "no joint subset"))
                                   : clean_take(flags.input, flags.transcript, options, &warnings);
  for (const std::string& w : warnings) std::cerr << w << '\n';
  if (!take) {
    std::cerr << take.error().to_string() << '\n';
    return kExitInputError;
  }
  if (!ok_or_report(write_bvh(flags.output, take->bvh))) return kExitOutputError;
  const double duration = take->bvh.frames / flags.fps;
  int kept = 0;
  for (const Window& w : take->windows) kept += w.kept ? 1 : 0;
  std::printf("%s: %d frames at %g fps (%.2f s), %d joints\n", flags.output.c_str(), take->bvh.frames, flags.fps,
              duration, take->bvh.skeleton.joint_count());
  std::printf("windows: %d kept, %zu dropped (fewer than %d words)\n", kept, take->windows.size() - static_cast<std::size_t>(kept),
              options.windows.min_words);
  static const char* const kNames[] = {"kept", "dropped", "no full window"};
  double kept_seconds = 0;
  for (const WindowSpan& span : window_spans(take->windows, take->bvh.frames, flags.window)) {
    const double start = span.first_frame / flags.fps, end = span.end_frame / flags.fps;
    std::printf("  %-15s %8.2f - %8.2f s\n", kNames[span.kind], start, end);
    if (span.kind == WindowSpan::Kept) kept_seconds += end - start;
  }
  std::printf("kept spans cover %.2f of %.2f s\n", kept_seconds, duration);
  return kExitOk;
}

}  // namespace

void add_clean_command(CLI::App& app, Runner& run) {
  auto flags = std::make_shared<CleanFlags>();
  CLI::App* cmd = app.add_subcommand(
      "clean", "Clean one take to BVH the way `dataset build` does (resample, joint subset, root mode) and report "
               "which time spans its windows keep and drop.");
  cmd->footer("Examples:\n"
              "  bvhtok clean take.bvh --transcript take.tsv -o take_clean.bvh --joints twh-upper\n"
              "  bvhtok clean take.bvh -o take_clean.bvh --joints twh-full --root fix");
  cmd->add_option("input", flags->input, "Input BVH file")->required()->check(kInputFile);
  cmd->add_option("--transcript", flags->transcript, "The take's transcript (.tsv, .json or .TextGrid); without it no window is dropped")
      ->check(kInputFile);
  cmd->add_option("-o,--output", flags->output, "Output BVH file")->required();
  cmd->add_option("--joints", flags->joints, "Joint subset: a preset or a YAML file")->required();
  cmd->add_option("--fps", flags->fps, "Frame rate (default 20)")->check(kFrameRate);
  cmd->add_option("--window", flags->window, "Window length in frames (default 64)")->check(CLI::PositiveNumber);
  cmd->add_option("--step", flags->step, "Frames between window starts (default 10)")->check(CLI::PositiveNumber);
  cmd->add_option("--min-words", flags->min_words, "Windows with fewer words are dropped (default 2)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--root", flags->root, "Root handling: keep (default), fix, velocity (velocity writes the same BVH as keep)")
      ->check(CLI::IsMember({"keep", "fix", "velocity"}));
  add_transcript_flags(*cmd, flags->transcript_flags);
  cmd->callback([&run, flags] { run = [flags] { return run_clean(*flags); }; });
}

}  // namespace bvhtok::cli
