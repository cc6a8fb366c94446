// `bvhtok codec train`, `bvhtok tokenize`, `bvhtok decode`: codecs reached through the registry.
#include <cstdio>

#include "bvhtok/pipeline/codec_eval.hpp"
#include "bvhtok/pipeline/codec_model.hpp"
#include "bvhtok/plugins/registry.hpp"
#include "bvhtok/pipeline/tokens.hpp"
#include "bvhtok/base/files.hpp"
#include "bvhtok/skeleton/bvh_writer.hpp"
#include "bvhtok/interchange/character_file.hpp"
#include "bvhtok/skeleton/retarget.hpp"
#include "commands.hpp"
#include "progress.hpp"
#include "training_command.hpp"

namespace bvhtok::cli {

namespace {

struct TrainFlags {
  std::string dataset, codec, precision;
  TrainingFlags training;
};

// "step 120/1000  loss 0.1230  recon 0.1200  perplexity 45.2  codes 60/64  resets 0  12.3 steps/s  ~71 s left"
// "step 120/2000  loss 0.4100  recon 0.3900  val 0.4500  perplexity 98.0  codes used 120  resets 3 (total)  8.10 steps/s  ~232 s left"
// several streams: "... codes used 480 412 390  perplexity 402 311 290  resets ..." (one figure per stream)
class TrainProgress {
 public:
  void operator()(const CodecTrainProgress& p) {
    if (p.validation_reconstruction >= 0) validation_ = p.validation_reconstruction;
    resets_ += p.resets;
    if (!line_.due(p.step, p.steps)) return;
    std::string details = format("loss %.4f  recon %.4f", p.loss, p.reconstruction);
    if (validation_ >= 0) details += format("  val %.4f", validation_);
    if (p.streams.size() > 1) {  // "codes used 480 410 ...  perplexity 402 311 ..." per stream
      std::string used = "  codes used", perplexity = "  perplexity";
      for (const StreamUsage& u : p.streams) used += format(" %d", u.codes_used), perplexity += format(" %.0f", u.perplexity);
      details += used + perplexity;
    } else {
      details += format("  perplexity %.1f  codes used %d", p.perplexity, p.codes_used);
    }
    details += format("  resets %ld (total)", resets_);
    if (p.communication_seconds > 0) details += format("  all-reduce %.1f s", p.communication_seconds);
    line_.draw(p.step, p.steps, details.c_str());
  }

 private:
  TrainingProgressLine line_;
  double validation_ = -1;
  long resets_ = 0;  // dead codes reset since this run started
};

int run_train(const TrainFlags& flags) {
  if (flags.codec.empty() && flags.training.resume.empty()) {
    std::cerr << "error: --codec is required (unless --resume names a checkpoint)\n";
    return kExitUsage;
  }
  TrainProgress progress;
  CodecTrainRequest request;
  request.dataset = flags.dataset;
  request.codec = flags.codec;
  request.precision = precision_flag(flags.precision);
  return run_training_command<ModelFile, CodecTrainRequest>(
      flags.training, request, {}, "codec config",
      [&](const CodecTrainRequest& r, bool lead) {
        return train_codec_model(r, [&](const CodecTrainProgress& p) {
          if (lead) progress(p);
        });
      },
      write_model_file,
      [&](const ModelFile& model) {
        std::printf("%s: codec %s, %ld steps, %d tokens per window of %d frames, codebook %d, %d features\n",
                    flags.training.output.c_str(), model.codec.c_str(), model.trained_steps, model.tokens_per_window,
                    model.window_frames, model.codebook_size, model.feature_size);
      });
}

struct ModelFlags {
  std::string input, model, output;
  std::vector<std::string> plugins;
  std::string streams;       ///< tokenize: "0..K" or "all"
  std::string template_bvh;  ///< decode: put the motion onto this file's full skeleton
  std::string target;        ///< decode: then retarget it onto this character
  std::string precision;     ///< --precision: fp32, bf16 or empty (the model's)
};

// The model file and its codec, or the exit code after reporting why not.
int open_model(const ModelFlags& flags, ModelFile& model, std::unique_ptr<Codec>& codec) {
  if (int code = load_requested_plugins(flags.plugins); code != kExitOk) return code;
  if (!value_or_report(read_model_file(flags.model), model)) return kExitInputError;
  if (!value_or_report(codec_from_model(model, flags.model, precision_flag(flags.precision)), codec)) return kExitInputError;
  return kExitOk;
}

int run_tokenize(const ModelFlags& flags) {
  if (!outputs_writable({flags.output}, {flags.input, flags.model})) return kExitOutputError;
  ModelFile model;
  std::unique_ptr<Codec> codec;
  if (int code = open_model(flags, model, codec); code != kExitOk) return code;
  int streams = -1;
  if (!flags.streams.empty() && !value_or_report(parse_stream_range(flags.streams, model.streams), streams)) return kExitUsage;
  TokenFile tokens;
  if (!value_or_report(tokenize_bvh(flags.input, model, *codec, streams), tokens)) return kExitInputError;
  if (!ok_or_report(write_token_file(flags.output, tokens))) return kExitOutputError;
  const std::string streams_kept = tokens.streams.size() > 1 || model.streams.size() > 1
                                       ? "; " + describe_streams(tokens.streams) + " of " + std::to_string(model.streams.size())
                                       : "";
  std::printf("%s: %zu windows x %d tokens (%d frames at %g fps%s)\n", flags.output.c_str(), tokens.start_frames.size(),
              tokens.tokens_per_window, tokens.frames, tokens.fps, streams_kept.c_str());
  return kExitOk;
}

int run_decode(const ModelFlags& flags) {
  if (!outputs_writable({flags.output}, {flags.input, flags.model, flags.template_bvh, flags.target})) return kExitOutputError;
  ModelFile model;
  std::unique_ptr<Codec> codec;
  if (int code = open_model(flags, model, codec); code != kExitOk) return code;
  TokenFile tokens;
  if (!value_or_report(read_token_file(flags.input), tokens)) return kExitInputError;
  Bvh bvh;
  if (!value_or_report(flags.template_bvh.empty() ? decode_tokens(tokens, model, *codec)
                                                   : decode_tokens_onto_template(tokens, model, *codec, flags.template_bvh),
                       bvh))
    return kExitInputError;
  if (!flags.target.empty()) {
    Bvh target;
    if (!value_or_report(read_character_skeleton(flags.target), target) || !value_or_report(retarget_by_name(bvh, target, flags.target), bvh))
      return kExitInputError;
  }
  if (!ok_or_report(write_bvh(flags.output, bvh))) return kExitOutputError;
  std::printf("%s: %d frames at %g fps, %d joints\n", flags.output.c_str(), bvh.frames, tokens.fps, bvh.skeleton.joint_count());
  return kExitOk;
}

struct EvalFlags {
  ModelFlags model;
  std::string dataset, split = "val", json, streams;
};

int run_eval(const EvalFlags& flags) {
  if (!outputs_writable({flags.json}, {flags.model.model})) return kExitOutputError;
  ModelFile model;
  std::unique_ptr<Codec> codec;
  if (int code = open_model(flags.model, model, codec); code != kExitOk) return code;
  int streams = -1;
  if (!flags.streams.empty() && !value_or_report(parse_stream_range(flags.streams, model.streams), streams)) return kExitUsage;
  CodecEvaluation e;
  if (!value_or_report(evaluate_codec(model, *codec, flags.dataset, flags.split, streams), e)) return kExitInputError;
  std::printf("%s on %s (%s split): %zu windows\n", flags.model.model.c_str(), flags.dataset.c_str(), flags.split.c_str(), e.windows);
  std::printf("%-24s %12s %12s\n", "joint", "angle (deg)", "position");
  for (std::size_t j = 0; j < e.joints.size(); ++j)
    std::printf("%-24s %12.3f %12.3f\n", e.joints[j].c_str(), e.angle_degrees[j], e.position_cm[j]);
  std::printf("%-24s %12.3f %12.3f\n", "mean", e.mean_angle_degrees, e.mean_position_cm);
  for (const CodecEvaluation::Stream& s : e.streams)
    std::printf("%s%scodes used %d of %d, perplexity %.1f\n", e.streams.size() > 1 ? s.stream.name.c_str() : "",
                e.streams.size() > 1 ? ": " : "", s.codes_used, s.stream.codebook_size, s.perplexity);
  if (!flags.json.empty())
    if (!ok_or_report(write_file_atomically(flags.json, evaluation_json(e)))) return kExitOutputError;
  return kExitOk;
}

void add_plugin_flag(CLI::App* cmd, std::vector<std::string>& plugins) {
  cmd->add_option("--plugin", plugins, "A codec plugin library to load first (repeatable; also BVHTOK_PLUGIN_PATH)")
      ->check(kInputFile);
}

}  // namespace

void add_codec_commands(CLI::App& app, Runner& run) {
  CLI::App* codec = app.add_subcommand("codec", "Train motion tokenizers (codecs) on a dataset.");
  codec->require_subcommand(1);
  auto train = std::make_shared<TrainFlags>();
  CLI::App* t = codec->add_subcommand("train", "Train a registered codec on a dataset and write a self-contained model file.");
  t->footer("The codec is found by name in the registry (`bvhtok plugins`): vqvae (the seed paper's VQ-VAE) and fsq are\n"
            "built in; their YAML config is in data-spec/codec-config.md (every number has a default). The model file holds\n"
            "the codec's config and state, the dataset's statistics, skeleton and cleaning options (data-spec/model.md).\n"
            "Every --checkpoint-every steps, and at the end, a checkpoint OUTPUT.ckpt is written (atomically); if the run\n"
            "stops, or to train longer, continue it with --resume OUTPUT.ckpt (same dataset; --steps is the total). One\n"
            "thread and a fixed --seed give bit-identical models, resumed or not; so does any fixed --threads count for the\n"
            "built-in codecs, which train one rank per thread (at most 256; each on an equal share of every batch,\n"
            "gradients summed in rank order: the batches one thread would train on).\n"
            "Data-parallel (vqvae, fsq): --nproc N starts N ranks here; on several machines start the same command on\n"
            "each with WORLD_SIZE, RANK, MASTER_ADDR, MASTER_PORT set (data-spec/distributed.md). Each rank reads its\n"
            "shard of the windows, gradients and codebook statistics are summed, rank 0 writes; training.batch_size is the whole batch.\n\n"
            "Examples:\n  bvhtok codec train --dataset data/upper --codec vqvae -o upper.model --steps 20000\n"
            "  bvhtok codec train --dataset data/upper --codec vqvae -o upper.model --nproc 2 --threads 1\n"
            "  bvhtok codec train --dataset data/upper --codec fsq --config small.yaml -o upper_fsq.model\n"
            "  bvhtok codec train --dataset data/upper --codec vqvae -o upper.model --precision bf16   (mixed precision)\n"
            "  bvhtok codec train --dataset data/upper --resume upper.model.ckpt -o upper.model --steps 20000\n"
            "  bvhtok codec train --dataset data/upper --codec kmeans --plugin ./libbvhtok_kmeans_codec.so -o upper.model");
  t->add_option("--dataset", train->dataset, "Dataset directory (bvhtok dataset build)")->required()->check(kInputFolder);
  t->add_option("--codec", train->codec, "Registered codec name: vqvae, fsq or a plugin's");
  add_training_flags(t, train->training, "Model file", "The codec's YAML config", 1000);
  add_precision_flag(t, train->precision, "training (and of the model's later tokenize and decode)");
  t->callback([&run, train] { run = [train] { return run_train(*train); }; });

  auto eval = std::make_shared<EvalFlags>();
  CLI::App* e = codec->add_subcommand("eval", "Reconstruction error of a trained codec on a dataset: mean geodesic angle "
                                              "per joint (degrees) and root-aligned FK position error (file units, cm for "
                                              "GENEA), codes used and perplexity.");
  e->footer("Example:\n  bvhtok codec eval --model upper.model --dataset data/upper --split val --json eval.json");
  e->add_option("--model", eval->model.model, "Model file")->required()->check(kInputFile);
  e->add_option("--dataset", eval->dataset, "Dataset directory")->required()->check(kInputFolder);
  e->add_option("--split", eval->split, "val (default), trn or all")->check(CLI::IsMember({"val", "trn", "all"}));
  e->add_option("--json", eval->json, "Also write the report as JSON here");
  e->add_option("--streams", eval->streams, "Decode only token streams 0..K (residual layers of rvq: coarser motion), or all (default)");
  add_precision_flag(e, eval->model.precision, "encoding and decoding");
  add_plugin_flag(e, eval->model.plugins);
  e->callback([&run, eval] { run = [eval] { return run_eval(*eval); }; });

  auto tokenize = std::make_shared<ModelFlags>();
  CLI::App* k = app.add_subcommand("tokenize", "Clean a BVH clip the way the model's dataset was cleaned, window it and "
                                               "write its codebook indices (data-spec/tokens.md).");
  k->footer("A codec may write several token streams (rvq: one per residual layer, coarse to fine); --streams 0..K keeps the\n"
            "first K + 1, which decode to a coarser motion.\n\n"
            "Examples:\n  bvhtok tokenize take.bvh --model upper.model -o take.tokens\n"
            "  bvhtok tokenize take.bvh --model upper_rvq.model --streams 0..1 -o take_coarse.tokens");
  k->add_option("input", tokenize->input, "BVH file")->required()->check(kInputFile);
  k->add_option("--model", tokenize->model, "Model file")->required()->check(kInputFile);
  k->add_option("-o,--output", tokenize->output, "Token file to write")->required();
  k->add_option("--streams", tokenize->streams, "Keep only token streams 0..K (the first residual layers of rvq), or all (default)");
  add_precision_flag(k, tokenize->precision, "encoding");
  add_plugin_flag(k, tokenize->plugins);
  k->callback([&run, tokenize] { run = [tokenize] { return run_tokenize(*tokenize); }; });

  auto decode = std::make_shared<ModelFlags>();
  CLI::App* d = app.add_subcommand("decode", "Turn a token file back into a BVH clip with the model that made it "
                                             "(overlapping windows blended).");
  d->footer("Examples:\n  bvhtok decode take.tokens --model upper.model -o take_decoded.bvh\n"
            "  bvhtok decode take.tokens --model upper.model -o take_full.bvh --template take.bvh\n"
            "    (every joint of take.bvh: the modelled ones decoded, the others as in take.bvh)\n"
            "  bvhtok decode take.tokens --model upper.model -o take_mine.bvh --template take.bvh --target my_character.bvh");
  d->add_option("input", decode->input, "Token file")->required()->check(kInputFile);
  d->add_option("--model", decode->model, "Model file")->required()->check(kInputFile);
  d->add_option("-o,--output", decode->output, "BVH file to write")->required();
  d->add_option("--template", decode->template_bvh,
                "Write on this BVH's full skeleton (e.g. the original take): joints the model lacks take its "
                "motion, folded joints are unfolded")
      ->check(kInputFile);
  d->add_option("--target", decode->target,
                "Retarget the clip onto this character (a BVH: its first frame, or its OFFSETs, the rest pose; or a glTF "
                "character, .glb/.gltf, or FBX/Collada, .fbx/.dae: the BVH is then on its skeleton (for bvhtok retarget --to it -o .glb); joints "
                "matched by name, as bvhtok retarget does), after --template")
      ->check(kInputFile);
  add_precision_flag(d, decode->precision, "decoding");
  add_plugin_flag(d, decode->plugins);
  d->callback([&run, decode] { run = [decode] { return run_decode(*decode); }; });
}

}  // namespace bvhtok::cli
