// `bvhtok eval IN.bvh [IN2.bvh ...] [--reference REF.bvh ...] [--audio IN.wav] [--seam-every N]
// [--fgd MODEL] [--json OUT.json]`: objective gesture metrics of BVH clips (data-spec/metrics.md).
// Not to be confused with `bvhtok codec eval` (reconstruction error of a codec model). The FGD
// extractor is reached through the registry, so only --fgd loads the torch plugins.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>

#include "bvhtok/base/files.hpp"
#include "bvhtok/pipeline/fgd_model.hpp"
#include "bvhtok/pipeline/gesture_eval.hpp"
#include "bvhtok/preview/plot.hpp"
#include "commands.hpp"

namespace bvhtok::cli {

namespace {

struct EvalCommandOptions {
  std::vector<std::string> inputs;
  std::vector<std::string> references;
  std::string audio;
  int seam_every = 0;
  int seam_first = 0;  ///< 0: the first seam is at seam_every
  std::string json;
  std::string plot;  ///< PNG of the histograms and per-joint jerk
  std::string fgd;   ///< FGD model file (bvhtok eval train-fgd)
  std::vector<std::string> plugins;
  int bins = 50;
  double velocity_max = 0;      ///< 0: chosen from the references' motion (or the inputs')
  double acceleration_max = 0;  ///< likewise
  double fps = 0;  ///< 0: each clip at its own rate
  std::string preset;  ///< a benchmark's definitions (genea2022)
};

std::string number(double v) {
  if (std::isnan(v)) return "-";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.4g", v);
  return buffer;
}

// The report as a table, one line per input, then the pooled FGD and the diversity.
void print_report(const GestureEvalRequest& request, const GestureEvalReport& report) {
  for (const std::string& note : report.notes) std::fprintf(stderr, "note: %s\n", note.c_str());
  const bool with_reference = !request.references.empty(), with_audio = !request.audio.empty(), with_seams = request.seam_every > 0;
  std::printf("%-32s %7s %12s %12s", "file", "frames", "jerk", "accel");
  if (with_reference) std::printf(" %9s %9s", "vel_H", "acc_H");
  // Chunk lengths are frames at the FGD model's rate: fgd30@20fps is 1.5 s, GENEA's fgd30 (at 30 fps) 1 s.
  const std::string at = request.fgd ? "@" + shortest_decimal(request.fgd->model().fps) + "fps" : "";
  for (int f : report.chunk_frames) std::printf(" %12s", ("fgd" + std::to_string(f) + at).c_str());
  if (with_seams) std::printf(" %9s", "seam");
  if (with_audio) std::printf(" %9s", "beat");
  std::printf("\n");
  for (const GestureClipResult& r : report.inputs) {
    std::printf("%-32s %7d %12s %12s", r.file.c_str(), r.clip.frames, number(r.jerk.mean).c_str(), number(r.acceleration.mean).c_str());
    if (r.velocity_hellinger)
      std::printf(" %9s %9s", number(*r.velocity_hellinger).c_str(), number(*r.acceleration_hellinger).c_str());
    for (double v : r.fgd) std::printf(" %12s", number(v).c_str());
    if (r.seam) std::printf(" %9s", number(r.seam->ratio).c_str());
    if (r.beat_alignment) std::printf(" %9s", number(*r.beat_alignment).c_str());
    std::printf("\n");
  }
  if (!report.pooled_fgd.empty()) {
    std::printf("FGD (all inputs pooled, against the pooled reference):");
    for (std::size_t i = 0; i < report.pooled_fgd.size(); ++i)
      std::printf(" %d frames %s%s", report.chunk_frames[i], number(report.pooled_fgd[i]).c_str(), i + 1 < report.pooled_fgd.size() ? "," : "");
    std::printf("\n");
  }
  if (report.pooled_velocity_hellinger)
    std::printf("Hellinger (all inputs pooled, against the pooled reference): velocity %s, acceleration %s\n",
                number(*report.pooled_velocity_hellinger).c_str(), number(*report.pooled_acceleration_hellinger).c_str());
  if (report.diversity) std::printf("diversity (mean pairwise joint distance): %s units\n", number(*report.diversity).c_str());
  for (const DiversityGroup& g : report.diversity_groups)
    std::printf("diversity of the %zu inputs with %d joints (%s, ...): %s units\n", g.files.size(), g.joints,
                g.files.front().c_str(), number(g.diversity).c_str());
}

int run_eval(EvalCommandOptions o) {
  for (std::vector<std::string>* files : {&o.inputs, &o.references})
    if (!value_or_report(bvh_files_in(*files), *files)) return kExitInputError;
  std::vector<std::string> inputs = o.inputs;
  inputs.insert(inputs.end(), o.references.begin(), o.references.end());
  inputs.insert(inputs.end(), {o.audio, o.fgd});
  if (!outputs_writable({o.json, o.plot}, inputs)) return kExitOutputError;
  if (o.inputs.empty()) {
    std::cerr << "bvhtok eval: give the BVH clips to evaluate (or a subcommand: train-fgd); see bvhtok eval --help\n";
    return kExitUsage;
  }
  if (!o.fgd.empty() && o.references.empty()) {
    std::cerr << "bvhtok eval: --fgd compares with reference motion: give it with --reference\n";
    return kExitUsage;
  }
  std::optional<FgdExtractor> extractor;
  if (!o.fgd.empty()) {
    if (int code = load_requested_plugins(o.plugins); code != kExitOk) return code;
    extractor.emplace();
    if (!value_or_report(FgdExtractor::load(o.fgd), *extractor)) return kExitInputError;
  }
  GestureEvalRequest request{o.inputs, o.references, o.audio, o.seam_every, o.seam_first,
                             extractor ? &*extractor : nullptr, o.fgd, o.bins, o.velocity_max, o.acceleration_max, o.fps, {}};
  if (!o.preset.empty()) apply_gesture_eval_preset(*find_gesture_eval_preset(o.preset), request);
  Expected<GestureEvalReport> report =
      evaluate_gestures(request, [](const Error& e) { std::cerr << e.to_string("warning") << '\n'; });
  if (!report) {
    std::cerr << report.error().to_string() << '\n';
    return kExitInputError;
  }
  print_report(request, *report);
  if (!o.json.empty()) {
    if (!ok_or_report(write_file_atomically(o.json, gesture_report_json(request, *report)))) return kExitOutputError;
    std::printf("wrote %s\n", o.json.c_str());
  }
  if (!o.plot.empty()) {
    const preview::Image picture = preview::plot_charts(gesture_report_charts(request, *report));
    if (!ok_or_report(preview::write_png(o.plot, picture))) return kExitOutputError;
    std::printf("wrote %s\n", o.plot.c_str());
  }
  return kExitOk;
}

}  // namespace

void add_eval_command(CLI::App& app, Runner& run) {
  auto options = std::make_shared<EvalCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "eval", "Objective gesture metrics of BVH clips: jerk, acceleration, Hellinger distances of speed histograms against "
              "reference motion, seam jerk ratio, beat alignment with speech onsets, diversity. (For a codec's "
              "reconstruction error see `bvhtok codec eval`.)");
  cmd->footer(
      "Examples:\n"
      "  bvhtok eval take.bvh                                        # jerk and acceleration\n"
      "  bvhtok eval gen.bvh --reference real1.bvh real2.bvh         # Hellinger distances vs pooled reference\n"
      "  bvhtok eval gen20fps.bvh --fps 30                           # jerk as GENEA measures it (at 30 fps)\n"
      "  bvhtok eval system/*.bvh --reference genea/val/bvh --preset genea2022   # GENEA 2022's definitions\n"
      "  bvhtok eval gen.bvh --audio speech.wav --seam-every 54      # beat alignment and seam jerk ratio\n"
      "  bvhtok eval gen.bvh --seam-every 54 --seam-first 64         # seams of bvhtok generate --stitch paper\n"
      "  bvhtok eval s1.bvh s2.bvh s3.bvh --json eval.json           # several samples: diversity too\n"
      "  bvhtok eval gen.bvh --reference real.bvh --plot eval.png    # histograms and per-joint jerk as a picture\n"
      "  bvhtok eval train-fgd genea/trn/bvh --joints twh-upper -o upper.fgd   # train the FGD feature extractor\n"
      "  bvhtok eval gen*.bvh --reference genea/val/bvh --fgd upper.fgd        # FGD per clip and pooled\n"
      "Definitions and units: data-spec/metrics.md.");
  cmd->add_option("inputs", options->inputs, "BVH clips to evaluate (or folders: every *.bvh in them)");
  cmd->add_option("--reference", options->references,
                  "Reference BVH clips or folders (pooled) for the histogram distances and FGD");
  cmd->add_option("--fgd", options->fgd, "FGD model file (bvhtok eval train-fgd): also the Frechet Gesture Distance of "
                                         "each input and of all inputs pooled against the reference, per chunk length")
      ->check(kInputFile);
  cmd->add_option("--plugin", options->plugins, "A plugin library to load first, e.g. one with another embedder (repeatable)")
      ->check(kInputFile);
  cmd->add_option("--audio", options->audio, "Speech audio (WAV) for beat alignment");
  cmd->add_option("--seam-first", options->seam_first, "Frame of the first seam (default: the spacing)")
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--seam-every", options->seam_every, "Seam spacing in frames for the seam jerk ratio (e.g. 10 or 54)")
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--json", options->json, "Also write the report as JSON here (atomically)");
  cmd->add_option("--plot", options->plot, "Also draw the speed and acceleration histograms (inputs and the pooled "
                                           "reference) and the per-joint jerk bars to this PNG");
  CLI::Option* fps = cmd->add_option("--fps", options->fps,
                  "Resample every clip (inputs and references) to this rate before measuring, as GENEA measures at 30; "
                  "seam frames then count at this rate (default: each clip at its own rate)")
      ->check(kFrameRate);
  CLI::Option* bins = cmd->add_option("--bins", options->bins, "Histogram bins (default 50)")->check(CLI::Range(1, 100000));
  CLI::Option* velocity_max =
      cmd->add_option("--velocity-max", options->velocity_max, "Upper edge of the speed histogram, units/s (default: the references' 99th percentile, or the "
                      "inputs' without references, rounded up to 1, 2, 2.5 or 5 x 10^k)")
          ->check(CLI::PositiveNumber);
  CLI::Option* acceleration_max = cmd->add_option("--acceleration-max", options->acceleration_max,
                                                  "Upper edge of the acceleration histogram, units/s^2 (default: chosen as --velocity-max's)")
                                      ->check(CLI::PositiveNumber);
  std::string presets = "Measure as a benchmark did:";
  for (const std::string& name : gesture_eval_preset_names())
    presets += " " + name + " (" + find_gesture_eval_preset(name)->description + ")";
  cmd->add_option("--preset", options->preset, presets + "; it fixes --fps, the joints and the histogram bins")
      ->check(CLI::IsMember(gesture_eval_preset_names()))
      ->excludes(fps)
      ->excludes(bins)
      ->excludes(velocity_max)
      ->excludes(acceleration_max);
  add_fgd_train_command(*cmd, run);
  cmd->callback([&run, options, cmd] {
    if (cmd->got_subcommand("train-fgd")) return;
    run = [options] { return run_eval(*options); };
  });
}

}  // namespace bvhtok::cli
