// The gesture tokenizer of the seed paper: S. Lu and A. Feng, "The DeepMotion entry to the GENEA
// Challenge 2022", ICMI '22 (International Conference on Multimodal Interaction), ACM, 2022,
// doi:10.1145/3536221.3558059, section 4.2: a VQ-VAE that turns a window of T = 64 frames of motion
// features into T / 4 = 16 codebook indices and back. The encoder and decoder follow T2M-GPT
// (networks.hpp); the quantizer is the EMA vector quantizer with dead-code reset, or FSQ
// or residual VQ (quantizers.hpp). Shapes: x (N, P, T) features as channels, z (N, d, T / 4), indices (N, T / 4).
#pragma once

#include <torch/torch.h>

#include <functional>
#include <memory>
#include <optional>
#include <random>

#include "bvhtok/codec/codec_config.hpp"
#include "networks.hpp"
#include "quantizers.hpp"

namespace bvhtok::codec {

/// How a training batch's losses are normalised: by the whole batch (every rank's windows), so that
/// the ranks' gradients add up to the batch's.
struct LossScale {
  std::int64_t batch_size = 0;  ///< windows of the whole batch
  double variance = 1;          ///< of the normalised training data: the reconstruction loss is L1 / variance
};

/// What one training forward pass gives.
struct VqVaeOutput {
  torch::Tensor reconstruction;       ///< x_hat (N, P, T)
  torch::Tensor indices;              ///< (N, T / 4) int64; (N, layers_used, T / 4) for residual VQ
  torch::Tensor reconstruction_loss;  ///< scalar: sum |x_hat - x| / (batch_size T P) / variance
  torch::Tensor loss;                 ///< scalar: reconstruction + commitment weight x commitment + velocity weight x velocity
  int resets = 0;                     ///< dead codes the quantizer reset in this pass
  int layers_used = 1;                ///< residual layers used (quantizer dropout may keep fewer)
};

/// The three parts of the tokenizer, saved and loaded together (their names are the archive's keys).
struct VqVaeImpl : torch::nn::Module {
  VqVaeImpl(const CodecConfig& config, int feature_size);

  /// The training pass: encoder -> quantize (updating the codebook; `batch` gives what the quantizer
  /// must know of the whole batch, from this rank's latents) -> decoder, and the losses. With a
  /// `rounding_seed`, under bfloat16, the encoder's pass (forward and backward) rounds stochastically,
  /// its random streams drawn from the seed (torch_support::StochasticRounding); nullopt rounds to
  /// nearest (training.stochastic_rounding).
  VqVaeOutput forward(const torch::Tensor& x, const LossScale& scale, std::mt19937_64& rng,
                      const BatchContextOf& batch, std::optional<std::uint64_t> rounding_seed);
  /// Inference: features (N, P, T) -> indices (N, T / 4) int64 ((N, Q, T / 4) for residual VQ),
  /// through the encoder's inference pass. Within a torch_support::MixedPrecision scope the
  /// convolutions of forward, encode and decode run in bfloat16, the quantizer always in float32.
  torch::Tensor encode(const torch::Tensor& x);
  /// Inference: indices (N, T / 4) int64 ((N, q, T / 4), the first q residual layers) -> features
  /// (N, P, T), through the decoder's inference pass.
  torch::Tensor decode(const torch::Tensor& indices);

  /// quantizer->quantize in training, with autocast off.
  Quantized quantize_in_float32(const torch::Tensor& z, std::mt19937_64& rng, const BatchContextOf& batch);

  Encoder encoder{nullptr};
  std::shared_ptr<QuantizerImpl> quantizer;
  Decoder decoder{nullptr};
  double commitment_weight = 0, velocity_weight = 0;
};
TORCH_MODULE(VqVae);

}  // namespace bvhtok::codec
