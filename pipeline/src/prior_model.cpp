#include "bvhtok/base/files.hpp"
#include "bvhtok/pipeline/prior_model.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "bvhtok/motion/dataset_index.hpp"
#include "bvhtok/motion/dataset_reader.hpp"
#include "bvhtok/motion/npy.hpp"
#include "bvhtok/motion/word_vectors.hpp"
#include "bvhtok/pipeline/codec_model.hpp"
#include "bvhtok/plugins/registry.hpp"
#include "training_driver.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "section_file.hpp"

namespace bvhtok {
inline namespace pipeline {

namespace {

// A prior learns gestures from speech: a motion-only dataset (data-spec/dataset.md) has none.
Status check_has_speech(const DatasetIndex& index) {
  if (index.has_speech) return {};
  return file_error(index.path, "the dataset holds motion only (no audio.npy, word_ids.npy or vocab.json), and a prior "
                                "learns gestures from speech: build the dataset again from takes with audio");
}

// A dataset's windows as the prior sees them: tokens, audio and word ids, split.
struct PriorDataset {
  std::vector<std::string> vocabulary;
  double fps = 20;
  int frames = 0, tokens = 0, samples = 0, audio_rate = 16000;
  std::size_t train_total = 0, validation_total = 0;  // windows of the whole dataset (all shards)
  struct Split {
    std::size_t count = 0;
    std::vector<std::int32_t> tokens, word_ids;
    std::vector<std::int16_t> audio;
  } train, validation;
};

Error unknown_prior(const std::string& name, const std::string& file) {
  std::string known;
  for (const PriorEntry& p : Registry::instance().priors()) known += (known.empty() ? "" : ", ") + p.name;
  return file_error(file, "no prior named '" + name + "' is registered (known: " + (known.empty() ? "none" : known) +
                               "); load the plugin library that provides it (by path, or from a folder on BVHTOK_PLUGIN_PATH)");
}

template <class T>
void append_rows(std::vector<T>& out, const std::vector<T>& all, std::size_t row, std::size_t row_size) {
  out.insert(out.end(), all.begin() + static_cast<std::ptrdiff_t>(row * row_size),
             all.begin() + static_cast<std::ptrdiff_t>((row + 1) * row_size));
}

// The codec's tokens for the windows `keep` marks (all, or a rank's shard), from the cache when it
// has them. The cache holds every window's tokens; a shard tokenized by itself is cached on its own.
Expected<std::vector<std::int32_t>> dataset_tokens(const std::string& dataset, const ModelFile& model, const Codec& codec,
                                                   const FileFingerprint& codec_file, const std::string& cache_dir,
                                                   const std::vector<bool>& keep, DatasetShard shard,
                                                   const std::function<void(const std::string&)>& note) {
  const std::string windows_path = dataset + "/windows.npy";
  Expected<FileFingerprint> windows_file = fingerprint_file(windows_path);
  if (!windows_file) return windows_file.error();
  const std::size_t k = static_cast<std::size_t>(codec.tokens_per_window());
  auto cache_path = [&](bool of_shard) {
    char name[96];
    std::snprintf(name, sizeof name, "tokens-%016llx-%016llx", static_cast<unsigned long long>(codec_file.hash),
                  static_cast<unsigned long long>(windows_file->hash));
    std::string file = name;
    if (of_shard) file += "-shard-" + std::to_string(shard.index) + "-of-" + std::to_string(shard.count);
    return (cache_dir.empty() ? dataset + "/cache" : cache_dir) + "/" + file + ".npy";
  };
  std::error_code ec;
  for (bool of_shard : {false, true}) {
    if (of_shard && shard.count == 1) break;
    const std::string cache = cache_path(of_shard);
    if (!std::filesystem::exists(cache, ec)) continue;
    // A shard's own cache is read whole; the cache of every window only for this shard's rows.
    std::size_t rows = 0, expected_rows = 0;
    for (bool kept : keep) expected_rows += of_shard ? kept : 1;
    Expected<NpyIntArray<std::int32_t>> cached =
        of_shard || shard.count == 1 ? read_npy_int32(cache)
                 : read_npy_int32_rows(cache, [&](std::size_t row) { return row < keep.size() && keep[row]; }, &rows);
    if (cached && (of_shard || shard.count == 1)) rows = cached->shape.empty() ? 0 : cached->shape[0];
    if (cached && cached->shape.size() == 2 && cached->shape[1] == k && rows == expected_rows) {
      note("tokens from the cache " + cache);
      return cached->data;
    }
    note("ignoring the unreadable token cache " + cache);
  }
  std::size_t rows = 0;
  Expected<NpyArray> windows =
      read_npy_rows(windows_path, [&](std::size_t row) { return row < keep.size() && keep[row]; }, &rows);
  if (!windows) return windows.error();
  if (windows->shape.size() != 3 || rows != keep.size() || windows->shape[1] != static_cast<std::size_t>(model.window_frames) ||
      windows->shape[2] != static_cast<std::size_t>(model.feature_size))
    return file_error(windows_path, "windows of " + std::to_string(windows->shape.size() == 3 ? windows->shape[1] : 0) +
                                         " frames x " + std::to_string(windows->shape.size() == 3 ? windows->shape[2] : 0) +
                                         " features (" + std::to_string(rows) + " rows), but the codec takes " +
                                         std::to_string(model.window_frames) + " x " + std::to_string(model.feature_size) +
                                         " and index.json lists " + std::to_string(keep.size()) + " windows");
  normalise_features(windows->data, model.mean, model.std);
  TensorView view;
  view.shape = {static_cast<std::int64_t>(windows->shape[0]), model.window_frames, model.feature_size};
  view.data = windows->data.data();
  note("tokenizing " + std::to_string(windows->shape[0]) + " windows with the codec");
  Expected<Tensor> tokens = codec.encode(view);
  if (!tokens) return tokens.error();
  const std::string cache = cache_path(shard.count > 1);
  std::filesystem::create_directories(std::filesystem::path(cache).parent_path(), ec);
  NpyStreamWriter writer(cache, "<i4", {k});
  Status written = writer.append(tokens->i32.data(), windows->shape[0]);
  if (written) written = writer.finish();
  note(written ? "cached the tokens in " + cache : "could not cache the tokens: " + written.error().to_string());
  return tokens->i32;
}

Expected<PriorDataset> load_prior_dataset(const std::string& dir, const ModelFile& model, const Codec& codec,
                                          const FileFingerprint& codec_file, const std::string& cache_dir, DatasetShard shard,
                                          const std::function<void(const std::string&)>& note) {
  Expected<DatasetIndex> index = read_dataset_index(dir);
  if (!index) return index.error();
  if (Status s = check_has_speech(*index); !s) return s.error();
  PriorDataset out;
  std::vector<bool> is_validation = index->validation_windows();
  out.fps = index->fps;
  out.audio_rate = index->audio_rate;
  if (index->joints != model.joints) return file_error(index->path, "the dataset's joints differ from those of the codec model");
  std::string vocab_text;
  if (Status s = read_file(dir + "/vocab.json", vocab_text); !s) return s.error();
  try {
    out.vocabulary = nlohmann::json::parse(vocab_text).at("words").get<std::vector<std::string>>();
  } catch (const nlohmann::json::exception& e) {
    return file_error(dir + "/vocab.json", std::string("malformed vocabulary: ") + e.what());
  }
  hold_out_when_no_validation(is_validation, 10);
  const std::vector<bool> keep = shard_rows(is_validation, shard, out.train_total, out.validation_total);
  auto kept = [&](std::size_t row) { return row < keep.size() && keep[row]; };
  std::size_t audio_rows = 0, word_rows = 0;
  Expected<NpyIntArray<std::int16_t>> audio = read_npy_int16_rows(dir + "/audio.npy", kept, &audio_rows);
  if (!audio) return audio.error();
  Expected<NpyIntArray<std::int32_t>> words = read_npy_int32_rows(dir + "/word_ids.npy", kept, &word_rows);
  if (!words) return words.error();
  const std::size_t n = is_validation.size(), held = static_cast<std::size_t>(std::count(keep.begin(), keep.end(), true));
  if (audio->shape.size() != 2 || audio_rows != n || words->shape.size() != 2 || word_rows != n ||
      words->shape[1] != static_cast<std::size_t>(model.window_frames))
    return file_error(dir, "audio.npy, word_ids.npy and index.json disagree on the number of windows or frames");
  for (std::int32_t id : words->data)
    if (id < 0 || id > static_cast<std::int32_t>(out.vocabulary.size()))
      return file_error(dir + "/word_ids.npy", "a word id outside the vocabulary of vocab.json");
  Expected<std::vector<std::int32_t>> tokens = dataset_tokens(dir, model, codec, codec_file, cache_dir, keep, shard, note);
  if (!tokens) return tokens.error();
  if (tokens->size() != held * static_cast<std::size_t>(codec.tokens_per_window()))
    return file_error(dir, "the tokenized windows do not match index.json");
  out.frames = model.window_frames;
  out.tokens = codec.tokens_per_window();
  out.samples = static_cast<int>(audio->shape[1]);
  std::size_t row = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!keep[i]) continue;
    PriorDataset::Split& split = is_validation[i] ? out.validation : out.train;
    append_rows(split.tokens, *tokens, row, static_cast<std::size_t>(out.tokens));
    append_rows(split.word_ids, words->data, row, static_cast<std::size_t>(out.frames));
    append_rows(split.audio, audio->data, row, static_cast<std::size_t>(out.samples));
    ++split.count;
    ++row;
  }
  return out;
}

PriorWindows windows_of(const PriorDataset::Split& split, const PriorDataset& d) {
  const auto n = static_cast<std::int64_t>(split.count);
  PriorWindows w;
  w.audio.dtype = DType::Int16;
  w.audio.shape = {n, d.samples};
  w.audio.data = split.audio.data();
  w.word_ids.dtype = DType::Int32;
  w.word_ids.shape = {n, d.frames};
  w.word_ids.data = split.word_ids.data();
  w.tokens.dtype = DType::Int32;
  w.tokens.shape = {n, d.tokens};
  w.tokens.data = split.tokens.data();
  return w;
}

// The rows of the embedding table a .vec file gives: (V + 2) x dim, found flags per row.
struct InitialEmbeddings {
  std::vector<float> values;
  std::vector<std::int32_t> found;
  int dimension = 0;
};

Expected<InitialEmbeddings> initial_embeddings(const std::string& path, const std::vector<std::string>& vocabulary,
                                               const std::function<void(const std::string&)>& note) {
  Expected<WordVectors> vectors = read_word_vectors(path, vocabulary);
  if (!vectors) return vectors.error();
  InitialEmbeddings e;
  e.dimension = vectors->dimension;
  const std::size_t rows = vocabulary.size() + 2, dim = static_cast<std::size_t>(e.dimension);
  e.values.assign(rows * dim, 0.0f);
  e.found.assign(rows, 0);
  for (std::size_t k = 0; k < vocabulary.size(); ++k) {
    e.found[k + 1] = vectors->found[k];
    std::copy_n(vectors->values.begin() + static_cast<std::ptrdiff_t>(k * dim), dim,
                e.values.begin() + static_cast<std::ptrdiff_t>((k + 1) * dim));
  }
  note("word vectors: " + std::to_string(vectors->found_count) + " of the " + std::to_string(vocabulary.size()) +
       " dataset words found in " + path + " (" + std::to_string(e.dimension) + "-d); the others are learned");
  return e;
}

// Creates the requested prior for the shape the dataset's index.json promises (its vocabulary size
// aside), to refuse a bad config early; the errors are the prior's.
Status check_prior_config(const PriorTrainRequest& request, const ModelFile& model, const Codec& codec) {
  const PriorEntry* entry = Registry::instance().find_prior(request.prior);
  if (!entry) return unknown_prior(request.prior, "");
  Expected<DatasetIndex> index = read_dataset_index(request.dataset);
  if (!index) return index.error();
  if (Status s = check_has_speech(*index); !s) return s;
  if (index->audio_rate <= 0) return file_error(index->path, "malformed index: audio_rate must be positive");
  PriorShape shape;
  shape.audio_samples_per_window = static_cast<int>(std::lround(index->audio_rate / index->fps * model.window_frames));
  shape.window_frames = model.window_frames;
  shape.tokens_per_window = codec.tokens_per_window();
  shape.codebook_size = codec.codebook_size();
  shape.streams = codec.streams();
  shape.vocabulary_size = 1;
  Expected<std::unique_ptr<Prior>> prior = entry->create(request.config_yaml, shape);
  return prior ? Status{} : Status{prior.error()};
}

Expected<std::unique_ptr<Prior>> resume_prior(const PriorTrainRequest& request, const PriorFile& expected) {
  Expected<PriorFile> checkpoint = read_prior_file(request.resume);
  if (!checkpoint) return checkpoint.error();
  auto refuse = [&](const std::string& why) { return cannot_resume(request.resume, why); };
  if (checkpoint->prior != request.prior) return refuse("it is a checkpoint of prior '" + checkpoint->prior + "'");
  const PriorEntry* entry = Registry::instance().find_prior(checkpoint->prior);
  if (!entry) return unknown_prior(checkpoint->prior, request.resume);
  const auto resolve = [&](const std::string& yaml) {
    return resolved_config(entry->create(yaml, checkpoint->shape), request.precision, request);
  };
  if (Status s = check_resumable(*checkpoint, checkpoint->prior_config, request, "a finished prior", resolve); !s) return s.error();
  if (!(checkpoint->codec_file == expected.codec_file)) return refuse("it was trained with another codec model");
  if (checkpoint->vocabulary != expected.vocabulary || checkpoint->shape.audio_samples_per_window != expected.shape.audio_samples_per_window)
    return refuse("the dataset's vocabulary or audio differ from those it was trained on");
  Expected<std::unique_ptr<Prior>> prior = prior_from_file(*checkpoint, request.resume);
  if (!prior) return prior;
  if (Status s = restore_training_state(**prior, *checkpoint, request); !s) return s.error();
  return prior;
}

}  // namespace

Expected<PriorFile> train_prior_model(const PriorTrainRequest& request,
                                      const std::function<void(const PriorTrainProgress&)>& progress,
                                      const std::function<void(const std::string&)>& note_callback) {
  auto note = [&](const std::string& line) {
    if (note_callback) note_callback(line);
  };
  Expected<ModelFile> model = read_model_file(request.codec_model);
  if (!model) return model.error();
  Expected<FileFingerprint> codec_file = fingerprint_file(request.codec_model);
  if (!codec_file) return codec_file.error();
  Expected<std::unique_ptr<Codec>> codec = codec_from_model(*model, request.codec_model);
  if (!codec) return codec.error();
  // A config the prior refuses is reported before the dataset is read and tokenized (minutes on a
  // large one): the prior is created once for the shape the dataset's index promises.
  if (request.resume.empty())
    if (Status s = check_prior_config(request, *model, **codec); !s) return s.error();
  const DistributedOptions& ranks = request.options.distributed;
  Expected<PriorDataset> data = load_prior_dataset(request.dataset, *model, **codec, *codec_file, request.cache_dir,
                                                   {ranks.rank, ranks.world_size}, note);
  if (!data) return data.error();
  if (data->train_total == 0) return file_error(request.dataset, "the dataset has no training windows");

  PriorFile file;
  file.prior = request.prior;
  file.fps = data->fps;
  file.audio_rate = data->audio_rate;
  file.vocabulary = data->vocabulary;
  file.codec = model->codec;
  file.codec_path = request.codec_model;
  file.codec_file = *codec_file;
  PriorShape& shape = file.shape;
  shape.window_frames = data->frames;
  shape.tokens_per_window = data->tokens;
  shape.codebook_size = (*codec)->codebook_size();
  shape.streams = (*codec)->streams();
  shape.audio_samples_per_window = data->samples;
  shape.vocabulary_size = static_cast<int>(data->vocabulary.size());

  PriorTrainingData training{windows_of(data->train, *data), windows_of(data->validation, *data), {}, {},
                             static_cast<std::int64_t>(data->train_total), static_cast<std::int64_t>(data->validation_total)};
  InitialEmbeddings embeddings;
  if (!request.word_vectors.empty()) {
    Expected<InitialEmbeddings> e = initial_embeddings(request.word_vectors, data->vocabulary, note);
    if (!e) return e.error();
    embeddings = std::move(*e);
    shape.word_vector_size = embeddings.dimension;
    const auto rows = static_cast<std::int64_t>(embeddings.found.size());
    training.word_vectors = {DType::Float32, {rows, embeddings.dimension}, embeddings.values.data()};
    training.word_vector_found = {DType::Int32, {rows}, embeddings.found.data()};
  }

  Expected<std::unique_ptr<Prior>> prior = Error{};
  if (!request.resume.empty()) {
    if (!request.word_vectors.empty()) note("the word vectors are ignored when resuming: the checkpoint has the embeddings");
    prior = resume_prior(request, file);
  } else {
    const PriorEntry* entry = Registry::instance().find_prior(request.prior);
    if (!entry) return unknown_prior(request.prior, "");
    prior = entry->create(request.config_yaml, shape);
  }
  if (!prior) return prior.error();
  if (request.precision)
    if (Status s = (*prior)->set_precision(*request.precision); !s) return s.error();
  file.prior_config = (*prior)->config_yaml();
  file.shape = (*prior)->shape();

  return train_into_file(request, **prior, std::move(file), training, progress, &write_prior_file);
}

Expected<std::unique_ptr<Prior>> prior_from_file(const PriorFile& file, const std::string& path) {
  const PriorEntry* entry = Registry::instance().find_prior(file.prior);
  if (!entry) return unknown_prior(file.prior, path);
  Expected<std::unique_ptr<Prior>> prior = entry->create(file.prior_config, file.shape);
  if (!prior) return file_error(path, prior.error().message);
  std::istringstream state(file.state);
  if (Status s = (*prior)->load(state); !s) return file_error(path, "cannot load the prior state: " + s.error().message);
  return prior;
}

}  // namespace pipeline
}  // namespace bvhtok
