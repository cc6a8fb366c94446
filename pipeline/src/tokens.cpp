#include "bvhtok/pipeline/tokens.hpp"
#include "bvhtok/base/json_text.hpp"
#include "bvhtok/base/limits.hpp"

#include <nlohmann/json.hpp>
#include <zlib.h>

#include <algorithm>

#include "bvhtok/motion/dataset.hpp"
#include "bvhtok/motion/dataset_reader.hpp"
#include "bvhtok/base/files.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "stream_json.hpp"

namespace bvhtok {
inline namespace pipeline {

using nlohmann::json;

std::uint32_t model_identity(const ModelFile& model) {
  json identity = {model.codec, model.codec_config, model.window_frames, model.feature_size,
                   model.tokens_per_window, model.codebook_size, model.dataset_options, model.joints};
  if (model.streams.size() > 1) identity.push_back(detail::streams_json(model.streams));  // single-stream identities are unchanged
  const std::string text = json_text(identity);
  return static_cast<std::uint32_t>(crc32(0L, reinterpret_cast<const Bytef*>(text.data()), static_cast<uInt>(text.size())));
}

Status write_token_file(const std::string& path, const TokenFile& t) {
  json windows = json::array();
  for (std::size_t w = 0; w < t.start_frames.size(); ++w)
    windows.push_back(std::vector<std::int32_t>(t.tokens.begin() + static_cast<std::ptrdiff_t>(w * static_cast<std::size_t>(t.tokens_per_window)),
                                                t.tokens.begin() + static_cast<std::ptrdiff_t>((w + 1) * static_cast<std::size_t>(t.tokens_per_window))));
  json doc = {{"format", "bvhtok-tokens"}, {"version", kTokenFileVersion}, {"source", t.source}, {"codec", t.codec},
                    {"model_id", t.model_crc}, {"fps", t.fps}, {"window", t.window}, {"step", t.step},
                    {"frames", t.frames}, {"tokens_per_window", t.tokens_per_window},
                    {"start_frames", t.start_frames}, {"tokens", windows}};
  if (!t.streams.empty()) doc["streams"] = detail::streams_json(t.streams);
  return write_file_atomically(path, json_text(doc) + "\n");
}

Expected<TokenFile> read_token_file(const std::string& path) {
  std::string text;
  if (Status s = read_file(path, text); !s) return s.error();
  try {
    const json doc = json::parse(text);
    if (doc.value("format", "") != "bvhtok-tokens") return file_error(path, "not a bvhtok token file");
    const json& version = doc.at("version");
    if (!is_whole_number(version, 1, kTokenFileVersion))
      return file_error(path, "token file version " + json_text(version) + " is not one this bvhtok reads (1 to " +
                                  std::to_string(kTokenFileVersion) + ")");
    TokenFile t;
    t.path = path;
    t.source = doc.at("source").get<std::string>();
    t.codec = doc.at("codec").get<std::string>();
    t.model_crc = whole_number<std::uint32_t>(doc.at("model_id"));
    t.fps = doc.at("fps").get<double>();
    for (const char* key : {"window", "step", "frames", "tokens_per_window"})
      if (!is_whole_number(doc.at(key), 0, 2147483647))
        return file_error(path, std::string("'") + key + "' is " + json_text(doc.at(key)) + ", not a whole number from 0 to 2147483647");
    t.window = whole_number<int>(doc.at("window"));
    t.step = whole_number<int>(doc.at("step"));
    t.frames = whole_number<int>(doc.at("frames"));
    t.tokens_per_window = whole_number<int>(doc.at("tokens_per_window"));
    if (doc.contains("streams")) {  // without: the model's one stream (every version 1 file)
      Expected<TokenStreams> streams = detail::streams_from_header(doc, -1, t.tokens_per_window);
      if (!streams) return file_error(path, streams.error().message);
      t.streams = std::move(*streams);
    }
    for (const json& start : doc.at("start_frames")) {
      if (!is_whole_number(start, 0, 2147483647))
        return file_error(path, "a start frame is " + json_text(start) + ", not a whole number from 0 to 2147483647");
      t.start_frames.push_back(whole_number<int>(start));
    }
    const auto& windows = doc.at("tokens");
    if (windows.size() != t.start_frames.size()) return file_error(path, "token rows and start frames differ in number");
    if (t.start_frames.empty() || t.window <= 0 || t.tokens_per_window <= 0 || !(t.fps > 0))
      return file_error(path, "no windows, or a window, token count or frame rate that is not positive");
    if (Status s = check_frame_rate(t.fps, "'fps'", path); !s) return s.error();
    if (Status s = check_count(t.frames, kMaxClipFrames, "frames", path); !s) return s.error();
    if (t.window > t.frames) return file_error(path, "'window' (" + std::to_string(t.window) + ") is longer than the clip");
    // The windows cover the clip up to its last frame: a frame count beyond that is corrupt (and would
    // make decode allocate for frames nobody encoded).
    if (t.frames != static_cast<long long>(*std::max_element(t.start_frames.begin(), t.start_frames.end())) + t.window)
      return file_error(path, "'frames' (" + std::to_string(t.frames) + ") does not end where the last window ends");
    for (std::size_t w = 0; w < windows.size(); ++w) {
      const json& row = windows.at(w);
      if (!row.is_array() || row.size() != static_cast<std::size_t>(t.tokens_per_window))
        return file_error(path, "window " + std::to_string(w) + " holds " + std::to_string(row.is_array() ? row.size() : 0) +
                                     " tokens, expected " + std::to_string(t.tokens_per_window));
      if (t.start_frames[w] < 0 || static_cast<long long>(t.start_frames[w]) + t.window > t.frames)
        return file_error(path, "window " + std::to_string(w) + " lies outside the clip's " + std::to_string(t.frames) + " frames");
      for (const json& token : row) {
        // Only whole numbers in range: 1.5, -1, 2^31 or 1e30 are not token indices (no rounding, no wrapping).
        if (!is_whole_number(token, 0, 2147483647))
          return file_error(path, "window " + std::to_string(w) + " holds " + json_text(token) +
                                       ", which is not a token index (a whole number from 0 to 2147483647)");
        t.tokens.push_back(static_cast<std::int32_t>(token.get<std::int64_t>()));
      }
    }
    return t;
  } catch (const json::exception& e) {
    return file_error(path, std::string("malformed token file: ") + e.what());
  }
}

Expected<int> parse_stream_range(const std::string& text, const TokenStreams& streams) {
  const int count = static_cast<int>(streams.size());
  if (text == "all") return count;
  int last = -1;
  std::size_t used = 0;
  if (text.rfind("0..", 0) == 0 && text.size() > 3 && text.size() < 9 &&
      text.find_first_not_of("0123456789", 3) == std::string::npos)
    last = std::stoi(text.substr(3), &used);
  if (last < 0 || last >= count)
    return general_error("--streams '" + text + "' is not 0..K with K from 0 to " + std::to_string(count - 1) + ", or all (the model has " +
                         describe_streams(streams) + ")");
  return last + 1;
}

Expected<TokenFile> tokenize_bvh(const std::string& bvh_path, const ModelFile& model, const Codec& codec, int streams) {
  const int stream_count = static_cast<int>(model.streams.size());
  const int kept = streams < 0 ? stream_count : streams;
  if (kept < 1 || kept > stream_count)
    return general_error("cannot keep " + std::to_string(kept) + " of the model's " + describe_streams(model.streams));
  if (kept < stream_count && !codec.decodes_stream_prefixes())
    return general_error("codec '" + model.codec + "' decodes only all of its " + describe_streams(model.streams) +
                         ": tokenizing fewer would give tokens nothing can decode");
  Expected<DatasetOptions> options = dataset_options_from_json(model.dataset_options);
  if (!options) return file_error(bvh_path, options.error().message);
  Expected<CleanedFeatures> clean = clean_features(bvh_path, *options);
  if (!clean) return clean.error();
  if (clean->feature_size != model.feature_size)
    return file_error(bvh_path, "cleaned to " + std::to_string(clean->feature_size) + " features, but the model takes " +
                                     std::to_string(model.feature_size) + " (another skeleton?)");
  if (clean->joints != model.joints) {
    std::size_t j = 0;
    while (j < clean->joints.size() && j < model.joints.size() && clean->joints[j] == model.joints[j]) ++j;
    const auto name = [&](const std::vector<std::string>& joints) { return j < joints.size() ? "'" + joints[j] + "'" : "none"; };
    return file_error(bvh_path, "its joints differ from the model's: joint " + std::to_string(j + 1) + " is " + name(clean->joints) +
                                     " here but " + name(model.joints) + " in the model (another skeleton?)");
  }
  const int window = model.window_frames, step = options->windows.step;
  if (clean->frames < window)
    return file_error(bvh_path, "the clip has " + std::to_string(clean->frames) + " frames after cleaning, fewer than one window of " +
                                     std::to_string(window));
  TokenFile out;
  out.source = bvh_path;
  out.codec = model.codec;
  out.model_crc = model_identity(model);
  out.fps = options->windows.fps;
  out.window = window;
  out.step = step;
  out.frames = clean->frames;
  out.streams.assign(model.streams.begin(), model.streams.begin() + kept);
  out.tokens_per_window = stream_tokens(out.streams);
  for (long long s = 0; s + window <= clean->frames; s += step) out.start_frames.push_back(static_cast<int>(s));
  if (out.start_frames.back() + window < clean->frames) out.start_frames.push_back(clean->frames - window);
  const std::size_t size = static_cast<std::size_t>(window) * static_cast<std::size_t>(model.feature_size);
  std::vector<float> windows(out.start_frames.size() * size);
  for (std::size_t w = 0; w < out.start_frames.size(); ++w)
    std::copy_n(clean->features.data() + static_cast<std::size_t>(out.start_frames[w]) * static_cast<std::size_t>(model.feature_size), size,
                windows.data() + w * size);
  normalise_features(windows, model.mean, model.std);
  TensorView view;
  view.shape = {static_cast<std::int64_t>(out.start_frames.size()), window, model.feature_size};
  view.data = windows.data();
  Expected<Tensor> tokens = codec.encode(view);
  if (!tokens) return file_error(bvh_path, tokens.error().message);
  const std::size_t all = static_cast<std::size_t>(model.tokens_per_window), keep = static_cast<std::size_t>(out.tokens_per_window);
  out.tokens.reserve(out.start_frames.size() * keep);
  for (std::size_t w = 0; w < out.start_frames.size(); ++w)  // the first streams are each row's first columns
    out.tokens.insert(out.tokens.end(), tokens->i32.begin() + static_cast<std::ptrdiff_t>(w * all),
                      tokens->i32.begin() + static_cast<std::ptrdiff_t>(w * all + keep));
  return out;
}

Expected<Bvh> decode_tokens(const TokenFile& tokens, const ModelFile& model, const Codec& codec) {
  const std::string& token_file = tokens.path.empty() ? tokens.source : tokens.path;
  if (tokens.model_crc != model_identity(model))
    return file_error(token_file, "these tokens were made by another model (codec '" + tokens.codec + "', from " + tokens.source + ")");
  const TokenStreams& streams = tokens.streams.empty() ? model.streams : tokens.streams;
  if (streams.size() > model.streams.size() || !std::equal(streams.begin(), streams.end(), model.streams.begin()) ||
      stream_tokens(streams) != tokens.tokens_per_window)
    return file_error(token_file, "its " + describe_streams(streams) + " are not the first streams of the model's " +
                                      describe_streams(model.streams));
  if (streams.size() < model.streams.size() && !codec.decodes_stream_prefixes())
    return file_error(token_file, "holds " + std::to_string(streams.size()) + " of the " + std::to_string(model.streams.size()) +
                                      " streams, and codec '" + model.codec + "' decodes only all of them");
  Expected<DatasetOptions> options = dataset_options_from_json(model.dataset_options);
  if (!options) return options.error();
  if (tokens.window != model.window_frames || std::abs(tokens.fps - options->windows.fps) > 1e-9 * options->windows.fps)
    return file_error(token_file, "the tokens are windows of " + std::to_string(tokens.window) + " frames at " + json_text(tokens.fps) +
                                      " fps, but the model's are " + std::to_string(model.window_frames) + " frames at " +
                                      json_text(options->windows.fps) + " fps");
  if (Status s = check_stream_tokens(streams, tokens.tokens.data(), static_cast<std::int64_t>(tokens.start_frames.size()),
                                     tokens.tokens_per_window);
      !s)
    return file_error(token_file, s.error().message);
  Tensor indices = Tensor::ints({static_cast<std::int64_t>(tokens.start_frames.size()), tokens.tokens_per_window});
  indices.i32 = tokens.tokens;
  Expected<Tensor> windows = codec.decode(indices.view());
  if (!windows) return windows.error();
  denormalise_features(windows->f32, model.mean, model.std);
  const std::size_t p = static_cast<std::size_t>(model.feature_size);
  std::vector<double> sum(static_cast<std::size_t>(tokens.frames) * p, 0.0), weight(static_cast<std::size_t>(tokens.frames), 0.0);
  for (std::size_t w = 0; w < tokens.start_frames.size(); ++w)
    for (int f = 0; f < tokens.window; ++f) {
      const double edge = std::min(f + 1, tokens.window - f);  // 1 at the edges, largest in the middle
      const std::size_t frame = static_cast<std::size_t>(tokens.start_frames[w] + f);
      const float* row = &windows->f32[(w * static_cast<std::size_t>(tokens.window) + static_cast<std::size_t>(f)) * p];
      for (std::size_t k = 0; k < p; ++k) sum[frame * p + k] += edge * row[k];
      weight[frame] += edge;
    }
  std::vector<float> blended(sum.size());
  for (std::size_t i = 0; i < sum.size(); ++i) blended[i] = static_cast<float>(weight[i / p] > 0 ? sum[i] / weight[i / p] : 0.0);
  Expected<Bvh> skeleton = parse_bvh(model.skeleton_bvh, "model skeleton");
  if (!skeleton) return skeleton.error();
  return bvh_from_feature_matrix(skeleton->skeleton, blended.data(), tokens.frames, model.feature_size, options->root, tokens.fps);
}

Expected<Bvh> decode_tokens_onto_template(const TokenFile& tokens, const ModelFile& model, const Codec& codec,
                                          const std::string& template_path) {
  Expected<Bvh> template_bvh = read_bvh(template_path);
  if (!template_bvh) return template_bvh.error();
  Expected<DatasetOptions> options = dataset_options_from_json(model.dataset_options);
  if (!options) return options.error();
  Expected<Bvh> decoded = decode_tokens(tokens, model, codec);
  if (!decoded) return decoded.error();
  return unfold_onto_template(*decoded, *template_bvh, options->root, template_path);
}

}  // namespace pipeline
}  // namespace bvhtok
