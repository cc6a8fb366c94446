// The built-in priors: `gpt` (the seed paper's conditioned GPT-2 over codec tokens).
#pragma once

#include <memory>
#include <string>

#include "bvhtok/plugins/prior.hpp"
#include "bvhtok/plugins/registry.hpp"

namespace bvhtok::prior {

/// Creates the built-in prior `name` ("gpt") from its YAML config for `shape`.
Expected<std::unique_ptr<Prior>> create_prior(const std::string& name, const std::string& config_yaml, const PriorShape& shape);

/// Registers the built-in priors with `registrar`.
void register_priors(PluginRegistrar& registrar);

}  // namespace bvhtok::prior
