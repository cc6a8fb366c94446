// A Prior over libtorch: the GptPrior of networks.hpp (condition encoders and the GPT-2 decoder) behind
// the plugin interface, trained with AdamW on next-token cross-entropy in the torch_support training
// loop, sampled token by token with top-k (with several token streams: position by position, stream by
// stream within a position).
#pragma once

#include <torch/torch.h>

#include <array>

#include <random>

#include "bvhtok/plugins/prior.hpp"
#include "bvhtok/torch_support/collective.hpp"
#include "bvhtok/torch_support/training_run.hpp"
#include "bvhtok/prior/prior_config.hpp"
#include "networks.hpp"

namespace bvhtok::prior {

class TorchPrior final : public Prior {
 public:
  TorchPrior(std::string name, PriorConfig config, PriorShape shape);

  std::string name() const override { return name_; }
  std::string config_yaml() const override { return prior_config_yaml(config_); }
  PriorShape shape() const override { return shape_; }

  Status train(const PriorTrainingData& data, const TrainOptions& options,
               const std::function<void(const PriorTrainProgress&)>& progress) override;
  Expected<PriorSample> sample(const PriorWindows& condition, const PriorSampleOptions& options) const override;
  Expected<PriorScore> evaluate(const PriorWindows& windows) const override;
  /// Sets training.precision: bf16 trains in mixed precision.
  Status set_precision(Precision precision) override;
  Status save(std::ostream& out) const override;
  Status load(std::istream& in) override;
  Status save_training_state(std::ostream& out) const override;
  Status load_training_state(std::istream& in) override;
  long trained_steps() const override { return run_.step; }

 private:
  Precision training_precision() const;  // config_.training.precision
  struct Batch {
    torch::Tensor audio, word_ids, tokens;  // float (N, S), long (N, T), long (N, K)
    std::vector<std::int64_t> positions;    // in training: each row's place in the whole batch
  };
  void build(unsigned seed);
  /// Whether `data` has validation windows.
  static bool has_validation(const PriorTrainingData& data);
  /// The start of a training run: fresh weights built (and the word vectors loaded) unless trained or loaded.
  void begin_run(const PriorTrainingData& data, const TrainOptions& options);
  /// train() on `ranks` thread ranks: this prior is rank 0, copies of it (take_training_state_of) the others.
  Status train_on_threads(const PriorTrainingData& data, const TrainOptions& options,
                          const std::function<void(const PriorTrainProgress&)>& progress, int ranks);
  /// Becomes a copy of `rank0` for training: weights, optimizer state, step and generators.
  void take_training_state_of(const TorchPrior& rank0);
  /// One rank's training loop: on `thread_ranks` (a thread rank), else on options.distributed's ranks.
  Status train_rank(const PriorTrainingData& data, const TrainOptions& options,
                    const std::function<void(const PriorTrainProgress&)>& progress, torch_support::Collective* thread_ranks);
  void load_word_vectors(const PriorTrainingData& data);
  /// This rank's rows of a batch drawn from the whole training set of `total` windows.
  Batch sample_batch(const PriorWindows& windows, std::int64_t total, const torch_support::Collective& ranks);
  double train_step(const Batch& batch, torch_support::Collective& ranks);
  /// Summed NLL, correct predictions and tokens over at most `limit` of the rows first, first + stride,
  /// ... of `windows`.
  std::array<double, 3> score_sums(const PriorWindows& windows, std::int64_t limit, std::int64_t first = 0,
                                   std::int64_t stride = 1) const;
  /// Rows start, start + stride, ... (before end) of `windows` as tensors.
  Batch rows(const PriorWindows& windows, std::int64_t start, std::int64_t end, std::int64_t stride = 1) const;
  torch::Tensor logits(const Batch& batch) const;  // teacher-forced, (N, K, |V|), -inf beyond a smaller stream's codebook
  /// The tokens (rows, K) long sampled for the condition `prefix` (rows, C, width) after the given
  /// tokens `forced` (rows, S, M) long (undefined: none), position by position with one decoder step
  /// per position (depth or parallel heads) or token by token (interleaved); with
  /// options.keep_logits each drawn token's logits go to out.logits, rows from `first_row` on.
  torch::Tensor sample_aligned(const torch::Tensor& prefix, const torch::Tensor& forced, const PriorSampleOptions& options,
                               at::Generator& generator, std::int64_t first_row, PriorSample& out) const;
  torch::Tensor sample_interleaved(const torch::Tensor& prefix, const torch::Tensor& forced, const PriorSampleOptions& options,
                                   at::Generator& generator, std::int64_t first_row, PriorSample& out) const;

  std::string name_;
  PriorConfig config_;
  PriorShape shape_;
  mutable GptPrior net_{nullptr};
  torch_support::TrainingRun run_;  // optimizer, step, warm-up, generators, fresh weights
};

}  // namespace bvhtok::prior
