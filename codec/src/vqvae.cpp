#include "vqvae.hpp"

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
                               const BatchContextOf& batch) {
  const std::int64_t frames = x.size(2), features = x.size(1);
  const torch::Tensor z = encoder(x);                                      // (n, d, T / 4)
  const Quantized q = quantizer->quantize(z, true, rng, batch);            // latents (n, d, T / 4), indices (n, [Q,] T / 4)
  const torch::Tensor x_hat = decoder(q.latents);                          // (n, P, T)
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

torch::Tensor VqVaeImpl::encode(const torch::Tensor& x) {
  return quantizer->indices(encoder->infer(x));  // (N, P, T) -> (N, d, T / 4) -> (N, [Q,] T / 4)
}

torch::Tensor VqVaeImpl::decode(const torch::Tensor& indices) {
  return decoder->infer(quantizer->dequantize(indices));  // (N, [q,] T / 4) -> (N, d, T / 4) -> (N, P, T)
}

}  // namespace bvhtok::codec
