// The codec plugin interface: a motion tokenizer that turns windows of features into codebook
// indices and back (the VQ-VAE of the seed paper is one; FSQ another; plugins add more).
//
// Shapes: windows are float32 (N, T, P) — N windows of T frames of P features, normalised with the
// dataset's mean and std; indices are int32 (N, tokens_per_window()), the codec's token streams side
// by side (token_streams.hpp), each token inside its stream's codebook.
// A codec is created from its YAML config by a factory registered under its name (registry.hpp).
#pragma once

#include <functional>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "bvhtok/plugins/tensor.hpp"
#include "bvhtok/plugins/token_streams.hpp"
#include "bvhtok/plugins/precision.hpp"
#include "bvhtok/plugins/training.hpp"
#include "bvhtok/base/error.hpp"

namespace bvhtok {
inline namespace plugins {

/// Version of this interface (codec.hpp, prior.hpp, embedder.hpp, tensor.hpp, training.hpp, distributed.hpp,
/// registry.hpp). A plugin built against another version is refused at load time, naming both versions. Bump
/// on any change to these headers.
constexpr int kPluginInterfaceVersion = 8;  // 3 added priors, 4 motion embedders, 5 one TrainOptions for all kinds, 6 token streams and CodecShape, 7 precision (Codec and Prior set_precision), 8 TrainOptions::stop_check

/// Training data handed to a codec: normalised windows, split into training and validation sets.
/// In a distributed run (options.distributed) each rank holds a shard: window t of the whole
/// training set (t = 0 .. train_total - 1) is row t / world_size of rank t % world_size's `train`;
/// the same for validation.
struct CodecTrainingData {
  TensorView train;       ///< float32 (N, T, P)
  TensorView validation;  ///< float32 (M, T, P); M may be 0
  std::int64_t train_total = -1;       ///< windows of the whole training set; -1: train.shape[0] (not sharded)
  std::int64_t validation_total = -1;  ///< the same for validation
};

/// How one token stream's codes were used in a training step's batch.
struct StreamUsage {
  double perplexity = 0;  ///< exp(entropy) of the stream's code usage
  int codes_used = 0;     ///< distinct codes of the stream in the batch
};

/// What a codec reports while it trains (a progress line is drawn from it).
struct CodecTrainProgress {
  long step = 0, steps = 0;
  double loss = 0, reconstruction = 0;  ///< training loss and its reconstruction part
  double perplexity = 0;                ///< exp(entropy) of code usage (stream 0's in a multi-stream codec)
  int codes_used = 0;                   ///< distinct codes used in the step's batch (stream 0's)
  std::vector<StreamUsage> streams;     ///< per token stream of a multi-stream codec; may be empty for one stream
  int resets = 0;                       ///< dead codes reset in the step
  double communication_seconds = 0;     ///< time spent exchanging with the other ranks so far (0 on one process)
  /// Reconstruction loss on the validation windows, measured now and then; negative when not
  /// measured at this step (or there are no validation windows).
  double validation_reconstruction = -1;
};

class Codec {
 public:
  virtual ~Codec() = default;
  /// The registered name ("vqvae", "fsq", ...).
  virtual std::string name() const = 0;
  /// The configuration in YAML, complete (every default written out).
  virtual std::string config_yaml() const = 0;
  /// T and P of the windows it takes.
  virtual int window_frames() const = 0;
  virtual int feature_size() const = 0;
  /// Tokens of one window, every stream's together.
  virtual int tokens_per_window() const = 0;
  /// The codebook of a single-stream codec; the largest stream's for several.
  virtual int codebook_size() const = 0;
  /// The token streams, side by side in the indices; one for a single-codebook codec.
  virtual TokenStreams streams() const { return single_stream(codebook_size(), tokens_per_window()); }
  /// Whether decode() also takes the first s streams alone (s >= 1): residual layers, coarse to fine.
  virtual bool decodes_stream_prefixes() const { return false; }

  virtual Status train(const CodecTrainingData& data, const TrainOptions& options,
                       const std::function<void(const CodecTrainProgress&)>& progress) = 0;
  /// float32 (N, T, P) -> int32 (N, tokens_per_window()).
  virtual Expected<Tensor> encode(const TensorView& windows) const = 0;
  /// int32 (N, tokens_per_window()) -> float32 (N, T, P); where decodes_stream_prefixes(), also
  /// int32 (N, stream_tokens(streams(), s)) for the first s streams.
  virtual Expected<Tensor> decode(const TensorView& indices) const = 0;
  /// The arithmetic of train(), encode() and decode() from now on (--precision of codec train,
  /// tokenize, decode and generate; without it the codec's own default, its config's `precision` for
  /// the built-in codecs). config_yaml() then records it. Errors: a codec that computes in float32
  /// only refuses bf16 (this default). A processor without bfloat16 instructions makes train(),
  /// encode() and decode() in bf16 return an error (require_bf16 in base/cpu_features.hpp).
  virtual Status set_precision(Precision precision) {
    if (precision == Precision::Float32) return {};
    return general_error("codec '" + name() + "' computes in float32 only (precision bf16 is not available for it)");
  }

  /// The learned state (weights), written after the config by the model file (data-spec/model.md).
  virtual Status save(std::ostream& out) const = 0;
  virtual Status load(std::istream& in) = 0;

  /// What a run needs beyond `save` to continue where it stopped (optimizer moments, step count,
  /// random state). After load() and load_training_state(), train() continues from that step up
  /// to options.steps. Codecs that cannot resume keep these defaults, which refuse.
  virtual Status save_training_state(std::ostream&) const {
    return general_error("codec '" + name() + "' cannot save a training checkpoint");
  }
  virtual Status load_training_state(std::istream&) {
    return general_error("codec '" + name() + "' cannot resume training from a checkpoint");
  }
  /// Steps trained so far (0 for a fresh codec).
  virtual long trained_steps() const { return 0; }
};

struct CodecShape;
/// Creates a codec from its YAML config (empty: all defaults) for windows of the given shape.
using CodecFactory = std::function<Expected<std::unique_ptr<Codec>>(const std::string& config_yaml, const CodecShape& shape)>;

/// What a codec is built for.
struct CodecShape {
  int window_frames = 0;  ///< T
  int feature_size = 0;   ///< P
  /// The feature joints in order (data-spec/dataset.md, windows.npy): joint j's 6D rotation is
  /// features 6j .. 6j + 5, and the P - 6J features after the last joint's are the root's motion.
  /// Empty where unknown; a codec that needs the names (a body-part codec) then refuses.
  std::vector<std::string> joints;
  /// Creates another registered codec by name (Registry::create_codec fills it in), for codecs built
  /// of codecs; empty where there is no registry.
  std::function<Expected<std::unique_ptr<Codec>>(const std::string& name, const std::string& config_yaml, const CodecShape& shape)>
      create_codec;
};

}  // namespace plugins
}  // namespace bvhtok
