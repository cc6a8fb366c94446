// The Frechet Gesture Distance end to end, FGD's one home in the application: training a registered
// motion embedder on natural motion into an FGD model file, turning BVH clips into the embedder's
// features with it, and the distance between two sets of features. (The Gaussian and Frechet math and
// the position chunks are metrics/frechet.hpp; the built-in embedder is a plugin, codec/src/fgd_embedder.)
// The model file records everything the features depend on: the embedder and its config, the
// joints it reads (by name), the frame rate, the chunk lengths and the position scale. Layout in
// data-spec/fgd-model.md; definitions of chunks and distance in data-spec/metrics.md.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "bvhtok/plugins/embedder.hpp"
#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok {
inline namespace pipeline {

/// Version of the FGD model file layout written by write_fgd_model_file.
constexpr std::uint32_t kFgdModelFileVersion = 1;

struct FgdModelFile {
  std::string embedder;                ///< registered embedder name ("fgd-conv")
  std::string embedder_config;         ///< its complete YAML config
  std::vector<std::string> joints;     ///< the joints read, by name; channels are x, y, z of each in this order
  double fps = 20;                     ///< frames per second clips are resampled to
  std::vector<int> chunk_frames;       ///< chunk lengths in frames (each gives one FGD); stride is half of each
  double scale = 1;                    ///< file units per scaled unit (positions are divided by it)
  int feature_size = 0;                ///< D
  long trained_steps = 0;
  int training_clips = 0;              ///< how many clips it was trained on (informational)
  std::string state;                   ///< Embedder::save
};

/// Writes `model` to `path` atomically (temporary file + rename).
Status write_fgd_model_file(const std::string& path, const FgdModelFile& model);

/// Reads and checks an FGD model file. Errors name the file: not an FGD model file, a newer
/// version, truncated, a checksum mismatch, a malformed header.
Expected<FgdModelFile> read_fgd_model_file(const std::string& path);

/// The stride between chunks of `frames` frames: frames / 2 (at least 1).
int chunk_stride(int frames);

struct FgdTrainRequest {
  std::vector<std::string> inputs;       ///< BVH files, or directories searched recursively for *.bvh
  std::vector<std::string> joints;       ///< joint names to read; empty: every joint of the first clip
  std::string embedder = "fgd-conv";     ///< registered embedder name
  std::string config_yaml;               ///< the embedder's config; empty for its defaults
  double fps = 20;                       ///< frame rate the clips are resampled to
  std::vector<int> chunk_frames{30, 60, 90};  ///< the GENEA chunk lengths
  double validation_fraction = 0.1;      ///< every k-th chunk (k = round(1 / fraction)) is held out; 0: none
  TrainOptions options;
};

/// Reads the clips (warnings go to `note`), resamples them to request.fps, takes the named joints'
/// positions, cuts them into chunks of each length (stride half the length), measures the scale
/// (root mean square of the translation-free positions), creates the embedder through the registry
/// and trains it; returns the complete model file. Errors name the file (and line for BVH syntax):
/// no clips, a clip lacking a joint, no clip long enough for a chunk length.
Expected<FgdModelFile> train_fgd_model(const FgdTrainRequest& request,
                                       const std::function<void(const EmbedderTrainProgress&)>& progress,
                                       const std::function<void(const std::string&)>& note = {});

/// A trained FGD model ready to give features.
class FgdExtractor {
 public:
  /// Reads the model file and creates its embedder through the registry with its state.
  static Expected<FgdExtractor> load(const std::string& path);
  const FgdModelFile& model() const { return model_; }
  /// The features of every chunk of `clip` (read from `file_name`, for messages), one matrix per
  /// chunk length of the model (rows: chunks, columns: D; no rows when the clip is shorter than
  /// the chunk). The clip is resampled to the model's fps and its joints are found by name; an
  /// error lists the joints it lacks.
  Expected<std::vector<Eigen::MatrixXd>> features(const Bvh& clip, const std::string& file_name) const;

 private:
  FgdModelFile model_;
  std::shared_ptr<Embedder> embedder_;
};

/// FGD features of several clips: one matrix per chunk length of the model, the rows of every clip added.
struct FgdFeatureSet {
  std::vector<Eigen::MatrixXd> by_length;  ///< per chunk length: chunks x D
  /// Adds the rows of one clip's features (FgdExtractor::features).
  void append(const std::vector<Eigen::MatrixXd>& features);
};

/// The Frechet Gesture Distance of `features` against `reference` per chunk length (squared feature
/// units): the Frechet distance of the two sets' Gaussians; NaN where either has fewer than 2 chunks.
std::vector<double> fgd_per_chunk_length(const FgdFeatureSet& features, const FgdFeatureSet& reference);

/// The BVH files among `inputs`: files as given, directories searched recursively for *.bvh (sorted).
/// An error names an input that does not exist.
Expected<std::vector<std::string>> bvh_files_in(const std::vector<std::string>& inputs);

}  // namespace pipeline
}  // namespace bvhtok
