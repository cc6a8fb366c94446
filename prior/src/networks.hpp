// The networks of the GPT prior of S. Lu and A. Feng, "The DeepMotion entry to the GENEA Challenge
// 2022", ICMI '22, ACM, doi:10.1145/3536221.3558059 (section 4.3); prior_config.hpp has the numbers:
// the audio and text condition encoders (after Y. Yoon et al., "Speech Gesture Generation from the
// Trimodal Context of Text, Audio, and Speaker Identity", ACM TOG 39(6), 2020,
// doi:10.1145/3414685.3417838) and the GPT-2 decoder over codec tokens (A. Radford et al., "Language
// Models are Unsupervised Multitask Learners", OpenAI, 2019). Shapes are (batch, ...).
#pragma once

#include <torch/torch.h>

#include "bvhtok/prior/prior_config.hpp"

namespace bvhtok::prior {

/// Raw waveform (N, S) in [-1, 1] -> per-frame features (N, T, d1), T = S / product(strides).
struct AudioEncoderImpl : torch::nn::Module {
  explicit AudioEncoderImpl(const AudioEncoderConfig& config);
  torch::Tensor forward(const torch::Tensor& audio);
  torch::nn::Sequential layers;
  int output_dim = 0;
};
TORCH_MODULE(AudioEncoder);

/// Word ids per frame (N, T) (0: none, the embedding's row 0 stays zero) -> (N, T, d2): embedding,
/// a temporal convolution network (ReLU after each dilated conv), a linear layer.
struct TextEncoderImpl : torch::nn::Module {
  TextEncoderImpl(const TextEncoderConfig& config, int word_ids);
  torch::Tensor forward(const torch::Tensor& word_ids);
  torch::nn::Embedding embedding{nullptr};
  torch::nn::ModuleList convolutions;
  torch::nn::Linear output{nullptr};
  std::vector<int> dilations;
};
TORCH_MODULE(TextEncoder);

/// Audio and text of a window -> the condition prefix (N, C, width): the per-frame features
/// concatenated (the paper's f_c, T x (d1 + d2)), every `frames_per_condition` frames pooled by a
/// linear layer into one vector.
struct ConditionEncoderImpl : torch::nn::Module {
  ConditionEncoderImpl(const PriorConfig& config, int word_ids);
  torch::Tensor forward(const torch::Tensor& audio, const torch::Tensor& word_ids);
  AudioEncoder audio{nullptr};
  TextEncoder text{nullptr};
  torch::nn::Linear pool{nullptr};
  int frames_per_condition = 1;
};
TORCH_MODULE(ConditionEncoder);

/// The keys and values of the positions seen so far, per layer (N, heads, L, d_head): sampling
/// computes each new position once instead of re-running the whole sequence.
struct KeyValueCache {
  std::vector<torch::Tensor> keys, values;
};

/// softmax(Q K^T / sqrt(d_head) + mask) V over `heads` heads, written out (libtorch 1.13 has no
/// fused attention). `mask` is additive: 0 where attending is allowed, -inf elsewhere; undefined:
/// every position is seen. With `keys` and `values` (a layer's cache), x's positions attend to the
/// cached ones too, and are appended to them.
struct SelfAttentionImpl : torch::nn::Module {
  SelfAttentionImpl(int width, int heads, double dropout);
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& mask, torch::Tensor* keys = nullptr,
                        torch::Tensor* values = nullptr);
  torch::nn::Linear qkv{nullptr}, projection{nullptr};
  torch::nn::Dropout attention_dropout{nullptr}, output_dropout{nullptr};
  int heads;
};
TORCH_MODULE(SelfAttention);

/// A pre-LayerNorm GPT-2 block: x + attention(ln(x)), then x + mlp(ln(x)).
struct BlockImpl : torch::nn::Module {
  explicit BlockImpl(const TransformerConfig& config);
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& mask, torch::Tensor* keys = nullptr,
                        torch::Tensor* values = nullptr);
  torch::nn::LayerNorm attention_norm{nullptr}, mlp_norm{nullptr};
  SelfAttention attention{nullptr};
  torch::nn::Linear expand{nullptr}, contract{nullptr};
  torch::nn::Dropout dropout{nullptr};
};
TORCH_MODULE(Block);

/// The decoder: [condition prefix (C vectors), BOS, t_0, ..., t_{n-2}] -> logits (N, n, |V|) of
/// t_0 .. t_{n-1}. Token id |V| is BOS.
struct GptImpl : torch::nn::Module {
  GptImpl(const TransformerConfig& config, int condition_length, int tokens, int codebook_size);
  /// `condition` (N, C, width); `inputs` (N, n) long, BOS first, n <= tokens.
  torch::Tensor forward(const torch::Tensor& condition, const torch::Tensor& inputs);
  /// forward(), also filling `cache` with every layer's keys and values (for step()).
  torch::Tensor start(const torch::Tensor& condition, const torch::Tensor& inputs, KeyValueCache& cache);
  /// The logits (N, |V|) after one more input token (N, 1) at token index `index` (BOS is index 0),
  /// attending to the cached positions; extends `cache`. Equal to forward() on the whole sequence.
  torch::Tensor step(const torch::Tensor& token, std::int64_t index, KeyValueCache& cache);
  /// The additive mask for C + n positions.
  torch::Tensor mask(std::int64_t length) const;
  torch::nn::Embedding token_embedding{nullptr}, position_embedding{nullptr};
  torch::nn::Dropout dropout{nullptr};
  torch::nn::ModuleList blocks;
  torch::nn::LayerNorm final_norm{nullptr};
  torch::nn::Linear head{nullptr};
  int condition_length, codebook_size;

 private:
  torch::Tensor run(const torch::Tensor& condition, const torch::Tensor& inputs, KeyValueCache* cache);
};
TORCH_MODULE(Gpt);

/// What one teacher-forced pass of the prior gives.
struct GptPriorOutput {
  torch::Tensor logits;  ///< (N, K, |V|): the predicted distribution of each token t_k
  torch::Tensor loss;    ///< scalar: summed cross-entropy of the targets / `tokens_counted`, nats
};

/// The prior of the seed paper (S. Lu and A. Feng, "The DeepMotion entry to the GENEA Challenge
/// 2022", ICMI '22, ACM, doi:10.1145/3536221.3558059, section 4.3): a window's audio and words make
/// the condition prefix, and a GPT-2 decoder predicts the window's K codec tokens one after another.
/// Both halves are saved and loaded together (their names are the archive's keys).
struct GptPriorImpl : torch::nn::Module {
  GptPriorImpl(const PriorConfig& config, const PriorShape& shape);
  /// audio (N, S) float in [-1, 1], word_ids (N, T) long, tokens (N, K) long targets; `inputs` (N, K)
  /// long, the decoder's inputs [BOS, t_0, ..., t_{K-2}] (corrupted in training), undefined: from
  /// `tokens`; `tokens_counted` normalises the loss (the whole batch's tokens; 0: N K).
  GptPriorOutput forward(const torch::Tensor& audio, const torch::Tensor& word_ids, const torch::Tensor& tokens,
                         const torch::Tensor& inputs = {}, double tokens_counted = 0);
  ConditionEncoder condition{nullptr};
  Gpt gpt{nullptr};
  std::int64_t bos = 0;  ///< the BOS token id: |V|
};
TORCH_MODULE(GptPrior);

/// [BOS, t_0, ..., t_{K-2}]: the decoder's inputs for targets `tokens` (N, K) long.
torch::Tensor shifted_inputs(const torch::Tensor& tokens, std::int64_t bos);

}  // namespace bvhtok::prior
