// `bvhtok eval train-fgd`: trains the feature extractor of the Frechet Gesture Distance on natural
// motion and writes it as an FGD model file (data-spec/fgd-model.md), reached through the registry.
#include <algorithm>
#include <cstdio>
#include <thread>

#include "bvhtok/pipeline/fgd_model.hpp"
#include "bvhtok/pipeline/gesture_eval.hpp"
#include "bvhtok/skeleton/joint_subset.hpp"
#include "commands.hpp"
#include "progress.hpp"

namespace bvhtok::cli {

namespace {

struct FgdTrainFlags {
  std::vector<std::string> inputs, plugins;
  std::string output, joints, embedder = "fgd-conv", config;
  double fps = 20;
  std::vector<int> chunks{30, 60, 90};
  std::string preset;  ///< an eval preset's rate, joints and chunk lengths (genea2022)
  long steps = 3000;
  unsigned seed = 0, threads = std::max(1u, std::thread::hardware_concurrency());
};

int run_fgd_train(const FgdTrainFlags& flags) {
  std::vector<std::string> inputs = flags.inputs;
  inputs.push_back(flags.config);
  if (!outputs_writable({flags.output}, inputs)) return kExitOutputError;
  if (int code = load_requested_plugins(flags.plugins); code != kExitOk) return code;
  FgdTrainRequest request;
  request.inputs = flags.inputs;
  request.embedder = flags.embedder;
  request.fps = flags.fps;
  request.chunk_frames = flags.chunks;
  request.options.steps = flags.steps;
  request.options.seed = flags.seed;
  request.options.threads = flags.threads;
  if (!flags.joints.empty()) {
    JointSubset subset;
    if (!value_or_report(resolve_joint_subset(flags.joints), subset)) return kExitUsage;
    request.joints = subset.joints;
  }
  if (const GestureEvalPreset* preset = flags.preset.empty() ? nullptr : find_gesture_eval_preset(flags.preset)) {
    request.fps = preset->fps;
    request.chunk_frames = preset->fgd_chunk_frames;
    request.joints = preset->joints;
  }
  if (!read_config_file(flags.config, request.config_yaml)) return kExitInputError;
  TrainingProgressLine line;
  double validation = -1;
  auto progress = [&](const EmbedderTrainProgress& p) {
    if (p.validation_loss >= 0) validation = p.validation_loss;
    if (!line.due(p.step, p.steps)) return;
    char details[96];
    int n = std::snprintf(details, sizeof details, "loss %.5f", p.loss);
    if (validation >= 0) std::snprintf(details + n, sizeof details - n, "  val %.5f", validation);
    line.draw(p.step, p.steps, details);
  };
  Expected<FgdModelFile> trained =
      train_fgd_model(request, progress, [](const std::string& note) { std::fprintf(stderr, "note: %s\n", note.c_str()); });
  name_config_file(trained, "embedder config", flags.config);
  FgdModelFile model;
  if (!value_or_report(std::move(trained), model)) return kExitInputError;
  if (!ok_or_report(write_fgd_model_file(flags.output, model))) return kExitOutputError;
  std::string chunks;
  for (int f : model.chunk_frames) chunks += (chunks.empty() ? "" : ", ") + std::to_string(f);
  std::printf("%s: FGD extractor %s, %ld steps on %d clip(s), %zu joints at %g fps, chunks of %s frames, %d features\n",
              flags.output.c_str(), model.embedder.c_str(), model.trained_steps, model.training_clips, model.joints.size(),
              model.fps, chunks.c_str(), model.feature_size);
  return kExitOk;
}

}  // namespace

void add_fgd_train_command(CLI::App& eval, Runner& run) {
  auto flags = std::make_shared<FgdTrainFlags>();
  CLI::App* cmd = eval.add_subcommand(
      "train-fgd", "Train the feature extractor of the Frechet Gesture Distance on natural motion (BVH files or folders).");
  cmd->footer(
      "The clips are resampled to --fps, their joints' world positions are cut into chunks of each --chunks length\n"
      "(stride half the length), made translation-free and scaled, and the extractor (fgd-conv: a small conv\n"
      "autoencoder; config schema in data-spec/fgd-model.md) learns to reconstruct them; its encoder's features are\n"
      "what `bvhtok eval --fgd MODEL --reference ...` compares. Train it on the natural motion of the dataset you\n"
      "evaluate on (e.g. the GENEA training set), with the joints your generated clips have. Every 10th chunk is\n"
      "held out; the progress line shows the training and validation reconstruction error (squared scaled units).\n\n"
      "Examples:\n"
      "  bvhtok eval train-fgd genea/trn/bvh -o genea-upper.fgd --joints twh-upper\n"
      "  bvhtok eval train-fgd takes/ -o fgd.model --chunks 34 --fps 15 --steps 5000\n"
      "  bvhtok eval train-fgd genea/trn/bvh -o genea2022.fgd --preset genea2022   (GENEA's 1, 2, 3 s at 30 fps)\n"
      "  bvhtok eval gen.bvh --reference genea/val/bvh/*.bvh --fgd genea-upper.fgd");
  cmd->add_option("inputs", flags->inputs, "BVH files or folders (searched recursively for *.bvh) of natural motion")->required();
  cmd->add_option("-o,--output", flags->output, "FGD model file to write")->required();
  CLI::Option* joints = cmd->add_option("--joints", flags->joints,
                  "Joints to read: a preset (" + joint_preset_list() + ") or a YAML file "
                  "(default: every joint of the first clip)");
  CLI::Option* fps = cmd->add_option("--fps", flags->fps, "Frame rate the clips are resampled to (default 20)")->check(kFrameRate);
  CLI::Option* chunks =
      cmd->add_option("--chunks", flags->chunks,
                      "Chunk lengths in frames at --fps, comma-separated (default 30,60,90: GENEA's lengths, which are "
                      "1, 2 and 3 s only at --fps 30)")
          ->delimiter(',')
          ->check(CLI::Range(4, 100000));
  std::string presets;
  for (const std::string& name : gesture_eval_preset_names()) {
    const GestureEvalPreset& p = *find_gesture_eval_preset(name);
    std::string lengths;
    for (int f : p.fgd_chunk_frames) lengths += (lengths.empty() ? "" : ",") + std::to_string(f);
    presets += (presets.empty() ? "" : "; ") + name + ": " + shortest_decimal(p.fps) + " fps, chunks " + lengths + ", its " +
               std::to_string(p.joints.size()) + " joints";
  }
  cmd->add_option("--preset", flags->preset, "Train for `bvhtok eval --preset NAME` (" + presets + ")")
      ->check(CLI::IsMember(gesture_eval_preset_names()))
      ->excludes(fps)
      ->excludes(chunks)
      ->excludes(joints);
  cmd->add_option("--steps", flags->steps, "Training steps (default 3000)")->check(CLI::PositiveNumber);
  cmd->add_option("--seed", flags->seed, "Random seed (default 0; bit-reproducible on one thread)");
  cmd->add_option("--threads", flags->threads, "Compute threads (default: all cores)")->check(CLI::PositiveNumber);
  cmd->add_option("--embedder", flags->embedder, "Registered embedder name (default fgd-conv)");
  cmd->add_option("--config", flags->config, "The embedder's YAML config")->check(kInputFile);
  cmd->add_option("--plugin", flags->plugins, "A plugin library to load first (repeatable; also BVHTOK_PLUGIN_PATH)")
      ->check(kInputFile);
  cmd->callback([&run, flags] { run = [flags] { return run_fgd_train(*flags); }; });
}

}  // namespace bvhtok::cli
