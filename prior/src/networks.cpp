#include "networks.hpp"

#include "bvhtok/torch_support/onednn_conv.hpp"
#include "bvhtok/torch_support/onednn_linear.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace bvhtok::prior {

using torch_support::linear;  // the linear layers' products on oneDNN's sgemm

AudioEncoderImpl::AudioEncoderImpl(const AudioEncoderConfig& c) {
  int in = 1;
  for (std::size_t i = 0; i < c.channels.size(); ++i) {
    layers->push_back(torch::nn::Conv1d(
        torch::nn::Conv1dOptions(in, c.channels[i], c.kernel).stride(c.strides[i]).padding(c.kernel / 2)));
    layers->push_back(torch::nn::LeakyReLU(torch::nn::LeakyReLUOptions().negative_slope(c.leaky_slope)));
    in = c.channels[i];
  }
  output_dim = in;
  register_module("layers", layers);
}

torch::Tensor AudioEncoderImpl::forward(const torch::Tensor& audio) {
  if (!torch_support::bf16_training_products()) return layers->forward(audio.unsqueeze(1)).transpose(1, 2);  // (N, T, d1)
  // bf16 training: the layers on (N, C, 1, L) channels-last tensors, the convolutions' weight gradients as
  // bf16 matrix products (oneDNN's bf16 kernels reorder these long, narrow activations around each
  // convolution and take their weight gradients on a slow GEMM path).
  torch::Tensor x = audio.unsqueeze(1).unsqueeze(2);  // (N, 1, 1, samples): one channel, channels-last as it is
  for (const auto& layer : layers->children()) {
    if (const auto* conv = layer->as<torch::nn::Conv1dImpl>()) x = torch_support::conv_along_length(*conv, x);
    else x = layer->as<torch::nn::LeakyReLUImpl>()->forward(x);
  }
  return x.squeeze(2).transpose(1, 2);  // (N, T, d1), contiguous from the channels-last layout
}

TextEncoderImpl::TextEncoderImpl(const TextEncoderConfig& c, int word_ids) : dilations(c.dilations) {
  embedding = register_module("embedding", torch::nn::Embedding(torch::nn::EmbeddingOptions(word_ids, c.embedding_dim).padding_idx(0)));
  int in = c.embedding_dim;
  for (int d : c.dilations) {
    convolutions->push_back(torch::nn::Conv1d(torch::nn::Conv1dOptions(in, c.channels, c.kernel).dilation(d)));
    in = c.channels;
  }
  register_module("convolutions", convolutions);
  output = register_module("output", torch::nn::Linear(in, c.output_dim));
}

torch::Tensor TextEncoderImpl::forward(const torch::Tensor& word_ids) {
  torch::Tensor x = embedding(word_ids).transpose(1, 2);  // (N, E, T)
  for (std::size_t i = 0; i < convolutions->size(); ++i) {
    auto& conv = *convolutions[i]->as<torch::nn::Conv1dImpl>();
    const std::int64_t reach = (conv.options.kernel_size()->front() - 1) * dilations[i];  // frames the kernel spans beyond one
    x = torch::relu(conv.forward(torch::constant_pad_nd(x, {reach / 2, reach - reach / 2})));  // same length, centred
  }
  return linear(*output, x.transpose(1, 2));  // (N, T, d2)
}

ConditionEncoderImpl::ConditionEncoderImpl(const PriorConfig& c, int word_ids)
    : frames_per_condition(c.transformer.frames_per_condition) {
  audio = register_module("audio", AudioEncoder(c.audio));
  text = register_module("text", TextEncoder(c.text, word_ids));
  pool = register_module("pool", torch::nn::Linear((audio->output_dim + c.text.output_dim) * frames_per_condition, c.transformer.width));
}

torch::Tensor ConditionEncoderImpl::forward(const torch::Tensor& waveform, const torch::Tensor& word_ids) {
  const torch::Tensor frames = torch::cat({audio(waveform), text(word_ids)}, 2);  // (N, T, d1 + d2)
  const std::int64_t n = frames.size(0), t = frames.size(1);
  return linear(*pool, frames.reshape({n, t / frames_per_condition, -1}));  // (N, C = T / frames_per_condition, width)
}

SelfAttentionImpl::SelfAttentionImpl(int width, int heads_, double dropout) : heads(heads_) {
  qkv = register_module("qkv", torch::nn::Linear(width, 3 * width));
  projection = register_module("projection", torch::nn::Linear(width, width));
  attention_dropout = register_module("attention_dropout", torch_support::Dropout(dropout));
  output_dropout = register_module("output_dropout", torch_support::Dropout(dropout));
}

torch::Tensor SelfAttentionImpl::forward(const torch::Tensor& x, const torch::Tensor& mask, torch::Tensor* keys,
                                         torch::Tensor* values) {
  const std::int64_t n = x.size(0), length = x.size(1), width = x.size(2), head = width / heads;
  const torch::Tensor qkv_heads = linear(*qkv, x).view({n, length, 3, heads, head}).permute({2, 0, 3, 1, 4});  // (3, N, h, L, dh)
  torch::Tensor q = qkv_heads[0], k = qkv_heads[1], v = qkv_heads[2];  // (N, h, L, dh) each
  if (keys && values) {
    if (keys->defined()) {
      k = torch::cat({*keys, k}, 2);    // (N, h, cached + L, dh)
      v = torch::cat({*values, v}, 2);  // (N, h, cached + L, dh)
    }
    *keys = k;
    *values = v;
  }
  torch::Tensor scores = torch::matmul(q, k.transpose(-2, -1)) * (1.0 / std::sqrt(static_cast<double>(head)));  // (N, h, L, L')
  if (mask.defined()) scores = scores + mask;
  const torch::Tensor weights = attention_dropout(torch::softmax(scores, -1, torch::kFloat));     // (N, h, L, L'), float32 under autocast too
  const torch::Tensor y = torch::matmul(weights, v).transpose(1, 2).reshape({n, length, width});  // (N, L, width)
  return output_dropout(linear(*projection, y));                                                          // (N, L, width)
}

BlockImpl::BlockImpl(const TransformerConfig& c) {
  attention_norm = register_module("attention_norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({c.width})));
  attention = register_module("attention", SelfAttention(c.width, c.heads, c.dropout));
  mlp_norm = register_module("mlp_norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({c.width})));
  expand = register_module("expand", torch::nn::Linear(c.width, c.mlp_ratio * c.width));
  contract = register_module("contract", torch::nn::Linear(c.mlp_ratio * c.width, c.width));
  dropout = register_module("dropout", torch_support::Dropout(c.dropout));
}

torch::Tensor BlockImpl::forward(const torch::Tensor& x, const torch::Tensor& mask, torch::Tensor* keys,
                                 torch::Tensor* values) {
  const torch::Tensor h = x + attention(attention_norm(x), mask, keys, values);  // (N, L, width)
  return h + dropout(linear(*contract, torch::gelu(linear(*expand, mlp_norm(h)))));              // (N, L, width)
}

GptImpl::GptImpl(const TransformerConfig& c, int condition_length_, int tokens, int codebook_size)
    : GptImpl(c, condition_length_, tokens, std::vector<int>{codebook_size}) {}

GptImpl::GptImpl(const TransformerConfig& c, int condition_length_, int positions, std::vector<int> codebooks_)
    : condition_length(condition_length_), codebooks(std::move(codebooks_)), depth_steps(codebooks.size() > 1 && c.streams == "depth") {
  TORCH_CHECK(!codebooks.empty(), "a GPT prior needs at least one token stream");
  token_embedding = register_module("token_embedding", torch::nn::Embedding(codebooks[0] + 1, c.width));
  position_embedding = register_module("position_embedding", torch::nn::Embedding(condition_length + positions, c.width));
  dropout = register_module("dropout", torch_support::Dropout(c.dropout));
  for (int i = 0; i < c.layers; ++i) blocks->push_back(Block(c));
  register_module("blocks", blocks);
  final_norm = register_module("final_norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({c.width})));
  head = register_module("head", torch::nn::Linear(torch::nn::LinearOptions(c.width, codebooks[0]).bias(false)));
  if (codebooks.size() > 1) {  // registered after the one-stream modules: a one-stream prior keeps its names and initial values
    for (std::size_t s = 1; s < codebooks.size(); ++s) {
      stream_embeddings->push_back(torch::nn::Embedding(codebooks[s] + 1, c.width));
      if (depth_steps) depth_embeddings->push_back(torch::nn::Embedding(codebooks[s - 1], c.width));
      stream_heads->push_back(torch::nn::Linear(torch::nn::LinearOptions(c.width, codebooks[s]).bias(false)));
    }
    register_module("stream_embeddings", stream_embeddings);
    if (depth_steps) register_module("depth_embeddings", depth_embeddings);
    register_module("stream_heads", stream_heads);
  }
  // N(0, 0.02) weights and zero biases, as GPT-2 initialises, but without GPT-2's scaling of the
  // residual projections by 1 / sqrt(2 layers): a plain N(0, 0.02) initialisation.
  torch::NoGradGuard no_grad;
  for (auto& p : named_parameters()) {
    if (p.key().find("norm") != std::string::npos) continue;
    if (p.key().find("bias") != std::string::npos) p.value().zero_();
    else p.value().normal_(0.0, 0.02);
  }
}

torch::Tensor GptImpl::mask(std::int64_t length) const {
  // Position i may attend j when j is in the prefix or j <= i.
  const torch::Tensor i = torch::arange(length).unsqueeze(1), j = torch::arange(length).unsqueeze(0);
  const torch::Tensor allowed = (j < condition_length).logical_or(j <= i);
  return torch::zeros({length, length}).masked_fill(allowed.logical_not(), -std::numeric_limits<float>::infinity());
}

torch::Tensor GptImpl::forward(const torch::Tensor& condition, const torch::Tensor& inputs) {
  return run(condition, inputs, nullptr);
}

torch::Tensor GptImpl::start(const torch::Tensor& condition, const torch::Tensor& inputs, KeyValueCache& cache) {
  return run(condition, inputs, &cache);
}

torch::Tensor GptImpl::run(const torch::Tensor& condition, const torch::Tensor& inputs, KeyValueCache* cache) {
  TORCH_CHECK(codebooks.size() == 1, "GptImpl::forward is the one-stream pass; this decoder has ", codebooks.size(), " streams");
  return linear(*head, hidden(condition, token_embedding(inputs), cache)).to(torch::kFloat);  // (N, n, |V|); float32 under autocast too
}

torch::Tensor GptImpl::step(const torch::Tensor& token, std::int64_t index, KeyValueCache& cache) {
  TORCH_CHECK(codebooks.size() == 1, "GptImpl::step is the one-stream step; this decoder has ", codebooks.size(), " streams");
  return linear(*head, step_hidden(token_embedding(token), index, cache)).select(1, 0);  // (N, |V|)
}

torch::Tensor GptImpl::embed(const torch::Tensor& inputs) {
  TORCH_CHECK(inputs.dim() == 3 && inputs.size(1) == static_cast<std::int64_t>(codebooks.size()), "decoder inputs: expected (N, ",
              codebooks.size(), ", n), got ", inputs.sizes());
  torch::Tensor x = token_embedding(inputs.select(1, 0));  // (N, n, width)
  for (std::size_t s = 1; s < codebooks.size(); ++s)
    x = x + stream_embeddings[s - 1]->as<torch::nn::EmbeddingImpl>()->forward(inputs.select(1, static_cast<std::int64_t>(s)));
  return x;
}

torch::Tensor GptImpl::hidden(const torch::Tensor& condition, const torch::Tensor& embedded, KeyValueCache* cache) {
  const std::int64_t n = embedded.size(1), length = condition_length + n;
  torch::Tensor x = torch::cat({condition, embedded}, 1) + position_embedding->weight.slice(0, 0, length);  // (N, C + n, width)
  x = dropout(x);                                                                                          // (N, C + n, width)
  const torch::Tensor attention_mask = mask(length);
  if (cache) {
    cache->keys.assign(blocks->size(), torch::Tensor());
    cache->values.assign(blocks->size(), torch::Tensor());
  }
  for (std::size_t i = 0; i < blocks->size(); ++i)
    x = blocks[i]->as<BlockImpl>()->forward(x, attention_mask, cache ? &cache->keys[i] : nullptr,
                                           cache ? &cache->values[i] : nullptr);
  return final_norm(x.slice(1, condition_length, length));  // (N, n, width): the token positions only
}

torch::Tensor GptImpl::step_hidden(const torch::Tensor& embedded, std::int64_t index, KeyValueCache& cache) {
  // The newest position sees every earlier one: no mask.
  torch::Tensor x = embedded + position_embedding->weight.slice(0, condition_length + index, condition_length + index + 1);  // (N, 1, width)
  for (std::size_t i = 0; i < blocks->size(); ++i)
    x = blocks[i]->as<BlockImpl>()->forward(x, torch::Tensor(), &cache.keys[i], &cache.values[i]);
  return final_norm(x);  // (N, 1, width)
}

torch::Tensor GptImpl::stream_logits(const torch::Tensor& h, std::size_t stream, const torch::Tensor& depth) {
  if (stream == 0) return linear(*head, h).to(torch::kFloat);  // (..., codebooks[0]); float32 under autocast too
  return linear(*stream_heads[stream - 1]->as<torch::nn::LinearImpl>(), depth.defined() ? h + depth : h).to(torch::kFloat);  // (..., codebooks[s])
}

torch::Tensor GptImpl::depth_embedding(std::size_t stream, const torch::Tensor& tokens) {
  if (!depth_steps) return {};
  return depth_embeddings[stream]->as<torch::nn::EmbeddingImpl>()->forward(tokens);  // (..., width)
}

std::vector<torch::Tensor> GptImpl::stream_forward(const torch::Tensor& condition, const torch::Tensor& inputs,
                                                   const torch::Tensor& tokens) {
  const torch::Tensor h = hidden(condition, embed(inputs), nullptr);  // (N, n, width)
  std::vector<torch::Tensor> logits;
  torch::Tensor depth;  // (N, n, width): the earlier streams' true tokens at each position
  for (std::size_t s = 0; s < codebooks.size(); ++s) {
    logits.push_back(stream_logits(h, s, depth));  // (N, n, codebooks[s])
    if (depth_steps && s + 1 < codebooks.size()) {
      const torch::Tensor e = depth_embedding(s, tokens.select(1, static_cast<std::int64_t>(s)));  // (N, n, width)
      depth = depth.defined() ? depth + e : e;
    }
  }
  return logits;
}

std::vector<int> stream_codebooks(const PriorShape& shape) {
  if (shape.streams.size() <= 1) return {shape.codebook_size};
  std::vector<int> out;
  for (const TokenStream& s : shape.streams) out.push_back(s.codebook_size);
  return out;
}

GptPriorImpl::GptPriorImpl(const PriorConfig& c, const PriorShape& shape)
    : bos(stream_codebooks(shape)[0]), codebooks(stream_codebooks(shape)),
      interleaved(codebooks.size() > 1 && c.transformer.streams == "interleaved") {
  positions = shape.tokens_per_window / static_cast<int>(codebooks.size());
  condition = register_module("condition", ConditionEncoder(c, shape.vocabulary_size + 2));
  const int condition_length = shape.window_frames / c.transformer.frames_per_condition;
  if (!interleaved) {
    gpt = register_module("gpt", Gpt(c.transformer, condition_length, static_cast<int>(positions), codebooks));
    return;
  }
  std::int64_t vocabulary = 0;
  for (int codebook : codebooks) {
    offsets.push_back(vocabulary);
    vocabulary += codebook;
  }
  bos = vocabulary;
  stream_masks = torch::full({static_cast<std::int64_t>(codebooks.size()), vocabulary}, -std::numeric_limits<float>::infinity());
  for (std::size_t s = 0; s < codebooks.size(); ++s)
    stream_masks[static_cast<std::int64_t>(s)].slice(0, offsets[s], offsets[s] + codebooks[s]).zero_();
  gpt = register_module("gpt", Gpt(c.transformer, condition_length, shape.tokens_per_window, static_cast<int>(vocabulary)));
}

torch::Tensor GptPriorImpl::interleave(const torch::Tensor& tokens) const {
  const std::int64_t n = tokens.size(0), streams = static_cast<std::int64_t>(codebooks.size());
  const torch::Tensor offset = torch::tensor(offsets, torch::kLong).view({1, 1, streams});          // (1, 1, S)
  return (tokens.reshape({n, streams, -1}).transpose(1, 2) + offset).reshape({n, tokens.size(1)});  // (N, S m)
}

torch::Tensor GptPriorImpl::deinterleave(const torch::Tensor& sequence) const {
  const std::int64_t n = sequence.size(0), streams = static_cast<std::int64_t>(codebooks.size());
  const torch::Tensor offset = torch::tensor(offsets, torch::kLong).view({1, 1, streams});               // (1, 1, S)
  return (sequence.reshape({n, -1, streams}) - offset).transpose(1, 2).reshape({n, sequence.size(1)});  // (N, S m)
}

torch::Tensor shifted_inputs(const torch::Tensor& tokens, std::int64_t bos) {
  return torch::cat({torch::full({tokens.size(0), 1}, bos, torch::kLong), tokens.slice(1, 0, tokens.size(1) - 1)}, 1);
}

torch::Tensor GptPriorImpl::inputs_for(const torch::Tensor& tokens) const {
  if (codebooks.size() == 1) return shifted_inputs(tokens, bos);
  if (interleaved) return shifted_inputs(interleave(tokens), bos);
  const std::int64_t n = tokens.size(0), streams = static_cast<std::int64_t>(codebooks.size());
  const torch::Tensor per_stream = tokens.reshape({n, streams, positions});                                             // (N, S, L)
  const torch::Tensor bos_ids = torch::tensor(std::vector<std::int64_t>(codebooks.begin(), codebooks.end()), torch::kLong);  // (S)
  const torch::Tensor first = bos_ids.view({1, streams, 1}).expand({n, streams, 1});                                     // (N, S, 1)
  return torch::cat({first, per_stream.slice(2, 0, positions - 1)}, 2).reshape({n, streams * positions});               // (N, K)
}

GptPriorOutput GptPriorImpl::forward(const torch::Tensor& audio, const torch::Tensor& word_ids, const torch::Tensor& tokens,
                                     const torch::Tensor& inputs, double tokens_counted) {
  const torch::Tensor prefix = condition(audio, word_ids);  // (N, C, width)
  const double count = tokens_counted > 0 ? tokens_counted : static_cast<double>(tokens.numel());
  const auto summed = torch::nn::functional::CrossEntropyFuncOptions().reduction(torch::kSum);
  if (codebooks.size() == 1) {
    const torch::Tensor logits = gpt(prefix, inputs.defined() ? inputs : shifted_inputs(tokens, bos));  // (N, K, |V|)
    const torch::Tensor loss =
        torch::nn::functional::cross_entropy(logits.reshape({-1, logits.size(2)}), tokens.reshape({-1}), summed) / count;  // scalar
    return {logits, loss};
  }
  if (interleaved) return interleaved_forward(prefix, tokens, inputs, count);
  const std::int64_t n = tokens.size(0), streams = static_cast<std::int64_t>(codebooks.size());
  const int largest = *std::max_element(codebooks.begin(), codebooks.end());
  const torch::Tensor targets = tokens.reshape({n, streams, positions});                                       // (N, S, L)
  const torch::Tensor decoder_inputs = (inputs.defined() ? inputs : inputs_for(tokens)).reshape({n, streams, positions});  // (N, S, L)
  const std::vector<torch::Tensor> per_stream = gpt->stream_forward(prefix, decoder_inputs, targets);  // S x (N, L, V_s)
  std::vector<torch::Tensor> padded;
  torch::Tensor loss = torch::zeros({}, prefix.options());
  for (std::int64_t s = 0; s < streams; ++s) {
    const torch::Tensor& l = per_stream[static_cast<std::size_t>(s)];
    loss = loss + torch::nn::functional::cross_entropy(l.reshape({-1, l.size(2)}), targets.select(1, s).reshape({-1}), summed);
    padded.push_back(torch::constant_pad_nd(l, {0, largest - l.size(2)}, -std::numeric_limits<double>::infinity()));  // (N, L, |V|)
  }
  return {torch::stack(padded, 1).reshape({n, streams * positions, largest}), loss / count};  // (N, K, |V|), scalar
}

GptPriorOutput GptPriorImpl::interleaved_forward(const torch::Tensor& prefix, const torch::Tensor& tokens,
                                                 const torch::Tensor& inputs, double count) {
  const std::int64_t n = tokens.size(0), streams = static_cast<std::int64_t>(codebooks.size());
  const int largest = *std::max_element(codebooks.begin(), codebooks.end());
  const torch::Tensor masks = stream_masks.repeat({positions, 1});                                 // (K, vocabulary): token i's stream i % S
  const torch::Tensor logits = gpt(prefix, inputs.defined() ? inputs : inputs_for(tokens)) + masks;  // (N, K, vocabulary)
  const auto summed = torch::nn::functional::CrossEntropyFuncOptions().reduction(torch::kSum);
  const torch::Tensor loss =
      torch::nn::functional::cross_entropy(logits.reshape({-1, logits.size(2)}), interleave(tokens).reshape({-1}), summed) / count;
  const torch::Tensor by_stream = logits.view({n, positions, streams, logits.size(2)});  // (N, L, S, vocabulary)
  std::vector<torch::Tensor> padded;
  for (std::int64_t s = 0; s < streams; ++s) {
    const std::int64_t first = offsets[static_cast<std::size_t>(s)], codes = codebooks[static_cast<std::size_t>(s)];
    const torch::Tensor own = by_stream.select(2, s).slice(2, first, first + codes);                    // (N, L, V_s)
    padded.push_back(torch::constant_pad_nd(own, {0, largest - codes}, -std::numeric_limits<double>::infinity()));  // (N, L, |V|)
  }
  return {torch::stack(padded, 1).reshape({n, streams * positions, largest}), loss};  // (N, K, |V|) in the window's layout, scalar
}

}  // namespace bvhtok::prior
