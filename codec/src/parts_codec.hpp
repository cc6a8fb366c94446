// The body-part codec `parts`: the feature joints split into groups (parts_config.hpp), each group's
// columns tokenized by its own inner codec (any registered one), each part's tokens a token stream.
// Decoding joins the parts' columns into one pose: the features are local rotations, so the arms'
// rotations compose with the torso's decoded world transform in forward kinematics, as in the data.
#pragma once

#include <memory>
#include <vector>

#include "bvhtok/codec/parts_config.hpp"
#include "bvhtok/plugins/codec.hpp"

namespace bvhtok::codec {

/// Refuses windows `v` that are not float32 (N, frames, features); `what` names them in the error.
Status check_windows(const TensorView& v, int frames, int features, const char* what);
/// `values` as float32 (n, frames, features) windows (a view: `values` must outlive it).
TensorView view_of(const std::vector<float>& values, std::int64_t n, int frames, int features);

class PartsCodec final : public Codec {
 public:
  /// The codec for `shape` (which must name the feature joints and give a way to create the inner codec).
  static Expected<std::unique_ptr<Codec>> create(const std::string& config_yaml, const CodecShape& shape);

  std::string name() const override { return "parts"; }
  std::string config_yaml() const override { return parts_config_yaml(config_); }
  int window_frames() const override { return frames_; }
  int feature_size() const override { return features_; }
  int tokens_per_window() const override { return stream_tokens(streams_); }
  int codebook_size() const override { return largest_codebook(streams_); }
  /// Per part (in order) its inner codec's streams: "torso", or "torso layer 1" .. for a multi-stream inner codec.
  TokenStreams streams() const override { return streams_; }

  /// Trains every part for options.steps steps: one after another (config training: sequential), or
  /// all at once, each on its own thread with options.threads / parts compute threads ("together";
  /// not data-parallel). Progress counts every part's steps (parts x steps in all: one after
  /// another, part k's step s is step k x steps + s) with each part's code usage; a checkpoint is
  /// taken when every part still training has reached one (together: they wait for each other).
  Status train(const CodecTrainingData& data, const TrainOptions& options,
               const std::function<void(const CodecTrainProgress&)>& progress) override;
  Expected<Tensor> encode(const TensorView& windows) const override;
  Expected<Tensor> decode(const TensorView& indices) const override;
  /// Every part's codec in `precision` (the inner config then records it); a part's refusal is the error.
  Status set_precision(Precision precision) override;
  Status save(std::ostream& out) const override;
  Status load(std::istream& in) override;
  Status save_training_state(std::ostream& out) const override;
  Status load_training_state(std::istream& in) override;
  /// The steps of the least trained part.
  long trained_steps() const override;

 private:
  struct Part {
    BodyPartGroup group;
    std::vector<int> columns;  ///< its features' columns in the whole window
    std::unique_ptr<Codec> codec;
    /// It has begun training (or was loaded trained). A checkpoint taken before keeps an empty
    /// state for it, so that a resumed run builds it from the seed as the first run would have.
    bool started = false;
  };
  PartsCodec() = default;
  /// Every part's state (save_part: Codec::save or save_training_state), each a u64 length and its
  /// bytes (none for a part not started).
  Status save_parts(std::ostream& out, Status (Codec::*save_part)(std::ostream&) const, const char* what) const;
  /// Reads what save_parts wrote into every part (load_part: Codec::load or load_training_state).
  Status load_parts(std::istream& in, Status (Codec::*load_part)(std::istream&));
  /// (N, T, P) windows -> part k's (N, T, P_k) columns.
  std::vector<float> part_windows(const TensorView& windows, std::size_t k) const;
  /// Per part, the index of its first token stream among the codec's.
  std::vector<std::size_t> first_streams() const;
  /// The parts trained together (train()); `data[k]` is part k's data.
  Status train_together(const std::vector<CodecTrainingData>& data, const TrainOptions& options,
                        const std::function<void(const CodecTrainProgress&)>& progress);

  PartsConfig config_;
  int frames_ = 0, features_ = 0;
  std::vector<Part> parts_;
  TokenStreams streams_;
};

}  // namespace bvhtok::codec
