#include "bvhtok/codec/codecs.hpp"

#include "parts_codec.hpp"
#include "torch_codec.hpp"

namespace bvhtok::codec {

Expected<std::unique_ptr<Codec>> create_codec(const std::string& name, const std::string& config_yaml, int window_frames,
                                              int feature_size) {
  const std::string quantizer = name == "vqvae" ? "vq" : name == "fsq" ? "fsq" : name == "rvq" ? "rvq" : "";
  if (quantizer.empty()) return general_error("no built-in torch codec named '" + name + "' (vqvae, fsq, rvq)");
  if (window_frames < 1 || feature_size < 1)
    return general_error("windows of " + std::to_string(window_frames) + " x " + std::to_string(feature_size) + " features");
  Expected<CodecConfig> config = parse_codec_config(config_yaml, quantizer, window_frames, feature_size);
  if (!config) return config.error();
  try {
    return std::unique_ptr<Codec>(std::make_unique<TorchCodec>(name, std::move(*config), window_frames, feature_size));
  } catch (const std::exception& e) {
    return general_error(std::string("cannot build codec ") + name + ": " + e.what());
  }
}

Expected<std::unique_ptr<Codec>> create_codec(const std::string& name, const std::string& config_yaml, const CodecShape& shape) {
  if (name == "parts") return PartsCodec::create(config_yaml, shape);
  return create_codec(name, config_yaml, shape.window_frames, shape.feature_size);
}

void register_codecs(PluginRegistrar& registrar) {
  registrar.add_codec({"vqvae",
                       "VQ-VAE of the seed paper: conv encoder, EMA codebook with dead-code reset, conv decoder (libtorch)",
                       [](const std::string& yaml, const CodecShape& s) { return create_codec("vqvae", yaml, s.window_frames, s.feature_size); }, ""});
  registrar.add_codec({"fsq", "The same networks with finite scalar quantization: no codebook to collapse (libtorch)",
                       [](const std::string& yaml, const CodecShape& s) { return create_codec("fsq", yaml, s.window_frames, s.feature_size); }, ""});
  registrar.add_codec({"rvq",
                       "The same networks with residual VQ: 6 layers of 512-code EMA codebooks, quantizer dropout; each "
                       "layer a token stream, any first layers decode (MoMask) (libtorch)",
                       [](const std::string& yaml, const CodecShape& s) { return create_codec("rvq", yaml, s.window_frames, s.feature_size); }, ""});
  registrar.add_codec({"parts",
                       "Body-part codec: the joints split into parts (each arm with its hand, the torso, the legs with the "
                       "root), one inner codec per part, each part a token stream (EMAGE)",
                       &PartsCodec::create, ""});
}

}  // namespace bvhtok::codec
