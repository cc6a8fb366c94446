#include "quantizers.hpp"

#include <cmath>

namespace bvhtok::codec {

namespace {
// (N, d, L) -> (N * L, d) and back.
torch::Tensor flatten_latents(const torch::Tensor& z) { return z.permute({0, 2, 1}).reshape({-1, z.size(1)}); }
torch::Tensor unflatten_latents(const torch::Tensor& flat, const torch::Tensor& like) {
  return flat.reshape({like.size(0), like.size(2), like.size(1)}).permute({0, 2, 1});
}
torch::Tensor random_rows(const torch::Tensor& flat, std::int64_t count, std::mt19937_64& rng) {
  std::uniform_int_distribution<std::int64_t> pick(0, flat.size(0) - 1);
  std::vector<std::int64_t> rows(static_cast<std::size_t>(count));
  for (auto& r : rows) r = pick(rng);
  return flat.index_select(0, torch::tensor(rows, torch::kLong));
}
}  // namespace

VectorQuantizerImpl::VectorQuantizerImpl(const VectorQuantizerConfig& config, int code_dim) : config_(config) {
  const std::int64_t k = config.codebook_size;
  codebook = register_buffer("codebook", torch::randn({k, code_dim}));
  ema_count = register_buffer("ema_count", torch::ones({k}));
  ema_sum = register_buffer("ema_sum", codebook.clone());
  initialised = register_buffer("initialised", torch::zeros({1}));
}

torch::Tensor VectorQuantizerImpl::nearest(const torch::Tensor& flat) const {
  // ||x - c||^2 = ||x||^2 - 2 x.c + ||c||^2; ||x||^2 does not change the argmin.
  const torch::Tensor distance = codebook.pow(2).sum(1).unsqueeze(0) - 2 * torch::matmul(flat, codebook.t());
  return distance.argmin(1);
}

void VectorQuantizerImpl::initialise(const torch::Tensor& flat, std::mt19937_64& rng) {
  const double expected = static_cast<double>(flat.size(0)) / config_.codebook_size;
  if (config_.init == "data") codebook.copy_(random_rows(flat, config_.codebook_size, rng));
  ema_count.fill_(expected);
  ema_sum.copy_(codebook * expected);
  initialised.fill_(1);
}

void VectorQuantizerImpl::update(const torch::Tensor& flat, const torch::Tensor& codes, const BatchContext& batch) {
  const double decay = config_.ema_decay, epsilon = config_.laplace_epsilon;
  const std::int64_t k = config_.codebook_size;
  const torch::Tensor counts = torch::bincount(codes, {}, k).to(torch::kFloat);
  const torch::Tensor sums = torch::zeros_like(ema_sum).index_add_(0, codes, flat);
  if (batch.sum) batch.sum({counts, sums});  // the whole batch's assignments
  ema_count.mul_(decay).add_(counts, 1 - decay);
  ema_sum.mul_(decay).add_(sums, 1 - decay);
  const torch::Tensor total = ema_count.sum();
  const torch::Tensor smoothed = (ema_count + epsilon) / (total + k * epsilon) * total;
  codebook.copy_(ema_sum / smoothed.unsqueeze(1));
}

int VectorQuantizerImpl::reset_dead(const torch::Tensor& flat, std::mt19937_64& rng) {
  const double expected = static_cast<double>(flat.size(0)) / config_.codebook_size;
  const torch::Tensor dead = (ema_count < config_.dead_fraction * expected).nonzero().squeeze(1);
  const std::int64_t count = dead.size(0);
  if (count == 0) return 0;
  const torch::Tensor replacement = random_rows(flat, count, rng);
  codebook.index_copy_(0, dead, replacement);
  ema_sum.index_copy_(0, dead, replacement * expected);
  ema_count.index_fill_(0, dead, expected);
  return static_cast<int>(count);
}

Quantized VectorQuantizerImpl::quantize(const torch::Tensor& z, bool training, std::mt19937_64& rng,
                                        const BatchContextOf& batch_of) {
  const BatchContext batch = batch_of ? batch_of(z) : BatchContext{};
  const torch::Tensor flat = flatten_latents(z);
  const torch::Tensor all = batch.all_latents.defined() ? batch.all_latents : flat.detach();
  Quantized out;
  {
    torch::NoGradGuard no_grad;
    const torch::Tensor detached = flat.detach();
    if (training && initialised.item<float>() == 0) initialise(all, rng);
    out.indices = nearest(detached);
    if (training) {
      update(detached, out.indices, batch);
      if (config_.reset_dead_codes) out.resets = reset_dead(all, rng);
    }
  }
  const torch::Tensor chosen = codebook.index_select(0, out.indices);
  // The mean over the whole batch of ||z - sg(q)||^2 per latent value (this rank's part of it).
  out.commitment = (flat - chosen.detach()).pow(2).sum() / static_cast<double>(all.numel());
  const torch::Tensor straight_through = flat + (chosen - flat).detach();
  out.latents = unflatten_latents(straight_through, z);
  out.indices = out.indices.reshape({z.size(0), z.size(2)});
  return out;
}

torch::Tensor VectorQuantizerImpl::indices(const torch::Tensor& z) {
  return nearest(flatten_latents(z)).reshape({z.size(0), z.size(2)});
}

torch::Tensor VectorQuantizerImpl::dequantize(const torch::Tensor& indices) {
  const torch::Tensor flat = codebook.index_select(0, indices.reshape({-1}));
  return flat.reshape({indices.size(0), indices.size(1), codebook.size(1)}).permute({0, 2, 1});
}

ScalarQuantizerImpl::ScalarQuantizerImpl(const FsqConfig& config, int code_dim) : config_(config) {
  const int n = static_cast<int>(config.levels.size());
  project_in = register_module("project_in", torch::nn::Conv1d(torch::nn::Conv1dOptions(code_dim, n, 1)));
  project_out = register_module("project_out", torch::nn::Conv1d(torch::nn::Conv1dOptions(n, code_dim, 1)));
  std::vector<float> levels, half_width, half_range, offset, shift, basis;
  double radix = 1;
  constexpr double kEpsilon = 1e-3;  // tanh's open range then just covers the outer levels (as in the FSQ paper)
  for (int level : config.levels) {
    levels.push_back(static_cast<float>(level));
    half_width.push_back(static_cast<float>(level / 2));
    const double range = (level - 1) * (1 + kEpsilon) / 2, off = level % 2 == 0 ? 0.5 : 0.0;
    half_range.push_back(static_cast<float>(range));
    offset.push_back(static_cast<float>(off));
    shift.push_back(static_cast<float>(std::atanh(off / range)));
    basis.push_back(static_cast<float>(radix));
    radix *= level;
  }
  auto column = [](const std::vector<float>& v) { return torch::tensor(v).reshape({1, -1, 1}); };
  levels_ = column(levels), half_width_ = column(half_width), half_range_ = column(half_range);
  offset_ = column(offset), shift_ = column(shift), basis_ = column(basis);
}

int ScalarQuantizerImpl::codebook_size() const {
  int product = 1;
  for (int level : config_.levels) product *= level;
  return product;
}

torch::Tensor ScalarQuantizerImpl::rounded(const torch::Tensor& z) {
  const torch::Tensor bounded = torch::tanh(z + shift_) * half_range_ - offset_;
  const torch::Tensor straight_through = bounded + (torch::round(bounded) - bounded).detach();
  return straight_through / half_width_;
}

Quantized ScalarQuantizerImpl::quantize(const torch::Tensor& z, bool, std::mt19937_64&, const BatchContextOf&) {
  const torch::Tensor levels = rounded(project_in(z));
  Quantized out;
  out.latents = project_out(levels);
  {
    torch::NoGradGuard no_grad;
    const torch::Tensor digits = torch::round(levels.detach() * half_width_ + half_width_);
    out.indices = (digits * basis_).sum(1).to(torch::kLong);
  }
  out.commitment = torch::zeros({});
  return out;
}

torch::Tensor ScalarQuantizerImpl::indices(const torch::Tensor& z) {
  const torch::Tensor digits = torch::round(rounded(project_in(z)) * half_width_ + half_width_);
  return (digits * basis_).sum(1).to(torch::kLong);
}

torch::Tensor ScalarQuantizerImpl::dequantize(const torch::Tensor& indices) {
  const torch::Tensor digits = torch::remainder(torch::floor(indices.unsqueeze(1).to(torch::kFloat) / basis_), levels_);
  return project_out((digits - half_width_) / half_width_);
}

ResidualQuantizerImpl::ResidualQuantizerImpl(const ResidualConfig& residual, const VectorQuantizerConfig& layer, int code_dim)
    : dropout_probability_(residual.dropout_probability) {
  for (int q = 0; q < residual.layers; ++q)
    layers_.push_back(register_module("layer" + std::to_string(q), std::make_shared<VectorQuantizerImpl>(layer, code_dim)));
}

Quantized ResidualQuantizerImpl::quantize(const torch::Tensor& z, bool training, std::mt19937_64& rng,
                                          const BatchContextOf& batch) {
  int used = layers();
  if (training && dropout_probability_ > 0 && std::uniform_real_distribution<double>(0, 1)(rng) < dropout_probability_)
    used = std::uniform_int_distribution<int>(1, layers())(rng);
  torch::Tensor chosen_sum = torch::zeros_like(z), commitment = torch::zeros({});  // chosen_sum carries no gradient
  std::vector<torch::Tensor> indices;
  Quantized out;
  for (int q = 0; q < used; ++q) {
    // Layer q sees what the layers before it left; its commitment pulls z (through the residual) to the codes.
    const torch::Tensor input = q == 0 ? z : z - chosen_sum;
    const Quantized layer = layers_[static_cast<std::size_t>(q)]->quantize(input, training, rng, batch);
    const torch::Tensor chosen = layer.latents.detach();  // the codes themselves (the straight-through value)
    chosen_sum = chosen_sum + chosen;
    commitment = commitment + layer.commitment;
    indices.push_back(layer.indices);
    out.resets += layer.resets;
  }
  out.latents = z + (chosen_sum - z).detach();  // straight-through: the gradient reaches z once
  out.indices = torch::stack(indices, 1);       // (N, used, L)
  out.commitment = commitment / used;
  out.layers_used = used;
  return out;
}

torch::Tensor ResidualQuantizerImpl::indices(const torch::Tensor& z) {
  torch::Tensor residual = z;
  std::vector<torch::Tensor> codes;
  for (const auto& layer : layers_) {
    codes.push_back(layer->indices(residual));
    residual = residual - layer->dequantize(codes.back());
  }
  return torch::stack(codes, 1);  // (N, Q, L)
}

torch::Tensor ResidualQuantizerImpl::dequantize(const torch::Tensor& indices) {
  torch::Tensor sum = layers_.front()->dequantize(indices.select(1, 0));
  for (std::int64_t q = 1; q < indices.size(1); ++q) sum = sum + layers_[static_cast<std::size_t>(q)]->dequantize(indices.select(1, q));
  return sum;  // (N, d, L)
}

}  // namespace bvhtok::codec
