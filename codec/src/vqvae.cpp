#include "vqvae.hpp"

#include "bvhtok/torch_support/mixed_precision.hpp"
#include "bvhtok/torch_support/stochastic_rounding.hpp"

namespace bvhtok::codec {

VqVaeImpl::VqVaeImpl(const CodecConfig& config, int feature_size)
    : commitment_weight(config.vq.commitment), velocity_weight(config.training.velocity_weight) {
  encoder = register_module("encoder", Encoder(config.network, feature_size));
  if (config.quantizer == "vq")
    quantizer = register_module("quantizer", std::make_shared<VectorQuantizerImpl>(config.vq, config.network.code_dim));
  else if (config.quantizer == "rvq")
    quantizer = register_module("quantizer", std::make_shared<ResidualQuantizerImpl>(config.residual, config.vq, config.network.code_dim));
  else
    quantizer = register_module("quantizer", std::make_shared<ScalarQuantizerImpl>(config.fsq, config.network.code_dim));
  decoder = register_module("decoder", Decoder(config.network, feature_size));
}

VqVaeOutput VqVaeImpl::forward(const torch::Tensor& x, const LossScale& scale, std::mt19937_64& rng,
                               const BatchContextOf& batch, std::optional<std::uint64_t> rounding_seed) {
  const std::int64_t frames = x.size(2), features = x.size(1);
  // Under mixed precision the convolutions give bfloat16; the quantizer and the losses run in float32.
  const torch::Tensor z = [&] {
    std::optional<torch_support::StochasticRounding> stochastic;  // the encoder's pass only
    if (rounding_seed) stochastic.emplace(*rounding_seed);
    return encoder(x).to(torch::kFloat);                                   // (n, d, T / 4)
  }();
  const Quantized q = quantize_in_float32(z, rng, batch);                  // latents (n, d, T / 4), indices (n, [Q,] T / 4)
  const torch::Tensor x_hat = decoder(q.latents).to(torch::kFloat);        // (n, P, T)
  const double values = static_cast<double>(scale.batch_size) * frames * features;
  const torch::Tensor reconstruction = (x_hat - x).abs().sum() / values / scale.variance;  // scalar
  torch::Tensor loss = reconstruction + commitment_weight * q.commitment;                // scalar
  if (velocity_weight > 0) {
    const torch::Tensor velocity = x_hat.diff(1, 2) - x.diff(1, 2);                      // (n, P, T - 1)
    const double differences = static_cast<double>(scale.batch_size) * (frames - 1) * features;
    loss = loss + velocity_weight * velocity.abs().sum() / differences / scale.variance;
  }
  return {x_hat, q.indices, reconstruction, loss, q.resets, q.layers_used};
}

Quantized VqVaeImpl::quantize_in_float32(const torch::Tensor& z, std::mt19937_64& rng, const BatchContextOf& batch) {
  torch_support::FullPrecision full;
  return quantizer->quantize(z, true, rng, batch);
}

torch::Tensor VqVaeImpl::encode(const torch::Tensor& x) {
  const torch::Tensor z = encoder->infer(x).to(torch::kFloat);  // (N, P, T) -> (N, d, T / 4)
  torch_support::FullPrecision full;
  return quantizer->indices(z);  // -> (N, [Q,] T / 4)
}

torch::Tensor VqVaeImpl::decode(const torch::Tensor& indices) {
  torch::Tensor latents;
  {
    torch_support::FullPrecision full;
    latents = quantizer->dequantize(indices);  // (N, [q,] T / 4) -> (N, d, T / 4)
  }
  return decoder->infer(latents).to(torch::kFloat);  // -> (N, P, T)
}

}  // namespace bvhtok::codec
