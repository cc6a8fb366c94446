// The FGD feature extractor fgd-conv and the FGD model file: training on real Trinity-skeleton
// clips lowers the reconstruction error, features are reproducible and survive save/load, the
// FGD of a set with itself is 0 and is blind to where in the world the motion happens, and bad
// model files are refused.
#include <torch/torch.h>
#undef CHECK

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "bvhtok/codec/codecs.hpp"
#include "bvhtok/metrics/frechet.hpp"
#include "bvhtok/pipeline/fgd_model.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/skeleton/joint_subset.hpp"
#include "fgd_embedder.hpp"  // codec/src
#include "test_support.hpp"

using namespace bvhtok;

namespace {

const char* kTinyEmbedder = "network: {width: 16, feature_size: 8}\ntraining: {batch_size: 16, validate_every: 20}\n";

std::vector<std::string> trinity_clips() {
  return {test::shared_file("naogestures_trinity/rand_21.bvh"), test::shared_file("naogestures_trinity/sampled_3_temp100_0k_2.bvh")};
}

// The registry knows fgd-conv (tests link the codec code rather than loading the plugin library).
void register_fgd_conv() {
  static const bool done = [] {
    codec::register_embedders(Registry::instance());
    return true;
  }();
  (void)done;
}

// A trained tiny FGD model file (written once per test run).
const std::string& tiny_fgd_model() {
  static const std::string path = [] {
    register_fgd_conv();
    FgdTrainRequest request;
    request.inputs = trinity_clips();
    request.joints = joint_subset_preset("trinity-upper")->joints;
    request.config_yaml = kTinyEmbedder;
    request.chunk_frames = {30, 60};
    request.options.steps = 60;
    request.options.threads = 1;
    Expected<FgdModelFile> model = train_fgd_model(request, {});
    REQUIRE_MESSAGE(model.ok(), (model ? "" : model.error().to_string()));
    const std::string out = (std::filesystem::temp_directory_path() / "bvhtok_fgd_test.fgd").string();
    REQUIRE(write_fgd_model_file(out, *model).ok());
    return out;
  }();
  return path;
}

Bvh read(const std::string& path) {
  Expected<Bvh> bvh = read_bvh(path);
  REQUIRE(bvh.ok());
  return *bvh;
}

double fgd(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return metrics::frechet_distance(metrics::gaussian_stats(a), metrics::gaussian_stats(b));
}

}  // namespace

TEST_CASE("fgd-conv: config defaults, YAML overrides and errors naming the key") {
  Expected<codec::FgdEmbedderConfig> defaults = codec::parse_fgd_embedder_config("");
  REQUIRE(defaults.ok());
  CHECK(defaults->network.feature_size == 32);
  Expected<codec::FgdEmbedderConfig> round = codec::parse_fgd_embedder_config(codec::fgd_embedder_config_yaml(*defaults));
  REQUIRE(round.ok());
  CHECK(codec::fgd_embedder_config_yaml(*round) == codec::fgd_embedder_config_yaml(*defaults));
  Expected<codec::FgdEmbedderConfig> tiny = codec::parse_fgd_embedder_config(kTinyEmbedder);
  REQUIRE(tiny.ok());
  CHECK(tiny->network.width == 16);
  Expected<codec::FgdEmbedderConfig> unknown = codec::parse_fgd_embedder_config("network:\n  depth: 3\n");
  REQUIRE_FALSE(unknown.ok());
  CHECK(unknown.error().message.find("network.depth") != std::string::npos);
  CHECK(unknown.error().line == 2);
  CHECK_FALSE(codec::parse_fgd_embedder_config("network: {feature_size: 0}").ok());
}

TEST_CASE("fgd-conv learns to reconstruct chunks of real motion; features are reproducible") {
  // Chunks of 30 frames of the Trinity upper body, scaled as train_fgd_model does.
  std::vector<metrics::PositionChunks> sets(2);
  for (const std::string& path : trinity_clips()) {
    const metrics::JointPositions clip = metrics::joint_positions(read(path));
    std::vector<int> joints;
    for (int j = 0; j < 15; ++j) joints.push_back(j);
    metrics::append_position_chunks(sets[path == trinity_clips()[0] ? 0 : 1], clip, joints, 30, 15, 20.0);
  }
  const TensorView train{DType::Float32, {sets[0].count, 30, 45}, sets[0].values.data()};
  const TensorView validation{DType::Float32, {sets[1].count, 30, 45}, sets[1].values.data()};
  codec::FgdEmbedder embedder(*codec::parse_fgd_embedder_config(kTinyEmbedder), 45);
  std::vector<double> validation_losses;
  TrainOptions options;
  options.steps = 200;
  options.threads = 1;
  REQUIRE(embedder.train({{train}, {validation}}, options, [&](const EmbedderTrainProgress& p) {
                    if (p.validation_loss >= 0) validation_losses.push_back(p.validation_loss);
                  }).ok());
  REQUIRE(validation_losses.size() == 10);
  CHECK(validation_losses.back() < 0.5 * validation_losses.front());

  // The same seed on one thread trains the same weights.
  codec::FgdEmbedder first(*codec::parse_fgd_embedder_config(kTinyEmbedder), 45);
  codec::FgdEmbedder second(*codec::parse_fgd_embedder_config(kTinyEmbedder), 45);
  options.steps = 10;
  REQUIRE(first.train({{train}, {}}, options, {}).ok());
  REQUIRE(second.train({{train}, {}}, options, {}).ok());
  std::stringstream first_state, second_state;
  REQUIRE(first.save(first_state).ok());
  REQUIRE(second.save(second_state).ok());
  CHECK(first_state.str() == second_state.str());

  Expected<Tensor> features = embedder.embed(validation);
  REQUIRE(features.ok());
  CHECK(features->shape == std::vector<std::int64_t>{sets[1].count, 8});
  std::stringstream state;
  REQUIRE(embedder.save(state).ok());
  codec::FgdEmbedder loaded(*codec::parse_fgd_embedder_config(kTinyEmbedder), 45);
  REQUIRE(loaded.load(state).ok());
  CHECK(loaded.embed(validation)->f32 == features->f32);
  // Another chunk length goes through the same network.
  const TensorView longer{DType::Float32, {1, 60, 45}, sets[0].values.data()};
  CHECK(embedder.embed(longer)->shape == std::vector<std::int64_t>{1, 8});
  // Wrong shapes are errors, not crashes.
  const TensorView wrong{DType::Float32, {1, 30, 44}, sets[0].values.data()};
  CHECK_FALSE(embedder.embed(wrong).ok());
  codec::FgdEmbedder wider(*codec::parse_fgd_embedder_config("network: {width: 24, feature_size: 8}"), 45);
  std::stringstream again;
  REQUIRE(embedder.save(again).ok());
  CHECK_FALSE(wider.load(again).ok());
}

TEST_CASE("FGD model file: trained through the registry, FGD 0 with itself, blind to translation") {
  Expected<FgdExtractor> extractor = FgdExtractor::load(tiny_fgd_model());
  REQUIRE_MESSAGE(extractor.ok(), (extractor ? "" : extractor.error().to_string()));
  CHECK(extractor->model().chunk_frames == std::vector<int>{30, 60});
  CHECK(extractor->model().joints.size() == 15);
  CHECK(extractor->model().scale > 1);

  const Bvh clip = read(trinity_clips()[0]);
  Expected<std::vector<Eigen::MatrixXd>> features = extractor->features(clip, "clip");
  REQUIRE(features.ok());
  REQUIRE(features->size() == 2);
  CHECK((*features)[0].cols() == 8);
  CHECK((*features)[0].rows() > (*features)[1].rows());
  CHECK(fgd((*features)[0], (*features)[0]) < 1e-9);

  // The same clip moved 3 m sideways (root position channels) gives the same features.
  Bvh moved = clip;
  for (int f = 0; f < moved.frames; ++f) moved.frame(f)[0] += 300;
  Expected<std::vector<Eigen::MatrixXd>> moved_features = extractor->features(moved, "moved");
  REQUIRE(moved_features.ok());
  CHECK(((*moved_features)[0] - (*features)[0]).cwiseAbs().maxCoeff() < 1e-3);
  // Another clip is farther away.
  Expected<std::vector<Eigen::MatrixXd>> other = extractor->features(read(trinity_clips()[1]), "other");
  REQUIRE(other.ok());
  CHECK(fgd((*features)[0], (*other)[0]) > 1e-3);

  // A clip at another rate is resampled; a clip without the joints is refused, naming them.
  Expected<std::vector<Eigen::MatrixXd>> genea = extractor->features(test::genea_skeleton(), "genea.bvh");
  REQUIRE_FALSE(genea.ok());
  CHECK(genea.error().file == "genea.bvh");
  CHECK(genea.error().message.find("Spine") != std::string::npos);
}

TEST_CASE("FGD model file: truncated, corrupted or foreign files are refused") {
  const std::string& good = tiny_fgd_model();
  std::ifstream in(good, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string bad = good + ".bad";
  auto write = [&](const std::string& content) {
    std::ofstream(bad, std::ios::binary) << content;
  };
  write(bytes.substr(0, bytes.size() / 2));
  Expected<FgdModelFile> truncated = read_fgd_model_file(bad);
  REQUIRE_FALSE(truncated.ok());
  CHECK(truncated.error().file == bad);
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x40;
  write(flipped);
  CHECK_FALSE(read_fgd_model_file(bad).ok());
  write("BVHTOKPR this is a prior file, not an FGD model");
  Expected<FgdModelFile> foreign = read_fgd_model_file(bad);
  REQUIRE_FALSE(foreign.ok());
  CHECK(foreign.error().message.find("FGD model file") != std::string::npos);
  std::filesystem::remove(bad);
}

TEST_CASE("train_fgd_model: clear errors for clips too short, missing joints, unknown embedders") {
  register_fgd_conv();
  FgdTrainRequest request;
  request.inputs = trinity_clips();
  request.config_yaml = kTinyEmbedder;
  request.options.steps = 1;
  request.chunk_frames = {100000};
  Expected<FgdModelFile> too_long = train_fgd_model(request, {});
  REQUIRE_FALSE(too_long.ok());
  CHECK(too_long.error().message.find("100000 frames") != std::string::npos);
  request.chunk_frames = {30};
  request.joints = {"Hips", "NoSuchJoint"};
  Expected<FgdModelFile> missing = train_fgd_model(request, {});
  REQUIRE_FALSE(missing.ok());
  CHECK(missing.error().message.find("NoSuchJoint") != std::string::npos);
  request.joints = {};
  request.embedder = "no-such-embedder";
  Expected<FgdModelFile> unknown = train_fgd_model(request, {});
  REQUIRE_FALSE(unknown.ok());
  CHECK(unknown.error().message.find("fgd-conv") != std::string::npos);  // names the known ones
  request.inputs = {"/no/such/dir"};
  CHECK_FALSE(train_fgd_model(request, {}).ok());
}
