#include "torch_prior.hpp"

#include "bvhtok/torch_support/dropout.hpp"
#include "bvhtok/torch_support/mixed_precision.hpp"
#include "bvhtok/torch_support/torch_support.hpp"
#include "bvhtok/torch_support/training_loop.hpp"

#include <ATen/CPUGeneratorImpl.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace bvhtok::prior {

using torch_support::guarded;

namespace {

constexpr std::int64_t kInferenceBatch = 256;
constexpr std::int64_t kValidationWindows = 2048;

Status check_view(const TensorView& v, std::vector<DType> dtypes, std::int64_t columns, const char* what) {
  const bool dtype_ok = std::find(dtypes.begin(), dtypes.end(), v.dtype) != dtypes.end();
  if (!dtype_ok || v.shape.size() != 2 || v.shape[1] != columns || (v.numel() > 0 && !v.data))
    return general_error(std::string(what) + ": expected (N, " + std::to_string(columns) + "), got " + v.describe());
  return {};
}

Status check_windows(const PriorWindows& w, const PriorShape& s, bool with_tokens, const char* what) {
  if (Status st = check_view(w.audio, {DType::Float32, DType::Int16}, s.audio_samples_per_window, "audio"); !st)
    return general_error(std::string(what) + ": " + st.error().message);
  if (Status st = check_view(w.word_ids, {DType::Int32}, s.window_frames, "word ids"); !st)
    return general_error(std::string(what) + ": " + st.error().message);
  if (w.word_ids.shape[0] != w.audio.shape[0])
    return general_error(std::string(what) + ": audio and word ids have different window counts");
  const std::int32_t* ids = w.word_ids.i32();
  for (std::int64_t i = 0; i < w.word_ids.numel(); ++i)
    if (ids[i] < 0 || ids[i] > s.vocabulary_size + 1)
      return general_error(std::string(what) + ": word id " + std::to_string(ids[i]) + " outside [0, " +
                                 std::to_string(s.vocabulary_size + 1) + "]");
  if (!with_tokens) return {};
  if (Status st = check_view(w.tokens, {DType::Int32}, s.tokens_per_window, "tokens"); !st)
    return general_error(std::string(what) + ": " + st.error().message);
  if (w.tokens.shape[0] != w.audio.shape[0]) return general_error(std::string(what) + ": tokens and audio have different window counts");
  const std::int32_t* t = w.tokens.i32();
  if (s.streams.size() > 1) {
    if (Status st = check_stream_tokens(s.streams, t, w.tokens.shape[0], s.tokens_per_window); !st)
      return general_error(std::string(what) + ": " + st.error().message);
    return {};
  }
  for (std::int64_t i = 0; i < w.tokens.numel(); ++i)
    if (t[i] < 0 || t[i] >= s.codebook_size)
      return general_error(std::string(what) + ": token " + std::to_string(t[i]) + " outside the codebook of " +
                                 std::to_string(s.codebook_size));
  return {};
}

// Checks `given` (PriorSampleOptions::given) for n windows of `streams` streams of `positions` tokens,
// stream s's codes in [0, codebooks[s]): int32 (n, S x M), M < positions. Returns M.
Expected<std::int64_t> given_positions(const TensorView& given, std::int64_t n, const std::vector<int>& codebooks,
                                       std::int64_t positions, const PriorShape& shape) {
  if (!given.data) return std::int64_t{0};
  const std::int64_t streams = static_cast<std::int64_t>(codebooks.size());
  const bool fits = given.dtype == DType::Int32 && given.shape.size() == 2 && given.shape[0] == n && given.shape[1] % streams == 0 &&
                    given.shape[1] / streams < positions;
  if (!fits && streams == 1)
    return general_error("given tokens: expected int32 (" + std::to_string(n) + ", M < " + std::to_string(positions) + "), got " + given.describe());
  if (!fits)
    return general_error("given tokens: expected int32 (" + std::to_string(n) + ", " + std::to_string(streams) + " x M), M < " +
                         std::to_string(positions) + ": the first M tokens of each stream of " + describe_streams(shape.streams) + "; got " +
                         given.describe());
  const std::int64_t m = given.shape[1] / streams;
  for (std::int64_t i = 0; i < given.numel(); ++i) {
    const std::int32_t token = given.i32()[i];
    const std::size_t stream = m > 0 ? static_cast<std::size_t>((i % given.shape[1]) / m) : 0;
    if (token < 0 || token >= codebooks[stream])
      return general_error(streams == 1 ? std::string("given tokens: a token outside the codebook")
                                        : "given tokens: token " + std::to_string(token) + " of stream '" + shape.streams[stream].name +
                                              "' outside its codebook of " + std::to_string(codebooks[stream]));
  }
  return m;
}

// One token per row, (rows, 1) long: drawn with `generator` from the softmax of the `top_k` largest
// of `logits` (rows, V) divided by `temperature`.
torch::Tensor draw_top_k(const torch::Tensor& logits, double temperature, int top_k, at::Generator& generator) {
  const auto [values, indices] = torch::topk(logits / temperature, top_k, 1);                       // (rows, k) each
  const torch::Tensor choice = torch::multinomial(torch::softmax(values, 1), 1, false, generator);  // (rows, 1) in [0, k)
  return indices.gather(1, choice);                                                                 // (rows, 1)
}

// Copies one drawn token's logits (rows, codes) into PriorSample::logits at rows first_row.., window column `column`.
void keep_logits(PriorSample& out, const torch::Tensor& logits, std::int64_t rows, std::int64_t first_row, std::int64_t column,
                 std::int64_t k_tokens, std::int64_t vocabulary, std::int64_t codes) {
  for (std::int64_t r = 0; r < rows; ++r)
    std::copy_n(logits[r].data_ptr<float>(), codes, &out.logits.f32[static_cast<std::size_t>(((first_row + r) * k_tokens + column) * vocabulary)]);
}

torch::Tensor gather_rows(const TensorView& v, const torch::Tensor& index) {
  const torch::ScalarType type = v.dtype == DType::Float32 ? torch::kFloat : v.dtype == DType::Int32 ? torch::kInt : torch::kShort;
  const torch::Tensor all = torch::from_blob(const_cast<void*>(v.data), {v.shape[0], v.shape[1]}, type);
  return all.index_select(0, index);
}

torch::Tensor audio_rows(const TensorView& v, const torch::Tensor& index) {
  const torch::Tensor rows = gather_rows(v, index);
  return v.dtype == DType::Int16 ? rows.to(torch::kFloat) / 32767.0 : rows;
}

}  // namespace

TorchPrior::TorchPrior(std::string name, PriorConfig config, PriorShape shape)
    : name_(std::move(name)), config_(std::move(config)), shape_(shape) {
  torch_support::keep_freed_memory_in_heap();
  // Checkpoints keep torch's default generator too (as they always have; dropout now draws from its own, DropoutSeed).
  run_.torch_generator = true;
  build(0);
}

void TorchPrior::build(unsigned seed) {
  run_.reseed(seed);
  net_ = GptPrior(config_, shape_);
  const PriorTrainingConfig& t = config_.training;
  run_.optimizer = std::make_unique<torch_support::FusedAdamW>(
      net_->parameters(), torch::optim::AdamWOptions(t.learning_rate).betas({t.beta1, t.beta2}).weight_decay(t.weight_decay));
  net_->eval();
}

void TorchPrior::load_word_vectors(const PriorTrainingData& data) {
  if (shape_.word_vector_size <= 0 || data.word_vectors.numel() == 0) return;
  torch::NoGradGuard no_grad;
  const torch::Tensor vectors = torch::from_blob(const_cast<void*>(data.word_vectors.data), {data.word_vectors.shape[0], data.word_vectors.shape[1]}, torch::kFloat);
  const torch::Tensor found = torch::from_blob(const_cast<void*>(data.word_vector_found.data), {data.word_vector_found.shape[0]}, torch::kInt).to(torch::kBool);
  torch::Tensor& table = net_->condition->text->embedding->weight;
  table.index_copy_(0, found.nonzero().squeeze(1), vectors.index({found}));
}

TorchPrior::Batch TorchPrior::rows(const PriorWindows& w, std::int64_t start, std::int64_t end, std::int64_t stride) const {
  const torch::Tensor index = torch::arange(start, end, stride, torch::kLong);
  Batch b;
  b.audio = audio_rows(w.audio, index);
  b.word_ids = gather_rows(w.word_ids, index).to(torch::kLong);
  if (w.tokens.data) b.tokens = gather_rows(w.tokens, index).to(torch::kLong);
  return b;
}

TorchPrior::Batch TorchPrior::sample_batch(const PriorWindows& w, std::int64_t total, const torch_support::Collective& ranks) {
  torch_support::BatchShare share = torch_support::draw_batch_share(run_.rng, total, config_.training.batch_size, ranks);
  const torch::Tensor index = torch::tensor(share.rows, torch::kLong);
  return {audio_rows(w.audio, index), gather_rows(w.word_ids, index).to(torch::kLong), gather_rows(w.tokens, index).to(torch::kLong),
          std::move(share.positions)};
}

torch::Tensor TorchPrior::logits(const Batch& b) const {
  return net_->forward(b.audio, b.word_ids, b.tokens).logits;  // (N, K, |V|)
}

double TorchPrior::train_step(const Batch& b, torch_support::Collective& ranks) {
  const PriorTrainingConfig& t = config_.training;
  run_.apply_learning_rate(t.learning_rate);
  const std::int64_t k = shape_.tokens_per_window, batch = config_.training.batch_size, positions = net_->positions;
  // Every rank draws the step's seed alike; its dropout masks then depend on that and its rank only.
  const torch_support::DropoutSeed dropout_seed(torch_support::rank_dropout_seed(run_.rng(), ranks.rank()));
  torch::Tensor input_tokens = b.tokens;  // the tokens the decoder reads (corrupted), in the window's layout
  if (t.token_corruption > 0) {
    // Corrupt the tokens that are inputs (never the targets) with codes of the token's stream, drawn
    // from the run's own generator for the whole batch, so that every rank draws alike.
    std::bernoulli_distribution corrupt(t.token_corruption);
    std::vector<std::uniform_int_distribution<std::int64_t>> code;
    for (int codebook : net_->codebooks) code.emplace_back(0, codebook - 1);
    const auto is_input = [&](std::int64_t column) {  // the last token (of each stream, when aligned) is read by no one
      return net_->interleaved ? column != k - 1 : column % positions != positions - 1;
    };
    std::vector<std::int64_t> replacement(static_cast<std::size_t>(batch * k), -1);
    for (std::int64_t i = 0; i < batch * k; ++i)
      if (const std::int64_t column = i % k; is_input(column) && corrupt(run_.rng))
        replacement[static_cast<std::size_t>(i)] = code[static_cast<std::size_t>(column / positions)](run_.rng);
    input_tokens = b.tokens.clone();
    auto* in = input_tokens.data_ptr<std::int64_t>();
    for (std::size_t r = 0; r < b.positions.size(); ++r)
      for (std::int64_t j = 0; j < k; ++j)
        if (const std::int64_t c = replacement[static_cast<std::size_t>(b.positions[r] * k + j)]; c >= 0) in[r * k + j] = c;
  }
  const torch::Tensor inputs = net_->inputs_for(input_tokens);
  torch_support::drop_gradients(*net_);
  torch::Tensor loss = torch::zeros({});
  if (!b.positions.empty()) {  // a rank may hold none of a batch's windows: it adds nothing
    // The mean over the whole batch's tokens (this rank's share of it): the ranks' gradients add up.
    {
      torch_support::MixedPrecision mixed(training_precision());  // the backward pass follows the forward's types
      loss = net_->forward(b.audio, b.word_ids, b.tokens, inputs, static_cast<double>(batch * k)).loss;
    }
    loss.backward();
  }
  torch_support::zero_missing_gradients(*net_);
  torch_support::sum_gradients(ranks, *net_);
  if (t.gradient_clip > 0) torch::nn::utils::clip_grad_norm_(net_->parameters(), t.gradient_clip);
  run_.optimizer->step();
  ++run_.step;
  torch::Tensor total = loss.detach().reshape({1}).clone();
  ranks.sum(total);
  return total.item<double>();
}

Status TorchPrior::train(const PriorTrainingData& data, const TrainOptions& options,
                         const std::function<void(const PriorTrainProgress&)>& progress) {
  if (Status s = check_windows(data.train, shape_, true, "training windows"); !s) return s;
  if (Status s = torch_support::check_precision(training_precision(), "prior train"); !s) return s;
  if ((data.train_total >= 0 ? data.train_total : data.train.audio.shape[0]) == 0) return general_error("no training windows");
  if (has_validation(data))
    if (Status s = check_windows(data.validation, shape_, true, "validation windows"); !s) return s;
  const int ranks = torch_support::thread_rank_count(options, config_.training.batch_size);
  if (ranks == 1) return train_rank(data, options, progress, nullptr);
  return train_on_threads(data, options, progress, ranks);
}

bool TorchPrior::has_validation(const PriorTrainingData& data) {
  return data.validation.audio.shape.size() == 2 && (data.validation_total >= 0 ? data.validation_total : data.validation.audio.shape[0]) > 0;
}

Status TorchPrior::train_on_threads(const PriorTrainingData& data, const TrainOptions& options,
                                    const std::function<void(const PriorTrainProgress&)>& progress, int ranks) {
  return torch_support::train_on_thread_ranks(
      *this, ranks, options, progress, "training the prior", [&] { begin_run(data, options); },
      [&] {
        auto copy = std::make_unique<TorchPrior>(name_, config_, shape_);
        copy->take_training_state_of(*this);
        return copy;
      },
      [&](auto& model, const TrainOptions& o, const auto& shown, auto& rank) { return model.train_rank(data, o, shown, &rank); });
}

void TorchPrior::take_training_state_of(const TorchPrior& rank0) { run_.copy_from(rank0.run_, *rank0.net_, *net_); }

void TorchPrior::begin_run(const PriorTrainingData& data, const TrainOptions& options) {
  run_.begin(config_.training.warmup_steps, options.steps, [&] {
    build(options.seed);
    load_word_vectors(data);
  });
}

Status TorchPrior::train_rank(const PriorTrainingData& data, const TrainOptions& options,
                              const std::function<void(const PriorTrainProgress&)>& progress, torch_support::Collective* thread_ranks) {
  const std::int64_t train_total = data.train_total >= 0 ? data.train_total : data.train.audio.shape[0];
  torch_support::TrainingHooks<PriorTrainProgress> hooks;
  hooks.label = torch_support::training_label("training the prior", options.distributed);
  hooks.weights = "prior";
  hooks.prepare = [&](torch_support::Collective&) { begin_run(data, options); };
  hooks.network = [&]() -> torch::nn::Module& { return *net_; };
  hooks.steps_done = [&] { return run_.step; };
  hooks.step = [&](torch_support::Collective& ranks) {
    PriorTrainProgress p;
    p.loss = train_step(sample_batch(data.train, train_total, ranks), ranks);
    return p;
  };
  hooks.validate_every = config_.training.validate_every;
  if (has_validation(data))
    hooks.validate = [&](PriorTrainProgress& p, torch_support::Collective& ranks) {
      // Thread ranks share the validation set: each scores its shard, rows rank, rank + W, ...
      const bool shared = ranks.shares_data();
      const std::array<double, 3> v = score_sums(data.validation, kValidationWindows / ranks.world_size(),
                                                 shared ? ranks.rank() : 0, shared ? ranks.world_size() : 1);
      torch::Tensor sums = torch::tensor({v[0], v[1], v[2]}, torch::kDouble);
      ranks.sum(sums);
      const double count = std::max(1.0, sums[2].item<double>());
      p.validation_nll = sums[0].item<double>() / count;
      p.validation_accuracy = sums[1].item<double>() / count;
    };
  hooks.progress = progress;
  return torch_support::run_training(options, hooks, thread_ranks);
}

std::array<double, 3> TorchPrior::score_sums(const PriorWindows& windows, std::int64_t limit, std::int64_t first,
                                             std::int64_t stride) const {
  torch::InferenceMode inference;
  const bool was_training = net_->is_training();
  net_->eval();
  const std::int64_t available = std::max<std::int64_t>(0, (windows.audio.shape[0] - first + stride - 1) / stride);
  const std::int64_t n = std::min<std::int64_t>(available, limit);  // rows first + stride j, j < n
  double nll = 0, correct = 0;
  for (std::int64_t start = 0; start < n; start += kInferenceBatch) {
    const std::int64_t end = std::min(n, start + kInferenceBatch);
    const Batch b = rows(windows, first + stride * start, first + stride * end, stride);
    const torch::Tensor out = logits(b).reshape({-1, shape_.codebook_size});
    const torch::Tensor targets = b.tokens.reshape({-1});
    nll += torch::nn::functional::cross_entropy(out, targets, torch::nn::functional::CrossEntropyFuncOptions().reduction(torch::kSum)).item<double>();
    correct += out.argmax(1).eq(targets).sum().item<double>();
  }
  if (was_training) net_->train();
  return {nll, correct, static_cast<double>(n) * shape_.tokens_per_window};
}

Expected<PriorScore> TorchPrior::evaluate(const PriorWindows& windows) const {
  if (Status s = check_windows(windows, shape_, true, "evaluate"); !s) return s.error();
  return guarded("evaluating the prior", [&]() -> Expected<PriorScore> {
    const std::array<double, 3> sums = score_sums(windows, kValidationWindows);
    const double count = std::max(1.0, sums[2]);
    return PriorScore{sums[0] / count, sums[1] / count};
  });
}

Expected<PriorSample> TorchPrior::sample(const PriorWindows& condition, const PriorSampleOptions& o) const {
  if (Status s = check_windows(condition, shape_, false, "sample"); !s) return s.error();
  if (o.top_k < 1) return general_error("top-k must be at least 1");
  if (!(o.temperature > 0) || !std::isfinite(o.temperature)) return general_error("the temperature must be a positive number");
  const std::vector<int> codebooks = stream_codebooks(shape_);
  const std::int64_t n = condition.audio.shape[0], k_tokens = shape_.tokens_per_window;
  const std::int64_t streams = static_cast<std::int64_t>(codebooks.size()), positions = k_tokens / streams;
  const Expected<std::int64_t> given_or = given_positions(o.given, n, codebooks, positions, shape_);
  if (!given_or) return given_or.error();
  const std::int64_t given = *given_or;  // positions given in every stream
  return guarded("sampling the prior", [&]() -> Expected<PriorSample> {
    torch::InferenceMode inference;
    net_->eval();
    if (o.threads > 0) torch::set_num_threads(o.threads);
    at::Generator generator = at::make_generator<at::CPUGeneratorImpl>(o.seed);
    PriorSample out;
    out.tokens = Tensor::ints({n, k_tokens});
    const std::int64_t v = shape_.codebook_size;
    if (o.keep_logits) {
      out.logits = Tensor::floats({n, k_tokens, v});
      for (std::int64_t token = 0; token < n * k_tokens; ++token)  // -inf beyond a smaller stream's codebook
        std::fill(out.logits.f32.begin() + token * v + codebooks[static_cast<std::size_t>((token % k_tokens) / positions)],
                  out.logits.f32.begin() + (token + 1) * v, -std::numeric_limits<float>::infinity());
    }
    for (std::int64_t start = 0; start < n; start += kInferenceBatch) {
      const std::int64_t end = std::min(n, start + kInferenceBatch);
      const Batch b = rows(condition, start, end);
      const torch::Tensor prefix = net_->condition(b.audio, b.word_ids);  // (rows, C, width)
      torch::Tensor forced;  // (rows, S, M) long: the given tokens
      if (given > 0)
        forced = torch::from_blob(const_cast<void*>(o.given.data), {n, streams, given}, torch::kInt).slice(0, start, end).to(torch::kLong);
      const torch::Tensor result = (net_->interleaved ? sample_interleaved(prefix, forced, o, generator, start, out)
                                                      : sample_aligned(prefix, forced, o, generator, start, out))
                                       .to(torch::kInt).contiguous();  // (rows, K)
      std::copy_n(result.data_ptr<std::int32_t>(), (end - start) * k_tokens, out.tokens.i32.data() + start * k_tokens);
    }
    return out;
  });
}

torch::Tensor TorchPrior::sample_aligned(const torch::Tensor& prefix, const torch::Tensor& forced, const PriorSampleOptions& o,
                                         at::Generator& generator, std::int64_t first_row, PriorSample& out) const {
  Gpt& gpt = net_->gpt;
  const std::vector<int>& codebooks = net_->codebooks;
  const std::int64_t rows_n = prefix.size(0), streams = static_cast<std::int64_t>(codebooks.size()), positions = net_->positions;
  const std::int64_t k_tokens = shape_.tokens_per_window, given = forced.defined() ? forced.size(2) : 0;
  const torch::Tensor bos = torch::tensor(std::vector<std::int64_t>(codebooks.begin(), codebooks.end()), torch::kLong).view({1, streams, 1});
  torch::Tensor tokens = bos.expand({rows_n, streams, 1}).clone();  // (rows, S, 1): every stream's BOS
  if (given > 0) tokens = torch::cat({tokens, forced}, 2);         // (rows, S, 1 + M)
  KeyValueCache cache;
  torch::Tensor hidden = gpt->hidden(prefix, gpt->embed(tokens), &cache);  // (rows, 1 + M, width)
  std::int64_t at = given;  // the position of `hidden` whose tokens are drawn next
  for (std::int64_t position = given; position < positions; ++position) {
    std::vector<torch::Tensor> drawn;  // per stream (rows, 1)
    torch::Tensor depth;               // (rows, width): the tokens drawn at this position so far (depth heads)
    for (std::int64_t s = 0; s < streams; ++s) {
      const std::size_t stream = static_cast<std::size_t>(s);
      const torch::Tensor next_logits =
          (s == 0 ? gpt->stream_logits(hidden, 0, {}).select(1, at) : gpt->stream_logits(hidden.select(1, at), stream, depth)).contiguous();  // (rows, V_s)
      if (o.keep_logits) keep_logits(out, next_logits, rows_n, first_row, s * positions + position, k_tokens, shape_.codebook_size, codebooks[stream]);
      drawn.push_back(draw_top_k(next_logits, o.temperature, std::min(o.top_k, codebooks[stream]), generator));  // (rows, 1)
      if (gpt->depth_steps && s + 1 < streams) {
        const torch::Tensor e = gpt->depth_embedding(stream, drawn.back().select(1, 0));  // (rows, width)
        depth = depth.defined() ? depth + e : e;
      }
    }
    const torch::Tensor step_tokens = torch::stack(drawn, 1);  // (rows, S, 1)
    tokens = torch::cat({tokens, step_tokens}, 2);            // (rows, S, 1 + position + 1)
    if (position + 1 < positions) {
      hidden = gpt->step_hidden(gpt->embed(step_tokens), position + 1, cache);  // (rows, 1, width)
      at = 0;
    }
  }
  return tokens.slice(2, 1, positions + 1).reshape({rows_n, k_tokens});  // (rows, K) long
}

torch::Tensor TorchPrior::sample_interleaved(const torch::Tensor& prefix, const torch::Tensor& forced, const PriorSampleOptions& o,
                                             at::Generator& generator, std::int64_t first_row, PriorSample& out) const {
  Gpt& gpt = net_->gpt;
  const std::vector<int>& codebooks = net_->codebooks;
  const std::int64_t rows_n = prefix.size(0), streams = static_cast<std::int64_t>(codebooks.size()), positions = net_->positions;
  const std::int64_t k_tokens = shape_.tokens_per_window, given = forced.defined() ? forced.size(2) : 0;
  torch::Tensor sequence = torch::full({rows_n, 1}, net_->bos, torch::kLong);  // (rows, 1 + i): BOS, then tokens in decoder order
  if (given > 0) sequence = torch::cat({sequence, net_->interleave(forced.reshape({rows_n, streams * given}))}, 1);  // (rows, 1 + S M)
  KeyValueCache cache;
  torch::Tensor logits = gpt->start(prefix, sequence, cache).select(1, sequence.size(1) - 1);  // (rows, vocabulary)
  for (std::int64_t i = streams * given; i < k_tokens; ++i) {
    const std::int64_t s = i % streams, position = i / streams, first = net_->offsets[static_cast<std::size_t>(s)];
    const int codes = codebooks[static_cast<std::size_t>(s)];
    const torch::Tensor own = logits.slice(1, first, first + codes).contiguous();  // (rows, V_s)
    if (o.keep_logits) keep_logits(out, own, rows_n, first_row, s * positions + position, k_tokens, shape_.codebook_size, codes);
    const torch::Tensor token = draw_top_k(own, o.temperature, std::min(o.top_k, codes), generator) + first;  // (rows, 1)
    sequence = torch::cat({sequence, token}, 1);
    if (i + 1 < k_tokens) logits = gpt->step(token, i + 1, cache);  // (rows, vocabulary)
  }
  return net_->deinterleave(sequence.slice(1, 1));  // (rows, K) long
}

Status TorchPrior::set_precision(Precision precision) {
  config_.training.precision = precision_name(precision);
  return {};
}

Precision TorchPrior::training_precision() const {
  return config_.training.precision == "bf16" ? Precision::BFloat16 : Precision::Float32;
}

Status TorchPrior::save(std::ostream& out) const {
  return torch_support::save_module(out, *net_, "saving the prior state");
}

Status TorchPrior::load(std::istream& in) {
  return run_.load_weights(in, *net_, "prior", [&] { build(0); });
}

Status TorchPrior::save_training_state(std::ostream& out) const { return run_.save(out); }

Status TorchPrior::load_training_state(std::istream& in) { return run_.load(in, "prior"); }

}  // namespace bvhtok::prior
