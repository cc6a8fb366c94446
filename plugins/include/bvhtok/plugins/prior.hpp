// The prior plugin interface: a model of which codec tokens go with which speech. Given a window's
// condition (its audio and the words spoken in it) it samples the window's tokens one after the
// other (the GPT prior of the seed paper is one; plugins add more).
//
// Shapes, for N windows of T frames: audio is float32 (N, S), S samples at the prior's audio rate
// (16 kHz: 51200 for 64 frames at 20 fps), values in [-1, 1] (or int16, value / 32767, as datasets
// store it); word ids are int32 (N, T), one per
// frame (0: no word spoken, 1..V: the prior's vocabulary, V + 1: a word not in it); tokens are int32
// (N, K) codec indices in [0, codebook_size). A prior is created from its YAML config by a factory
// registered under its name (registry.hpp).
#pragma once

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>

#include "bvhtok/plugins/tensor.hpp"
#include "bvhtok/plugins/token_streams.hpp"
#include "bvhtok/plugins/precision.hpp"
#include "bvhtok/plugins/training.hpp"
#include "bvhtok/base/error.hpp"

namespace bvhtok {
inline namespace plugins {

/// The sizes a prior is built for (fixed by the codec and the dataset it is trained on).
struct PriorShape {
  int window_frames = 64;               ///< T
  int tokens_per_window = 16;           ///< K, every stream's together
  int codebook_size = 0;                ///< token values are in [0, codebook_size) (the largest stream's codebook)
  /// The codec's token streams (token_streams.hpp), side by side in a window's K tokens; empty: one
  /// stream of codebook_size x tokens_per_window.
  TokenStreams streams;
  int audio_samples_per_window = 51200; ///< S
  int vocabulary_size = 0;              ///< V: word ids 1..V are known words, V + 1 is "unknown word"
  int word_vector_size = 0;             ///< dimension of the given word vectors; 0: embeddings are learned from scratch
};

/// What conditions a batch of windows (and, in training, the tokens that go with it).
struct PriorWindows {
  TensorView audio;     ///< float32 (N, S) in [-1, 1], or int16 (N, S) meaning value / 32767
  TensorView word_ids;  ///< int32 (N, T)
  TensorView tokens;    ///< int32 (N, K); only read by train() and evaluate()
};

/// In a distributed run each rank holds a shard, as for codecs (CodecTrainingData): window t of the
/// whole training set is row t / world_size of rank t % world_size's `train`; the same for validation.
struct PriorTrainingData {
  PriorWindows train, validation;  ///< validation may have N = 0
  /// Optional initial word embeddings: float32 (V + 2, word_vector_size), row k for word id k;
  /// `word_vector_found` int32 (V + 2) says which rows hold a given vector (the others are learned).
  TensorView word_vectors, word_vector_found;
  std::int64_t train_total = -1;       ///< windows of the whole training set; -1: not sharded
  std::int64_t validation_total = -1;  ///< the same for validation
};

/// What a prior reports while it trains.
struct PriorTrainProgress {
  long step = 0, steps = 0;
  double loss = 0;                  ///< training loss (mean negative log-likelihood per token, nats)
  /// On the validation windows, measured now and then; negative when not measured at this step.
  double validation_nll = -1;       ///< nats per token
  double validation_accuracy = -1;  ///< fraction of tokens whose most likely prediction is right
  double communication_seconds = 0; ///< time spent exchanging with the other ranks so far (0 on one process)
};

/// How tokens are sampled.
struct PriorSampleOptions {
  int top_k = 10;            ///< sample among the k most likely tokens (1: always the most likely)
  double temperature = 1.0;  ///< logits are divided by it before the softmax; > 0
  std::uint64_t seed = 0;    ///< the same seed, condition and options give the same tokens
  /// Optional int32 (N, M), M < K: the first M tokens of each window are these (not sampled); the
  /// rest are sampled after them (how a window continues the previous one). With S aligned streams,
  /// int32 (N, S x M): the first M tokens of every stream, stream 0's first.
  TensorView given;
  bool keep_logits = false;  ///< also return the logits every token was drawn from
  /// Compute threads (0: leave the library's setting). Sampling is many small steps, which one
  /// thread runs fastest; with torch this setting is process-wide (the codec's decoding uses it too).
  unsigned threads = 0;
};

struct PriorSample {
  Tensor tokens;  ///< int32 (N, K)
  Tensor logits;  ///< float32 (N, K, codebook_size) before temperature and top-k (beyond a smaller stream's codebook: -inf); empty unless keep_logits
};

/// Negative log-likelihood and accuracy of a prior on windows with known tokens.
struct PriorScore {
  double nll = 0;       ///< mean over tokens, nats
  double accuracy = 0;  ///< fraction of tokens that are the most likely prediction
};

class Prior {
 public:
  virtual ~Prior() = default;
  /// The registered name ("gpt", ...).
  virtual std::string name() const = 0;
  /// The configuration in YAML, complete (every default written out).
  virtual std::string config_yaml() const = 0;
  virtual PriorShape shape() const = 0;

  virtual Status train(const PriorTrainingData& data, const TrainOptions& options,
                       const std::function<void(const PriorTrainProgress&)>& progress) = 0;
  /// The tokens of each window, drawn autoregressively (condition.tokens is not read).
  virtual Expected<PriorSample> sample(const PriorWindows& condition, const PriorSampleOptions& options) const = 0;
  virtual Expected<PriorScore> evaluate(const PriorWindows& windows) const = 0;
  /// The arithmetic of train() from now on (prior train --precision; without it the prior's own
  /// default, `training.precision` of the built-in gpt's config); config_yaml() then records it.
  /// Sampling and evaluation stay float32. The default accepts fp32 and refuses bf16.
  virtual Status set_precision(Precision precision) {
    if (precision == Precision::Float32) return {};
    return general_error("prior '" + name() + "' trains in float32 only (precision bf16 is not available for it)");
  }

  /// The learned state (weights), written by the prior file (data-spec/prior.md).
  virtual Status save(std::ostream& out) const = 0;
  virtual Status load(std::istream& in) = 0;
  /// What a run needs beyond `save` to continue where it stopped; the defaults refuse.
  virtual Status save_training_state(std::ostream&) const {
    return general_error("prior '" + name() + "' cannot save a training checkpoint");
  }
  virtual Status load_training_state(std::istream&) {
    return general_error("prior '" + name() + "' cannot resume training from a checkpoint");
  }
  /// Steps trained so far (0 for a fresh prior).
  virtual long trained_steps() const { return 0; }
};

/// Creates a prior from its YAML config (empty: all defaults) for the given shape.
using PriorFactory = std::function<Expected<std::unique_ptr<Prior>>(const std::string& config_yaml, const PriorShape& shape)>;

}  // namespace plugins
}  // namespace bvhtok
