// `bvhtok prior train`: a prior over a frozen codec's tokens, reached through the registry.
#include <cstdio>

#include "bvhtok/pipeline/prior_model.hpp"
#include "commands.hpp"
#include "progress.hpp"
#include "training_command.hpp"

namespace bvhtok::cli {

namespace {

struct PriorTrainFlags {
  std::string dataset, codec, prior = "gpt", word_vectors, cache, precision;
  TrainingFlags training;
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
  PriorProgressLine progress;
  PriorTrainRequest request;
  request.dataset = flags.dataset;
  request.codec_model = flags.codec;
  request.prior = flags.prior;
  request.word_vectors = flags.word_vectors;
  request.cache_dir = flags.cache;
  request.precision = precision_flag(flags.precision);
  return run_training_command<PriorFile, PriorTrainRequest>(
      flags.training, request, {flags.codec, flags.word_vectors}, "prior config",
      [&](const PriorTrainRequest& r, bool lead) {
        return train_prior_model(
            r,
            [&](const PriorTrainProgress& p) {
              if (lead) progress(p);
            },
            [lead](const std::string& note) {
              if (lead) std::fprintf(stderr, "note: %s\n", note.c_str());
            });
      },
      write_prior_file,
      [&](const PriorFile& prior) {
        std::printf("%s: prior %s, %ld steps, %d tokens per window over codebook %d, vocabulary %d words, for codec %s (%s)\n",
                    flags.training.output.c_str(), prior.prior.c_str(), prior.trained_steps, prior.shape.tokens_per_window,
                    prior.shape.codebook_size, prior.shape.vocabulary_size, prior.codec_path.c_str(),
                    prior.codec_file.describe().c_str());
      });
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
            "or WORLD_SIZE/RANK/MASTER_ADDR/MASTER_PORT: data-spec/distributed.md) work as in `codec train`; so do\n"
            "thread ranks: with --threads N >= 2 the prior trains one rank per thread on equal shares of every batch.\n"
            "A fixed --seed and --threads give bit-identical priors, resumed or not (each rank's dropout masks are\n"
            "drawn from its own seed; another --threads count draws other masks).\n\n"
            "Examples:\n  bvhtok prior train --dataset data/upper --codec upper.model -o upper.prior --steps 20000\n"
            "  bvhtok prior train --dataset data/upper --codec upper.model -o upper.prior --word-vectors crawl-300d-2M.vec\n"
            "  bvhtok prior train --dataset data/upper --codec upper.model --resume upper.prior.ckpt -o upper.prior --steps 40000");
  t->add_option("--dataset", train->dataset, "Dataset directory (bvhtok dataset build), with audio and transcripts")
      ->required()->check(kInputFolder);
  t->add_option("--codec", train->codec, "The trained codec model file (bvhtok codec train)")->required()->check(kInputFile);
  t->add_option("--prior", train->prior, "Registered prior name (default gpt)");
  t->add_option("--word-vectors", train->word_vectors, "FastText/word2vec .vec text file initialising the word embeddings "
                                                      "(data-spec/word-vectors.md)")->check(kInputFile);
  t->add_option("--cache", train->cache, "Directory for the tokenized dataset (default DATASET/cache)");
  add_training_flags(t, train->training, "Prior file", "The prior's YAML config", 2000);
  add_precision_flag(t, train->precision, "training (sampling in generate is float32)");
  t->callback([&run, train] { run = [train] { return run_prior_train(*train); }; });
}

}  // namespace bvhtok::cli
