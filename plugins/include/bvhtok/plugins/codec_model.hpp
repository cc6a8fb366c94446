// Training a registered codec on a dataset into a model file, and getting the codec back from one.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "bvhtok/plugins/codec.hpp"
#include "bvhtok/plugins/model_file.hpp"

namespace bvhtok {

struct CodecTrainRequest {
  std::string dataset;       ///< dataset directory (data-spec/dataset.md)
  std::string codec;         ///< registered codec name
  std::string config_yaml;   ///< the codec's config; empty for its defaults
  CodecTrainOptions options;
};

/// Loads the dataset (normalised; validation = split `val`, or every 10th window), creates the codec
/// through the registry, trains it, and returns the complete model file (not yet written).
Expected<ModelFile> train_codec_model(const CodecTrainRequest& request,
                                      const std::function<void(const CodecTrainProgress&)>& progress);

/// The codec a model file describes, created through the registry and loaded with its state.
Expected<std::unique_ptr<Codec>> codec_from_model(const ModelFile& model, const std::string& model_path);

}  // namespace bvhtok
