// The configuration of the built-in torch codecs (`vqvae`, `fsq` and `rvq`): one struct holding every
// number of the seed paper's tokenizer (section 4.2) and of T2M-GPT's training recipe as a named
// default, overridden key by key from YAML (schema: data-spec/codec-config.md). No torch here.
#pragma once

#include <string>
#include <vector>

#include "bvhtok/base/error.hpp"
#include "bvhtok/plugins/precision.hpp"

namespace bvhtok::codec {

/// The 1D convolution encoder and decoder (T2M-GPT topology): Conv1d(P->width, k3), ReLU, then per
/// downsampling step a strided Conv1d(k4, stride 2) and `residual_depth` dilated residual blocks;
/// finally Conv1d(width->code_dim, k3). The decoder mirrors it with nearest x2 upsampling.
struct NetworkConfig {
  int width = 256;            ///< channels W of the hidden convolutions (the paper scale is 512)
  int code_dim = 128;         ///< d: dimension of each latent (the paper's 128)
  int downsample_steps = 2;   ///< s = 2^steps frames per token: 64 frames -> 16 tokens
  int residual_depth = 3;     ///< residual blocks per step
  int dilation_growth = 3;    ///< dilations 1, 3, 9, ... within a step
};

/// The vector quantizer: a codebook updated by exponential moving averages, with dead-code reset.
struct VectorQuantizerConfig {
  int codebook_size = 0;         ///< |V|; 0: the paper's default, 128 up to 18 joints (upper body), else 1024
  double ema_decay = 0.99;       ///< decay of the codebook's moving averages
  double laplace_epsilon = 1e-5; ///< Laplace smoothing of the code counts
  double commitment = 0.02;      ///< beta: weight of ||z - sg(q)||^2 (T2M-GPT, Jukebox)
  std::string init = "data";     ///< "data": codebook from the first batch's encoder outputs; "random": N(0,1)
  bool reset_dead_codes = true;  ///< replace rarely used codes by current encoder outputs (Jukebox)
  /// A code is dead when its moving-average count per step falls below this fraction of the
  /// expected count (batch x tokens / |V|): relative, so it means the same at any batch size.
  double dead_fraction = 0.1;
};

/// Finite scalar quantization (Mentzer et al. 2023): project each latent to len(levels) numbers,
/// bound them with tanh and round each to its number of levels. Codebook size = product of levels.
struct FsqConfig {
  std::vector<int> levels;  ///< empty: [8, 5, 5, 5] (1000 codes) above 18 joints, else [5, 5, 5] (125)
};

/// Residual vector quantization (MoMask: C. Guo et al., "MoMask: Generative Masked Modeling of 3D
/// Human Motions", CVPR 2024, arXiv:2312.00063; after N. Zeghidour et al., "SoundStream", 2021,
/// arXiv:2107.03312): `layers` vector quantizers, each configured by `vq` (its own EMA codebook of
/// vq.codebook_size codes with dead-code reset), the first quantizing the latent and each next one
/// what the previous left (the residual). Each layer is a token stream; any first layers decode.
struct ResidualConfig {
  int layers = 6;                    ///< Q: quantizer layers (MoMask's 6)
  /// Quantizer dropout: with this probability a training batch keeps only its first q layers, q drawn
  /// uniformly from 1..Q (MoMask's 0.2), so that every prefix of the layers learns to decode.
  double dropout_probability = 0.2;
};

/// The optimisation (AdamW with linear warm-up, the loss of the paper).
struct TrainingConfig {
  int batch_size = 32;          ///< windows per step
  double learning_rate = 2e-4;  ///< after warm-up
  double beta1 = 0.9, beta2 = 0.99;
  double weight_decay = 0.0;
  long warmup_steps = 1000;     ///< linear warm-up, never longer than a tenth of the first run's steps (a resumed run keeps it)
  double velocity_weight = 0.5; ///< weight of the L1 loss on frame differences (0: off)
  long validate_every = 100;    ///< steps between validation measurements
  /// Under bf16: the encoder's training pass rounds its bfloat16 values stochastically
  /// (torch_support/stochastic_rounding.hpp) rather than to nearest. Measured on the tokenizer
  /// protocol over 17 seeds it moves the held-out error from +4.7 % (cm) / +1.8 % (deg) above
  /// float32's to +2.8 % / +3.1 %, not a clear gain, at 3 % more time per step. Nothing under fp32.
  bool stochastic_rounding = false;
};

/// Everything the built-in codecs are configured by. `quantizer` is "vq" (codec vqvae), "fsq" or
/// "rvq" (codec rvq: `residual` layers of the `vq` quantizer).
struct CodecConfig {
  std::string quantizer = "vq";
  /// The arithmetic of training and, unless --precision says otherwise, of encode and decode:
  /// fp32, or bf16 (mixed precision: the convolutions in bfloat16 with float32 sums; weights, Adam's
  /// moments and the codebook's statistics in float32). `codec train --precision` overrides it and
  /// the trained model records the precision it was trained in.
  Precision precision = Precision::Float32;
  NetworkConfig network;
  VectorQuantizerConfig vq;
  FsqConfig fsq;
  ResidualConfig residual;
  TrainingConfig training;

  /// Latent positions per window: T / 2^downsample_steps (16 for 64 frames).
  int token_positions(int window_frames) const { return window_frames >> network.downsample_steps; }
  /// Token streams: the residual layers (rvq), else 1.
  int streams() const { return quantizer == "rvq" ? residual.layers : 1; }
  /// Tokens per window, every stream's: positions x streams.
  int tokens_per_window(int window_frames) const { return token_positions(window_frames) * streams(); }
  /// |V| (vq, and each rvq layer) or the product of the FSQ levels.
  int codebook_size() const;
};

/// Parses `yaml` (empty: all defaults) over the defaults for windows of `window_frames` x
/// `feature_size` (which choose the preset-dependent defaults), and checks every value. Unknown keys
/// are errors, naming the key and its line.
Expected<CodecConfig> parse_codec_config(const std::string& yaml, const std::string& quantizer, int window_frames,
                                         int feature_size);

/// The complete config as YAML (every value written out); parse_codec_config reads it back.
std::string codec_config_yaml(const CodecConfig& config);

}  // namespace bvhtok::codec
