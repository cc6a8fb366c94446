// The built-in torch codecs: `vqvae` (the seed paper's tokenizer: conv encoder, EMA vector
// quantizer with dead-code reset, conv decoder) and `fsq` (the same networks with finite scalar
// quantization); and the FGD feature extractor `fgd-conv`. They live in the plugin library libbvhtok_codecs.so, which bvhtok loads only for
// commands that need a model; this header has no torch in it.
#pragma once

#include <memory>
#include <string>

#include "bvhtok/plugins/registry.hpp"

namespace bvhtok::codec {

/// Creates codec `name` ("vqvae" or "fsq") from its YAML config for windows of T x P features.
Expected<std::unique_ptr<Codec>> create_codec(const std::string& name, const std::string& config_yaml, int window_frames,
                                              int feature_size);

/// Registers vqvae and fsq with `registrar` (what the plugin library's entry point does).
void register_codecs(PluginRegistrar& registrar);

/// Registers the motion embedder fgd-conv, the FGD feature extractor (fgd_embedder.hpp).
void register_embedders(PluginRegistrar& registrar);

}  // namespace bvhtok::codec
