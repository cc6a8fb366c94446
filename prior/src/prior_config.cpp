#include "bvhtok/prior/prior_config.hpp"

#include <algorithm>
#include <sstream>

#include "bvhtok/base/yaml_config.hpp"

namespace bvhtok::prior {

namespace {

const char* const kConfigName = "prior config";

Status check(bool ok, const std::string& what) { return config::check(kConfigName, ok, what); }

std::string list(const std::vector<int>& values) {
  std::string out = "[";
  for (std::size_t i = 0; i < values.size(); ++i) out += (i ? ", " : "") + std::to_string(values[i]);
  return out + "]";
}

Status validate(const PriorConfig& c, const PriorShape& shape) {
  const AudioEncoderConfig& a = c.audio;
  const TextEncoderConfig& x = c.text;
  const TransformerConfig& g = c.transformer;
  const PriorTrainingConfig& t = c.training;
  long stride_product = 1;
  bool strides_positive = !a.strides.empty();
  for (int s : a.strides) {
    strides_positive &= s >= 1 && s <= 64;
    // Out-of-range strides are refused below; meanwhile the product stays bounded (no overflow).
    stride_product = std::min(stride_product * std::clamp(s, 1, 64), 1L << 40);
  }
  bool channels_positive = !a.channels.empty();
  for (int ch : a.channels) channels_positive &= ch >= 1 && ch <= 4096;
  bool dilations_positive = !x.dilations.empty();
  for (int d : x.dilations) dilations_positive &= d >= 1 && d <= 1024;
  const bool whole_frames = shape.window_frames > 0 && shape.audio_samples_per_window % shape.window_frames == 0;
  const long samples_per_frame = whole_frames ? shape.audio_samples_per_window / shape.window_frames : 0;
  for (const Status& s :
       {check(channels_positive && a.channels.size() <= 8, "audio.channels must hold 1 to 8 numbers in [1, 4096]"),
        check(strides_positive && a.strides.size() == a.channels.size(), "audio.strides must hold one number in [1, 64] per audio.channels entry"),
        check(whole_frames, "the audio of a window (" + std::to_string(shape.audio_samples_per_window) +
                                " samples) is not a whole number of samples per frame"),
        check(!whole_frames || stride_product == samples_per_frame,
              "the product of audio.strides " + list(a.strides) + " is " + std::to_string(stride_product) + ", but a frame has " +
                  std::to_string(samples_per_frame) + " audio samples: choose strides whose product is " +
                  std::to_string(samples_per_frame)),
        check(a.kernel >= 1 && a.kernel <= 255 && a.kernel % 2 == 1, "audio.kernel must be odd, in [1, 255]"),
        check(a.leaky_slope >= 0 && a.leaky_slope < 1, "audio.leaky_slope must be in [0, 1)"),
        check(x.embedding_dim >= 1 && x.embedding_dim <= 4096, "text.embedding_dim must be in [1, 4096]"),
        check(x.channels >= 1 && x.channels <= 4096, "text.channels must be in [1, 4096]"),
        check(x.kernel >= 1 && x.kernel <= 16, "text.kernel must be in [1, 16]"),
        check(dilations_positive && x.dilations.size() <= 16, "text.dilations must hold 1 to 16 numbers in [1, 1024]"),
        check(x.output_dim >= 1 && x.output_dim <= 4096, "text.output_dim must be in [1, 4096]"),
        check(g.layers >= 1 && g.layers <= 64, "transformer.layers must be in [1, 64]"),
        check(g.heads >= 1 && g.heads <= 64, "transformer.heads must be in [1, 64]"),
        check(g.width >= 1 && g.width <= 8192 && g.width % std::max(1, g.heads) == 0,
              "transformer.width must be in [1, 8192] and a multiple of transformer.heads"),
        check(g.mlp_ratio >= 1 && g.mlp_ratio <= 16, "transformer.mlp_ratio must be in [1, 16]"),
        check(g.dropout >= 0 && g.dropout < 1, "transformer.dropout must be in [0, 1)"),
        check(g.streams == "depth" || g.streams == "parallel" || g.streams == "interleaved",
              "transformer.streams must be depth, parallel or interleaved"),
        check(g.frames_per_condition >= 1 && shape.window_frames % std::max(1, g.frames_per_condition) == 0,
              "transformer.frames_per_condition must divide the window of " + std::to_string(shape.window_frames) + " frames"),
        check(t.batch_size >= 1 && t.batch_size <= 65536, "training.batch_size must be in [1, 65536]"),
        check(t.learning_rate > 0, "training.learning_rate must be > 0"),
        check(t.beta1 >= 0 && t.beta1 < 1 && t.beta2 >= 0 && t.beta2 < 1, "training.beta1/beta2 must be in [0, 1)"),
        check(t.weight_decay >= 0, "training.weight_decay must be >= 0"),
        check(t.warmup_steps >= 0, "training.warmup_steps must be >= 0"),
        check(t.gradient_clip >= 0, "training.gradient_clip must be >= 0"),
        check(t.token_corruption >= 0 && t.token_corruption < 1, "training.token_corruption must be in [0, 1)"),
        check(t.validate_every >= 1, "training.validate_every must be >= 1"),
        check(t.precision == "fp32" || t.precision == "bf16", "training.precision must be fp32 or bf16")})
    if (!s) return s;
  return {};
}

}  // namespace

Expected<PriorConfig> parse_prior_config(const std::string& yaml, const PriorShape& shape) {
  using config::into;
  PriorConfig c;
  AudioEncoderConfig& a = c.audio;
  TextEncoderConfig& x = c.text;
  TransformerConfig& g = c.transformer;
  PriorTrainingConfig& t = c.training;
  if (Status s = config::read_sections(
          kConfigName, yaml,
          {{"audio", {{"channels", into(a.channels)}, {"strides", into(a.strides)}, {"kernel", into(a.kernel)},
                      {"leaky_slope", into(a.leaky_slope)}}},
           {"text", {{"embedding_dim", into(x.embedding_dim)}, {"channels", into(x.channels)}, {"kernel", into(x.kernel)},
                     {"dilations", into(x.dilations)}, {"output_dim", into(x.output_dim)}}},
           {"transformer", {{"layers", into(g.layers)}, {"heads", into(g.heads)}, {"width", into(g.width)},
                            {"mlp_ratio", into(g.mlp_ratio)}, {"dropout", into(g.dropout)},
                            {"frames_per_condition", into(g.frames_per_condition)}, {"streams", into(g.streams)}}},
           {"training", {{"batch_size", into(t.batch_size)}, {"learning_rate", into(t.learning_rate)}, {"beta1", into(t.beta1)},
                         {"beta2", into(t.beta2)}, {"weight_decay", into(t.weight_decay)}, {"warmup_steps", into(t.warmup_steps)},
                         {"gradient_clip", into(t.gradient_clip)}, {"token_corruption", into(t.token_corruption)},
                         {"validate_every", into(t.validate_every)}, {"precision", into(t.precision)}}}});
      !s)
    return s.error();
  if (shape.word_vector_size > 4096)  // the word vectors' size, not the config's: say so
    return general_error("the word vectors have " + std::to_string(shape.word_vector_size) +
                         " values per word; the prior's text encoder takes at most 4096 (data-spec/word-vectors.md)");
  if (shape.word_vector_size > 0) x.embedding_dim = shape.word_vector_size;
  if (Status s = validate(c, shape); !s) return s.error();
  return c;
}

std::string prior_config_yaml(const PriorConfig& c) {
  using config::number;
  std::ostringstream out;
  const AudioEncoderConfig& a = c.audio;
  const TextEncoderConfig& x = c.text;
  const TransformerConfig& g = c.transformer;
  const PriorTrainingConfig& t = c.training;
  out << "audio:\n  channels: " << list(a.channels) << "\n  strides: " << list(a.strides) << "\n  kernel: " << a.kernel
      << "\n  leaky_slope: " << number(a.leaky_slope) << "\n"
      << "text:\n  embedding_dim: " << x.embedding_dim << "\n  channels: " << x.channels << "\n  kernel: " << x.kernel
      << "\n  dilations: " << list(x.dilations) << "\n  output_dim: " << x.output_dim << "\n"
      << "transformer:\n  layers: " << g.layers << "\n  heads: " << g.heads << "\n  width: " << g.width
      << "\n  mlp_ratio: " << g.mlp_ratio << "\n  dropout: " << number(g.dropout)
      << "\n  frames_per_condition: " << g.frames_per_condition << "\n  streams: " << g.streams << "\n"
      << "training:\n  batch_size: " << t.batch_size << "\n  learning_rate: " << number(t.learning_rate)
      << "\n  beta1: " << number(t.beta1) << "\n  beta2: " << number(t.beta2) << "\n  weight_decay: " << number(t.weight_decay)
      << "\n  warmup_steps: " << t.warmup_steps << "\n  gradient_clip: " << number(t.gradient_clip)
      << "\n  token_corruption: " << number(t.token_corruption) << "\n  validate_every: " << t.validate_every
      << "\n  precision: " << t.precision << "\n";
  return out.str();
}

}  // namespace bvhtok::prior
