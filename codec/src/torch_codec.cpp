#include "torch_codec.hpp"

#include "bvhtok/torch_support/torch_support.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace bvhtok::codec {

namespace {

constexpr std::int64_t kInferenceBatch = 256;  // windows per forward pass in encode/decode/validation
constexpr std::int64_t kValidationWindows = 2048;

using torch_support::guarded;

// Windows (N, T, P) as a tensor sharing the caller's memory.
torch::Tensor window_tensor(const TensorView& v) {
  return torch::from_blob(const_cast<void*>(v.data), {v.shape[0], v.shape[1], v.shape[2]}, torch::kFloat);
}

Status check_windows(const TensorView& v, int frames, int features, const char* what) {
  if (v.dtype != DType::Float32 || v.shape.size() != 3 || v.shape[1] != frames || v.shape[2] != features)
    return Error{"", 0, 0, std::string(what) + ": expected float32 (N, " + std::to_string(frames) + ", " +
                               std::to_string(features) + "), got " + v.describe()};
  return {};
}

}  // namespace

TokenizerImpl::TokenizerImpl(const CodecConfig& config, int feature_size) {
  encoder = register_module("encoder", Encoder(config.network, feature_size));
  if (config.quantizer == "vq")
    quantizer = register_module("quantizer", std::make_shared<VectorQuantizerImpl>(config.vq, config.network.code_dim));
  else
    quantizer = register_module("quantizer", std::make_shared<ScalarQuantizerImpl>(config.fsq, config.network.code_dim));
  decoder = register_module("decoder", Decoder(config.network, feature_size));
}

TorchCodec::TorchCodec(std::string name, CodecConfig config, int window_frames, int feature_size)
    : name_(std::move(name)), config_(std::move(config)), window_frames_(window_frames), feature_size_(feature_size) {
  torch_support::keep_freed_memory_in_heap();
  build(0);
}

void TorchCodec::build(unsigned seed) {
  torch::manual_seed(seed);
  rng_.seed(seed);
  net_ = Tokenizer(config_, feature_size_);
  const TrainingConfig& t = config_.training;
  optimizer_ = std::make_unique<torch::optim::AdamW>(
      net_->parameters(),
      torch::optim::AdamWOptions(t.learning_rate).betas({t.beta1, t.beta2}).weight_decay(t.weight_decay));
  step_ = 0;
}

torch::Tensor TorchCodec::sample_batch(const TensorView& windows) {
  std::uniform_int_distribution<std::int64_t> pick(0, windows.shape[0] - 1);
  std::vector<std::int64_t> rows(static_cast<std::size_t>(config_.training.batch_size));
  for (auto& r : rows) r = pick(rng_);
  return window_tensor(windows).index_select(0, torch::tensor(rows, torch::kLong)).permute({0, 2, 1}).contiguous();
}

TorchCodec::StepResult TorchCodec::train_step(const torch::Tensor& x, double variance) {
  const TrainingConfig& t = config_.training;
  const double lr = t.learning_rate * (warmup_ > 0 ? std::min(1.0, static_cast<double>(step_ + 1) / warmup_) : 1.0);
  for (auto& group : optimizer_->param_groups()) static_cast<torch::optim::AdamWOptions&>(group.options()).lr(lr);

  const torch::Tensor z = net_->encoder(x);
  const Quantized q = net_->quantizer->quantize(z, true, rng_);
  const torch::Tensor reconstruction = net_->decoder(q.latents);
  const torch::Tensor recon_loss = (reconstruction - x).abs().mean() / variance;
  torch::Tensor loss = recon_loss + config_.vq.commitment * q.commitment;
  if (t.velocity_weight > 0) {
    const torch::Tensor velocity = reconstruction.diff(1, 2) - x.diff(1, 2);
    loss = loss + t.velocity_weight * velocity.abs().mean() / variance;
  }
  optimizer_->zero_grad();
  loss.backward();
  optimizer_->step();
  ++step_;
  return {loss.item<double>(), recon_loss.item<double>(), q.indices, q.resets};
}

double TorchCodec::validation_loss(const TensorView& windows, double variance) const {
  torch::InferenceMode inference;
  const std::int64_t n = std::min<std::int64_t>(windows.shape[0], kValidationWindows);
  const torch::Tensor all = window_tensor(windows);
  double sum = 0;
  for (std::int64_t start = 0; start < n; start += kInferenceBatch) {
    const torch::Tensor x = all.slice(0, start, std::min(n, start + kInferenceBatch)).permute({0, 2, 1});
    const torch::Tensor z = net_->encoder(x);
    const torch::Tensor reconstruction = net_->decoder(net_->quantizer->dequantize(net_->quantizer->indices(z)));
    sum += (reconstruction - x).abs().sum().item<double>();
  }
  return sum / (static_cast<double>(n) * window_frames_ * feature_size_) / variance;
}

Status TorchCodec::train(const CodecTrainingData& data, const CodecTrainOptions& options,
                         const std::function<void(const CodecTrainProgress&)>& progress) {
  if (Status s = check_windows(data.train, window_frames_, feature_size_, "training windows"); !s) return s;
  if (data.train.shape[0] == 0) return Error{"", 0, 0, "no training windows"};
  const bool validate = data.validation.shape.size() == 3 && data.validation.shape[0] > 0;
  if (validate)
    if (Status s = check_windows(data.validation, window_frames_, feature_size_, "validation windows"); !s) return s;
  return guarded("training", [&]() -> Status {
    torch::set_num_threads(static_cast<int>(std::max(1u, options.threads)));
    if (fresh_) {
      build(options.seed);
      warmup_ = std::min(config_.training.warmup_steps, options.steps / 10);  // kept by checkpoints
    }
    fresh_ = false;
    net_->train();
    // The variance of the (normalised) training data: the reconstruction loss is L1 / variance.
    const double variance = std::max(1e-8, window_tensor(data.train).var().item<double>());
    const std::int64_t k = codebook_size();
    while (step_ < options.steps) {
      const StepResult r = train_step(sample_batch(data.train), variance);
      CodecTrainProgress p;
      p.step = step_;
      p.steps = options.steps;
      p.loss = r.loss;
      p.reconstruction = r.reconstruction;
      p.resets = r.resets;
      const torch::Tensor counts = torch::bincount(r.indices.reshape({-1}), {}, k).to(torch::kDouble);
      const torch::Tensor probability = counts / counts.sum();
      p.perplexity = std::exp(-(probability * torch::log(probability.clamp_min(1e-12))).sum().item<double>());
      p.codes_used = static_cast<int>((counts > 0).sum().item<std::int64_t>());
      if (validate && (step_ % config_.training.validate_every == 0 || step_ == options.steps)) {
        net_->eval();
        p.validation_reconstruction = validation_loss(data.validation, variance);
        net_->train();
      }
      if (progress) progress(p);
      if (options.checkpoint && options.checkpoint_every > 0 && step_ % options.checkpoint_every == 0 &&
          step_ < options.steps)
        if (Status s = options.checkpoint(step_); !s) return s;
    }
    net_->eval();
    return {};
  });
}

Expected<Tensor> TorchCodec::encode(const TensorView& windows) const {
  if (Status s = check_windows(windows, window_frames_, feature_size_, "encode"); !s) return s.error();
  return guarded("encode", [&]() -> Expected<Tensor> {
    torch::InferenceMode inference;
    const std::int64_t n = windows.shape[0], tokens = tokens_per_window();
    Tensor out = Tensor::ints({n, tokens});
    const torch::Tensor all = window_tensor(windows);
    for (std::int64_t start = 0; start < n; start += kInferenceBatch) {
      const std::int64_t end = std::min(n, start + kInferenceBatch);
      const torch::Tensor x = all.slice(0, start, end).permute({0, 2, 1});
      const torch::Tensor codes = net_->quantizer->indices(net_->encoder(x)).to(torch::kInt).contiguous();
      std::copy_n(codes.data_ptr<std::int32_t>(), (end - start) * tokens, out.i32.data() + start * tokens);
    }
    return out;
  });
}

Expected<Tensor> TorchCodec::decode(const TensorView& indices) const {
  const std::int64_t tokens = tokens_per_window();
  if (indices.dtype != DType::Int32 || indices.shape.size() != 2 || indices.shape[1] != tokens)
    return Error{"", 0, 0, "decode: expected int32 (N, " + std::to_string(tokens) + "), got " + indices.describe()};
  const std::int64_t n = indices.shape[0];
  for (std::int64_t i = 0; i < n * tokens; ++i)
    if (indices.i32()[i] < 0 || indices.i32()[i] >= codebook_size())
      return Error{"", 0, 0, "decode: index " + std::to_string(indices.i32()[i]) + " is outside the codebook of " +
                                 std::to_string(codebook_size())};
  return guarded("decode", [&]() -> Expected<Tensor> {
    torch::InferenceMode inference;
    Tensor out = Tensor::floats({n, window_frames_, feature_size_});
    const torch::Tensor all =
        torch::from_blob(const_cast<std::int32_t*>(indices.i32()), {n, tokens}, torch::kInt).to(torch::kLong);
    const std::int64_t window_values = static_cast<std::int64_t>(window_frames_) * feature_size_;
    for (std::int64_t start = 0; start < n; start += kInferenceBatch) {
      const std::int64_t end = std::min(n, start + kInferenceBatch);
      const torch::Tensor motion =
          net_->decoder(net_->quantizer->dequantize(all.slice(0, start, end))).permute({0, 2, 1}).contiguous();
      std::copy_n(motion.data_ptr<float>(), (end - start) * window_values, out.f32.data() + start * window_values);
    }
    return out;
  });
}

Status TorchCodec::save(std::ostream& out) const {
  return torch_support::save_module(out, *net_, "saving the codec state");
}

Status TorchCodec::load(std::istream& in) {
  if (Status s = torch_support::load_module(in, *net_, "codec"); !s) {
    build(0);  // never keep a half-loaded network
    return s;
  }
  net_->eval();
  fresh_ = false;
  return {};
}

Status TorchCodec::save_training_state(std::ostream& out) const {
  return torch_support::save_training_state(out, *optimizer_, step_, warmup_, rng_, false);
}

Status TorchCodec::load_training_state(std::istream& in) {
  torch_support::RunState run{0, 0, &rng_, false};
  if (Status s = torch_support::load_training_state(in, *optimizer_, run, "codec"); !s) return s;
  step_ = run.step;
  warmup_ = run.warmup;
  fresh_ = false;
  return {};
}

}  // namespace bvhtok::codec
