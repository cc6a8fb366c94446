#include "bvhtok/pipeline/model_file.hpp"
#include "bvhtok/base/json_text.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstring>

#include "section_file.hpp"
#include "stream_json.hpp"

namespace bvhtok {
inline namespace pipeline {

namespace {

constexpr char kMagic[8] = {'B', 'V', 'H', 'T', 'O', 'K', 'M', 'D'};

std::string floats_to_bytes(const std::vector<float>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float));
}

}  // namespace

Status write_model_file(const std::string& path, const ModelFile& model) {
  nlohmann::json header = {
      {"codec", model.codec},           {"codec_config", model.codec_config},
      {"window_frames", model.window_frames}, {"feature_size", model.feature_size},
      {"tokens_per_window", model.tokens_per_window}, {"codebook_size", model.codebook_size},
      {"dataset_options", model.dataset_options}, {"joints", model.joints},
      {"trained_steps", model.trained_steps}};
  header["streams"] = detail::streams_json(model.streams.empty() ? single_stream(model.codebook_size, model.tokens_per_window)
                                                                 : model.streams);
  detail::SectionWriter out(kMagic, kModelFileVersion);
  out.section(json_text(header));
  out.section(model.skeleton_bvh);
  out.section(floats_to_bytes(model.mean));
  out.section(floats_to_bytes(model.std));
  out.section(model.state);
  out.section(model.training_state);
  return out.write(path);
}

Expected<ModelFile> read_model_file(const std::string& path) {
  Expected<detail::SectionReader> fields = detail::SectionReader::open(path, kMagic, kModelFileVersion, "model file");
  if (!fields) return fields.error();
  auto fail = [&](std::string why) { return file_error(path, std::move(why)); };
  std::string header_text, mean, std;
  ModelFile model;
  for (auto [out, what] : {std::pair<std::string*, const char*>{&header_text, "header"}, {&model.skeleton_bvh, "skeleton"},
                           {&mean, "mean"}, {&std, "std"}, {&model.state, "codec state"}})
    if (Status s = fields->section(*out, what); !s) return s.error();
  if (fields->version() >= 2)
    if (Status s = fields->section(model.training_state, "training state"); !s) return s.error();
  if (Status s = fields->finish(); !s) return s.error();
  try {
    const nlohmann::json header = nlohmann::json::parse(header_text);
    model.codec = header.at("codec").get<std::string>();
    model.codec_config = header.at("codec_config").get<std::string>();
    model.window_frames = whole_number<int>(header.at("window_frames"));
    model.feature_size = whole_number<int>(header.at("feature_size"));
    model.tokens_per_window = whole_number<int>(header.at("tokens_per_window"));
    model.codebook_size = whole_number<int>(header.at("codebook_size"));
    model.dataset_options = header.at("dataset_options").get<std::string>();
    model.joints = header.at("joints").get<std::vector<std::string>>();
    model.trained_steps = header.contains("trained_steps") ? whole_number<long>(header.at("trained_steps"), 0) : 0L;
    Expected<TokenStreams> streams = detail::streams_from_header(header, model.codebook_size, model.tokens_per_window);
    if (!streams) return fail("inconsistent: " + streams.error().message);
    model.streams = std::move(*streams);
  } catch (const nlohmann::json::exception& e) {
    return fail(std::string("malformed header: ") + e.what());
  }
  if (model.feature_size < 1 || model.window_frames < 1 || model.tokens_per_window < 1 || model.codebook_size < 1)
    return fail("inconsistent: features, window frames, tokens per window and codebook size must each be at least 1");
  const std::size_t p = static_cast<std::size_t>(model.feature_size);
  if (mean.size() != p * sizeof(float) || std.size() != p * sizeof(float))
    return fail("inconsistent: " + std::to_string(model.feature_size) + " features but statistics of " +
                std::to_string(mean.size() / sizeof(float)) + " and " + std::to_string(std.size() / sizeof(float)));
  model.mean.resize(p);
  model.std.resize(p);
  std::memcpy(model.mean.data(), mean.data(), mean.size());
  std::memcpy(model.std.data(), std.data(), std.size());
  return model;
}

}  // namespace pipeline
}  // namespace bvhtok
