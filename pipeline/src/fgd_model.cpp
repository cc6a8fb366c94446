#include "bvhtok/pipeline/fgd_model.hpp"
#include "bvhtok/base/json_text.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "bvhtok/metrics/frechet.hpp"
#include "bvhtok/metrics/metrics.hpp"
#include "bvhtok/motion/resample.hpp"
#include "bvhtok/plugins/registry.hpp"
#include "bvhtok/base/yaml_config.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "section_file.hpp"

namespace bvhtok {
inline namespace pipeline {

namespace {
constexpr char kMagic[8] = {'B', 'V', 'H', 'T', 'O', 'K', 'F', 'G'};

// The joint positions of a clip at `fps` (file name for messages).
Expected<metrics::JointPositions> positions_at(const Bvh& bvh, double fps, const std::string& file_name) {
  if (same_rate(bvh, fps)) return metrics::joint_positions(bvh);
  Expected<Bvh> resampled = resample_to_fps(bvh, fps);
  if (!resampled) {
    Error e = resampled.error();
    if (e.file.empty()) e.file = file_name;
    return e;
  }
  return metrics::joint_positions(*resampled);
}

// The indices of `names` in `clip`; an error listing every name it lacks.
Expected<std::vector<int>> joint_indices(const metrics::JointPositions& clip, const std::vector<std::string>& names,
                                         const std::string& file_name) {
  std::vector<int> indices;
  std::string missing;
  for (const std::string& name : names) {
    const auto it = std::find(clip.names.begin(), clip.names.end(), name);
    if (it == clip.names.end())
      missing += (missing.empty() ? "" : ", ") + name;
    else
      indices.push_back(static_cast<int>(it - clip.names.begin()));
  }
  if (!missing.empty())
    return file_error(file_name, "lacks the joint(s) the FGD model reads: " + missing);
  return indices;
}

std::string rounded(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", value);
  return text;
}

TensorView view_of(const metrics::PositionChunks& c) {
  return TensorView{DType::Float32, {c.count, c.frames, c.channels}, c.values.data()};
}

Expected<std::unique_ptr<Embedder>> create_embedder(const std::string& name, const std::string& config, int channels) {
  const EmbedderEntry* entry = Registry::instance().find_embedder(name);
  if (!entry) {
    std::string known;
    for (const EmbedderEntry& e : Registry::instance().embedders()) known += (known.empty() ? "" : ", ") + e.name;
    return general_error("no motion embedder named '" + name + "' is registered (known: " +
                               (known.empty() ? "none; the built-in plugins did not load" : known) + ")");
  }
  return entry->create(config, channels);
}
}  // namespace

int chunk_stride(int frames) { return std::max(1, frames / 2); }

Status write_fgd_model_file(const std::string& path, const FgdModelFile& model) {
  const nlohmann::json header = {{"embedder", model.embedder},         {"embedder_config", model.embedder_config},
                                 {"joints", model.joints},             {"fps", model.fps},
                                 {"chunk_frames", model.chunk_frames}, {"scale", model.scale},
                                 {"feature_size", model.feature_size}, {"trained_steps", model.trained_steps},
                                 {"training_clips", model.training_clips}};
  detail::SectionWriter out(kMagic, kFgdModelFileVersion);
  out.section(json_text(header));
  out.section(model.state);
  return out.write(path);
}

Expected<FgdModelFile> read_fgd_model_file(const std::string& path) {
  Expected<detail::SectionReader> fields = detail::SectionReader::open(path, kMagic, kFgdModelFileVersion, "FGD model file");
  if (!fields) return fields.error();
  std::string header_text;
  FgdModelFile model;
  if (Status s = fields->section(header_text, "header"); !s) return s.error();
  if (Status s = fields->section(model.state, "embedder state"); !s) return s.error();
  if (Status s = fields->finish(); !s) return s.error();
  try {
    const nlohmann::json h = nlohmann::json::parse(header_text);
    model.embedder = h.at("embedder").get<std::string>();
    model.embedder_config = h.at("embedder_config").get<std::string>();
    model.joints = h.at("joints").get<std::vector<std::string>>();
    model.fps = h.at("fps").get<double>();
    model.chunk_frames = whole_numbers<int>(h.at("chunk_frames"));
    model.scale = h.at("scale").get<double>();
    model.feature_size = whole_number<int>(h.at("feature_size"));
    model.trained_steps = whole_number<long>(h.at("trained_steps"));
    model.training_clips = whole_number<int>(h.at("training_clips"));
  } catch (const nlohmann::json::exception& e) {
    return file_error(path, std::string("malformed header: ") + e.what());
  }
  const bool chunks_ok = !model.chunk_frames.empty() &&
                         std::all_of(model.chunk_frames.begin(), model.chunk_frames.end(), [](int f) { return f >= 1; });
  if (model.joints.empty() || !(model.fps > 0) || !(model.scale > 0) || model.feature_size <= 0 || !chunks_ok)
    return file_error(path, "malformed header: no joints, no chunk lengths, or a rate, scale or size that is not positive");
  return model;
}

Expected<std::vector<std::string>> bvh_files_in(const std::vector<std::string>& inputs) {
  namespace fs = std::filesystem;
  std::vector<std::string> files;
  for (const std::string& input : inputs) {
    std::error_code ec;
    if (fs::is_directory(input, ec)) {
      std::vector<std::string> found;
      for (auto it = fs::recursive_directory_iterator(input, ec); !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
        std::string extension = it->path().extension().string();
        std::transform(extension.begin(), extension.end(), extension.begin(), [](unsigned char c) { return std::tolower(c); });
        if (it->is_regular_file(ec) && extension == ".bvh") found.push_back(it->path().string());
      }
      if (ec) return file_error(input, "cannot list the directory: " + ec.message());
      std::sort(found.begin(), found.end());
      files.insert(files.end(), found.begin(), found.end());
    } else if (fs::exists(input, ec)) {
      files.push_back(input);
    } else {
      return file_error(input, "cannot open: No such file or directory");
    }
  }
  return files;
}

Expected<FgdModelFile> train_fgd_model(const FgdTrainRequest& request,
                                       const std::function<void(const EmbedderTrainProgress&)>& progress,
                                       const std::function<void(const std::string&)>& note) {
  auto tell = [&](const std::string& message) {
    if (note) note(message);
  };
  if (request.chunk_frames.empty() || !(request.fps > 0))
    return general_error("train_fgd_model: needs at least one chunk length and a positive frame rate");
  for (int frames : request.chunk_frames)
    if (frames < 4) return general_error("a chunk of " + std::to_string(frames) + " frames is too short (at least 4)");
  Expected<std::vector<std::string>> files = bvh_files_in(request.inputs);
  if (!files) return files.error();
  if (files->empty()) return general_error("no BVH files among the inputs");

  std::vector<metrics::JointPositions> clips;
  std::vector<std::string> joints = request.joints;
  BvhReadOptions read;
  read.on_warning = [&](const Error& e) { tell(e.to_string("warning")); };
  long frames = 0;
  std::vector<metrics::PositionChunks> sets(request.chunk_frames.size());
  for (const std::string& file : *files) {
    Expected<Bvh> bvh = read_bvh(file, read);
    if (!bvh) return bvh.error();
    Expected<metrics::JointPositions> clip = positions_at(*bvh, request.fps, file);
    if (!clip) return clip.error();
    if (joints.empty()) joints = clip->names;
    Expected<std::vector<int>> indices = joint_indices(*clip, joints, file);
    if (!indices) return indices.error();
    for (std::size_t i = 0; i < sets.size(); ++i)
      metrics::append_position_chunks(sets[i], *clip, *indices, request.chunk_frames[i], chunk_stride(request.chunk_frames[i]));
    frames += clip->frames;
  }
  for (std::size_t i = 0; i < sets.size(); ++i)
    if (sets[i].count == 0)
      return general_error("no clip has " + std::to_string(request.chunk_frames[i]) + " frames at " +
                                 config::number(request.fps) + " fps, the chunk length asked for");
  const double scale = metrics::root_mean_square(sets[0]);
  if (!(scale > 0)) return general_error("the clips do not move and all joints sit at one point: nothing to learn");

  // Scale, then split: every k-th chunk of each length is held out.
  const int every = request.validation_fraction > 0 ? std::max(2, static_cast<int>(std::lround(1.0 / request.validation_fraction))) : 0;
  std::vector<metrics::PositionChunks> train(sets.size()), validation(sets.size());
  for (std::size_t i = 0; i < sets.size(); ++i) {
    const metrics::PositionChunks& all = sets[i];
    const std::size_t chunk_values = static_cast<std::size_t>(all.frames) * all.channels;
    for (auto* part : {&train[i], &validation[i]}) {
      part->frames = all.frames;
      part->channels = all.channels;
    }
    for (int c = 0; c < all.count; ++c) {
      metrics::PositionChunks& part = every > 0 && c % every == every - 1 && all.count >= every ? validation[i] : train[i];
      const float* begin = all.values.data() + c * chunk_values;
      for (std::size_t v = 0; v < chunk_values; ++v) part.values.push_back(static_cast<float>(begin[v] / scale));
      ++part.count;
    }
    sets[i] = {};  // free the unsplit copy
  }
  EmbedderTrainingData data;
  for (std::size_t i = 0; i < train.size(); ++i) {
    data.train.push_back(view_of(train[i]));
    data.validation.push_back(view_of(validation[i]));
  }
  std::string counts;
  for (std::size_t i = 0; i < train.size(); ++i)
    counts += (i ? ", " : "") + std::to_string(train[i].count) + "+" + std::to_string(validation[i].count) + " of " +
              std::to_string(train[i].frames) + " frames";
  tell("read " + std::to_string(files->size()) + " clip(s), " + std::to_string(frames) + " frames at " +
       config::number(request.fps) + " fps, " + std::to_string(joints.size()) + " joints; chunks (train+validation): " +
       counts + "; scale " + rounded(scale) + " units");

  const int channels = 3 * static_cast<int>(joints.size());
  Expected<std::unique_ptr<Embedder>> embedder = create_embedder(request.embedder, request.config_yaml, channels);
  if (!embedder) return embedder.error();
  if (Status s = (*embedder)->train(data, request.options, progress); !s) return s.error();
  FgdModelFile model;
  model.embedder = request.embedder;
  model.embedder_config = (*embedder)->config_yaml();
  model.joints = joints;
  model.fps = request.fps;
  model.chunk_frames = request.chunk_frames;
  model.scale = scale;
  model.feature_size = (*embedder)->feature_size();
  model.trained_steps = request.options.steps;
  model.training_clips = static_cast<int>(files->size());
  std::ostringstream state;
  if (Status s = (*embedder)->save(state); !s) return s.error();
  model.state = state.str();
  return model;
}

Expected<FgdExtractor> FgdExtractor::load(const std::string& path) {
  Expected<FgdModelFile> model = read_fgd_model_file(path);
  if (!model) return model.error();
  Expected<std::unique_ptr<Embedder>> embedder =
      create_embedder(model->embedder, model->embedder_config, 3 * static_cast<int>(model->joints.size()));
  auto named = [&](Error e) {
    if (e.file.empty()) e.file = path;
    return e;
  };
  if (!embedder) return named(embedder.error());
  std::istringstream state(model->state);
  if (Status s = (*embedder)->load(state); !s) return named(s.error());
  if ((*embedder)->feature_size() != model->feature_size)
    return file_error(path, "inconsistent: feature_size " + std::to_string(model->feature_size) + " but the embedder gives " +
                                 std::to_string((*embedder)->feature_size()));
  FgdExtractor out;
  out.model_ = std::move(*model);
  out.embedder_ = std::move(*embedder);
  return out;
}

Expected<std::vector<Eigen::MatrixXd>> FgdExtractor::features(const Bvh& bvh, const std::string& file_name) const {
  Expected<metrics::JointPositions> clip = positions_at(bvh, model_.fps, file_name);
  if (!clip) return clip.error();
  Expected<std::vector<int>> indices = joint_indices(*clip, model_.joints, file_name);
  if (!indices) return indices.error();
  std::vector<Eigen::MatrixXd> out;
  for (int frames : model_.chunk_frames) {
    metrics::PositionChunks chunks;
    metrics::append_position_chunks(chunks, *clip, *indices, frames, chunk_stride(frames), model_.scale);
    if (chunks.count == 0) {
      out.emplace_back(0, model_.feature_size);
      continue;
    }
    Expected<Tensor> features = embedder_->embed(view_of(chunks));
    if (!features) {
      Error e = features.error();
      if (e.file.empty()) e.file = file_name;
      return e;
    }
    const Tensor& f = *features;
    if (f.shape != std::vector<std::int64_t>{chunks.count, model_.feature_size})
      return file_error(file_name, "the embedder returned features of another shape than (chunks, " +
                                        std::to_string(model_.feature_size) + ")");
    Eigen::MatrixXd m(chunks.count, model_.feature_size);
    for (int r = 0; r < chunks.count; ++r)
      for (int c = 0; c < model_.feature_size; ++c) m(r, c) = f.f32[static_cast<std::size_t>(r) * model_.feature_size + c];
    out.push_back(std::move(m));
  }
  return out;
}

void FgdFeatureSet::append(const std::vector<Eigen::MatrixXd>& features) {
  if (by_length.empty()) {
    by_length = features;
    return;
  }
  for (std::size_t i = 0; i < features.size(); ++i) {
    Eigen::MatrixXd& all = by_length[i];
    all.conservativeResize(all.rows() + features[i].rows(), Eigen::NoChange);
    all.bottomRows(features[i].rows()) = features[i];
  }
}

std::vector<double> fgd_per_chunk_length(const FgdFeatureSet& features, const FgdFeatureSet& reference) {
  std::vector<double> out;
  for (std::size_t i = 0; i < features.by_length.size(); ++i) {
    const Eigen::MatrixXd &a = features.by_length[i], &b = reference.by_length[i];
    out.push_back(a.rows() < 2 || b.rows() < 2 ? std::nan("")
                                               : metrics::frechet_distance(metrics::gaussian_stats(a), metrics::gaussian_stats(b)));
  }
  return out;
}

}  // namespace pipeline
}  // namespace bvhtok
