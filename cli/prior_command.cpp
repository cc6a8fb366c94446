// `bvhtok prior train`: a prior over a frozen codec's tokens, reached through the registry.
#include <algorithm>
#include <cstdio>
#include <thread>

#include "bvhtok/plugins/prior_model.hpp"
#include "commands.hpp"
#include "launch.hpp"
#include "progress.hpp"

namespace bvhtok::cli {

namespace {

struct PriorTrainFlags {
  std::string dataset, codec, prior = "gpt", config, output, resume, word_vectors, cache;
  std::vector<std::string> plugins;
  long steps = 2000, checkpoint_every = 500;
  unsigned seed = 0, threads = std::max(1u, std::thread::hardware_concurrency());
  LaunchFlags launch;
};

// "step 120/2000  loss 3.2100  val nll 3.4000  val top-1 0.210  8.10 steps/s  ~232 s left"
class PriorProgressLine {
 public:
  void operator()(const bvhtok::PriorTrainProgress& p) {
    if (p.validation_nll >= 0) {
      nll_ = p.validation_nll;
      accuracy_ = p.validation_accuracy;
    }
    if (!line_.due(p.step, p.steps)) return;
    char details[128];
    int n = std::snprintf(details, sizeof details, "loss %.4f", p.loss);
    if (nll_ >= 0) n += std::snprintf(details + n, sizeof details - n, "  val nll %.4f  val top-1 %.3f", nll_, accuracy_);
    if (p.communication_seconds > 0 && n < static_cast<int>(sizeof details))
      std::snprintf(details + n, sizeof details - n, "  all-reduce %.1f s", p.communication_seconds);
    line_.draw(p.step, p.steps, details);
  }

 private:
  TrainingProgressLine line_;
  double nll_ = -1, accuracy_ = -1;
};

int run_prior_train(const PriorTrainFlags& flags) {
  if (std::optional<int> job = spawn_local_ranks(flags.launch)) return *job;
  const std::optional<DistributedOptions> rank = this_rank(flags.launch);
  if (!rank) return kExitUsage;
  if (int code = load_requested_plugins(flags.plugins); code != kExitOk) return code;
  PriorTrainRequest request;
  request.options.distributed = *rank;
  request.dataset = flags.dataset;
  request.codec_model = flags.codec;
  request.prior = flags.prior;
  request.word_vectors = flags.word_vectors;
  request.cache_dir = flags.cache;
  request.options.steps = flags.steps;
  request.options.seed = flags.seed;
  request.options.threads = flags.threads;
  request.options.checkpoint_every = flags.checkpoint_every;
  request.checkpoint = flags.output + ".ckpt";
  request.resume = flags.resume;
  if (!read_config_file(flags.config, request.config_yaml)) return kExitInputError;
  PriorProgressLine progress;
  const bool lead = rank->rank == 0;  // rank 0 prints and writes
  Expected<PriorFile> trained = train_prior_model(
      request,
      [&](const PriorTrainProgress& p) {
        if (lead) progress(p);
      },
      [lead](const std::string& note) {
        if (lead) std::fprintf(stderr, "note: %s\n", note.c_str());
      });
  name_config_file(trained, "prior config", flags.config);
  PriorFile prior;
  if (!value_or_report(std::move(trained), prior)) {
    if (rank->distributed()) std::cerr << "rank " << rank->rank << " of " << rank->world_size << " stopped\n";
    return kExitInputError;
  }
  if (!lead) return kExitOk;
  if (!ok_or_report(write_prior_file(flags.output, prior))) return kExitOutputError;
  std::printf("%s: prior %s, %ld steps, %d tokens per window over codebook %d, vocabulary %d words, for codec %s (%s)\n",
              flags.output.c_str(), prior.prior.c_str(), prior.trained_steps, prior.shape.tokens_per_window,
              prior.shape.codebook_size, prior.shape.vocabulary_size, prior.codec_path.c_str(), prior.codec_file.describe().c_str());
  if (flags.checkpoint_every > 0)
    std::printf("%s: checkpoint of the finished run (continue it with --resume and a larger --steps)\n", request.checkpoint.c_str());
  return kExitOk;
}

}  // namespace

void add_prior_commands(CLI::App& app, Runner& run) {
  CLI::App* prior = app.add_subcommand("prior", "Train priors: which tokens go with which speech.");
  prior->require_subcommand(1);
  auto train = std::make_shared<PriorTrainFlags>();
  CLI::App* t = prior->add_subcommand("train", "Train a prior on a dataset's speech and its motion tokenized by a frozen codec.");
  t->footer("The dataset's windows are tokenized with the codec model (cached in DATASET/cache, or --cache), then the\n"
            "prior (gpt: the seed paper's GPT-2 over tokens, conditioned on audio and text encoders; config schema in\n"
            "data-spec/prior-config.md) learns to predict each token from the window's audio, words and the tokens\n"
            "before it. The progress line shows the training loss and, every 100 steps, the validation negative\n"
            "log-likelihood (nats per token) and top-1 accuracy. The prior file records the codec file's checksum;\n"
            "`bvhtok generate` refuses it with any other codec. Checkpoints, --resume and data-parallel runs (--nproc N,\n"
            "or WORLD_SIZE/RANK/MASTER_ADDR/MASTER_PORT: data-spec/distributed.md) work as in `codec train`.\n\n"
            "Examples:\n  bvhtok prior train --dataset data/upper --codec upper.model -o upper.prior --steps 20000\n"
            "  bvhtok prior train --dataset data/upper --codec upper.model -o upper.prior --word-vectors crawl-300d-2M.vec\n"
            "  bvhtok prior train --dataset data/upper --codec upper.model --resume upper.prior.ckpt -o upper.prior --steps 40000");
  t->add_option("--dataset", train->dataset, "Dataset directory (bvhtok dataset build), with audio and transcripts")
      ->required()->check(CLI::ExistingDirectory);
  t->add_option("--codec", train->codec, "The trained codec model file (bvhtok codec train)")->required()->check(CLI::ExistingFile);
  t->add_option("--prior", train->prior, "Registered prior name (default gpt)");
  t->add_option("--config", train->config, "The prior's YAML config")->check(CLI::ExistingFile);
  t->add_option("--word-vectors", train->word_vectors, "FastText/word2vec .vec text file initialising the word embeddings "
                                                      "(data-spec/word-vectors.md)")->check(CLI::ExistingFile);
  t->add_option("--cache", train->cache, "Directory for the tokenized dataset (default DATASET/cache)");
  t->add_option("-o,--output", train->output, "Prior file to write")->required();
  t->add_option("--steps", train->steps, "Total training steps (default 2000)")->check(CLI::PositiveNumber);
  t->add_option("--seed", train->seed, "Random seed (default 0)");
  t->add_option("--threads", train->threads, "Compute threads (default: all cores)")->check(CLI::PositiveNumber);
  t->add_option("--checkpoint-every", train->checkpoint_every, "Steps between checkpoints to OUTPUT.ckpt (default 500; 0: none)")
      ->check(CLI::NonNegativeNumber);
  t->add_option("--resume", train->resume, "Continue the run saved in this checkpoint (with any number of ranks)")
      ->check(CLI::ExistingFile);
  add_launch_options(t, train->launch);
  t->add_option("--plugin", train->plugins, "A plugin library to load first (repeatable; also BVHTOK_PLUGIN_PATH)")
      ->check(CLI::ExistingFile);
  t->callback([&run, train] { run = [train] { return run_prior_train(*train); }; });
}

}  // namespace bvhtok::cli
