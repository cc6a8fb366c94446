#include "torch_codec.hpp"

#include "bvhtok/torch_support/mixed_precision.hpp"
#include "bvhtok/torch_support/sharded_step.hpp"
#include "bvhtok/torch_support/torch_support.hpp"
#include "bvhtok/torch_support/training_loop.hpp"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

namespace bvhtok::codec {

namespace {

constexpr std::int64_t kInferenceBatch = 256;  // windows per forward pass in encode/decode/validation
constexpr std::int64_t kValidationWindows = 2048;

using torch_support::check_precision;
using torch_support::guarded;
using torch_support::MixedPrecision;

// Windows (N, T, P) as a tensor sharing the caller's memory.
torch::Tensor window_tensor(const TensorView& v) {
  return torch::from_blob(const_cast<void*>(v.data), {v.shape[0], v.shape[1], v.shape[2]}, torch::kFloat);
}

Status check_windows(const TensorView& v, int frames, int features, const char* what) {
  if (v.dtype != DType::Float32 || v.shape.size() != 3 || v.shape[1] != frames || v.shape[2] != features)
    return general_error(std::string(what) + ": expected float32 (N, " + std::to_string(frames) + ", " +
                               std::to_string(features) + "), got " + v.describe());
  return {};
}

}  // namespace

TorchCodec::TorchCodec(std::string name, CodecConfig config, int window_frames, int feature_size)
    : name_(std::move(name)), config_(std::move(config)), window_frames_(window_frames), feature_size_(feature_size) {
  torch_support::keep_freed_memory_in_heap();
  build(0);
}

void TorchCodec::build(unsigned seed) {
  run_.reseed(seed);
  net_ = VqVae(config_, feature_size_);
  const TrainingConfig& t = config_.training;
  run_.optimizer = std::make_unique<torch_support::FusedAdamW>(
      net_->parameters(),
      torch::optim::AdamWOptions(t.learning_rate).betas({t.beta1, t.beta2}).weight_decay(t.weight_decay));
}

TorchCodec::BatchPart TorchCodec::sample_batch(const torch::Tensor& windows, std::int64_t total,
                                               const torch_support::Collective& ranks) {
  const torch_support::BatchShare share = torch_support::draw_batch_share(run_.rng, total, config_.training.batch_size, ranks);
  const torch::Tensor x =
      windows.index_select(0, torch::tensor(share.rows, torch::kLong)).permute({0, 2, 1});  // channels-last strides, as the network wants them
  return {x, torch::tensor(share.positions, torch::kLong), config_.training.batch_size};
}

TorchCodec::StepResult TorchCodec::train_step(const BatchPart& batch, double variance, torch_support::Collective& ranks) {
  run_.apply_learning_rate(config_.training.learning_rate);

  const BatchContextOf whole_batch = [&](const torch::Tensor& z) {  // z (n, d, L)
    BatchContext context;
    if (ranks.distributed()) {
      // The latents of the whole batch, in batch order, on every rank (for initialisation and resets).
      torch::Tensor all = torch::zeros({batch.batch_size, z.size(2), z.size(1)});
      all.index_copy_(0, batch.positions, z.detach().permute({0, 2, 1}));
      ranks.sum(all);
      context.all_latents = all.reshape({-1, z.size(1)});
      context.sum = [&ranks](const std::vector<torch::Tensor>& tensors) { ranks.sum(tensors); };
    }
    return context;
  };
  // The encoder's stochastic rounding in bfloat16: a seed per step and rank (drawn only then, so that
  // float32 runs keep their batches).
  std::optional<std::uint64_t> rounding_seed;
  if (config_.precision == Precision::BFloat16 && config_.training.stochastic_rounding)
    rounding_seed = run_.rng() ^ (0x9e3779b97f4a7c15ull * static_cast<std::uint64_t>(ranks.rank() + 1));
  const VqVaeOutput out = [&] {
    MixedPrecision mixed(config_.precision);  // the backward pass follows the forward's types
    return net_->forward(batch.windows, {batch.batch_size, variance}, run_.rng, whole_batch, rounding_seed);
  }();
  const torch::Tensor& loss = out.loss;
  torch_support::drop_gradients(*net_);
  loss.backward();
  torch_support::zero_missing_gradients(*net_);
  torch_support::sum_gradients_and_step(ranks, *net_, *run_.optimizer);
  ++run_.step;
  const torch::Tensor per_stream = out.indices.reshape({out.indices.size(0), out.layers_used, out.indices.size(-1)});  // (n, used, L)
  std::vector<torch::Tensor> stream_counts;
  for (int q = 0; q < out.layers_used; ++q)
    stream_counts.push_back(torch::bincount(per_stream.select(1, q).reshape({-1}), {}, codebook_size()).to(torch::kFloat));
  torch::Tensor counts = torch::stack(stream_counts);  // (used, K)
  torch::Tensor totals = torch::stack({loss.detach(), out.reconstruction_loss.detach()});
  ranks.sum(std::vector<torch::Tensor>{counts, totals});
  return {totals[0].item<double>(), totals[1].item<double>(), counts, out.resets};
}

double TorchCodec::validation_loss(const torch::Tensor& all, double variance, torch_support::Collective& ranks) const {
  torch::InferenceMode inference;
  MixedPrecision mixed(config_.precision);
  const std::int64_t n = std::min<std::int64_t>(all.size(0), kValidationWindows / ranks.world_size());
  double sum = 0;
  for (std::int64_t start = 0; start < n; start += kInferenceBatch) {
    const torch::Tensor x = all.slice(0, start, std::min(n, start + kInferenceBatch)).permute({0, 2, 1});  // (n, P, T)
    const torch::Tensor reconstruction = net_->decode(net_->encode(x));  // (n, P, T)
    sum += (reconstruction - x).abs().sum().item<double>();
  }
  torch::Tensor totals = torch::tensor({sum, static_cast<double>(n)}, torch::kDouble);
  ranks.sum(totals);
  const double windows_seen = totals[1].item<double>();
  return windows_seen > 0 ? totals[0].item<double>() / (windows_seen * window_frames_ * feature_size_) / variance : -1;
}

namespace {
// The variance of every value of the training set (all ranks' shards) in double precision, from
// windows (N, T, P) each contiguous (a shard may be a strided view of the whole set): the sums of each
// window run in parallel and are added in window order, so the result does not depend on the thread
// count, and no double copy of the set (which can be gigabytes) is made.
double training_variance(const torch::Tensor& windows, torch_support::Collective& ranks) {
  const std::int64_t n = windows.size(0), values = windows.numel() / std::max<std::int64_t>(1, n);
  const float* first = windows.data_ptr<float>();
  const std::int64_t stride = windows.stride(0);
  std::vector<double> sums(static_cast<std::size_t>(n)), squares(static_cast<std::size_t>(n));
  at::parallel_for(0, n, 16, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t w = begin; w < end; ++w) {
      const float* v = first + w * stride;
      double sum = 0, square = 0;
      for (std::int64_t i = 0; i < values; ++i) {
        sum += v[i];
        square += static_cast<double>(v[i]) * v[i];
      }
      sums[static_cast<std::size_t>(w)] = sum;
      squares[static_cast<std::size_t>(w)] = square;
    }
  });
  torch::Tensor moments = torch::tensor({std::accumulate(sums.begin(), sums.end(), 0.0),
                                         std::accumulate(squares.begin(), squares.end(), 0.0),
                                         static_cast<double>(windows.numel())},
                                        torch::kDouble);
  ranks.sum(moments);
  const double sum = moments[0].item<double>(), square_sum = moments[1].item<double>(), count = moments[2].item<double>();
  return count > 1 ? (square_sum - sum * sum / count) / (count - 1) : 0;
}

}  // namespace

Status TorchCodec::train(const CodecTrainingData& data, const TrainOptions& options,
                         const std::function<void(const CodecTrainProgress&)>& progress) {
  if (Status s = check_windows(data.train, window_frames_, feature_size_, "training windows"); !s) return s;
  if (Status s = check_precision(config_.precision, "codec train"); !s) return s;
  const std::int64_t train_total = data.train_total >= 0 ? data.train_total : data.train.shape[0];
  if (train_total == 0) return general_error("no training windows");
  const bool validate = data.validation.shape.size() == 3 &&
                        (data.validation_total >= 0 ? data.validation_total : data.validation.shape[0]) > 0;
  if (validate)
    if (Status s = check_windows(data.validation, window_frames_, feature_size_, "validation windows"); !s) return s;
  const int ranks = torch_support::thread_rank_count(options, config_.training.batch_size);
  if (ranks == 1) return train_rank(data, options, progress, nullptr);
  return train_on_threads(data, options, progress, ranks);
}

Status TorchCodec::train_on_threads(const CodecTrainingData& data, const TrainOptions& options,
                                    const std::function<void(const CodecTrainProgress&)>& progress, int ranks) {
  return torch_support::train_on_thread_ranks(
      *this, ranks, options, progress, "training",
      [&] { run_.begin(config_.training.warmup_steps, options.steps, [&] { build(options.seed); }); },
      [&] {
        auto copy = std::make_unique<TorchCodec>(name_, config_, window_frames_, feature_size_);
        copy->take_training_state_of(*this);
        return copy;
      },
      [&](auto& model, const TrainOptions& o, const auto& shown, auto& rank) { return model.train_rank(data, o, shown, &rank); });
}

void TorchCodec::take_training_state_of(const TorchCodec& rank0) { run_.copy_from(rank0.run_, *rank0.net_, *net_); }

Status TorchCodec::train_rank(const CodecTrainingData& data, const TrainOptions& options,
                              const std::function<void(const CodecTrainProgress&)>& progress,
                              torch_support::Collective* thread_ranks) {
  const std::int64_t train_total = data.train_total >= 0 ? data.train_total : data.train.shape[0];
  const bool validate = data.validation.shape.size() == 3 &&
                        (data.validation_total >= 0 ? data.validation_total : data.validation.shape[0]) > 0;
  torch::Tensor train_windows, validation_windows;  // what this rank reads of them (thread ranks: all training windows)
  double variance = 1;  // of the (normalised) training data, all ranks': the reconstruction loss is L1 / variance
  std::vector<StreamUsage> usage(static_cast<std::size_t>(config_.streams()));
  torch_support::TrainingHooks<CodecTrainProgress> hooks;
  hooks.label = torch_support::training_label("training", options.distributed);
  hooks.weights = "codec (and codebook)";
  hooks.prepare = [&](torch_support::Collective& ranks) {
    run_.begin(config_.training.warmup_steps, options.steps, [&] { build(options.seed); });
    train_windows = window_tensor(data.train);
    if (validate) validation_windows = torch_support::shard(window_tensor(data.validation), ranks);
    variance = std::max(1e-8, training_variance(torch_support::shard(train_windows, ranks), ranks));
  };
  hooks.network = [&]() -> torch::nn::Module& { return *net_; };
  hooks.steps_done = [&] { return run_.step; };
  hooks.step = [&](torch_support::Collective& ranks) {
    const StepResult r = train_step(sample_batch(train_windows, train_total, ranks), variance, ranks);
    CodecTrainProgress p;
    p.loss = r.loss;
    p.reconstruction = r.reconstruction;
    p.resets = r.resets;
    // Each stream's usage; a residual layer that quantizer dropout left out keeps its last figures.
    for (std::int64_t q = 0; q < r.counts.size(0); ++q) {
      const torch::Tensor counts = r.counts[q].to(torch::kDouble);
      const torch::Tensor probability = counts / counts.sum();
      StreamUsage& u = usage[static_cast<std::size_t>(q)];
      u.perplexity = std::exp(-(probability * torch::log(probability.clamp_min(1e-12))).sum().item<double>());
      u.codes_used = static_cast<int>((counts > 0).sum().item<std::int64_t>());
    }
    p.perplexity = usage.front().perplexity;
    p.codes_used = usage.front().codes_used;
    if (usage.size() > 1) p.streams = usage;
    return p;
  };
  hooks.validate_every = config_.training.validate_every;
  if (validate)
    hooks.validate = [&](CodecTrainProgress& p, torch_support::Collective& ranks) {
      p.validation_reconstruction = validation_loss(validation_windows, variance, ranks);
    };
  hooks.progress = progress;
  return torch_support::run_training(options, hooks, thread_ranks);
}

Expected<Tensor> TorchCodec::encode(const TensorView& windows) const {
  if (Status s = check_windows(windows, window_frames_, feature_size_, "encode"); !s) return s.error();
  if (Status s = check_precision(config_.precision, "encode"); !s) return s.error();
  return guarded("encode", [&]() -> Expected<Tensor> {
    torch::InferenceMode inference;
    MixedPrecision mixed(config_.precision);
    const std::int64_t n = windows.shape[0], tokens = tokens_per_window();
    Tensor out = Tensor::ints({n, tokens});
    const torch::Tensor all = window_tensor(windows);
    for (std::int64_t start = 0; start < n; start += kInferenceBatch) {
      const std::int64_t end = std::min(n, start + kInferenceBatch);
      const torch::Tensor x = all.slice(0, start, end).permute({0, 2, 1});  // (n, P, T)
      const torch::Tensor codes = net_->encode(x).to(torch::kInt).reshape({end - start, -1}).contiguous();  // (n, [Q x] T / 4)
      std::copy_n(codes.data_ptr<std::int32_t>(), (end - start) * tokens, out.i32.data() + start * tokens);
    }
    return out;
  });
}

TokenStreams TorchCodec::streams() const {
  if (config_.quantizer != "rvq") return Codec::streams();
  TokenStreams layers;
  for (int q = 1; q <= config_.residual.layers; ++q)
    layers.push_back({"layer " + std::to_string(q), config_.codebook_size(), config_.token_positions(window_frames_)});
  return layers;
}

Expected<Tensor> TorchCodec::decode(const TensorView& indices) const {
  const TokenStreams all_streams = streams();
  if (indices.dtype != DType::Int32 || indices.shape.size() != 2)
    return general_error("decode: expected int32 (N, " + std::to_string(tokens_per_window()) + "), got " + indices.describe());
  Expected<int> stream_count = streams_in_prefix(all_streams, static_cast<int>(std::min<std::int64_t>(indices.shape[1], 1 << 30)));
  if (!stream_count || (*stream_count < static_cast<int>(all_streams.size()) && !decodes_stream_prefixes()))
    return general_error("decode: expected int32 (N, " + std::to_string(tokens_per_window()) + "), got " + indices.describe() +
                         (stream_count ? "" : ": " + stream_count.error().message));
  const std::int64_t n = indices.shape[0], tokens = indices.shape[1];
  if (Status s = check_stream_tokens(all_streams, indices.i32(), n, static_cast<int>(tokens)); !s)
    return general_error("decode: " + s.error().message);
  const std::int64_t layers = *stream_count, positions = config_.token_positions(window_frames_);
  if (Status s = check_precision(config_.precision, "decode"); !s) return s.error();
  return guarded("decode", [&]() -> Expected<Tensor> {
    torch::InferenceMode inference;
    MixedPrecision mixed(config_.precision);
    Tensor out = Tensor::floats({n, window_frames_, feature_size_});
    const torch::Tensor all =
        torch::from_blob(const_cast<std::int32_t*>(indices.i32()), {n, tokens}, torch::kInt).to(torch::kLong);
    const torch::Tensor codes = config_.quantizer == "rvq" ? all.reshape({n, layers, positions}) : all;  // (n, [q,] T / 4)
    const std::int64_t window_values = static_cast<std::int64_t>(window_frames_) * feature_size_;
    for (std::int64_t start = 0; start < n; start += kInferenceBatch) {
      const std::int64_t end = std::min(n, start + kInferenceBatch);
      const torch::Tensor motion = net_->decode(codes.slice(0, start, end)).permute({0, 2, 1}).contiguous();  // (n, T, P)
      std::copy_n(motion.data_ptr<float>(), (end - start) * window_values, out.f32.data() + start * window_values);
    }
    return out;
  });
}

Status TorchCodec::set_precision(Precision precision) {
  config_.precision = precision;
  return {};
}

Status TorchCodec::save(std::ostream& out) const {
  return torch_support::save_module(out, *net_, "saving the codec state");
}

Status TorchCodec::load(std::istream& in) {
  return run_.load_weights(in, *net_, "codec", [&] { build(0); });
}

Status TorchCodec::save_training_state(std::ostream& out) const { return run_.save(out); }

Status TorchCodec::load_training_state(std::istream& in) { return run_.load(in, "codec"); }

}  // namespace bvhtok::codec
