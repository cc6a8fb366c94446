#include "bvhtok/plugins/codec_model.hpp"

#include <sstream>

#include "bvhtok/motion/dataset_reader.hpp"
#include "bvhtok/plugins/registry.hpp"

namespace bvhtok {

namespace {
TensorView float_view(const std::vector<float>& data, std::size_t count, int frames, int features) {
  TensorView v;
  v.dtype = DType::Float32;
  v.shape = {static_cast<std::int64_t>(count), frames, features};
  v.data = data.data();
  return v;
}

Error unknown_codec(const std::string& name, const std::string& file) {
  std::string known;
  for (const CodecEntry& c : Registry::instance().codecs()) known += (known.empty() ? "" : ", ") + c.name;
  return Error{file, 0, 0, "no codec named '" + name + "' is registered (known: " + (known.empty() ? "none" : known) +
                               "); load its plugin with --plugin or BVHTOK_PLUGIN_PATH"};
}
}  // namespace

Expected<ModelFile> train_codec_model(const CodecTrainRequest& request,
                                      const std::function<void(const CodecTrainProgress&)>& progress) {
  const CodecEntry* entry = Registry::instance().find_codec(request.codec);
  if (!entry) return unknown_codec(request.codec, "");
  Expected<DatasetWindows> data = load_dataset_windows(request.dataset);
  if (!data) return data.error();
  if (data->train_count == 0) return Error{request.dataset, 0, 0, "the dataset has no training windows"};
  Expected<std::unique_ptr<Codec>> codec = entry->create(request.config_yaml, data->frames, data->features);
  if (!codec) return codec.error();
  const CodecTrainingData training{float_view(data->train, data->train_count, data->frames, data->features),
                                   float_view(data->validation, data->validation_count, data->frames, data->features)};
  if (Status s = (*codec)->train(training, request.options, progress); !s) return s.error();
  ModelFile model;
  model.codec = request.codec;
  model.codec_config = (*codec)->config_yaml();
  model.window_frames = data->frames;
  model.feature_size = data->features;
  model.tokens_per_window = (*codec)->tokens_per_window();
  model.codebook_size = (*codec)->codebook_size();
  model.dataset_options = data->options;
  model.joints = data->joints;
  model.skeleton_bvh = data->skeleton_bvh;
  model.mean = data->mean;
  model.std = data->std;
  std::ostringstream state;
  if (Status s = (*codec)->save(state); !s) return s.error();
  model.state = state.str();
  return model;
}

Expected<std::unique_ptr<Codec>> codec_from_model(const ModelFile& model, const std::string& model_path) {
  const CodecEntry* entry = Registry::instance().find_codec(model.codec);
  if (!entry) return unknown_codec(model.codec, model_path);
  Expected<std::unique_ptr<Codec>> codec = entry->create(model.codec_config, model.window_frames, model.feature_size);
  if (!codec) return Error{model_path, 0, 0, codec.error().message};
  std::istringstream state(model.state);
  if (Status s = (*codec)->load(state); !s) return Error{model_path, 0, 0, "cannot load the codec state: " + s.error().message};
  if ((*codec)->tokens_per_window() != model.tokens_per_window || (*codec)->codebook_size() != model.codebook_size)
    return Error{model_path, 0, 0, "the codec's shape does not match the model file's header"};
  return codec;
}

}  // namespace bvhtok
