// `bvhtok eval IN.bvh [IN2.bvh ...] [--reference REF.bvh ...] [--audio IN.wav] [--seam-every N]
// [--fgd MODEL] [--json OUT.json]`: objective gesture metrics of BVH clips (data-spec/metrics.md).
// Not to be confused with `bvhtok codec eval` (reconstruction error of a codec model). The FGD
// extractor is reached through the registry, so only --fgd loads the torch plugins.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <nlohmann/json.hpp>

#include "bvhtok/audio/audio.hpp"
#include "bvhtok/metrics/beats.hpp"
#include "bvhtok/metrics/frechet.hpp"
#include "bvhtok/metrics/metrics.hpp"
#include "bvhtok/plugins/fgd_model.hpp"
#include "bvhtok/skeleton/atomic_file.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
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
  double velocity_max = metrics::default_velocity_bins().max;
  double acceleration_max = metrics::default_acceleration_bins().max;
};

// Reads a BVH clip and its joint positions; prints the error (file:line:column) on failure.
bool load_clip(const std::string& path, Bvh& bvh, metrics::JointPositions& out) {
  BvhReadOptions read;
  read.on_warning = [](const Error& e) { std::cerr << e.to_string("warning") << '\n'; };
  if (!value_or_report(read_bvh(path, read), bvh)) return false;
  if (bvh.frames < 4) {
    std::cerr << Error{path, 0, 0, "the clip has " + std::to_string(bvh.frames) + " frames; the metrics need at least 4"}.to_string() << '\n';
    return false;
  }
  out = metrics::joint_positions(bvh);
  return true;
}

std::string number(double v) {
  if (std::isnan(v)) return "-";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.4g", v);
  return buffer;
}

// FGD features of clips, one matrix per chunk length of the model, rows of all clips stacked.
struct FgdFeatures {
  std::vector<Eigen::MatrixXd> by_length;
  void append(const std::vector<Eigen::MatrixXd>& features) {
    if (by_length.empty()) {
      by_length = features;
      return;
    }
    for (std::size_t i = 0; i < features.size(); ++i) {
      Eigen::MatrixXd& all = by_length[i];
      all.conservativeResize(all.rows() + features[i].rows(), Eigen::NoChange);
      all.bottomRows(features[i].rows()) = features[i];
    }
  }
  /// Appends the features of `bvh` (read from `path`); prints the error and returns false on failure.
  bool add(const FgdExtractor& extractor, const Bvh& bvh, const std::string& path) {
    std::vector<Eigen::MatrixXd> features;
    if (!value_or_report(extractor.features(bvh, path), features)) return false;
    append(features);
    return true;
  }
};

// The FGD of `features` against `reference` per chunk length; NaN where either has fewer than 2 chunks.
std::vector<double> fgd_values(const FgdFeatures& features, const FgdFeatures& reference) {
  std::vector<double> out;
  for (std::size_t i = 0; i < features.by_length.size(); ++i) {
    const Eigen::MatrixXd &a = features.by_length[i], &b = reference.by_length[i];
    out.push_back(a.rows() < 2 || b.rows() < 2 ? std::nan("")
                                               : metrics::frechet_distance(metrics::gaussian_stats(a), metrics::gaussian_stats(b)));
  }
  return out;
}

nlohmann::ordered_json by_chunk_length(const std::vector<int>& chunk_frames, const std::vector<double>& values) {
  nlohmann::ordered_json out = nlohmann::ordered_json::object();
  for (std::size_t i = 0; i < values.size(); ++i) out[std::to_string(chunk_frames[i])] = values[i];
  return out;
}

nlohmann::ordered_json per_joint(const metrics::JointPositions& clip, const std::vector<double>& values) {
  nlohmann::ordered_json out = nlohmann::ordered_json::object();
  for (std::size_t j = 0; j < values.size(); ++j) out[clip.names[j]] = values[j];
  return out;
}

int run_eval(EvalCommandOptions o) {
  for (std::vector<std::string>* files : {&o.inputs, &o.references})
    if (!value_or_report(bvh_files_in(*files), *files)) return kExitInputError;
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
  const bool with_fgd = extractor.has_value();
  std::vector<metrics::JointPositions> clips(o.inputs.size());
  std::vector<FgdFeatures> input_features(o.inputs.size());
  FgdFeatures pooled_features, reference_features;
  for (std::size_t i = 0; i < o.inputs.size(); ++i) {
    Bvh bvh;
    if (!load_clip(o.inputs[i], bvh, clips[i])) return kExitInputError;
    if (with_fgd) {
      if (!input_features[i].add(*extractor, bvh, o.inputs[i])) return kExitInputError;
      pooled_features.append(input_features[i].by_length);  // each input's features are computed once
    }
  }
  const metrics::HistogramOptions velocity_bins{o.bins, o.velocity_max};
  const metrics::HistogramOptions acceleration_bins{o.bins, o.acceleration_max};
  metrics::Histogram reference_velocity(velocity_bins), reference_acceleration(acceleration_bins);
  for (const std::string& path : o.references) {
    metrics::JointPositions clip;
    Bvh bvh;
    if (!load_clip(path, bvh, clip)) return kExitInputError;
    if (with_fgd && !reference_features.add(*extractor, bvh, path)) return kExitInputError;
    metrics::accumulate(reference_velocity, clip, 1);
    metrics::accumulate(reference_acceleration, clip, 2);
  }
  std::vector<double> onsets;
  if (!o.audio.empty()) {
    Audio audio;
    if (!value_or_report(read_audio_at(o.audio), audio)) return kExitInputError;
    onsets = metrics::audio_onsets(audio);
  }
  for (std::size_t i = 1; i < clips.size(); ++i)
    if (clips[i].joints != clips[0].joints) {
      std::cerr << Error{o.inputs[i], 0, 0, "has " + std::to_string(clips[i].joints) + " joints but " + o.inputs[0] + " has " +
                                            std::to_string(clips[0].joints) + ": diversity needs clips of one skeleton"}.to_string()
                << '\n';
      return kExitInputError;
    }

  const bool with_reference = !o.references.empty(), with_audio = !o.audio.empty(), with_seams = o.seam_every > 0;
  nlohmann::ordered_json report;
  report["units"] = {{"position", "file units (cm for GENEA)"}, {"jerk", "units/s^3"}, {"acceleration", "units/s^2"},
                     {"diversity", "units"}};
  report["options"] = {{"bins", o.bins}, {"velocity_max", o.velocity_max}, {"acceleration_max", o.acceleration_max},
                       {"seam_every", o.seam_every}, {"seam_first", o.seam_first > 0 ? o.seam_first : o.seam_every}};
  report["references"] = o.references;
  if (with_audio) report["audio"] = {{"file", o.audio}, {"onsets", onsets.size()}};
  const std::vector<int> chunk_frames = with_fgd ? extractor->model().chunk_frames : std::vector<int>{};
  if (with_fgd) {
    nlohmann::ordered_json reference_chunks = nlohmann::ordered_json::object();
    for (std::size_t i = 0; i < chunk_frames.size(); ++i) {
      const long rows = static_cast<long>(reference_features.by_length[i].rows());
      reference_chunks[std::to_string(chunk_frames[i])] = rows;
      if (rows <= extractor->model().feature_size)
        std::fprintf(stderr, "note: the reference has %ld chunks of %d frames for %d features: too few for a full-rank "
                             "covariance, so that FGD is a rough estimate (use more reference motion)\n",
                     rows, chunk_frames[i], extractor->model().feature_size);
    }
    report["fgd_model"] = {{"file", o.fgd}, {"embedder", extractor->model().embedder}, {"chunk_frames", chunk_frames},
                           {"reference_chunks", reference_chunks}};
  }
  std::printf("%-32s %7s %12s %12s", "file", "frames", "jerk", "accel");
  if (with_reference) std::printf(" %9s %9s", "vel_H", "acc_H");
  for (int f : chunk_frames) std::printf(" %9s", ("fgd" + std::to_string(f)).c_str());
  if (with_seams) std::printf(" %9s", "seam");
  if (with_audio) std::printf(" %9s", "beat");
  std::printf("\n");
  nlohmann::ordered_json inputs = nlohmann::ordered_json::array();
  preview::Chart speed_chart, acceleration_chart, jerk_chart;
  speed_chart.title = "JOINT SPEED (UNITS/S)";
  speed_chart.x_max = o.velocity_max;
  acceleration_chart.title = "JOINT ACCELERATION (UNITS/S^2)";
  acceleration_chart.x_max = o.acceleration_max;
  jerk_chart.kind = preview::Chart::Kind::Bars;
  jerk_chart.title = "MEAN JERK PER JOINT (UNITS/S^3)";
  jerk_chart.categories = clips[0].names;
  for (std::size_t i = 0; i < clips.size(); ++i) {
    const metrics::JointPositions& clip = clips[i];
    const metrics::DerivativeStats j = metrics::jerk(clip), a = metrics::acceleration(clip);
    nlohmann::ordered_json entry = {{"file", o.inputs[i]}, {"frames", clip.frames}, {"fps", clip.fps}, {"joints", clip.joints},
                            {"jerk", j.mean}, {"acceleration", a.mean}, {"jerk_per_joint", per_joint(clip, j.per_joint)},
                            {"acceleration_per_joint", per_joint(clip, a.per_joint)}};
    std::printf("%-32s %7d %12s %12s", o.inputs[i].c_str(), clip.frames, number(j.mean).c_str(), number(a.mean).c_str());
    metrics::Histogram v(velocity_bins), acc(acceleration_bins);
    metrics::accumulate(v, clip, 1);
    metrics::accumulate(acc, clip, 2);
    const std::string name = base_name(o.inputs[i]);
    speed_chart.series.push_back({name, v.counts});
    acceleration_chart.series.push_back({name, acc.counts});
    jerk_chart.series.push_back({name, j.per_joint});
    if (with_reference) {
      const double hv = metrics::hellinger_distance(v.counts, reference_velocity.counts);
      const double ha = metrics::hellinger_distance(acc.counts, reference_acceleration.counts);
      entry["velocity_hellinger"] = hv;
      entry["acceleration_hellinger"] = ha;
      std::printf(" %9s %9s", number(hv).c_str(), number(ha).c_str());
    }
    if (with_fgd) {
      const std::vector<double> fgd = fgd_values(input_features[i], reference_features);
      entry["fgd"] = by_chunk_length(chunk_frames, fgd);
      for (double v : fgd) std::printf(" %9s", number(v).c_str());
    }
    if (with_seams) {
      const metrics::SeamRatio s = metrics::seam_jerk_ratio(clip, o.seam_every, o.seam_first);
      entry["seam_jerk_ratio"] = s.ratio;
      entry["seam_jerk"] = s.seam;
      entry["non_seam_jerk"] = s.elsewhere;
      std::printf(" %9s", number(s.ratio).c_str());
    }
    if (with_audio) {
      const std::vector<int> beats = metrics::motion_beats(clip);
      const double score = metrics::beat_alignment(beats, clip.fps, onsets);
      entry["beat_alignment"] = score;
      entry["motion_beats"] = beats.size();
      std::printf(" %9s", number(score).c_str());
    }
    std::printf("\n");
    inputs.push_back(std::move(entry));
  }
  report["inputs"] = std::move(inputs);
  if (with_fgd) {
    const std::vector<double> fgd = fgd_values(pooled_features, reference_features);
    report["fgd"] = by_chunk_length(chunk_frames, fgd);
    std::printf("FGD (all inputs pooled, against the pooled reference):");
    for (std::size_t i = 0; i < fgd.size(); ++i) std::printf(" %d frames %s%s", chunk_frames[i], number(fgd[i]).c_str(), i + 1 < fgd.size() ? "," : "");
    std::printf("\n");
  }
  if (clips.size() > 1) {
    std::vector<const metrics::JointPositions*> pointers;
    for (const auto& c : clips) pointers.push_back(&c);
    const double d = metrics::diversity(pointers);
    report["diversity"] = d;
    std::printf("diversity (mean pairwise joint distance): %s units\n", number(d).c_str());
  }
  if (!o.json.empty()) {
    if (!ok_or_report(write_file_atomically(o.json, report.dump(2) + "\n"))) return kExitOutputError;
    std::printf("wrote %s\n", o.json.c_str());
  }
  if (!o.plot.empty()) {
    if (with_reference) {
      speed_chart.series.push_back({"reference", reference_velocity.counts});
      acceleration_chart.series.push_back({"reference", reference_acceleration.counts});
    }
    const preview::Image picture = preview::plot_charts({speed_chart, acceleration_chart, jerk_chart});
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
      ->check(CLI::ExistingFile);
  cmd->add_option("--plugin", options->plugins, "A plugin library to load first, e.g. one with another embedder (repeatable)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--audio", options->audio, "Speech audio (WAV) for beat alignment");
  cmd->add_option("--seam-first", options->seam_first, "Frame of the first seam (default: the spacing)")
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--seam-every", options->seam_every, "Seam spacing in frames for the seam jerk ratio (e.g. 10 or 54)")
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--json", options->json, "Also write the report as JSON here (atomically)");
  cmd->add_option("--plot", options->plot, "Also draw the speed and acceleration histograms (inputs and the pooled "
                                           "reference) and the per-joint jerk bars to this PNG");
  cmd->add_option("--bins", options->bins, "Histogram bins (default 50)")->check(CLI::Range(1, 100000));
  cmd->add_option("--velocity-max", options->velocity_max, "Upper edge of the speed histogram, units/s (default 500)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--acceleration-max", options->acceleration_max,
                  "Upper edge of the acceleration histogram, units/s^2 (default 10000)")
      ->check(CLI::PositiveNumber);
  add_fgd_train_command(*cmd, run);
  cmd->callback([&run, options, cmd] {
    if (cmd->got_subcommand("train-fgd")) return;
    run = [options] { return run_eval(*options); };
  });
}

}  // namespace bvhtok::cli
