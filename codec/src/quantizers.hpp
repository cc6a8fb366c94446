// The two quantizers behind the built-in codecs: the EMA vector quantizer of the seed paper (S. Lu and
// A. Feng, "The DeepMotion entry to the GENEA Challenge 2022", ICMI '22, doi:10.1145/3536221.3558059;
// after A. van den Oord et al., "Neural Discrete Representation Learning", NeurIPS 2017,
// arXiv:1711.00937), with dead-code reset as in T2M-GPT; and finite scalar quantization (F. Mentzer
// et al., "Finite Scalar Quantization: VQ-VAE Made Simple", ICLR 2024, arXiv:2309.15505); and residual
// VQ, layers of the first one on what the previous left (MoMask, arXiv:2312.00063). Latents are (N, d, L):
// L tokens of dimension d.
#pragma once

#include <torch/torch.h>

#include <functional>
#include <random>
#include <vector>

#include "bvhtok/codec/codec_config.hpp"

namespace bvhtok::codec {

struct Quantized {
  torch::Tensor latents;     ///< (N, d, L): the quantized latents, with a straight-through gradient to the input
  torch::Tensor indices;     ///< (N, L) int64 code indices; (N, layers_used, L) for a residual quantizer
  torch::Tensor commitment;  ///< scalar ||z - sg(q)||^2 (0 for FSQ; the mean over the layers used for residual)
  int resets = 0;            ///< dead codes replaced in this step
  int layers_used = 1;       ///< residual layers that quantized this batch (fewer than all under quantizer dropout)
};

/// What a training step's quantizer knows of the whole batch. In data-parallel training each rank
/// quantizes its part of the batch, and the codebook must change the same way on every rank.
struct BatchContext {
  /// (rows, d): the detached latents of the whole batch (every rank's), in batch order, the same on
  /// every rank; on one process, the latents being quantized.
  torch::Tensor all_latents;
  /// Replaces each tensor by its sum over the ranks (nothing on one process).
  std::function<void(const std::vector<torch::Tensor>&)> sum;
};

/// The batch context of the latents a quantizer quantizes (z, or a residual of it), from this rank's
/// part (N, d, L); empty: one process, no context needed.
using BatchContextOf = std::function<BatchContext(const torch::Tensor& latents)>;

/// A quantizer: latents -> codes -> latents. `training` updates its state (EMA, resets) using `rng`
/// and `batch`; losses are normalised by the whole batch's size, so the ranks' gradients add up.
struct QuantizerImpl : torch::nn::Module {
  virtual Quantized quantize(const torch::Tensor& z, bool training, std::mt19937_64& rng, const BatchContextOf& batch) = 0;
  /// (N, d, L) -> (N, L) int64 ((N, layers, L) for a residual quantizer), no gradient, no update.
  virtual torch::Tensor indices(const torch::Tensor& z) = 0;
  /// (N, L) int64 in [0, codebook_size) -> (N, d, L); a residual quantizer takes (N, q, L), its first q layers.
  virtual torch::Tensor dequantize(const torch::Tensor& indices) = 0;
  virtual int codebook_size() const = 0;
  /// Token streams it gives: its residual layers, else 1.
  virtual int layers() const { return 1; }
};

/// Nearest-neighbour codebook of |V| x d, updated by exponential moving averages of the assigned
/// latents (Laplace-smoothed counts), initialised from the first batch's latents, dead codes reset
/// to random current latents.
struct VectorQuantizerImpl : QuantizerImpl {
  VectorQuantizerImpl(const VectorQuantizerConfig& config, int code_dim);
  Quantized quantize(const torch::Tensor& z, bool training, std::mt19937_64& rng, const BatchContextOf& batch) override;
  torch::Tensor indices(const torch::Tensor& z) override;
  torch::Tensor dequantize(const torch::Tensor& indices) override;
  int codebook_size() const override { return config_.codebook_size; }

  torch::Tensor codebook, ema_count, ema_sum, initialised;  // buffers: saved with the module

 private:
  torch::Tensor nearest(const torch::Tensor& flat) const;  // (M, d) -> (M,) int64
  void initialise(const torch::Tensor& flat, std::mt19937_64& rng);
  void update(const torch::Tensor& flat, const torch::Tensor& codes, const BatchContext& batch);
  int reset_dead(const torch::Tensor& flat, std::mt19937_64& rng);
  VectorQuantizerConfig config_;
};

/// Finite scalar quantization: a 1x1 projection to len(levels) dimensions, tanh bounding, rounding
/// to the levels (straight-through), the code = the mixed-radix number of the rounded values.
struct ScalarQuantizerImpl : QuantizerImpl {
  ScalarQuantizerImpl(const FsqConfig& config, int code_dim);
  Quantized quantize(const torch::Tensor& z, bool training, std::mt19937_64& rng, const BatchContextOf& batch) override;
  torch::Tensor indices(const torch::Tensor& z) override;
  torch::Tensor dequantize(const torch::Tensor& indices) override;
  int codebook_size() const override;

  torch::nn::Conv1d project_in{nullptr}, project_out{nullptr};

 private:
  torch::Tensor rounded(const torch::Tensor& z);  // (N, n, L) levels in [-1, 1], straight-through
  torch::Tensor levels_, half_width_, half_range_, offset_, shift_, basis_;  // (n,) each, float
  FsqConfig config_;
};

/// Residual VQ: Q vector quantizers, layer q quantizing what layers 0..q-1 left of the latent; the
/// quantized latent is the sum of the chosen codes (straight-through to z once). In training, with
/// probability `dropout_probability` a batch uses only its first q layers (q uniform in 1..Q), and
/// only those layers' codebooks learn from it.
struct ResidualQuantizerImpl : QuantizerImpl {
  ResidualQuantizerImpl(const ResidualConfig& residual, const VectorQuantizerConfig& layer, int code_dim);
  Quantized quantize(const torch::Tensor& z, bool training, std::mt19937_64& rng, const BatchContextOf& batch) override;
  torch::Tensor indices(const torch::Tensor& z) override;
  torch::Tensor dequantize(const torch::Tensor& indices) override;
  int codebook_size() const override { return layers_.front()->codebook_size(); }
  int layers() const override { return static_cast<int>(layers_.size()); }

 private:
  std::vector<std::shared_ptr<VectorQuantizerImpl>> layers_;  // registered as layer0, layer1, ...
  double dropout_probability_;
};

}  // namespace bvhtok::codec
