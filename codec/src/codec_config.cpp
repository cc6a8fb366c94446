#include "bvhtok/codec/codec_config.hpp"

#include <map>
#include <sstream>

#include "bvhtok/base/yaml_config.hpp"

namespace bvhtok::codec {

namespace {

constexpr int kUpperBodyJoints = 18;  // GENEA 2022's upper-body subset; more joints count as full body

const char* const kConfigName = "codec config";

Error config_error(const YAML::Mark& mark, const std::string& message) { return config::error_at(kConfigName, mark, message); }
Status check(bool ok, const std::string& what) { return config::check(kConfigName, ok, what); }
using config::FieldReader;
using config::into;
using config::number;

Status validate(const CodecConfig& c, int window_frames) {
  const NetworkConfig& n = c.network;
  const TrainingConfig& t = c.training;
  for (const Status& s :
       {check(c.quantizer == "vq" || c.quantizer == "fsq" || c.quantizer == "rvq", "quantizer must be vq, fsq or rvq"),
        check(n.width >= 1 && n.width <= 8192, "network.width must be in [1, 8192]"),
        check(n.code_dim >= 1 && n.code_dim <= 4096, "network.code_dim must be in [1, 4096]"),
        check(n.downsample_steps >= 0 && n.downsample_steps <= 6, "network.downsample_steps must be in [0, 6]"),
        // (every check is evaluated: the shift only once the range is known to be safe)
        check(n.downsample_steps >= 0 && n.downsample_steps <= 6 && window_frames % (1 << n.downsample_steps) == 0 &&
                  (window_frames >> n.downsample_steps) >= 1,
              "the window of " + std::to_string(window_frames) + " frames is not a multiple of 2^downsample_steps"),
        check(n.residual_depth >= 0 && n.residual_depth <= 16, "network.residual_depth must be in [0, 16]"),
        check(n.dilation_growth >= 1 && n.dilation_growth <= 16, "network.dilation_growth must be in [1, 16]"),
        check(c.vq.codebook_size >= 2 && c.vq.codebook_size <= 65536, "vq.codebook_size must be in [2, 65536]"),
        check(c.vq.ema_decay > 0 && c.vq.ema_decay < 1, "vq.ema_decay must be in (0, 1)"),
        check(c.vq.laplace_epsilon > 0, "vq.laplace_epsilon must be > 0"),
        check(c.vq.commitment >= 0, "vq.commitment must be >= 0"),
        check(c.vq.init == "data" || c.vq.init == "random", "vq.init must be data or random"),
        check(c.vq.dead_fraction >= 0 && c.vq.dead_fraction < 1, "vq.dead_fraction must be in [0, 1)"),
        check(!c.fsq.levels.empty() && c.fsq.levels.size() <= 8, "fsq.levels must hold 1 to 8 numbers"),
        check(c.codebook_size() >= 2 && c.codebook_size() <= 65536, "the codebook (product of fsq.levels) must be in [2, 65536]"),
        check(c.residual.layers >= 1 && c.residual.layers <= 64, "residual.layers must be in [1, 64]"),
        check(c.residual.dropout_probability >= 0 && c.residual.dropout_probability <= 1,
              "residual.dropout_probability must be in [0, 1]"),
        check(t.batch_size >= 1 && t.batch_size <= 65536, "training.batch_size must be in [1, 65536]"),
        check(t.learning_rate > 0, "training.learning_rate must be > 0"),
        check(t.beta1 >= 0 && t.beta1 < 1 && t.beta2 >= 0 && t.beta2 < 1, "training.beta1/beta2 must be in [0, 1)"),
        check(t.weight_decay >= 0, "training.weight_decay must be >= 0"),
        check(t.warmup_steps >= 0, "training.warmup_steps must be >= 0"),
        check(t.velocity_weight >= 0, "training.velocity_weight must be >= 0"),
        check(t.validate_every >= 1, "training.validate_every must be >= 1")})
    if (!s) return s;
  for (int level : c.fsq.levels)
    if (level < 2 || level > 256) return check(false, "fsq.levels must each be in [2, 256]");
  return {};
}

}  // namespace

int CodecConfig::codebook_size() const {
  if (quantizer == "vq" || quantizer == "rvq") return vq.codebook_size;
  long product = 1;
  for (int level : fsq.levels) product = level > 0 && product <= (1L << 30) ? product * level : 0;
  return product > (1L << 30) ? 0 : static_cast<int>(product);
}

Expected<CodecConfig> parse_codec_config(const std::string& yaml, const std::string& quantizer, int window_frames,
                                         int feature_size) {
  CodecConfig c;
  c.quantizer = quantizer;
  const bool upper_body = feature_size / 6 <= kUpperBodyJoints;
  c.vq.codebook_size = quantizer == "rvq" ? 512 : upper_body ? 128 : 1024;  // rvq: MoMask's 512 per layer
  c.fsq.levels = upper_body ? std::vector<int>{5, 5, 5} : std::vector<int>{8, 5, 5, 5};
  try {
    const YAML::Node root = YAML::Load(yaml);
    if (root && !root.IsNull()) {
      if (!root.IsMap()) return config_error(root.Mark(), "the codec config must be a YAML mapping");
      NetworkConfig& n = c.network;
      VectorQuantizerConfig& v = c.vq;
      TrainingConfig& t = c.training;
      std::string named_quantizer = quantizer;
      const std::map<std::string, std::map<std::string, FieldReader>> sections = {
          {"network", {{"width", into(n.width)}, {"code_dim", into(n.code_dim)}, {"downsample_steps", into(n.downsample_steps)},
                       {"residual_depth", into(n.residual_depth)}, {"dilation_growth", into(n.dilation_growth)}}},
          {"vq", {{"codebook_size", into(v.codebook_size)}, {"ema_decay", into(v.ema_decay)},
                  {"laplace_epsilon", into(v.laplace_epsilon)}, {"commitment", into(v.commitment)}, {"init", into(v.init)},
                  {"reset_dead_codes", into(v.reset_dead_codes)}, {"dead_fraction", into(v.dead_fraction)}}},
          {"fsq", {{"levels", into(c.fsq.levels)}}},
          {"residual", {{"layers", into(c.residual.layers)}, {"dropout_probability", into(c.residual.dropout_probability)}}},
          {"training", {{"batch_size", into(t.batch_size)}, {"learning_rate", into(t.learning_rate)}, {"beta1", into(t.beta1)},
                        {"beta2", into(t.beta2)}, {"weight_decay", into(t.weight_decay)}, {"warmup_steps", into(t.warmup_steps)},
                        {"velocity_weight", into(t.velocity_weight)}, {"validate_every", into(t.validate_every)},
                        {"stochastic_rounding", into(t.stochastic_rounding)}}}};
      for (const auto& item : root) {
        const std::string key = item.first.as<std::string>();
        if (key == "precision") {
          Expected<Precision> precision = parse_precision(item.second.as<std::string>());
          if (!precision) return config_error(item.second.Mark(), precision.error().message);
          c.precision = *precision;
          continue;
        }
        if (key == "quantizer") {
          named_quantizer = item.second.as<std::string>();
          if (named_quantizer != quantizer)
            return config_error(item.second.Mark(), "this config is for quantizer '" + named_quantizer + "', the codec uses '" +
                                                        quantizer + "'");
          continue;
        }
        const auto section = sections.find(key);
        if (section == sections.end())
          return config_error(item.first.Mark(), "unknown key '" + key + "' (known: quantizer, precision, network, vq, fsq, residual, training)");
        if (Status s = config::read_section(kConfigName, item.second, key, section->second); !s) return s.error();
      }
    }
  } catch (const YAML::Exception& e) {
    return config_error(e.mark, e.msg);
  }
  if (Status s = validate(c, window_frames); !s) return s.error();
  return c;
}

std::string codec_config_yaml(const CodecConfig& c) {
  std::ostringstream out;
  out << "quantizer: " << c.quantizer << "\n"
      << "precision: " << precision_name(c.precision) << "\n"
      << "network:\n  width: " << c.network.width << "\n  code_dim: " << c.network.code_dim
      << "\n  downsample_steps: " << c.network.downsample_steps << "\n  residual_depth: " << c.network.residual_depth
      << "\n  dilation_growth: " << c.network.dilation_growth << "\n";
  if (c.quantizer == "vq" || c.quantizer == "rvq")
    out << "vq:\n  codebook_size: " << c.vq.codebook_size << "\n  ema_decay: " << number(c.vq.ema_decay)
        << "\n  laplace_epsilon: " << number(c.vq.laplace_epsilon) << "\n  commitment: " << number(c.vq.commitment) << "\n  init: " << c.vq.init
        << "\n  reset_dead_codes: " << (c.vq.reset_dead_codes ? "true" : "false") << "\n  dead_fraction: " << number(c.vq.dead_fraction)
        << "\n";
  else {
    out << "fsq:\n  levels: [";
    for (std::size_t i = 0; i < c.fsq.levels.size(); ++i) out << (i ? ", " : "") << c.fsq.levels[i];
    out << "]\n";
  }
  if (c.quantizer == "rvq")
    out << "residual:\n  layers: " << c.residual.layers << "\n  dropout_probability: " << number(c.residual.dropout_probability) << "\n";
  const TrainingConfig& t = c.training;
  out << "training:\n  batch_size: " << t.batch_size << "\n  learning_rate: " << number(t.learning_rate) << "\n  beta1: " << number(t.beta1)
      << "\n  beta2: " << number(t.beta2) << "\n  weight_decay: " << number(t.weight_decay) << "\n  warmup_steps: " << t.warmup_steps
      << "\n  velocity_weight: " << number(t.velocity_weight) << "\n  validate_every: " << t.validate_every
      << "\n  stochastic_rounding: " << (t.stochastic_rounding ? "true" : "false") << "\n";
  return out.str();
}

}  // namespace bvhtok::codec
