// The configuration of the built-in GPT prior (`gpt`): one struct holding every number of the seed
// paper's second stage (section 4.3: Trimodal-style condition encoders, a GPT-2 decoder over codec
// tokens) as a named default, overridden key by key from YAML (schema: data-spec/prior-config.md).
// No torch here.
#pragma once

#include <string>
#include <vector>

#include "bvhtok/plugins/prior.hpp"
#include "bvhtok/base/error.hpp"

namespace bvhtok::prior {

/// Strided 1D convolutions over the raw waveform (Trimodal): one LeakyReLU layer per channel count,
/// the product of the strides being the audio samples per frame (800 at 16 kHz and 20 fps), so the
/// output has one vector per frame.
struct AudioEncoderConfig {
  std::vector<int> channels{16, 32, 64, 32};  ///< output channels of each layer; the last is d1
  std::vector<int> strides{5, 5, 4, 8};       ///< one per layer; product = samples per frame
  int kernel = 15;                            ///< samples (odd)
  double leaky_slope = 0.3;
};

/// A word embedding at every frame where the word is spoken (zero elsewhere), a temporal
/// convolution network over frames, then a linear layer to d2.
struct TextEncoderConfig {
  int embedding_dim = 64;               ///< replaced by the word vectors' dimension when they are given
  int channels = 64;                    ///< of the temporal convolutions
  int kernel = 2;                       ///< frames
  std::vector<int> dilations{1, 2, 4, 8};
  int output_dim = 32;                  ///< d2
};

/// The GPT-2 decoder: the condition as a prefix of vectors (each pooling `frames_per_condition`
/// frames of the concatenated audio and text features), then BOS and the tokens; pre-LayerNorm
/// blocks with masked self-attention (the prefix sees itself, a token sees the prefix and the tokens
/// before it), learned positions, a 4x GELU MLP. The defaults train on 2 cores; the paper scale is
/// about width 512, 6 to 8 layers.
struct TransformerConfig {
  int layers = 4;
  int heads = 8;
  int width = 256;               ///< d_model; a multiple of heads
  int mlp_ratio = 4;
  double dropout = 0.1;
  int frames_per_condition = 4;  ///< 64 frames -> 16 condition vectors; 1: one per frame (the paper's T x (d1 + d2))
  /// How several token streams (RVQ layers, body parts) are predicted; one stream ignores it.
  /// "depth": one transformer position per window position, stream 0 from its hidden state and each
  /// later stream from it plus the embeddings of the earlier streams' tokens there (RQ-Transformer);
  /// "parallel": every stream from the hidden state alone, independent given the past;
  /// "interleaved": one transformer position per token, position l's streams one after another.
  std::string streams = "depth";
};

/// The optimisation: AdamW with linear warm-up and gradient clipping, next-token cross-entropy.
struct PriorTrainingConfig {
  int batch_size = 32;
  double learning_rate = 3e-4;
  double beta1 = 0.9, beta2 = 0.95;
  double weight_decay = 0.01;
  long warmup_steps = 200;        ///< never longer than a tenth of the first run's steps
  double gradient_clip = 1.0;     ///< max global gradient norm; 0: off
  /// Probability that an input token is replaced by a random code (T2M-GPT uses 0.5): teaches the
  /// prior to continue sensibly after its own mistakes. Targets are never corrupted.
  double token_corruption = 0.1;
  long validate_every = 100;      ///< steps between validation measurements
  /// fp32, or bf16: mixed precision training (the linear layers and attention products in
  /// bfloat16 with float32 sums; weights, Adam's moments, layer norms, softmax and the loss in
  /// float32). Sampling and validation are float32 either way.
  std::string precision = "fp32";
};

struct PriorConfig {
  AudioEncoderConfig audio;
  TextEncoderConfig text;
  TransformerConfig transformer;
  PriorTrainingConfig training;
};

/// Parses `yaml` (empty: all defaults) over the defaults and checks every value against `shape`
/// (the strides must give one vector per frame; frames_per_condition must divide the window).
/// Unknown keys are errors naming the key and its line. With word vectors (shape.word_vector_size >
/// 0) the embedding dimension is theirs.
Expected<PriorConfig> parse_prior_config(const std::string& yaml, const PriorShape& shape);

/// The complete config as YAML (every value written out); parse_prior_config reads it back.
std::string prior_config_yaml(const PriorConfig& config);

}  // namespace bvhtok::prior
