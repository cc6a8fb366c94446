// Codec train -> model file -> tokenize -> decode, through the registry, with the example codec
// on the demo takes shipped in data/takes.
#include <doctest/doctest.h>

#include "bvhtok/motion/dataset.hpp"
#include "bvhtok/pipeline/codec_eval.hpp"
#include "bvhtok/pipeline/codec_model.hpp"
#include "bvhtok/plugins/registry.hpp"
#include "bvhtok/pipeline/tokens.hpp"
#include "bvhtok/base/files.hpp"
#include "bvhtok/skeleton/bvh_writer.hpp"
#include "test_support.hpp"

using namespace bvhtok;

namespace {

struct Trained {
  test::TempDir dir;
  ModelFile model;
  std::unique_ptr<Codec> codec;
  std::string clip = std::string(BVHTOK_REPO_DATA) + "/takes/trn/bvh/demo_000.bvh";
  Trained() {
    Registry& registry = Registry::instance();
    if (!registry.find_codec("kmeans")) REQUIRE(registry.load_plugin(BVHTOK_KMEANS_PLUGIN).ok());
    Expected<std::vector<TakeFiles>> takes = find_takes(std::string(BVHTOK_REPO_DATA) + "/takes");
    REQUIRE(takes.ok());
    DatasetOptions options;
    options.joints = *joint_subset_preset("trinity-upper");
    REQUIRE(build_dataset(*takes, dir.file("ds"), options).ok());
    CodecTrainRequest request;
    request.dataset = dir.file("ds");
    request.codec = "kmeans";
    request.config_yaml = "codebook_size: 32\n";
    request.options.steps = 25;
    request.options.seed = 3;
    Expected<ModelFile> trained = train_codec_model(request, {});
    REQUIRE_MESSAGE(trained.ok(), (trained.ok() ? "" : trained.error().to_string()));
    REQUIRE(write_model_file(dir.file("m.model"), *trained).ok());
    Expected<ModelFile> read = read_model_file(dir.file("m.model"));
    REQUIRE(read.ok());
    model = std::move(read).value();
    Expected<std::unique_ptr<Codec>> c = codec_from_model(model, dir.file("m.model"));
    REQUIRE(c.ok());
    codec = std::move(c).value();
  }
};

}  // namespace

TEST_CASE("train -> model file -> tokenize -> decode reproduces the cleaned clip roughly") {
  Trained t;
  CHECK(t.model.codec == "kmeans");
  CHECK(t.model.feature_size == 15 * 6);
  CHECK(t.model.joints.front() == "Spine");
  Expected<TokenFile> tokens = tokenize_bvh(t.clip, t.model, *t.codec);
  REQUIRE(tokens.ok());
  CHECK(tokens->frames == 200);
  CHECK(tokens->start_frames.back() == 200 - 64);  // a last window ends at the last frame
  REQUIRE(write_token_file(t.dir.file("a.tokens"), *tokens).ok());
  Expected<TokenFile> back = read_token_file(t.dir.file("a.tokens"));
  REQUIRE(back.ok());
  CHECK(back->tokens == tokens->tokens);
  CHECK(back->start_frames == tokens->start_frames);

  Expected<Bvh> decoded = decode_tokens(*back, t.model, *t.codec);
  REQUIRE(decoded.ok());
  CHECK(decoded->frames == 200);
  DatasetOptions options;
  options.joints = *joint_subset_preset("trinity-upper");
  Expected<CleanedTake> clean = clean_take(t.clip, "", options);
  REQUIRE(clean.ok());
  const LocalPoses a = local_poses_from_channels(*decoded);
  const LocalPoses b = local_poses_from_channels(clean->bvh);
  double total = 0;
  int count = 0;
  for (int f = 0; f < 200; ++f)
    for (int n = 0; n < a.nodes; ++n, ++count) total += a.rotations[a.at(f, n)].angularDistance(b.rotations[b.at(f, n)]);
  const double mean_degrees = total / count * 180.0 / 3.14159265358979;
  CAPTURE(mean_degrees);
  CHECK(mean_degrees < 5.0);  // a coarse codec, but close to the motion it was trained on

  // Decoded motion tokenizes to mostly the same indices.
  REQUIRE(write_bvh(t.dir.file("decoded.bvh"), *decoded).ok());
  Expected<TokenFile> again = tokenize_bvh(t.dir.file("decoded.bvh"), t.model, *t.codec);
  REQUIRE(again.ok());
  REQUIRE(again->tokens.size() == tokens->tokens.size());
  std::size_t same = 0;
  for (std::size_t i = 0; i < tokens->tokens.size(); ++i) same += again->tokens[i] == tokens->tokens[i];
  CHECK(static_cast<double>(same) / static_cast<double>(tokens->tokens.size()) > 0.5);
}

TEST_CASE("tokens of another model, malformed token files and unknown codecs are refused") {
  Trained t;
  Expected<TokenFile> tokens = tokenize_bvh(t.clip, t.model, *t.codec);
  REQUIRE(tokens.ok());
  ModelFile other = t.model;
  other.codec_config = "codebook_size: 16\n";
  CHECK(decode_tokens(*tokens, other, *t.codec).error().message.find("another model") != std::string::npos);
  REQUIRE(write_file_atomically(t.dir.file("bad.tokens"), "{\"format\": \"bvhtok-tokens\", \"version\": 1}").ok());
  CHECK_FALSE(read_token_file(t.dir.file("bad.tokens")).ok());
  TokenFile huge = *tokens;
  huge.frames = 2000000000;  // hostile: decode must not allocate for it
  REQUIRE(write_token_file(t.dir.file("huge.tokens"), huge).ok());
  CHECK(read_token_file(t.dir.file("huge.tokens")).error().message.find("more than the limit of 10000000") != std::string::npos);
  huge.frames = 1000;  // within the limit, but not where the windows end
  REQUIRE(write_token_file(t.dir.file("huge.tokens"), huge).ok());
  CHECK(read_token_file(t.dir.file("huge.tokens")).error().message.find("does not end where the last window ends") != std::string::npos);
  ModelFile unknown = t.model;
  unknown.codec = "no-such-codec";
  Expected<std::unique_ptr<Codec>> none = codec_from_model(unknown, "x.model");
  REQUIRE_FALSE(none.ok());
  CHECK(none.error().message.find("no codec named 'no-such-codec'") != std::string::npos);
  // A clip on another skeleton cannot be tokenized with this model.
  Bvh genea = test::genea_skeleton();
  test::synthesise_smooth_motion(genea, 100, 10.0);
  REQUIRE(write_bvh(t.dir.file("genea.bvh"), genea).ok());
  CHECK_FALSE(tokenize_bvh(t.dir.file("genea.bvh"), t.model, *t.codec).ok());
}

TEST_CASE("codec eval: reconstruction errors, codes used and perplexity on the validation split") {
  Trained t;
  Expected<CodecEvaluation> e = evaluate_codec(t.model, *t.codec, t.dir.file("ds"), "val");
  REQUIRE_MESSAGE(e.ok(), (e.ok() ? "" : e.error().to_string()));
  CHECK(e->windows > 0);
  CHECK(e->joints.size() == 15);
  CHECK(e->mean_angle_degrees > 0.0);
  CHECK(e->mean_angle_degrees < 20.0);
  CHECK(e->position_cm[0] < 1e-9);  // the root is held at its OFFSET: root-aligned
  CHECK(e->codes_used >= 1);
  CHECK(e->codes_used <= 32);
  CHECK(e->perplexity >= 1.0);
  CHECK(e->perplexity <= e->codes_used + 1e-9);
  Expected<CodecEvaluation> train = evaluate_codec(t.model, *t.codec, t.dir.file("ds"), "trn");
  REQUIRE(train.ok());
  CHECK(train->mean_angle_degrees <= e->mean_angle_degrees + 1.0);  // it was fitted on these
  CHECK(evaluation_json(*e).find("\"mean_angle_degrees\"") != std::string::npos);
  CHECK_FALSE(evaluate_codec(t.model, *t.codec, t.dir.file("ds"), "test").ok());
}
