#include "bvhtok/base/files.hpp"
#include "bvhtok/base/json_text.hpp"
#include "bvhtok/pipeline/prior_file.hpp"

#include <nlohmann/json.hpp>

#include <cstdio>

#include "bvhtok/skeleton/bvh_reader.hpp"
#include "section_file.hpp"
#include "stream_json.hpp"

namespace bvhtok {
inline namespace pipeline {

namespace {
constexpr char kMagic[8] = {'B', 'V', 'H', 'T', 'O', 'K', 'P', 'R'};
}  // namespace

std::string FileFingerprint::describe() const {
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(hash));
  return std::string("fnv1a64 ") + hex + ", " + std::to_string(bytes) + " bytes";
}

Expected<FileFingerprint> fingerprint_file(const std::string& path) {
  std::string bytes;
  if (Status s = read_file(path, bytes); !s) return s.error();
  FileFingerprint f;
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : bytes) h = (h ^ c) * 0x100000001b3ULL;
  f.hash = h;
  f.bytes = bytes.size();
  return f;
}

Status write_prior_file(const std::string& path, const PriorFile& prior) {
  const PriorShape& s = prior.shape;
  nlohmann::json header = {
      {"prior", prior.prior},
      {"prior_config", prior.prior_config},
      {"window_frames", s.window_frames},
      {"tokens_per_window", s.tokens_per_window},
      {"codebook_size", s.codebook_size},
      {"audio_samples_per_window", s.audio_samples_per_window},
      {"vocabulary_size", s.vocabulary_size},
      {"word_vector_size", s.word_vector_size},
      {"fps", prior.fps},
      {"audio_rate", prior.audio_rate},
      {"codec", prior.codec},
      {"codec_path", prior.codec_path},
      {"codec_fnv1a64", prior.codec_file.hash},
      {"codec_bytes", prior.codec_file.bytes},
      {"trained_steps", prior.trained_steps}};
  header["streams"] = detail::streams_json(s.streams.empty() ? single_stream(s.codebook_size, s.tokens_per_window) : s.streams);
  detail::SectionWriter out(kMagic, kPriorFileVersion);
  out.section(json_text(header));
  out.section(json_text(nlohmann::json(prior.vocabulary)));
  out.section(prior.state);
  out.section(prior.training_state);
  return out.write(path);
}

Expected<PriorFile> read_prior_file(const std::string& path) {
  Expected<detail::SectionReader> fields = detail::SectionReader::open(path, kMagic, kPriorFileVersion, "prior file");
  if (!fields) return fields.error();
  std::string header_text, vocabulary_text;
  PriorFile prior;
  for (auto [out, what] : {std::pair<std::string*, const char*>{&header_text, "header"}, {&vocabulary_text, "vocabulary"},
                           {&prior.state, "prior state"}, {&prior.training_state, "training state"}})
    if (Status s = fields->section(*out, what); !s) return s.error();
  if (Status s = fields->finish(); !s) return s.error();
  try {
    const nlohmann::json h = nlohmann::json::parse(header_text);
    prior.prior = h.at("prior").get<std::string>();
    prior.prior_config = h.at("prior_config").get<std::string>();
    PriorShape& s = prior.shape;
    s.window_frames = whole_number<int>(h.at("window_frames"));
    s.tokens_per_window = whole_number<int>(h.at("tokens_per_window"));
    s.codebook_size = whole_number<int>(h.at("codebook_size"));
    s.audio_samples_per_window = whole_number<int>(h.at("audio_samples_per_window"));
    s.vocabulary_size = whole_number<int>(h.at("vocabulary_size"));
    s.word_vector_size = whole_number<int>(h.at("word_vector_size"));
    Expected<TokenStreams> streams = detail::streams_from_header(h, s.codebook_size, s.tokens_per_window);
    if (!streams) return file_error(path, "inconsistent: " + streams.error().message);
    s.streams = std::move(*streams);
    prior.fps = h.at("fps").get<double>();
    prior.audio_rate = whole_number<int>(h.at("audio_rate"));
    prior.codec = h.at("codec").get<std::string>();
    prior.codec_path = h.at("codec_path").get<std::string>();
    prior.codec_file.hash = unsigned_number(h.at("codec_fnv1a64"));
    prior.codec_file.bytes = unsigned_number(h.at("codec_bytes"));
    prior.trained_steps = whole_number<long>(h.at("trained_steps"));
    prior.vocabulary = nlohmann::json::parse(vocabulary_text).get<std::vector<std::string>>();
  } catch (const nlohmann::json::exception& e) {
    return file_error(path, std::string("malformed header: ") + e.what());
  }
  const PriorShape& s = prior.shape;
  if (s.window_frames <= 0 || s.tokens_per_window <= 0 || s.codebook_size <= 0 || s.audio_samples_per_window <= 0 ||
      s.vocabulary_size < 0 || s.word_vector_size < 0 || !(prior.fps > 0) || prior.audio_rate <= 0)
    return file_error(path, "malformed header: a size or rate is not positive");
  if (prior.vocabulary.size() != static_cast<std::size_t>(s.vocabulary_size))
    return file_error(path, "inconsistent: vocabulary_size " + std::to_string(s.vocabulary_size) + " but " +
                                 std::to_string(prior.vocabulary.size()) + " words");
  return prior;
}

Status check_prior_codec(const PriorFile& prior, const std::string& prior_path, const std::string& codec_path) {
  Expected<FileFingerprint> codec = fingerprint_file(codec_path);
  if (!codec) return codec.error();
  if (*codec == prior.codec_file) return {};
  return file_error(prior_path, "this prior was trained with the codec model '" + prior.codec_path + "' (" +
                                     prior.codec_file.describe() + "), not with '" + codec_path + "' (" +
                                     codec->describe() + "): its tokens would mean something else. Use the codec it "
                                     "was trained with, or train a prior for this codec (bvhtok prior train)");
}

}  // namespace pipeline
}  // namespace bvhtok
