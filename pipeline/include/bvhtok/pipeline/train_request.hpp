// What every training run of the pipeline is asked (codec_model.hpp, prior_model.hpp): the dataset, the
// plugin's config, the options, where checkpoints go and what to resume.
#pragma once

#include <string>

#include "bvhtok/plugins/training.hpp"

namespace bvhtok {
inline namespace pipeline {

struct TrainRequest {
  std::string dataset;       ///< dataset directory (data-spec/dataset.md)
  std::string config_yaml;   ///< the plugin's config; empty for its defaults (or the checkpoint's)
  TrainOptions options;      ///< options.checkpoint is set by the training driver
  std::string checkpoint;    ///< where checkpoints go (a model or prior file with training state); empty: none
  std::string resume;        ///< a checkpoint to continue from; empty: start afresh
};

}  // namespace pipeline
}  // namespace bvhtok
