// How well a codec reconstructs a dataset's windows (`bvhtok codec eval`).
#pragma once

#include <string>
#include <vector>

#include "bvhtok/plugins/codec.hpp"
#include "bvhtok/pipeline/model_file.hpp"

namespace bvhtok {
inline namespace pipeline {

struct CodecEvaluation {
  std::size_t windows = 0;
  std::vector<std::string> joints;
  std::vector<double> angle_degrees;   ///< per joint: mean geodesic angle between original and decoded local rotation
  std::vector<double> position_cm;     ///< per joint: mean FK position error with the root held at its OFFSET (root-aligned), file units
  double mean_angle_degrees = 0, mean_position_cm = 0;  ///< over all joints
  int codes_used = 0, codebook_size = 0;  ///< stream 0's in a multi-stream codec
  double perplexity = 0;               ///< exp(entropy) of the code distribution over the evaluated windows (stream 0's)
  /// Per decoded token stream (one for a single-stream codec): its name and codebook, codes used, perplexity.
  struct Stream {
    TokenStream stream;
    int codes_used = 0;
    double perplexity = 0;
  };
  std::vector<Stream> streams;
};

/// Encodes and decodes the windows of `dataset` (split "val": the validation windows as
/// load_dataset_windows chooses them; "trn": the training windows; "all") and measures the errors.
/// `streams` >= 1 decodes only the first streams (a codec that decodes prefixes); negative: all.
Expected<CodecEvaluation> evaluate_codec(const ModelFile& model, const Codec& codec, const std::string& dataset,
                                         const std::string& split = "val", int streams = -1);

/// The same measurement on `windows`: whole windows of the model's T x P features, normalised with
/// the model's mean and std (as load_dataset_windows gives them).
Expected<CodecEvaluation> evaluate_codec_on_windows(const ModelFile& model, const Codec& codec, std::vector<float> windows,
                                                   int streams = -1);

/// The evaluation as JSON text (the machine-readable report).
std::string evaluation_json(const CodecEvaluation& evaluation);

}  // namespace pipeline
}  // namespace bvhtok
