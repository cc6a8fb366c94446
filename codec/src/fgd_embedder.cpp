#include "fgd_embedder.hpp"

#include <random>
#include <sstream>

#include "bvhtok/codec/codecs.hpp"
#include "bvhtok/base/yaml_config.hpp"
#include "bvhtok/torch_support/torch_support.hpp"

namespace bvhtok::codec {

namespace {
const char* const kConfigName = "embedder config";
namespace F = torch::nn::functional;

torch::nn::Conv1d conv(int in, int out, int kernel, int stride = 1) {
  return torch::nn::Conv1d(torch::nn::Conv1dOptions(in, out, kernel).stride(stride).padding(kernel == 4 ? 1 : kernel / 2));
}
torch::nn::LeakyReLU leaky(double slope) { return torch::nn::LeakyReLU(torch::nn::LeakyReLUOptions().negative_slope(slope)); }

// The chunks of a (N, T, C) float32 view as a (N, C, T) tensor, rows [begin, end).
torch::Tensor chunk_batch(const TensorView& set, std::int64_t begin, std::int64_t end) {
  const std::int64_t frames = set.shape[1], channels = set.shape[2];
  const float* first = set.f32() + begin * frames * channels;
  return torch::from_blob(const_cast<float*>(first), {end - begin, frames, channels}, torch::kFloat32).permute({0, 2, 1});
}

Status check_set(const TensorView& set, int channels, const char* what) {
  if (set.dtype != DType::Float32 || set.shape.size() != 3 || set.shape[2] != channels || set.shape[1] < 4)
    return general_error(std::string(what) + " must be float32 (N, T >= 4, " + std::to_string(channels) + "), not " +
                               set.describe());
  return {};
}
}  // namespace

Expected<FgdEmbedderConfig> parse_fgd_embedder_config(const std::string& yaml) {
  using config::into;
  FgdEmbedderConfig c;
  auto& n = c.network;
  auto& t = c.training;
  if (Status s = config::read_sections(
          kConfigName, yaml,
          {{"network", {{"width", into(n.width)}, {"feature_size", into(n.feature_size)},
                        {"pooled_frames", into(n.pooled_frames)}, {"leaky_slope", into(n.leaky_slope)}}},
           {"training", {{"batch_size", into(t.batch_size)}, {"learning_rate", into(t.learning_rate)},
                         {"validate_every", into(t.validate_every)}}}});
      !s)
    return s.error();
  for (const Status& s : {config::check(kConfigName, n.width >= 1 && n.width <= 4096, "network.width must be in [1, 4096]"),
                          config::check(kConfigName, n.feature_size >= 1 && n.feature_size <= 4096,
                                        "network.feature_size must be in [1, 4096]"),
                          config::check(kConfigName, n.pooled_frames >= 1 && n.pooled_frames <= 64,
                                        "network.pooled_frames must be in [1, 64]"),
                          config::check(kConfigName, n.leaky_slope >= 0 && n.leaky_slope < 1, "network.leaky_slope must be in [0, 1)"),
                          config::check(kConfigName, t.batch_size >= 1 && t.batch_size <= 65536,
                                        "training.batch_size must be in [1, 65536]"),
                          config::check(kConfigName, t.learning_rate > 0, "training.learning_rate must be > 0"),
                          config::check(kConfigName, t.validate_every >= 1, "training.validate_every must be >= 1")})
    if (!s) return s.error();
  return c;
}

std::string fgd_embedder_config_yaml(const FgdEmbedderConfig& c) {
  std::ostringstream out;
  out << "network:\n  width: " << c.network.width << "\n  feature_size: " << c.network.feature_size
      << "\n  pooled_frames: " << c.network.pooled_frames << "\n  leaky_slope: " << config::number(c.network.leaky_slope)
      << "\ntraining:\n  batch_size: " << c.training.batch_size << "\n  learning_rate: " << config::number(c.training.learning_rate)
      << "\n  validate_every: " << c.training.validate_every << "\n";
  return out.str();
}

ChunkAutoencoderImpl::ChunkAutoencoderImpl(const FgdEmbedderConfig::Network& n, int channels) : network(n) {
  const int w = n.width;
  encoder = register_module("encoder", torch::nn::Sequential(conv(channels, w, 3), leaky(n.leaky_slope), conv(w, w, 4, 2),
                                                             leaky(n.leaky_slope), conv(w, 2 * w, 3), leaky(n.leaky_slope)));
  to_feature = register_module("to_feature", torch::nn::Linear(2 * w * n.pooled_frames, n.feature_size));
  from_feature = register_module("from_feature", torch::nn::Linear(n.feature_size, 2 * w * n.pooled_frames));
  decoder = register_module("decoder", torch::nn::Sequential(conv(2 * w, w, 3), leaky(n.leaky_slope), conv(w, w, 3),
                                                             leaky(n.leaky_slope), conv(w, channels, 3)));
}

torch::Tensor ChunkAutoencoderImpl::encode(const torch::Tensor& chunks) {
  torch::Tensor h = F::adaptive_avg_pool1d(encoder->forward(chunks), F::AdaptiveAvgPool1dFuncOptions(network.pooled_frames));
  return to_feature->forward(h.flatten(1));
}

torch::Tensor ChunkAutoencoderImpl::decode(const torch::Tensor& features, std::int64_t frames) {
  torch::Tensor h = F::leaky_relu(from_feature->forward(features), F::LeakyReLUFuncOptions().negative_slope(network.leaky_slope));
  h = h.view({features.size(0), 2 * network.width, network.pooled_frames});
  h = F::interpolate(h, F::InterpolateFuncOptions().size(std::vector<std::int64_t>{frames}).mode(torch::kLinear).align_corners(false));
  return decoder->forward(h);
}

FgdEmbedder::FgdEmbedder(FgdEmbedderConfig config, int channels)
    : config_(std::move(config)), channels_(channels), net_(ChunkAutoencoder(config_.network, channels)) {}

double FgdEmbedder::validation_loss(const std::vector<TensorView>& sets) const {
  torch::NoGradGuard no_grad;
  double sum = 0;
  std::int64_t count = 0;
  for (const TensorView& set : sets)
    for (std::int64_t begin = 0; begin < set.shape[0]; begin += 256) {
      const std::int64_t end = std::min<std::int64_t>(set.shape[0], begin + 256);
      const torch::Tensor x = chunk_batch(set, begin, end);
      const torch::Tensor y = net_->decode(net_->encode(x), x.size(2));
      sum += F::mse_loss(y, x, F::MSELossFuncOptions().reduction(torch::kSum)).item<double>();
      count += x.numel();
    }
  return count > 0 ? sum / static_cast<double>(count) : -1;
}

Status FgdEmbedder::train(const EmbedderTrainingData& data, const TrainOptions& options,
                          const std::function<void(const EmbedderTrainProgress&)>& progress) {
  if (data.train.empty()) return general_error("fgd-conv: no training chunks");
  for (const TensorView& set : data.train) {
    if (Status s = check_set(set, channels_, "training chunks"); !s) return s;
    if (set.shape[0] < 1) return general_error("fgd-conv: a set of training chunks is empty");
  }
  for (const TensorView& set : data.validation)
    if (Status s = check_set(set, channels_, "validation chunks"); !s) return s;
  return torch_support::guarded("training fgd-conv", [&]() -> Status {
    torch_support::keep_freed_memory_in_heap();
    if (options.threads > 0) torch::set_num_threads(static_cast<int>(options.threads));
    torch::manual_seed(options.seed);
    net_ = ChunkAutoencoder(config_.network, channels_);
    net_->train();
    torch::optim::Adam optimizer(net_->parameters(), torch::optim::AdamOptions(config_.training.learning_rate));
    std::mt19937_64 rng(options.seed);
    const int batch = config_.training.batch_size;
    for (long step = 1; step <= options.steps; ++step) {
      const TensorView& set = data.train[static_cast<std::size_t>(step - 1) % data.train.size()];
      std::uniform_int_distribution<std::int64_t> pick(0, set.shape[0] - 1);
      std::vector<torch::Tensor> rows;
      for (int b = 0; b < batch; ++b) {
        const std::int64_t i = pick(rng);
        rows.push_back(chunk_batch(set, i, i + 1));
      }
      const torch::Tensor x = torch::cat(rows, 0).contiguous();
      const torch::Tensor loss = F::mse_loss(net_->decode(net_->encode(x), x.size(2)), x);
      optimizer.zero_grad();
      loss.backward();
      optimizer.step();
      EmbedderTrainProgress p;
      p.step = step;
      p.steps = options.steps;
      p.loss = loss.item<double>();
      if (step % config_.training.validate_every == 0 || step == options.steps) {
        net_->eval();
        p.validation_loss = validation_loss(data.validation);
        net_->train();
      }
      if (progress) progress(p);
    }
    net_->eval();
    return {};
  });
}

Expected<Tensor> FgdEmbedder::embed(const TensorView& chunks) const {
  if (Status s = check_set(chunks, channels_, "chunks"); !s) return s.error();
  return torch_support::guarded("fgd-conv features", [&]() -> Expected<Tensor> {
    torch::NoGradGuard no_grad;
    net_->eval();
    const std::int64_t n = chunks.shape[0];
    const int d = feature_size();
    Tensor out = Tensor::floats({n, d});
    for (std::int64_t begin = 0; begin < n; begin += 256) {
      const std::int64_t end = std::min<std::int64_t>(n, begin + 256);
      const torch::Tensor f = net_->encode(chunk_batch(chunks, begin, end).contiguous()).contiguous();
      std::copy(f.data_ptr<float>(), f.data_ptr<float>() + f.numel(), out.f32.begin() + begin * d);
    }
    return out;
  });
}

Status FgdEmbedder::save(std::ostream& out) const { return torch_support::save_module(out, *net_, "saving fgd-conv"); }

Status FgdEmbedder::load(std::istream& in) {
  net_ = ChunkAutoencoder(config_.network, channels_);
  Status s = torch_support::load_module(in, *net_, "fgd-conv");
  net_->eval();
  return s;
}

void register_embedders(PluginRegistrar& registrar) {
  registrar.add_embedder(
      {"fgd-conv", "FGD feature extractor: conv autoencoder over chunks of joint positions, 32 features (libtorch)",
       [](const std::string& yaml, int channels) -> Expected<std::unique_ptr<Embedder>> {
         if (channels < 3 || channels % 3 != 0)
           return general_error("fgd-conv reads x, y, z of each joint: " + std::to_string(channels) + " channels");
         Expected<FgdEmbedderConfig> config = parse_fgd_embedder_config(yaml);
         if (!config) return config.error();
         return torch_support::guarded("building fgd-conv", [&]() -> Expected<std::unique_ptr<Embedder>> {
           return std::unique_ptr<Embedder>(std::make_unique<FgdEmbedder>(std::move(*config), channels));
         });
       },
       ""});
}

}  // namespace bvhtok::codec
