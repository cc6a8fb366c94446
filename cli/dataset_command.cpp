// `bvhtok dataset build DIR -o OUT` and `bvhtok dataset info OUT`.
#include <algorithm>
#include <cstdio>
#include <set>
#include <iostream>

#include "bvhtok/motion/dataset.hpp"
#include "bvhtok/motion/dataset_info.hpp"
#include "commands.hpp"
#include "transcript_flags.hpp"
#include "progress.hpp"

namespace bvhtok::cli {

namespace {

struct BuildFlags {
  std::string input, output, joints, root = "keep", retarget_to;
  double fps = 20;
  int window = 64, step = 10, min_words = 2, audio_rate = 16000;
  double audio_tolerance = 1.0;
  bool mirror = false, strict = false, force = false, motion_only = false;
  TranscriptFlags transcript_flags;
  unsigned jobs = 0;
};

// "5 built (3 with speech, 2 with audio but no transcript) of 2 speakers, 1 skipped (1 without audio)".
std::string take_counts(const DatasetReport& report) {
  int built = 0, speech = 0, audio_only = 0, skipped = 0, without_audio = 0;
  std::set<std::string> speakers;
  for (const TakeReport& t : report.takes) {
    if (!t.ok) {
      ++skipped;
      without_audio += t.lacks_speech;
      continue;
    }
    ++built;
    speech += t.has_audio && t.has_transcript;
    audio_only += t.has_audio && !t.has_transcript;
    if (!t.speaker.empty()) speakers.insert(t.speaker);
  }
  std::string out = std::to_string(built) + " built";
  if (report.motion_only) out += " (motion only)";
  else if (audio_only > 0)
    out += " (" + std::to_string(speech) + " with speech, " + std::to_string(audio_only) + " with audio but no transcript)";
  if (!speakers.empty()) out += " of " + std::to_string(speakers.size()) + (speakers.size() == 1 ? " speaker" : " speakers");
  out += ", " + std::to_string(skipped) + " skipped";
  if (without_audio > 0) out += " (" + std::to_string(without_audio) + " without audio)";
  return out;
}

int run_build(const BuildFlags& flags) {
  DatasetOptions options;
  options.windows = {flags.fps, flags.window, flags.step, flags.min_words};
  options.root = *parse_root_mode(flags.root);
  options.mirror = flags.mirror;
  options.strict = flags.strict;
  options.transcript = transcript_read_options(flags.transcript_flags);
  options.audio_rate = flags.audio_rate;
  options.audio_tolerance = flags.audio_tolerance;
  options.threads = flags.jobs;
  options.overwrite = flags.force;
  options.overwrite_remedy = "use --force to replace it";
  options.motion_only = flags.motion_only;
  options.motion_only_remedy = "use --motion-only to build windows of motion alone (enough to train a codec)";
  options.retarget_to = flags.retarget_to;
  options.retarget_remedy = "give --retarget-to SKELETON.bvh to retarget them onto one skeleton";
  if (!value_or_report(resolve_joint_subset(flags.joints), options.joints)) return kExitUsage;
  Expected<std::vector<TakeFiles>> takes = find_takes(flags.input);
  if (!takes) {
    std::cerr << takes.error().to_string() << '\n';
    return kExitInputError;
  }
  ProgressLine progress("dataset", static_cast<int>(takes->size() * (flags.mirror ? 2 : 1)), "takes");
  int skipped = 0;
  Expected<DatasetReport> report = build_dataset(*takes, flags.output, options, [&](const TakeReport& take) {
    for (const std::string& w : take.warnings) std::cerr << "\n" << w << '\n';
    if (!take.ok) {
      ++skipped;
      std::cerr << "\n" << take.error << " (take " << take.name << " skipped)\n";
    }
    progress.step();
  });
  progress.finish();
  if (!report) {
    std::cerr << report.error().to_string() << '\n';
    return report.error().file == flags.output ? kExitOutputError : kExitInputError;
  }
  const std::size_t total = report->windows_kept + report->windows_dropped;
  std::printf("dataset: %s\n", flags.output.c_str());
  std::printf("takes:   %s\n", take_counts(*report).c_str());
  if (report->motion_only)
    std::printf("windows: %zu kept, %zu dropped, %d features each\n", report->windows_kept, report->windows_dropped,
                report->feature_size);
  else
    std::printf("windows: %zu kept, %zu dropped (%.1f %% with fewer than %d words), %d features each\n",
                report->windows_kept, report->windows_dropped,
                total > 0 ? 100.0 * static_cast<double>(report->windows_dropped) / static_cast<double>(total) : 0.0,
                flags.min_words, report->feature_size);
  return skipped > 0 ? kExitInputError : kExitOk;
}

int run_info(const std::string& dir) {
  Expected<DatasetSummary> s = read_dataset_summary(dir);
  if (!s) {
    std::cerr << s.error().to_string() << '\n';
    return kExitInputError;
  }
  std::printf("dataset:   %s (format version %d)\n", dir.c_str(), s->version);
  std::printf("options:   %s\n", s->options.c_str());
  std::printf("takes:     %d", s->takes);
  for (const auto& [split, n] : s->takes_per_split) std::printf("  %s %d", split.c_str(), n);
  std::printf("; %d skipped\n", s->skipped_takes);
  if (!s->has_speech) std::printf("parts:     motion only (no audio, no words: for a codec, not a prior)\n");
  else std::printf("parts:     motion, audio, words (%d take(s) with audio but no transcript)\n", s->audio_only_takes);
  for (const std::string& why : s->skipped) std::printf("  skipped %s\n", why.c_str());
  std::printf("speakers:  ");
  for (const auto& [speaker, n] : s->takes_per_speaker) std::printf("%s (%d)  ", speaker.empty() ? "unknown" : speaker.c_str(), n);
  std::printf("\nmotion:    %.3f hours in the takes\n", s->motion_hours);
  const std::size_t total = s->windows_kept + s->windows_dropped;
  std::printf("windows:   %zu kept (%.3f window-hours), %zu dropped (%.1f %%)\n", s->windows_kept, s->window_hours,
              s->windows_dropped, total ? 100.0 * static_cast<double>(s->windows_dropped) / static_cast<double>(total) : 0.0);
  std::printf("words per kept window:\n");
  int most = 1;
  for (const auto& [words, n] : s->words_per_window) most = std::max(most, n);
  for (const auto& [words, n] : s->words_per_window)
    std::printf("  %3d %6d %s\n", words, n, std::string(static_cast<std::size_t>(40.0 * n / most + 0.5), '#').c_str());
  std::printf("features:  %d per frame (%zu joints x 6%s)\n", s->feature_size, s->joints.size(),
              s->feature_size > static_cast<int>(s->joints.size()) * 6 ? " + root trajectory" : "");
  if (!s->mean.empty()) {
    const auto [mean_lo, mean_hi] = std::minmax_element(s->mean.begin(), s->mean.end());
    const auto [std_lo, std_hi] = std::minmax_element(s->std.begin(), s->std.end());
    std::printf("           mean %.3f..%.3f, std %.3f..%.3f (training split)\n", *mean_lo, *mean_hi, *std_lo, *std_hi);
  }
  return kExitOk;
}

}  // namespace

void add_dataset_command(CLI::App& app, Runner& run) {
  CLI::App* cmd = app.add_subcommand("dataset", "Build training datasets from takes of speech and motion, and describe them.");
  cmd->require_subcommand(1);
  auto flags = std::make_shared<BuildFlags>();
  CLI::App* build = cmd->add_subcommand(
      "build", "Clean every take of a GENEA-style folder (BVH + TSV/JSON/TextGrid transcript + WAV) into windows of features, "
               "audio and word ids: resampled, joint subset, root mode, windows with too few words dropped.");
  build->footer(
      "Input layout: DIR/{trn,val}/{bvh,tsv,wav}/NAME.* (any split names); NAME.bvh, NAME.tsv and NAME.wav in one\n"
      "folder (split 'trn'); or BEAT's speaker folders, DIR/1/1_wayne_0_1_1.{bvh,TextGrid,wav} (speaker from the name\n"
      "or the folder; BEAT's .json, .csv and .txt annotations are not read). A transcript may be NAME.tsv,\n"
      "NAME.TextGrid (Praat) or NAME.json. Speakers come from metadata CSV files (fname,has_finger,speaker_id) in DIR\n"
      "or a split. Every take must have the first take's skeleton (after --joints): takes of another rig or rest\n"
      "pose are refused, or with --retarget-to SKELETON.bvh retargeted onto that skeleton first (as bvhtok retarget\n"
      "does; takes already on it are kept as they are).\n"
      "Output: windows.npy (N x window x P float32), audio.npy (N x samples int16), word_ids.npy (N x window int32),\n"
      "mean.npy, std.npy, vocab.json, index.json, skeletons/; see data-spec/dataset.md. A broken take is reported and\n"
      "skipped (exit code 1 at the end), or fatal with --strict. The directory appears only when complete.\n"
      "A take needs its audio; one without a transcript keeps all its windows and conditions on audio alone.\n"
      "Motion without speech: --motion-only reads only the BVH files and writes windows.npy, mean.npy, std.npy,\n"
      "index.json and skeletons/, which codec train, tokenize and codec eval use (prior train needs speech).\n\n"
      "Examples:\n"
      "  bvhtok dataset build genea2022 -o data/upper --joints twh-upper\n"
      "  bvhtok dataset build my_mocap/ -o data/mocap --joints twh-upper --motion-only   (a folder of BVH files)\n"
      "  bvhtok dataset build beat_english_v0.2.1 -o data/beat --joints beat-upper-fingers   (BEAT, 120 fps -> 20)\n"
      "  bvhtok dataset build mixed/ -o data/mixed --joints twh-upper --retarget-to genea_rest.bvh   (several rigs)\n"
      "  bvhtok dataset build takes/ -o data/full --joints twh-full --root velocity --mirror --jobs 2");
  build->add_option("input", flags->input, "Folder of takes")->required()->check(kInputFolder);
  build->add_option("-o,--output", flags->output, "Dataset directory to create")->required();
  build->add_option("--joints", flags->joints, "Joint subset: a preset (" + joint_preset_list() + ") or a YAML file")->required();
  build->add_option("--fps", flags->fps, "Frame rate of the windows (default 20)")->check(kFrameRate);
  build->add_option("--window", flags->window, "Window length in frames (default 64)")->check(CLI::PositiveNumber);
  build->add_option("--step", flags->step, "Frames between window starts (default 10)")->check(CLI::PositiveNumber);
  build->add_option("--min-words", flags->min_words, "Drop windows with fewer words (default 2; 0 keeps all)")->check(CLI::NonNegativeNumber);
  build->add_option("--root", flags->root, "Root handling: keep (default), fix or velocity")->check(CLI::IsMember({"keep", "fix", "velocity"}));
  build->add_flag("--mirror", flags->mirror, "Also add every take mirrored left/right");
  build->add_option("--audio-rate", flags->audio_rate, "Sample rate of the stored audio in Hz (default 16000)")->check(kAudioRate);
  build->add_option("--audio-tolerance", flags->audio_tolerance,
                    "Seconds of audio/motion length difference accepted without a warning (default 1)")->check(CLI::NonNegativeNumber);
  add_transcript_flags(*build, flags->transcript_flags);
  build->add_flag("--motion-only", flags->motion_only,
                  "Windows of motion alone, from BVH files without audio or transcripts: enough to train a codec "
                  "(prior train refuses such a dataset)");
  build->add_option("--retarget-to", flags->retarget_to,
                    "Retarget every take of another skeleton onto this one (a BVH; its first frame, or its OFFSETs, the "
                    "rest pose) before cleaning")
      ->check(kInputFile);
  build->add_flag("--strict", flags->strict, "Stop at the first broken take (and at audio/motion length mismatches)");
  build->add_flag("--force", flags->force, "Replace the output directory if it exists");
  build->add_option("-j,--jobs", flags->jobs, "Takes cleaned in parallel (default: one per core)");
  build->callback([&run, flags] { run = [flags] { return run_build(*flags); }; });

  auto dir = std::make_shared<std::string>();
  CLI::App* info = cmd->add_subcommand("info", "Describe a dataset: takes, splits, speakers, hours, windows kept and "
                                               "dropped, words per window, feature statistics.");
  info->footer("Example:\n  bvhtok dataset info data/upper");
  info->add_option("dataset", *dir, "Dataset directory")->required()->check(kInputFolder);
  info->callback([&run, dir] { run = [dir] { return run_info(*dir); }; });
}

}  // namespace bvhtok::cli
