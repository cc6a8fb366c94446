// `bvhtok generate`: gestures for a speech recording, through a codec and a prior from the registry.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "bvhtok/audio/audio.hpp"
#include "bvhtok/motion/dataset.hpp"
#include "bvhtok/motion/transcript.hpp"
#include "bvhtok/pipeline/codec_model.hpp"
#include "bvhtok/pipeline/generate.hpp"
#include "bvhtok/pipeline/prior_model.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/skeleton/bvh_writer.hpp"
#include "bvhtok/interchange/character_file.hpp"
#include "bvhtok/skeleton/retarget.hpp"
#include "commands.hpp"
#include "transcript_flags.hpp"

namespace bvhtok::cli {

namespace {

struct GenerateFlags {
  std::string codec, prior, audio, transcript, output, template_bvh, target, stitch = "blend";
  std::string precision;  ///< --precision of the codec's decoding: fp32, bf16 or empty (the model's)
  std::vector<std::string> plugins;
  GenerateOptions options;
  bool stream = false;
  TranscriptFlags transcript_flags;
};

// OUT.bvh for one take; OUT_1.bvh, OUT_2.bvh, ... for several.
std::string take_path(const std::string& output, int take, int takes) {
  if (takes == 1) return output;
  const std::filesystem::path p(output);
  return (p.parent_path() / (p.stem().string() + "_" + std::to_string(take + 1) + p.extension().string())).string();
}

void print_latency(const std::vector<double>& seconds, double window_step_seconds) {
  if (seconds.empty()) return;
  double sum = 0, worst = 0;
  for (double s : seconds) {
    sum += s;
    worst = std::max(worst, s);
  }
  std::fprintf(stderr, "%zu windows: latency per window %.1f ms mean, %.1f ms max (a window adds %.2f s of motion)\n",
               seconds.size(), 1e3 * sum / static_cast<double>(seconds.size()), 1e3 * worst, window_step_seconds);
}

struct Loaded {
  ModelFile codec_model;
  std::unique_ptr<Codec> codec;
  PriorFile prior_file;
  std::unique_ptr<Prior> prior;
  Audio audio;
  Transcript transcript;
  bool has_transcript = false;
  DatasetOptions dataset;
  Bvh template_bvh;
  Bvh target;  ///< --target: the character the takes are retargeted onto
  GestureModels models() const { return {&codec_model, codec.get(), &prior_file, prior.get()}; }
};

int load(const GenerateFlags& f, Loaded& l) {
  if (int code = load_requested_plugins(f.plugins); code != kExitOk) return code;
  if (!value_or_report(read_prior_file(f.prior), l.prior_file)) return kExitInputError;
  if (!ok_or_report(check_prior_codec(l.prior_file, f.prior, f.codec))) return kExitInputError;
  if (!value_or_report(read_model_file(f.codec), l.codec_model)) return kExitInputError;
  if (!value_or_report(codec_from_model(l.codec_model, f.codec, precision_flag(f.precision)), l.codec)) return kExitInputError;
  if (!value_or_report(prior_from_file(l.prior_file, f.prior), l.prior)) return kExitInputError;
  if (!value_or_report(read_audio_at(f.audio, l.prior_file.audio_rate), l.audio)) return kExitInputError;
  if (!f.transcript.empty()) {
    if (!value_or_report(read_transcript(f.transcript, transcript_read_options(f.transcript_flags)), l.transcript)) return kExitInputError;
    l.has_transcript = true;
  }
  if (!value_or_report(dataset_options_from_json(l.codec_model.dataset_options), l.dataset)) return kExitInputError;
  if (!f.template_bvh.empty() && !value_or_report(read_bvh(f.template_bvh), l.template_bvh)) return kExitInputError;
  if (!f.target.empty() && !value_or_report(read_character_skeleton(f.target), l.target)) return kExitInputError;
  return kExitOk;
}

int run_stream(const GenerateFlags& f, Loaded& l) {
  if (l.dataset.root == RootMode::Velocity) {
    std::cerr << f.codec << ": error: --stream needs a codec whose dataset keeps or fixes the root (this one models root "
                            "velocity, which must be integrated over the whole take); generate without --stream\n";
    return kExitUsage;
  }
  std::vector<std::string> notes;
  const Transcript words = condition_words(l.has_transcript ? &l.transcript : nullptr, l.audio, l.prior_file, notes);
  for (const std::string& n : notes) std::fprintf(stderr, "note: %s\n", n.c_str());
  GestureClips clips;
  if (!value_or_report(GestureClips::create(l.models(), f.template_bvh.empty() ? nullptr : &l.template_bvh, f.template_bvh),
                       clips))
    return kExitInputError;
  // The header: the skeleton with the frame count the audio gives.
  const int frames = static_cast<int>(std::lround(l.audio.duration() * l.prior_file.fps));
  Expected<Bvh> empty = clips.clip(nullptr, 0);
  if (!empty) {
    std::cerr << empty.error().to_string() << '\n';
    return kExitInputError;
  }
  std::fputs(format_bvh_header(*empty, frames).c_str(), stdout);
  std::fflush(stdout);
  Expected<std::unique_ptr<GestureStream>> stream = GestureStream::create(
      l.models(), l.has_transcript ? &words : nullptr, f.options, [&](int, int, const float* rows, int n) -> Status {
        Expected<Bvh> clip = clips.clip(rows, n);
        if (!clip) return clip.error();
        std::string lines;
        append_bvh_motion(lines, *clip);
        std::fputs(lines.c_str(), stdout);
        std::fflush(stdout);
        return {};
      });
  std::unique_ptr<GestureStream> generator;
  if (!value_or_report(std::move(stream), generator)) return kExitInputError;
  // Audio arrives in chunks of 100 ms, as from a microphone (without waiting for real time).
  const std::size_t chunk = static_cast<std::size_t>(l.prior_file.audio_rate / 10);
  for (std::size_t at = 0; at < l.audio.samples.size(); at += chunk)
    if (!ok_or_report(generator->push_audio(l.audio.samples.data() + at, std::min(chunk, l.audio.samples.size() - at))))
      return kExitInputError;
  if (!ok_or_report(generator->finish())) return kExitInputError;
  print_latency(generator->window_seconds(), generator->frames_per_window_step() / l.prior_file.fps);
  return kExitOk;
}

int run_generate(const GenerateFlags& flags) {
  if (!outputs_writable({flags.output}, {flags.codec, flags.prior, flags.audio, flags.transcript, flags.template_bvh, flags.target}))
    return kExitOutputError;
  GenerateFlags f = flags;
  f.options.stitch = f.stitch == "paper" ? StitchMode::Paper : StitchMode::Blend;
  if (!f.stream && f.output.empty()) {
    std::cerr << "error: -o OUT.bvh is required (or --stream to write to stdout)\n";
    return kExitUsage;
  }
  if (f.stream && f.options.samples != 1) {
    std::cerr << "error: --stream writes one take; leave out --samples\n";
    return kExitUsage;
  }
  Loaded l;
  if (int code = load(f, l); code != kExitOk) return code;
  if (!ok_or_report(check_gesture_models(l.models(), f.options))) return kExitUsage;
  if (f.stream) return run_stream(f, l);
  const auto started = std::chrono::steady_clock::now();
  GeneratedGestures g;
  if (!value_or_report(generate_gestures(l.models(), l.audio, l.has_transcript ? &l.transcript : nullptr, f.options), g))
    return kExitInputError;
  const double compute = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  for (const std::string& n : g.notes) std::fprintf(stderr, "note: %s\n", n.c_str());
  for (std::size_t k = 0; k < g.takes.size(); ++k) {
    Bvh take = std::move(g.takes[k]);
    if (!f.template_bvh.empty() &&
        !value_or_report(unfold_onto_template(take, l.template_bvh, l.dataset.root, f.template_bvh), take))
      return kExitInputError;
    if (!f.target.empty() && !value_or_report(retarget_by_name(take, l.target, f.target), take)) return kExitInputError;
    const std::string path = take_path(f.output, static_cast<int>(k), static_cast<int>(g.takes.size()));
    if (!ok_or_report(write_bvh(path, take))) return kExitOutputError;
    std::printf("%s: %d frames at %g fps (%.2f s), %d joints\n", path.c_str(), take.frames, l.prior_file.fps,
                take.frames / l.prior_file.fps, take.skeleton.joint_count());
  }
  const double motion = l.audio.duration() * static_cast<double>(g.takes.size());
  std::printf("%zu take(s) of %.2f s for %s (%s stitching, top-k %d, temperature %g, seed %llu) in %.2f s: %.0fx real time\n",
              g.takes.size(), l.audio.duration(), f.audio.c_str(), f.stitch.c_str(), f.options.top_k, f.options.temperature,
              static_cast<unsigned long long>(f.options.seed), compute, compute > 0 ? motion / compute : 0.0);
  return kExitOk;
}

}  // namespace

void add_generate_command(CLI::App& app, Runner& run) {
  auto flags = std::make_shared<GenerateFlags>();
  CLI::App* g = app.add_subcommand("generate", "Gestures for a speech recording (and its transcript): a prior samples "
                                               "tokens window by window, the codec decodes them into BVH.");
  g->footer("The speech is cut into windows of the codec's length (64 frames, 3.2 s at 20 fps); each window's tokens are\n"
            "sampled one by one from the prior's top-k most likely (k = 10, the paper's), decoded, and the windows are\n"
            "stitched into one clip as long as the audio. --stitch paper is the seed paper's method (10-frame overlap,\n"
            "the next window's overlapping frames dropped: jerky seams); blend (default) starts each window with the\n"
            "previous window's last 6 tokens (--blend-tokens) and cross-fades the 24 frames they span. --samples N\n"
            "writes N different takes for the same speech (OUT_1.bvh, ...): one speech has many valid gestures.\n"
            "Without --transcript the gestures follow the audio alone. The same --seed and inputs give the same takes.\n"
            "--stream writes the BVH to stdout as windows are made (audio fed in 100 ms chunks, as from a microphone)\n"
            "and reports the latency per window.\n\n"
            "Examples:\n  bvhtok generate --codec upper.model --prior upper.prior --audio talk.wav --transcript talk.tsv -o talk.bvh\n"
            "  bvhtok generate --codec upper.model --prior upper.prior --audio talk.wav -o talk.bvh --samples 3 --seed 7\n"
            "  bvhtok generate --codec upper.model --prior upper.prior --audio talk.wav --stream > live.bvh\n"
            "  bvhtok generate ... -o talk_full.bvh --template original_take.bvh   (onto the full skeleton)\n"
            "  bvhtok generate ... -o talk_mine.bvh --template original_take.bvh --target my_character.bvh");
  g->add_option("--codec", flags->codec, "Codec model file (bvhtok codec train)")->required()->check(kInputFile);
  g->add_option("--prior", flags->prior, "Prior file trained for that codec (bvhtok prior train)")->required()->check(kInputFile);
  g->add_option("--audio", flags->audio, "Speech audio (WAV, FLAC, ...; resampled to the prior's rate)")->required()->check(kInputFile);
  g->add_option("--transcript", flags->transcript, "Word-timed transcript (.tsv, .json or .TextGrid; data-spec/transcript.md)")
      ->check(kInputFile);
  add_transcript_flags(*g, flags->transcript_flags);
  g->add_option("-o,--output", flags->output, "BVH file to write (OUT_1.bvh, OUT_2.bvh, ... with --samples)");
  g->add_option("--template", flags->template_bvh, "Write on this BVH's full skeleton (joints the model lacks keep its motion)")
      ->check(kInputFile);
  g->add_option("--samples", flags->options.samples, "Takes to generate (default 1)")->check(CLI::Range(1, 1024));
  g->add_option("--top-k", flags->options.top_k, "Sample among the k most likely tokens (default 10; 1: always the most likely)")
      ->check(CLI::PositiveNumber);
  g->add_option("--temperature", flags->options.temperature, "Divide the logits by this before sampling (default 1)")
      ->check(CLI::PositiveNumber);
  g->add_option("--seed", flags->options.seed, "Random seed (default 0)");
  g->add_option("--threads", flags->options.threads, "Compute threads (default 1: sampling is many small steps, which one "
                                                    "thread runs fastest; more help with many --samples)")
      ->check(CLI::PositiveNumber);
  g->add_option("--stitch", flags->stitch, "blend (default) or paper")->check(CLI::IsMember({"blend", "paper"}));
  g->add_option("--blend-tokens", flags->options.blend_tokens,
                "blend: tokens carried into the next window; the frames they span are cross-faded (default 6)")
      ->check(CLI::Range(1, 1024));
  CLI::Option* stream = g->add_flag("--stream", flags->stream, "Write the BVH to stdout window by window; report the latency per window");
  g->add_option("--target", flags->target,
                "Retarget the takes onto this character (a BVH: its first frame, or its OFFSETs, the rest pose; or a glTF "
                "character, .glb/.gltf, or FBX/Collada, .fbx/.dae: the BVH is then on its skeleton (for bvhtok retarget --to it -o .glb); joints "
                "matched by name, as bvhtok retarget does), after --template")
      ->check(kInputFile)
      ->excludes(stream);
  add_precision_flag(g, flags->precision, "the codec's decoding (the prior samples in float32)");
  g->add_option("--plugin", flags->plugins, "A plugin library to load first (repeatable; also BVHTOK_PLUGIN_PATH)")
      ->check(kInputFile);
  g->callback([&run, flags] { run = [flags] { return run_generate(*flags); }; });
}

}  // namespace bvhtok::cli
