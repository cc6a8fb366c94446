// The networks of the GPT prior of S. Lu and A. Feng, "The DeepMotion entry to the GENEA Challenge
// 2022", ICMI '22, ACM, doi:10.1145/3536221.3558059 (section 4.3); prior_config.hpp has the numbers:
// the audio and text condition encoders (after Y. Yoon et al., "Speech Gesture Generation from the
// Trimodal Context of Text, Audio, and Speaker Identity", ACM TOG 39(6), 2020,
// doi:10.1145/3414685.3417838) and the GPT-2 decoder over codec tokens (A. Radford et al., "Language
// Models are Unsupervised Multitask Learners", OpenAI, 2019). Shapes are (batch, ...).
#pragma once

#include <torch/torch.h>

#include <vector>

#include "bvhtok/prior/prior_config.hpp"
#include "bvhtok/torch_support/dropout.hpp"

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
  torch_support::Dropout attention_dropout{nullptr}, output_dropout{nullptr};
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
  torch_support::Dropout dropout{nullptr};
};
TORCH_MODULE(Block);

/// The decoder: [condition prefix (C vectors), BOS, t_0, ..., t_{n-2}] -> logits (N, n, |V|) of
/// t_0 .. t_{n-1}. Token id |V| is BOS.
///
/// With S > 1 aligned token streams (RVQ layers or body parts) of `positions` tokens each, the
/// transformer still runs over `positions` positions, not S x positions (after MoMask, C. Guo et
/// al., CVPR 2024, arXiv:2312.00063, and the RQ-Transformer, D. Lee et al., CVPR 2022,
/// arXiv:2203.01941): position l's input is the sum of every stream's embedding of its token at
/// position l - 1 (each stream's BOS, id codebooks[s], at position 0), and the hidden state h_l
/// predicts position l's tokens, stream 0 from head(h_l), stream j > 0 from
/// stream_heads[j-1](h_l + sum_{i<j} depth_embeddings[i](token_i at l)): a depth step conditioned
/// on the earlier streams of the same position (transformer.streams "depth"), or from
/// stream_heads[j-1](h_l) alone ("parallel": no depth embeddings). With one stream only the seed
/// paper's modules exist (their names are the archive's keys). ("interleaved" is a one-stream
/// decoder over every stream's tokens in turn: GptPriorImpl.)
struct GptImpl : torch::nn::Module {
  /// One stream of `tokens` tokens in [0, codebook_size).
  GptImpl(const TransformerConfig& config, int condition_length, int tokens, int codebook_size);
  /// S = codebooks.size() >= 1 aligned streams of `positions` tokens, stream s's in [0, codebooks[s]).
  GptImpl(const TransformerConfig& config, int condition_length, int positions, std::vector<int> codebooks);
  /// One stream: `condition` (N, C, width); `inputs` (N, n) long, BOS first, n <= tokens.
  torch::Tensor forward(const torch::Tensor& condition, const torch::Tensor& inputs);
  /// forward(), also filling `cache` with every layer's keys and values (for step()).
  torch::Tensor start(const torch::Tensor& condition, const torch::Tensor& inputs, KeyValueCache& cache);
  /// The logits (N, |V|) after one more input token (N, 1) at token index `index` (BOS is index 0),
  /// attending to the cached positions; extends `cache`. Equal to forward() on the whole sequence.
  torch::Tensor step(const torch::Tensor& token, std::int64_t index, KeyValueCache& cache);

  /// Any S: the input embeddings (N, n, width) of `inputs` (N, S, n) long, stream s's inputs in
  /// [0, codebooks[s]] (codebooks[s] is its BOS): the sum of the streams' token embeddings.
  torch::Tensor embed(const torch::Tensor& inputs);
  /// The final-normed hidden states (N, n, width) of the token positions after the `condition`
  /// prefix (N, C, width), for embedded inputs (N, n, width); with `cache`, fills it (for step_hidden()).
  torch::Tensor hidden(const torch::Tensor& condition, const torch::Tensor& embedded, KeyValueCache* cache);
  /// The hidden state (N, 1, width) of one more embedded position (N, 1, width) at token index
  /// `index`, attending to the cached positions; extends `cache`.
  torch::Tensor step_hidden(const torch::Tensor& embedded, std::int64_t index, KeyValueCache& cache);
  /// Stream s's logits (..., codebooks[s]) from hidden states (..., width) plus, for s > 0, `depth`
  /// (..., width): the sum of depth_embedding(i, token i) over the streams i < s of the same position
  /// (undefined with parallel heads).
  torch::Tensor stream_logits(const torch::Tensor& hidden, std::size_t stream, const torch::Tensor& depth);
  /// What stream s's tokens (...) long add to the depth sum of the later streams: (..., width);
  /// undefined with parallel heads.
  torch::Tensor depth_embedding(std::size_t stream, const torch::Tensor& tokens);
  /// Teacher-forced, any S: each stream's logits (N, n, codebooks[s]) from `inputs` (N, S, n) long
  /// (embed()) and the true tokens (N, S, n) long of the same positions (the depth steps' inputs).
  std::vector<torch::Tensor> stream_forward(const torch::Tensor& condition, const torch::Tensor& inputs,
                                            const torch::Tensor& tokens);

  /// The additive mask for C + n positions.
  torch::Tensor mask(std::int64_t length) const;
  torch::nn::Embedding token_embedding{nullptr}, position_embedding{nullptr};  ///< stream 0's tokens (and BOS); positions
  torch_support::Dropout dropout{nullptr};
  torch::nn::ModuleList blocks;
  torch::nn::LayerNorm final_norm{nullptr};
  torch::nn::Linear head{nullptr};  ///< stream 0's logits
  /// S > 1 only (not registered for one stream): the input embeddings of streams 1..S-1 (BOS
  /// included), the depth embeddings of streams 0..S-2 and the heads of streams 1..S-1.
  torch::nn::ModuleList stream_embeddings, depth_embeddings, stream_heads;
  int condition_length;
  std::vector<int> codebooks;  ///< per stream: its tokens are in [0, codebooks[s])
  bool depth_steps = false;    ///< S > 1 with transformer.streams "depth": the heads see the earlier streams

 private:
  torch::Tensor run(const torch::Tensor& condition, const torch::Tensor& inputs, KeyValueCache* cache);
};
TORCH_MODULE(Gpt);

/// What one teacher-forced pass of the prior gives.
struct GptPriorOutput {
  /// (N, K, |V|): the predicted distribution of each token t_k, in the window's layout (stream s's
  /// token t at k = s L + t); |V| is the largest codebook, -inf beyond a smaller stream's
  torch::Tensor logits;
  torch::Tensor loss;    ///< scalar: summed cross-entropy of the targets / `tokens_counted`, nats
};

/// The prior of the seed paper (S. Lu and A. Feng, "The DeepMotion entry to the GENEA Challenge
/// 2022", ICMI '22, ACM, doi:10.1145/3536221.3558059, section 4.3): a window's audio and words make
/// the condition prefix, and a GPT-2 decoder predicts the window's K codec tokens one after another
/// (with S aligned token streams: L = K / S positions of S tokens each, GptImpl; or, with
/// transformer.streams "interleaved", one decoder position per token in the order t(0, 0), t(1, 0),
/// ..., t(S-1, 0), t(0, 1), ... (stream, position), over one vocabulary of every stream's codes,
/// stream s's at offsets[s] + code, each token's logits masked to its stream's codes).
/// Both halves are saved and loaded together (their names are the archive's keys).
struct GptPriorImpl : torch::nn::Module {
  GptPriorImpl(const PriorConfig& config, const PriorShape& shape);
  /// audio (N, S) float in [-1, 1], word_ids (N, T) long, tokens (N, K) long targets; `inputs` (N, K)
  /// long, the decoder's inputs [BOS, t_0, ..., t_{K-2}] (per stream, side by side, with several
  /// streams; corrupted in training), undefined: from `tokens`; `tokens_counted` normalises the
  /// loss (the whole batch's tokens; 0: N K).
  GptPriorOutput forward(const torch::Tensor& audio, const torch::Tensor& word_ids, const torch::Tensor& tokens,
                         const torch::Tensor& inputs = {}, double tokens_counted = 0);
  /// The decoder's inputs (N, K) long for targets `tokens` (N, K) long: each stream's tokens
  /// shifted right behind its BOS (shifted_inputs() for one stream); interleaved: the interleaved
  /// tokens shifted right behind the one BOS.
  torch::Tensor inputs_for(const torch::Tensor& tokens) const;
  /// Interleaved only: tokens (N, S m) long in the window's layout (stream s's token l at s m + l;
  /// m = L for whole windows, fewer for given first positions) -> (N, S m) long in the decoder's
  /// order, each at its stream's offset.
  torch::Tensor interleave(const torch::Tensor& tokens) const;
  /// The inverse of interleave(): decoder-order ids (N, S m) long -> the window's layout.
  torch::Tensor deinterleave(const torch::Tensor& sequence) const;
  ConditionEncoder condition{nullptr};
  Gpt gpt{nullptr};  ///< interleaved: one stream of every stream's codes, K positions
  std::int64_t bos = 0;  ///< the BOS token id of stream 0: its codebook size (interleaved: the vocabulary's)
  std::int64_t positions = 0;  ///< L: tokens per stream (K for one stream)
  std::vector<int> codebooks;  ///< the token streams' codebooks (whatever the decoder's layout)
  bool interleaved = false;    ///< S > 1 with transformer.streams "interleaved"
  std::vector<std::int64_t> offsets;  ///< interleaved: stream s's first id in the one vocabulary
  torch::Tensor stream_masks;  ///< interleaved: (S, vocabulary) additive, 0 on stream s's ids, -inf elsewhere

 private:
  /// forward() of the interleaved decoder for the condition `prefix` (N, C, width).
  GptPriorOutput interleaved_forward(const torch::Tensor& prefix, const torch::Tensor& tokens, const torch::Tensor& inputs,
                                     double count);
};
TORCH_MODULE(GptPrior);

/// [BOS, t_0, ..., t_{K-2}]: the decoder's inputs for targets `tokens` (N, K) long.
torch::Tensor shifted_inputs(const torch::Tensor& tokens, std::int64_t bos);

/// The codebook of every stream of `shape` (one: shape.codebook_size, when shape.streams is empty).
std::vector<int> stream_codebooks(const PriorShape& shape);

}  // namespace bvhtok::prior
