#include "bvhtok/pipeline/codec_model.hpp"

#include <sstream>

#include "bvhtok/motion/dataset_reader.hpp"
#include "bvhtok/plugins/registry.hpp"
#include "training_driver.hpp"

namespace bvhtok {
inline namespace pipeline {

namespace {
TensorView float_view(const std::vector<float>& data, std::size_t count, int frames, int features) {
  TensorView v;
  v.dtype = DType::Float32;
  v.shape = {static_cast<std::int64_t>(count), frames, features};
  v.data = data.data();
  return v;
}

}  // namespace

ModelFile describe_model(const std::string& codec_name, const Codec& codec, const DatasetWindows& data) {
  ModelFile model;
  model.codec = codec_name;
  model.codec_config = codec.config_yaml();
  model.window_frames = data.frames;
  model.feature_size = data.features;
  model.tokens_per_window = codec.tokens_per_window();
  model.codebook_size = codec.codebook_size();
  model.streams = codec.streams();
  model.dataset_options = data.options;
  model.joints = data.joints;
  model.skeleton_bvh = data.skeleton_bvh;
  model.mean = data.mean;
  model.std = data.std;
  return model;
}

namespace {

// The codec of checkpoint `path`, ready to continue on `data`, or why it cannot.
Expected<std::unique_ptr<Codec>> resume_codec(const std::string& path, const CodecTrainRequest& request,
                                              const DatasetWindows& data) {
  Expected<ModelFile> checkpoint = read_model_file(path);
  if (!checkpoint) return checkpoint.error();
  if (!request.codec.empty() && checkpoint->codec != request.codec)
    return cannot_resume(path, "it is a checkpoint of codec '" + checkpoint->codec + "', not '" + request.codec + "'");
  const auto resolve = [&](const std::string& yaml) {
    return resolved_config(Registry::instance().create_codec(checkpoint->codec, yaml,
                                                             {checkpoint->window_frames, checkpoint->feature_size, checkpoint->joints, {}}),
                           request.precision, request);
  };
  if (Status s = check_resumable(*checkpoint, checkpoint->codec_config, request, "a finished model", resolve); !s) return s.error();
  if (checkpoint->feature_size != data.features || checkpoint->window_frames != data.frames ||
      checkpoint->joints != data.joints || checkpoint->dataset_options != data.options)
    return cannot_resume(path, "the dataset's windows, joints or cleaning options differ from those it was trained on");
  Expected<std::unique_ptr<Codec>> codec = codec_from_model(*checkpoint, path);
  if (!codec) return codec;
  if (Status s = restore_training_state(**codec, *checkpoint, request); !s) return s.error();
  return codec;
}
}  // namespace

Expected<ModelFile> train_codec_model(const CodecTrainRequest& request,
                                      const std::function<void(const CodecTrainProgress&)>& progress) {
  const DistributedOptions& ranks = request.options.distributed;
  Expected<DatasetWindows> data = load_dataset_windows(request.dataset, 10, {ranks.rank, ranks.world_size});
  if (!data) return data.error();
  if (data->train_total == 0) return file_error(request.dataset, "the dataset has no training windows");
  Expected<std::unique_ptr<Codec>> codec = Error{};
  std::string codec_name = request.codec;
  if (!request.resume.empty()) {
    codec = resume_codec(request.resume, request, *data);
    if (codec) codec_name = (*codec)->name();
  } else {
    codec = Registry::instance().create_codec(request.codec, request.config_yaml, {data->frames, data->features, data->joints, {}});
  }
  if (!codec) return codec.error();
  if (request.precision)
    if (Status s = (*codec)->set_precision(*request.precision); !s) return s.error();
  const CodecTrainingData training{float_view(data->train, data->train_count, data->frames, data->features),
                                   float_view(data->validation, data->validation_count, data->frames, data->features),
                                   static_cast<std::int64_t>(data->train_total),
                                   static_cast<std::int64_t>(data->validation_total)};
  return train_into_file(request, **codec, describe_model(codec_name, **codec, *data), training, progress, &write_model_file);
}

Expected<std::unique_ptr<Codec>> codec_from_model(const ModelFile& model, const std::string& model_path,
                                                  std::optional<Precision> precision) {
  Expected<std::unique_ptr<Codec>> codec =
      Registry::instance().create_codec(model.codec, model.codec_config, {model.window_frames, model.feature_size, model.joints, {}});
  if (!codec) return file_error(model_path, codec.error().message);
  std::istringstream state(model.state);
  if (Status s = (*codec)->load(state); !s) return file_error(model_path, "cannot load the codec state: " + s.error().message);
  if ((*codec)->tokens_per_window() != model.tokens_per_window || (*codec)->codebook_size() != model.codebook_size ||
      (*codec)->streams() != model.streams)
    return file_error(model_path, "the codec's shape does not match the model file's header");
  if (precision)
    if (Status s = (*codec)->set_precision(*precision); !s) return file_error(model_path, s.error().message);
  return codec;
}

}  // namespace pipeline
}  // namespace bvhtok
