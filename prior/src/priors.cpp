#include "bvhtok/prior/priors.hpp"

#include "torch_prior.hpp"

namespace bvhtok::prior {

Expected<std::unique_ptr<Prior>> create_prior(const std::string& name, const std::string& config_yaml, const PriorShape& shape) {
  if (name != "gpt") return general_error("no built-in prior named '" + name + "'");
  if (shape.codebook_size < 2 || shape.tokens_per_window < 1 || shape.window_frames < 1 || shape.vocabulary_size < 0)
    return general_error("invalid prior shape");
  if (!shape.streams.empty()) {
    // The decoder's positions hold one token of every stream (networks.hpp, GptImpl).
    if (!streams_aligned(shape.streams))
      return general_error("the gpt prior needs token streams of equal length (each of its positions holds one token of every stream); "
                           "the codec has " + describe_streams(shape.streams));
    if (stream_tokens(shape.streams) != shape.tokens_per_window || largest_codebook(shape.streams) != shape.codebook_size)
      return general_error("invalid prior shape: " + describe_streams(shape.streams) + " are not " + std::to_string(shape.tokens_per_window) +
                           " tokens per window of at most " + std::to_string(shape.codebook_size) + " codes");
    for (const TokenStream& s : shape.streams)
      if (s.codebook_size < 1 || s.tokens_per_window < 1) return general_error("invalid prior shape: an empty stream in " + describe_streams(shape.streams));
  }
  Expected<PriorConfig> config = parse_prior_config(config_yaml, shape);
  if (!config) return config.error();
  try {  // as the codec: a config too large for memory is an error, not an abort
    return std::unique_ptr<Prior>(std::make_unique<TorchPrior>(name, std::move(*config), shape));
  } catch (const c10::Error& e) {
    return general_error(std::string("cannot build prior ") + name + ": " + e.what_without_backtrace());
  } catch (const std::exception& e) {
    return general_error(std::string("cannot build prior ") + name + ": " + e.what());
  }
}

void register_priors(PluginRegistrar& registrar) {
  registrar.add_prior({"gpt", "GPT-2 over codec tokens, conditioned on audio and text encoders (libtorch)",
                       [](const std::string& yaml, const PriorShape& shape) { return create_prior("gpt", yaml, shape); }, ""});
}

}  // namespace bvhtok::prior
