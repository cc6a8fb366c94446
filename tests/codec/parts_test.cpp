// The body-part codec `parts`: its groups (the arms-torso preset on TWH, Trinity and full bodies,
// explicit groups and their errors), a window split into parts and joined again, and training every
// part with an inner vqvae.
// libtorch defines a CHECK macro of its own: include it first and let doctest define CHECK last.
#include <torch/torch.h>
#undef CHECK

#include <doctest/doctest.h>

#include <chrono>
#include <cstring>
#include <map>
#include <numeric>
#include <sstream>
#include <thread>

#include "bvhtok/codec/parts_config.hpp"
#include "bvhtok/pipeline/codec_eval.hpp"
#include "codec_test_support.hpp"

using namespace bvhtok;
using namespace bvhtok::test;

namespace {

// SYNTHETIC, lossless: a test-only inner codec that remembers every window it encoded and gives its
// number as the window's one token, so a split and join through it must give the input back exactly.
class RememberingCodec final : public Codec {
 public:
  RememberingCodec(int frames, int features) : frames_(frames), features_(features) {}
  std::string name() const override { return "remember"; }
  std::string config_yaml() const override { return ""; }
  int window_frames() const override { return frames_; }
  int feature_size() const override { return features_; }
  int tokens_per_window() const override { return 1; }
  int codebook_size() const override { return 1 << 20; }
  Status train(const CodecTrainingData&, const TrainOptions&, const std::function<void(const CodecTrainProgress&)>&) override { return {}; }
  Expected<Tensor> encode(const TensorView& windows) const override {
    Tensor out = Tensor::ints({windows.shape[0], 1});
    const std::size_t size = static_cast<std::size_t>(frames_) * static_cast<std::size_t>(features_);
    for (std::int64_t w = 0; w < windows.shape[0]; ++w) {
      out.i32[static_cast<std::size_t>(w)] = static_cast<std::int32_t>(seen_.size());
      seen_.emplace_back(windows.f32() + static_cast<std::size_t>(w) * size, windows.f32() + static_cast<std::size_t>(w + 1) * size);
    }
    return out;
  }
  Expected<Tensor> decode(const TensorView& indices) const override {
    Tensor out = Tensor::floats({indices.shape[0], frames_, features_});
    const std::size_t size = static_cast<std::size_t>(frames_) * static_cast<std::size_t>(features_);
    for (std::int64_t w = 0; w < indices.shape[0]; ++w) {
      const auto& window = seen_.at(static_cast<std::size_t>(indices.i32()[w]));
      std::copy(window.begin(), window.end(), out.f32.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(w) * size));
    }
    return out;
  }
  Status save(std::ostream&) const override { return {}; }
  Status load(std::istream&) override { return {}; }

 private:
  int frames_, features_;
  mutable std::vector<std::vector<float>> seen_;
};

// SYNTHETIC: a test-only inner codec whose training takes `options.steps` steps, reaches every
// checkpoint, and never reports progress (a plugin may report rarely or never).
class SilentTrainingCodec final : public Codec {
 public:
  SilentTrainingCodec(int frames, int features) : frames_(frames), features_(features) {}
  std::string name() const override { return "silent"; }
  std::string config_yaml() const override { return ""; }
  int window_frames() const override { return frames_; }
  int feature_size() const override { return features_; }
  int tokens_per_window() const override { return 1; }
  int codebook_size() const override { return 2; }
  Status train(const CodecTrainingData&, const TrainOptions& options, const std::function<void(const CodecTrainProgress&)>&) override {
    while (steps_ < options.steps) {
      ++steps_;
      if (options.checkpoint && options.checkpoint_every > 0 && steps_ % options.checkpoint_every == 0 && steps_ < options.steps)
        if (Status s = options.checkpoint(steps_); !s) return s;
    }
    return {};
  }
  Expected<Tensor> encode(const TensorView& windows) const override { return Tensor::ints({windows.shape[0], 1}); }
  Expected<Tensor> decode(const TensorView& indices) const override { return Tensor::floats({indices.shape[0], frames_, features_}); }
  Status save(std::ostream&) const override { return {}; }
  Status load(std::istream&) override { return {}; }
  Status save_training_state(std::ostream&) const override { return {}; }
  Status load_training_state(std::istream&) override { return {}; }
  long trained_steps() const override { return steps_; }

 private:
  int frames_, features_;
  long steps_ = 0;
};

// How the parts codec builds its inner codecs here: the real built-in ones, or the remembering one.
CodecShape shape_for(const DatasetWindows& w, bool remembering) {
  CodecShape shape{w.frames, w.features, w.joints, {}};
  shape.create_codec = [remembering](const std::string& name, const std::string& yaml,
                                     const CodecShape& inner) -> Expected<std::unique_ptr<Codec>> {
    if (remembering) return std::unique_ptr<Codec>(std::make_unique<RememberingCodec>(inner.window_frames, inner.feature_size));
    return codec::create_codec(name, yaml, inner);
  };
  return shape;
}

std::unique_ptr<Codec> make_parts(const std::string& yaml, const DatasetWindows& w, bool remembering = false) {
  Expected<std::unique_ptr<Codec>> codec = codec::create_codec("parts", yaml, shape_for(w, remembering));
  REQUIRE_MESSAGE(codec.ok(), (codec.ok() ? "" : codec.error().to_string()));
  return std::move(codec).value();
}

std::map<std::string, std::vector<std::string>> groups_of(const std::vector<std::string>& joints) {
  Expected<std::vector<codec::BodyPartGroup>> groups = codec::resolve_parts(codec::PartsConfig{}, joints);
  REQUIRE_MESSAGE(groups.ok(), (groups.ok() ? "" : groups.error().to_string()));
  std::map<std::string, std::vector<std::string>> out;
  for (const codec::BodyPartGroup& g : *groups) out[g.name + (g.root ? " (root)" : "")] = g.joints;
  return out;
}

}  // namespace

TEST_CASE("the arms-torso preset splits TWH, Trinity and full bodies into the torso and each arm with its hand") {
  const auto trinity = groups_of(joint_subset_preset("trinity-upper")->joints);
  REQUIRE(trinity.size() == 3);
  CHECK(trinity.at("torso (root)") == std::vector<std::string>{"Spine", "Spine1", "Spine2", "Spine3", "Neck", "Neck1", "Head"});
  CHECK(trinity.at("left_arm") == std::vector<std::string>{"LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand"});
  CHECK(trinity.at("right_arm") == std::vector<std::string>{"RightShoulder", "RightArm", "RightForeArm", "RightHand"});
  const auto twh = groups_of(joint_subset_preset("twh-upper")->joints);
  REQUIRE(twh.size() == 3);
  CHECK(twh.at("left_arm") == std::vector<std::string>{"b_l_shoulder", "b_l_arm", "b_l_arm_twist", "b_l_forearm", "b_l_wrist_twist", "b_l_wrist"});
  CHECK(twh.at("torso (root)").size() == 6);
  const auto full = groups_of(joint_subset_preset("trinity-full")->joints);
  REQUIRE(full.size() == 4);
  CHECK(full.at("lower_body (root)") == std::vector<std::string>{"RightUpLeg", "RightLeg", "RightFoot", "LeftUpLeg", "LeftLeg", "LeftFoot"});
  CHECK(full.at("torso").front() == "Hips");
}

TEST_CASE("explicit parts: read from YAML and written back; a missing, doubled or forgotten joint is an error naming it") {
  const std::vector<std::string> joints = {"Spine", "Head", "LeftArm", "RightArm"};
  const std::string yaml =
      "inner: fsq\ninner_config: {fsq: {levels: [4, 4]}}\n"
      "parts:\n  - {name: core, joints: [Head, Spine], root: true}\n  - {name: arms, joints: [LeftArm, RightArm]}\n";
  Expected<codec::PartsConfig> c = codec::parse_parts_config(yaml);
  REQUIRE(c.ok());
  CHECK(c->inner == "fsq");
  CHECK(c->inner_config.find("levels") != std::string::npos);
  Expected<std::vector<codec::BodyPartGroup>> groups = codec::resolve_parts(*c, joints);
  REQUIRE(groups.ok());
  CHECK(groups->front().joints == std::vector<std::string>{"Spine", "Head"});  // in the features' order
  Expected<codec::PartsConfig> back = codec::parse_parts_config(codec::parts_config_yaml(*c));
  REQUIRE(back.ok());
  CHECK(codec::parts_config_yaml(*back) == codec::parts_config_yaml(*c));

  auto error_of = [&](const std::string& parts) {
    Expected<codec::PartsConfig> config = codec::parse_parts_config(parts);
    REQUIRE(config.ok());
    Expected<std::vector<codec::BodyPartGroup>> resolved = codec::resolve_parts(*config, joints);
    REQUIRE_FALSE(resolved.ok());
    return resolved.error().message;
  };
  CHECK(error_of("parts:\n  - {name: core, joints: [Spine, Head, LeftHand], root: true}\n  - {name: arms, joints: [LeftArm, RightArm]}\n")
            .find("part 'core' names joint 'LeftHand', which the features do not have") != std::string::npos);
  CHECK(error_of("parts:\n  - {name: core, joints: [Spine, Head, LeftArm], root: true}\n  - {name: arms, joints: [LeftArm, RightArm]}\n")
            .find("joint 'LeftArm' is in two parts, 'core' and 'arms'") != std::string::npos);
  CHECK(error_of("parts:\n  - {name: core, joints: [Spine, Head], root: true}\n  - {name: arms, joints: [LeftArm]}\n")
            .find("joint 'RightArm' is in no part") != std::string::npos);
  CHECK(error_of("parts:\n  - {name: core, joints: [Spine, Head]}\n  - {name: arms, joints: [LeftArm, RightArm]}\n")
            .find("exactly one part must take the root motion") != std::string::npos);
  const Expected<codec::PartsConfig> unknown = codec::parse_parts_config("parts:\n  - {name: a, joint: [Spine]}\n");
  REQUIRE_FALSE(unknown.ok());
  CHECK(unknown.error().line == 2);
  CHECK_FALSE(codec::parse_parts_config("preset: everything\n").ok());
  CHECK_FALSE(codec::parse_parts_config("inner: parts\n").ok());
}

TEST_CASE("a window split into parts and joined again is the same window, and the same pose in forward kinematics") {
  const DatasetWindows& w = trinity_windows();
  std::unique_ptr<Codec> codec = make_parts("", w, true);
  const TokenStreams streams = codec->streams();
  REQUIRE(streams.size() == 3);
  CHECK(streams[0].name == "torso");
  CHECK(streams[1].name == "left_arm");
  const TensorView windows = view_of(w.validation, w.validation_count, w.frames, w.features);
  Expected<Tensor> tokens = codec->encode(windows);
  REQUIRE(tokens.ok());
  CHECK(tokens->shape == std::vector<std::int64_t>{static_cast<std::int64_t>(w.validation_count), 3});
  Expected<Tensor> joined = codec->decode(tokens->view());
  REQUIRE(joined.ok());
  CHECK(std::memcmp(joined->f32.data(), w.validation.data(), w.validation.size() * sizeof(float)) == 0);
  // The same through the evaluation's forward kinematics: no angle or position error at all.
  Expected<std::unique_ptr<Codec>> again = codec::create_codec("parts", "", shape_for(w, true));
  REQUIRE(again.ok());
  Expected<CodecEvaluation> e = evaluate_codec_on_windows(model_for(w, **again), **again, w.validation);
  REQUIRE(e.ok());
  CHECK(e->mean_angle_degrees == doctest::Approx(0.0).epsilon(1e-9));
  CHECK(e->mean_position_cm == doctest::Approx(0.0).epsilon(1e-9));
}

TEST_CASE("parts with vqvae inside: every part trains and reports its codes, decodes, and saves and loads") {
  const DatasetWindows& w = trinity_windows();
  const std::string yaml = "inner: vqvae\ninner_config: {network: {width: 48, code_dim: 32}, vq: {codebook_size: 32},"
                           " training: {batch_size: 16, learning_rate: 0.002, validate_every: 25}}\n";
  std::unique_ptr<Codec> codec = make_parts(yaml, w);
  CHECK(codec->tokens_per_window() == 48);
  CHECK(codec->codebook_size() == 32);
  CHECK_FALSE(codec->decodes_stream_prefixes());
  std::vector<CodecTrainProgress> seen;
  REQUIRE(codec->train(training_data(w), steps(40), [&](const CodecTrainProgress& p) { seen.push_back(p); }).ok());
  REQUIRE(seen.size() == 120);
  CHECK(seen.back().step == 120);
  CHECK(seen.back().steps == 120);
  REQUIRE(seen.back().streams.size() == 3);
  for (const StreamUsage& u : seen.back().streams) CHECK(u.codes_used >= 2);
  CHECK(codec->trained_steps() == 40);

  const TensorView windows = view_of(w.validation, w.validation_count, w.frames, w.features);
  Expected<Tensor> tokens = codec->encode(windows);
  REQUIRE(tokens.ok());
  Expected<Tensor> decoded = codec->decode(tokens->view());
  REQUIRE(decoded.ok());
  std::unique_ptr<Codec> copy = make_parts(codec->config_yaml(), w);
  std::istringstream state(saved(*codec));
  REQUIRE(copy->load(state).ok());
  Expected<Tensor> tokens2 = copy->encode(windows);
  REQUIRE(tokens2.ok());
  CHECK(tokens2->i32 == tokens->i32);
  std::istringstream truncated(saved(*codec).substr(0, 100));
  std::unique_ptr<Codec> other = make_parts(yaml, w);
  const Status refused = other->load(truncated);
  REQUIRE_FALSE(refused.ok());
  CHECK(refused.error().message.find("part '") != std::string::npos);
  Tensor bad = *tokens;
  bad.i32[20] = 32;  // left_arm's codebook has 32 codes
  const Expected<Tensor> out_of_range = codec->decode(bad.view());
  REQUIRE_FALSE(out_of_range.ok());
  CHECK(out_of_range.error().message.find("left_arm") != std::string::npos);
}

TEST_CASE("the parts codec refuses a shape without joint names or a registry, and an inner codec it cannot build") {
  const DatasetWindows& w = trinity_windows();
  CHECK_FALSE(codec::create_codec("parts", "", CodecShape{w.frames, w.features, {}, shape_for(w, false).create_codec}).ok());
  CHECK_FALSE(codec::create_codec("parts", "", CodecShape{w.frames, w.features, w.joints, {}}).ok());
  const Expected<std::unique_ptr<Codec>> bad_inner = codec::create_codec("parts", "inner_config: {vq: {codebook_size: 1}}\n", shape_for(w, false));
  REQUIRE_FALSE(bad_inner.ok());
  CHECK(bad_inner.error().message.find("part 'torso'") != std::string::npos);
}

namespace {

const std::string kSmallInner = "inner: vqvae\ninner_config: {network: {width: 48, code_dim: 32}, vq: {codebook_size: 32},"
                                " training: {batch_size: 16, learning_rate: 0.002, validate_every: 25}}\n";

// The tokens of the validation windows.
std::vector<std::int32_t> tokens_of(const Codec& codec, const DatasetWindows& w) {
  Expected<Tensor> tokens = codec.encode(view_of(w.validation, w.validation_count, w.frames, w.features));
  REQUIRE_MESSAGE(tokens.ok(), (tokens.ok() ? "" : tokens.error().to_string()));
  return tokens->i32;
}

// A codec of `yaml` with the weights and training state saved in `state` (a checkpoint's halves).
std::unique_ptr<Codec> resumed(const std::string& yaml, const DatasetWindows& w, const std::pair<std::string, std::string>& state) {
  std::unique_ptr<Codec> codec = make_parts(yaml, w);
  std::istringstream weights(state.first), training(state.second);
  REQUIRE(codec->load(weights).ok());
  REQUIRE(codec->load_training_state(training).ok());
  return codec;
}

}  // namespace

TEST_CASE("parts trained together: all at once, as reproducible as one after another; checkpoints hold every part; resumes mid-part") {
  const DatasetWindows& w = trinity_windows();
  const std::string together = kSmallInner + "training: together\n";
  // One after another, with a checkpoint every 10 steps of a part: at 10, 20, then 40, 50, then 70, 80 of 90.
  std::unique_ptr<Codec> sequential = make_parts(kSmallInner, w);
  std::map<long, std::pair<std::string, std::string>> sequential_states;
  TrainOptions options = steps(30);
  options.checkpoint_every = 10;
  options.checkpoint = [&](long step) -> Status {
    std::ostringstream weights, training;
    if (Status s = sequential->save(weights); !s) return s;
    if (Status s = sequential->save_training_state(training); !s) return s;
    sequential_states[step] = {weights.str(), training.str()};
    return {};
  };
  REQUIRE(sequential->train(training_data(w), options, nullptr).ok());
  std::vector<long> taken;
  for (const auto& entry : sequential_states) taken.push_back(entry.first);
  CHECK(taken == std::vector<long>{10, 20, 40, 50, 70, 80});
  const std::vector<std::int32_t> expected = tokens_of(*sequential, w);

  // Together: the same tokens (each part on one thread, from the same seed), every step reported once.
  std::unique_ptr<Codec> parallel = make_parts(together, w);
  CHECK(parallel->config_yaml().find("training: together") != std::string::npos);
  std::vector<long> reported;
  std::vector<std::pair<long, long>> meetings;  // (step, least trained part's steps) at each checkpoint
  std::vector<std::string> together_states;
  options.checkpoint = [&](long step) -> Status {
    meetings.emplace_back(step, parallel->trained_steps());
    std::ostringstream training;
    if (Status s = parallel->save_training_state(training); !s) return s;
    together_states.push_back(training.str());
    return {};
  };
  REQUIRE(parallel->train(training_data(w), options, [&](const CodecTrainProgress& p) {
                    reported.push_back(p.step);
                    CHECK(p.steps == 90);
                    CHECK(p.streams.size() == 3);
                  }).ok());
  std::vector<long> every(90);
  std::iota(every.begin(), every.end(), 1L);
  CHECK(reported == every);  // the steps of all parts, counted as they come
  // Every part waits at each checkpoint, so each is taken with all three at 10, then at 20 steps.
  CHECK(meetings == std::vector<std::pair<long, long>>{{30, 10}, {60, 20}});
  CHECK(parallel->trained_steps() == 30);
  CHECK(tokens_of(*parallel, w) == expected);

  // Resumed from the middle of part 2's training (part 1 done, part 3 untouched), in either mode:
  // the same model as the run that was never stopped.
  const std::pair<std::string, std::string>& middle = sequential_states.at(50);
  std::unique_ptr<Codec> continued = resumed(kSmallInner, w, middle);
  CHECK(continued->trained_steps() == 0);  // the least trained part
  REQUIRE(continued->train(training_data(w), steps(30), nullptr).ok());
  CHECK(continued->trained_steps() == 30);
  CHECK(tokens_of(*continued, w) == expected);
  std::unique_ptr<Codec> continued_together = resumed(together, w, middle);
  options.checkpoint = [&](long step) -> Status {  // parts at different steps still meet
    meetings.emplace_back(step, continued_together->trained_steps());
    return {};
  };
  meetings.clear();
  REQUIRE(continued_together->train(training_data(w), options, nullptr).ok());
  CHECK(!meetings.empty());
  CHECK(tokens_of(*continued_together, w) == expected);
}

TEST_CASE("parts trained together: a failing checkpoint stops every part with its error; data-parallel runs are refused") {
  const DatasetWindows& w = trinity_windows();
  const std::string together = kSmallInner + "training: together\n";
  std::unique_ptr<Codec> codec = make_parts(together, w);
  TrainOptions options = steps(30);
  options.checkpoint_every = 10;
  int calls = 0;
  options.checkpoint = [&](long) -> Status {
    ++calls;
    return general_error("disk full");
  };
  const Status stopped = codec->train(training_data(w), options, nullptr);
  REQUIRE_FALSE(stopped.ok());
  CHECK(stopped.error().message.find("disk full") != std::string::npos);
  CHECK(calls == 1);
  CHECK(codec->trained_steps() == 10);  // every part stopped at the checkpoint

  TrainOptions distributed = steps(30);
  distributed.distributed.world_size = 2;
  const Status refused = make_parts(together, w)->train(training_data(w), distributed, nullptr);
  REQUIRE_FALSE(refused.ok());
  CHECK(refused.error().message.find("training: sequential") != std::string::npos);
  const Expected<codec::PartsConfig> bad = codec::parse_parts_config("training: braided\n");
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().to_string().find("sequential or together") != std::string::npos);
}

TEST_CASE("parts trained together: inner codecs that never report progress still start one after another and meet") {
  const DatasetWindows& w = trinity_windows();
  CodecShape shape{w.frames, w.features, w.joints, {}};
  shape.create_codec = [](const std::string&, const std::string&, const CodecShape& inner) -> Expected<std::unique_ptr<Codec>> {
    return std::unique_ptr<Codec>(std::make_unique<SilentTrainingCodec>(inner.window_frames, inner.feature_size));
  };
  Expected<std::unique_ptr<Codec>> codec = codec::create_codec("parts", "training: together\n", shape);
  REQUIRE(codec.ok());
  TrainOptions options = steps(30);
  options.checkpoint_every = 10;
  std::vector<long> meetings;
  options.checkpoint = [&](long step) -> Status {
    meetings.push_back(step);
    return {};
  };
  REQUIRE((*codec)->train(training_data(w), options, nullptr).ok());
  CHECK(meetings == std::vector<long>{30, 60});
  CHECK((*codec)->trained_steps() == 30);
}

namespace {
// SYNTHETIC: test-only inner codecs for a parts codec trained together. A patient one takes up to
// options.steps steps of 1 ms each, reporting each and asking the stop check after each; a failing
// one fails at once.
class PatientCodec final : public Codec {
 public:
  PatientCodec(int frames, int features, bool fails) : frames_(frames), features_(features), fails_(fails) {}
  std::string name() const override { return fails_ ? "failing" : "patient"; }
  std::string config_yaml() const override { return ""; }
  int window_frames() const override { return frames_; }
  int feature_size() const override { return features_; }
  int tokens_per_window() const override { return 1; }
  int codebook_size() const override { return 2; }
  Status train(const CodecTrainingData&, const TrainOptions& options, const std::function<void(const CodecTrainProgress&)>& progress) override {
    if (fails_) return general_error("the arms broke");
    while (steps_ < options.steps) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      ++steps_;
      CodecTrainProgress p;
      p.step = steps_;
      p.steps = options.steps;
      if (progress) progress(p);
      if (options.stop_check)
        if (Status s = options.stop_check(); !s) return s;
    }
    return {};
  }
  Expected<Tensor> encode(const TensorView& windows) const override { return Tensor::ints({windows.shape[0], 1}); }
  Expected<Tensor> decode(const TensorView& indices) const override { return Tensor::floats({indices.shape[0], frames_, features_}); }
  Status save(std::ostream&) const override { return {}; }
  Status load(std::istream&) override { return {}; }
  long trained_steps() const override { return steps_; }

 private:
  int frames_, features_;
  bool fails_;
  long steps_ = 0;
};
}  // namespace

TEST_CASE("parts trained together: a failing part stops the others at their next step, with its own error") {
  const DatasetWindows& w = trinity_windows();
  CodecShape shape{w.frames, w.features, w.joints, {}};
  int made = 0;
  std::vector<const PatientCodec*> patient;
  shape.create_codec = [&](const std::string&, const std::string&, const CodecShape& inner) -> Expected<std::unique_ptr<Codec>> {
    auto codec = std::make_unique<PatientCodec>(inner.window_frames, inner.feature_size, ++made == 2);  // the second part fails
    if (made != 2) patient.push_back(codec.get());
    return std::unique_ptr<Codec>(std::move(codec));
  };
  Expected<std::unique_ptr<Codec>> codec = codec::create_codec("parts", "training: together\n", shape);
  REQUIRE(codec.ok());
  REQUIRE(made >= 2);
  const auto start = std::chrono::steady_clock::now();
  const Status stopped = (*codec)->train(training_data(w), steps(20000), nullptr);  // 20 s a part, unless stopped
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  REQUIRE_FALSE(stopped.ok());
  CHECK(stopped.error().message.find("the arms broke") != std::string::npos);
  CHECK(stopped.error().message.find("another part failed") == std::string::npos);
  CAPTURE(seconds);
  CHECK(seconds < 10);
  for (const PatientCodec* p : patient) CHECK(p->trained_steps() < 20000);
}
