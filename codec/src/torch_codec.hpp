// A Codec over libtorch: the VQ-VAE of vqvae.hpp (encoder -> quantize -> decoder; the quantizer EMA VQ,
// FSQ or residual VQ, whose layers are token streams) behind the plugin interface, trained with AdamW on the variance-normalised L1 reconstruction loss (+ velocity and
// commitment terms) in the torch_support training loop.
#pragma once

#include <torch/torch.h>

#include <random>

#include "bvhtok/codec/codec_config.hpp"
#include "bvhtok/plugins/codec.hpp"
#include "bvhtok/torch_support/collective.hpp"
#include "bvhtok/torch_support/training_run.hpp"
#include "vqvae.hpp"

namespace bvhtok::codec {

class TorchCodec final : public Codec {
 public:
  TorchCodec(std::string name, CodecConfig config, int window_frames, int feature_size);

  std::string name() const override { return name_; }
  std::string config_yaml() const override { return codec_config_yaml(config_); }
  int window_frames() const override { return window_frames_; }
  int feature_size() const override { return feature_size_; }
  int tokens_per_window() const override { return config_.tokens_per_window(window_frames_); }
  int codebook_size() const override { return config_.codebook_size(); }
  /// rvq: "layer 1" .. "layer Q", each |V| codes x T / 4 tokens; otherwise one stream.
  TokenStreams streams() const override;
  bool decodes_stream_prefixes() const override { return config_.quantizer == "rvq"; }

  Status train(const CodecTrainingData& data, const TrainOptions& options,
               const std::function<void(const CodecTrainProgress&)>& progress) override;
  Expected<Tensor> encode(const TensorView& windows) const override;
  Expected<Tensor> decode(const TensorView& indices) const override;
  /// Sets the config's `precision`: bf16 trains and runs the convolutions in bfloat16 (mixed precision).
  Status set_precision(Precision precision) override;
  Status save(std::ostream& out) const override;
  Status load(std::istream& in) override;
  Status save_training_state(std::ostream& out) const override;
  Status load_training_state(std::istream& in) override;
  long trained_steps() const override { return run_.step; }

 private:
  struct StepResult {
    double loss, reconstruction;
    torch::Tensor counts;  // (layers used, K): each stream's codes in the whole batch
    int resets;
  };
  // This rank's part of a batch: its windows (n, P, T) and their positions in the whole batch.
  struct BatchPart {
    torch::Tensor windows, positions;
    std::int64_t batch_size;
  };
  void build(unsigned seed);
  // One rank's training run: on one process, in a job of processes, or (given `thread_ranks`) as a
  // thread of this process.
  Status train_rank(const CodecTrainingData& data, const TrainOptions& options,
                    const std::function<void(const CodecTrainProgress&)>& progress, torch_support::Collective* thread_ranks);
  // The run on `ranks` threads: this codec is rank 0, each other rank a copy of it.
  Status train_on_threads(const CodecTrainingData& data, const TrainOptions& options,
                          const std::function<void(const CodecTrainProgress&)>& progress, int ranks);
  // This codec's weights, optimizer state, step and generator become `rank0`'s (same config).
  void take_training_state_of(const TorchCodec& rank0);
  StepResult train_step(const BatchPart& batch, double variance, torch_support::Collective& ranks);
  // The mean L1 error over (at most kValidationWindows of) `windows`, this rank's shard, all ranks'.
  double validation_loss(const torch::Tensor& windows, double variance, torch_support::Collective& ranks) const;
  BatchPart sample_batch(const torch::Tensor& windows, std::int64_t total, const torch_support::Collective& ranks);

  std::string name_;
  CodecConfig config_;
  int window_frames_, feature_size_;
  mutable VqVae net_{nullptr};  // forward passes are not const in libtorch
  torch_support::TrainingRun run_;  // optimizer, step, warm-up, generator, fresh weights
};

}  // namespace bvhtok::codec
