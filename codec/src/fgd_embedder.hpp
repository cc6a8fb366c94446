// The built-in motion embedder "fgd-conv": the feature extractor of the Frechet Gesture Distance,
// a small 1D convolutional autoencoder over chunks of joint positions (after the FGD extractor of
// Yoon et al. 2020, made length-agnostic by adaptive pooling). The encoder's output is the feature.
//   encoder: conv k3 (C -> w), conv k4 stride 2 (w -> w), conv k3 (w -> 2w), LeakyReLU after each,
//            adaptive average pooling to P frames, linear (2w P -> D)
//   decoder: linear (D -> 2w P), LeakyReLU, linear interpolation to T frames, conv k3 (2w -> w),
//            conv k3 (w -> w), conv k3 (w -> C)
// Trained with Adam on the mean squared reconstruction error, one chunk length per step in turn.
#pragma once

#include <torch/torch.h>

#include <string>

#include "bvhtok/plugins/embedder.hpp"

namespace bvhtok::codec {

/// Every number of fgd-conv, with its default; YAML overrides (data-spec/fgd-model.md).
struct FgdEmbedderConfig {
  struct Network {
    int width = 64;          ///< w, channels of the first convolutions
    int feature_size = 32;   ///< D, the feature vector (Yoon et al. use 32)
    int pooled_frames = 8;   ///< P, frames after adaptive pooling
    double leaky_slope = 0.2;
  } network;
  struct Training {
    int batch_size = 64;
    double learning_rate = 1e-3;
    int validate_every = 100;  ///< steps between validation losses
  } training;
};

/// Parses the YAML config (empty: defaults); errors name "embedder config", the key and its line.
Expected<FgdEmbedderConfig> parse_fgd_embedder_config(const std::string& yaml);
/// The complete config as YAML (every default written out); parses back to the same values.
std::string fgd_embedder_config_yaml(const FgdEmbedderConfig& config);

struct ChunkAutoencoderImpl : torch::nn::Module {
  ChunkAutoencoderImpl(const FgdEmbedderConfig::Network& network, int channels);
  /// Features (N, D) of chunks (N, C, T).
  torch::Tensor encode(const torch::Tensor& chunks);
  /// Chunks (N, C, frames) from features (N, D).
  torch::Tensor decode(const torch::Tensor& features, std::int64_t frames);

  FgdEmbedderConfig::Network network;
  torch::nn::Sequential encoder{nullptr};
  torch::nn::Linear to_feature{nullptr}, from_feature{nullptr};
  torch::nn::Sequential decoder{nullptr};
};
TORCH_MODULE(ChunkAutoencoder);

class FgdEmbedder final : public Embedder {
 public:
  FgdEmbedder(FgdEmbedderConfig config, int channels);
  std::string name() const override { return "fgd-conv"; }
  std::string config_yaml() const override { return fgd_embedder_config_yaml(config_); }
  int channels() const override { return channels_; }
  int feature_size() const override { return config_.network.feature_size; }
  Status train(const EmbedderTrainingData& data, const TrainOptions& options,
               const std::function<void(const EmbedderTrainProgress&)>& progress) override;
  Expected<Tensor> embed(const TensorView& chunks) const override;
  Status save(std::ostream& out) const override;
  Status load(std::istream& in) override;

 private:
  double validation_loss(const std::vector<TensorView>& sets) const;
  FgdEmbedderConfig config_;
  int channels_;
  mutable ChunkAutoencoder net_{nullptr};  // forward passes are not const in libtorch
};

}  // namespace bvhtok::codec
