// Training a registered codec on a dataset into a model file, and getting the codec back from one.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "bvhtok/plugins/codec.hpp"
#include "bvhtok/motion/dataset_reader.hpp"
#include "bvhtok/pipeline/model_file.hpp"
#include "bvhtok/pipeline/train_request.hpp"

namespace bvhtok {
inline namespace pipeline {

/// A codec training run: the shared request (the dataset, the codec's config, ...) and which codec.
struct CodecTrainRequest : TrainRequest {
  std::string codec;  ///< registered codec name
  /// --precision: the codec computes in this (Codec::set_precision) instead of its config's; the
  /// model records it. A resumed run may change it (the weights are float32 either way).
  std::optional<Precision> precision;
};

/// Loads the dataset (normalised; validation = split `val`, or every 10th window), creates the codec
/// through the registry (or restores it from `request.resume`, which must come from the same codec,
/// config and dataset layout), trains it up to options.steps, writing `request.checkpoint`
/// atomically every options.checkpoint_every steps and at the end (so a finished run can be
/// extended with more steps; codecs that cannot save a training state get none), and returns the complete model file (not yet
/// written). With options.distributed each rank reads only its shard of the windows and only rank 0
/// writes checkpoints; every rank returns the same model.
Expected<ModelFile> train_codec_model(const CodecTrainRequest& request,
                                      const std::function<void(const CodecTrainProgress&)>& progress);

/// The model file of `codec` (registered as `codec_name`) trained on `data`, without its state: the
/// codec's config, shape and streams and the windows' joints, skeleton, statistics and options.
ModelFile describe_model(const std::string& codec_name, const Codec& codec, const DatasetWindows& data);

/// The codec a model file describes, created through the registry and loaded with its state; with
/// `precision`, set to compute in it (Codec::set_precision; a codec's refusal names the model file).
Expected<std::unique_ptr<Codec>> codec_from_model(const ModelFile& model, const std::string& model_path,
                                                  std::optional<Precision> precision = std::nullopt);

}  // namespace pipeline
}  // namespace bvhtok
