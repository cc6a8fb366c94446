// The built-in codecs: `vqvae` (the seed paper's tokenizer: conv encoder, EMA vector quantizer with
// dead-code reset, conv decoder), `fsq` (the same networks with finite scalar quantization), `rvq`
// (with residual VQ, a token stream per layer) and `parts` (one inner codec per body part); and the
// FGD feature extractor `fgd-conv`. They live in the plugin library libbvhtok_codecs.so, which bvhtok loads only for
// commands that need a model; this header has no torch in it.
#pragma once

#include <memory>
#include <string>

#include "bvhtok/plugins/registry.hpp"

namespace bvhtok::codec {

/// Creates torch codec `name` ("vqvae", "fsq" or "rvq") from its YAML config for windows of T x P features.
Expected<std::unique_ptr<Codec>> create_codec(const std::string& name, const std::string& config_yaml, int window_frames,
                                              int feature_size);
/// Creates built-in codec `name` (also "parts", which needs shape.joints and shape.create_codec) for `shape`.
Expected<std::unique_ptr<Codec>> create_codec(const std::string& name, const std::string& config_yaml, const CodecShape& shape);

/// Registers vqvae, fsq, rvq and parts with `registrar` (what the plugin library's entry point does).
void register_codecs(PluginRegistrar& registrar);

/// Registers the motion embedder fgd-conv, the FGD feature extractor (fgd_embedder.hpp).
void register_embedders(PluginRegistrar& registrar);

}  // namespace bvhtok::codec
