// The motion-embedder plugin interface: a feature extractor that maps chunks of joint positions to
// feature vectors, trained on natural motion. The Frechet Gesture Distance compares the statistics
// of these features over two sets of clips (data-spec/metrics.md). The built-in embedder, "fgd-conv",
// is a small convolutional autoencoder whose encoder gives the features.
//
// Chunks are float32 (N, T, C): N chunks of T frames of C = 3 x joints coordinates, made
// translation-free and divided by a scale (metrics/frechet.hpp, position_chunks). Features are
// float32 (N, D). One embedder takes chunks of any length T >= 1.
#pragma once

#include <functional>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "bvhtok/plugins/tensor.hpp"
#include "bvhtok/plugins/training.hpp"
#include "bvhtok/base/error.hpp"

namespace bvhtok {
inline namespace plugins {

/// Training chunks, one set per chunk length (all with the embedder's C channels).
struct EmbedderTrainingData {
  std::vector<TensorView> train;       ///< float32 (N_i, T_i, C), N_i >= 1
  std::vector<TensorView> validation;  ///< the same lengths or empty; sets may have N = 0
};

/// What an embedder reports while it trains.
struct EmbedderTrainProgress {
  long step = 0, steps = 0;
  double loss = 0;              ///< training reconstruction loss (mean squared error in scaled units)
  double validation_loss = -1;  ///< on the validation chunks now and then; negative when not measured at this step
};

class Embedder {
 public:
  virtual ~Embedder() = default;
  /// The registered name ("fgd-conv", ...).
  virtual std::string name() const = 0;
  /// The configuration in YAML, complete (every default written out).
  virtual std::string config_yaml() const = 0;
  /// C, the coordinates per frame the embedder reads.
  virtual int channels() const = 0;
  /// D, the length of a feature vector.
  virtual int feature_size() const = 0;

  virtual Status train(const EmbedderTrainingData& data, const TrainOptions& options,
                       const std::function<void(const EmbedderTrainProgress&)>& progress) = 0;
  /// The features of each chunk: float32 (N, D) for chunks float32 (N, T, C).
  virtual Expected<Tensor> embed(const TensorView& chunks) const = 0;

  /// The learned state (weights), kept in the FGD model file (data-spec/fgd-model.md).
  virtual Status save(std::ostream& out) const = 0;
  virtual Status load(std::istream& in) = 0;
};

/// Creates an embedder from its YAML config (empty: all defaults) for C = `channels`.
using EmbedderFactory = std::function<Expected<std::unique_ptr<Embedder>>(const std::string& config_yaml, int channels)>;

}  // namespace plugins
}  // namespace bvhtok
