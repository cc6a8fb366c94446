// Training a registered prior on a dataset tokenized by a frozen codec, into a prior file; and
// getting the prior back from one.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "bvhtok/plugins/prior.hpp"
#include "bvhtok/pipeline/prior_file.hpp"
#include "bvhtok/pipeline/train_request.hpp"

namespace bvhtok {
inline namespace pipeline {

/// A prior training run: the shared request (the dataset, with audio and word ids; the prior's config;
/// ...), the frozen codec and the prior.
struct PriorTrainRequest : TrainRequest {
  std::string codec_model;   ///< the codec model file whose tokens the prior learns
  std::string prior = "gpt"; ///< registered prior name
  /// --precision: the prior trains in this (Prior::set_precision) instead of its config's; the
  /// prior file records it. A resumed run may change it.
  std::optional<Precision> precision;
  std::string word_vectors;  ///< optional .vec file initialising the word embeddings
  /// Where tokenized datasets are cached (one .npy per codec and dataset content); empty: DATASET/cache.
  /// An unwritable cache is a note, not an error.
  std::string cache_dir;
};

/// Reads the dataset's windows, audio, word ids and vocabulary; tokenizes the windows with the codec
/// (normalised with the codec model's statistics; cached); splits off validation (split `val`, or
/// every 10th window); creates the prior through the registry (or restores it from
/// `request.resume`, which must come from the same prior, codec file and vocabulary); trains it up
/// to options.steps, checkpointing as train_codec_model does; returns the complete prior file.
/// `note` receives one-line messages (cache use, word vectors found, ...). Errors name the file.
Expected<PriorFile> train_prior_model(const PriorTrainRequest& request,
                                      const std::function<void(const PriorTrainProgress&)>& progress,
                                      const std::function<void(const std::string&)>& note = {});

/// The prior a prior file describes, created through the registry and loaded with its state.
Expected<std::unique_ptr<Prior>> prior_from_file(const PriorFile& file, const std::string& path);

}  // namespace pipeline
}  // namespace bvhtok
