// The model file: round trip, and refusal of truncated, corrupted, foreign and newer files.
#include <doctest/doctest.h>

#include "bvhtok/pipeline/model_file.hpp"
#include "bvhtok/base/files.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "test_support.hpp"

using namespace bvhtok;

namespace {
ModelFile sample_model() {
  ModelFile m;
  m.codec = "kmeans";
  m.codec_config = "codebook_size: 16\nchunk: 4\n";
  m.window_frames = 64;
  m.feature_size = 3;
  m.tokens_per_window = 16;
  m.codebook_size = 16;
  m.dataset_options = R"({"fps":20.0,"window":64})";
  m.joints = {"Spine", "Head"};
  m.skeleton_bvh = "HIERARCHY\nROOT Spine\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n}\nMOTION\nFrames: 0\nFrame Time: 0.05\n";
  m.mean = {0.5f, -1.0f, 2.0f};
  m.std = {1.0f, 0.25f, 3.0f};
  m.state = std::string("\0\1\2state bytes\xff", 16);
  return m;
}
}  // namespace

TEST_CASE("model file round trip keeps every field") {
  test::TempDir dir;
  const std::string path = dir.file("m.bvhtok");
  const ModelFile m = sample_model();
  REQUIRE(write_model_file(path, m).ok());
  Expected<ModelFile> back = read_model_file(path);
  REQUIRE_MESSAGE(back.ok(), (back.ok() ? "" : back.error().to_string()));
  CHECK(back->codec == m.codec);
  CHECK(back->codec_config == m.codec_config);
  CHECK(back->window_frames == 64);
  CHECK(back->feature_size == 3);
  CHECK(back->tokens_per_window == 16);
  CHECK(back->codebook_size == 16);
  CHECK(back->dataset_options == m.dataset_options);
  CHECK(back->joints == m.joints);
  CHECK(back->skeleton_bvh == m.skeleton_bvh);
  CHECK(back->mean == m.mean);
  CHECK(back->std == m.std);
  CHECK(back->state == m.state);
}

TEST_CASE("truncated, corrupted, foreign and newer model files are refused, never crash") {
  test::TempDir dir;
  const std::string path = dir.file("m.bvhtok");
  REQUIRE(write_model_file(path, sample_model()).ok());
  std::string bytes;
  REQUIRE(read_file(path, bytes).ok());
  // Every truncation.
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    REQUIRE(write_file_atomically(dir.file("cut"), bytes.substr(0, n)).ok());
    Expected<ModelFile> cut = read_model_file(dir.file("cut"));
    REQUIRE_FALSE(cut.ok());
    CHECK(cut.error().file == dir.file("cut"));
  }
  // Every single flipped byte after the magic.
  for (std::size_t i = 8; i < bytes.size(); ++i) {
    std::string flipped = bytes;
    flipped[i] = static_cast<char>(flipped[i] ^ 0x5a);
    REQUIRE(write_file_atomically(dir.file("flip"), flipped).ok());
    REQUIRE_FALSE(read_model_file(dir.file("flip")).ok());
  }
  std::string corrupted = bytes;
  corrupted[bytes.size() / 2] ^= 1;
  REQUIRE(write_file_atomically(dir.file("bad"), corrupted).ok());
  CHECK(read_model_file(dir.file("bad")).error().message.find("checksum") != std::string::npos);
  // A BVH is not a model file.
  Expected<ModelFile> foreign = read_model_file(std::string(BVHTOK_TEST_CORPUS) + "/accept/crlf.bvh");
  REQUIRE_FALSE(foreign.ok());
  CHECK(foreign.error().message.find("not a bvhtok model file") != std::string::npos);
  // A newer version is named as such.
  std::string newer = bytes;
  newer[8] = 9;
  REQUIRE(write_file_atomically(dir.file("newer"), newer).ok());
  CHECK(read_model_file(dir.file("newer")).error().message.find("version 9 is newer") != std::string::npos);
  CHECK_FALSE(read_model_file(dir.file("missing")).ok());
}

TEST_CASE("model file token streams: written and read back; streams that disagree with the header are refused") {
  test::TempDir dir;
  ModelFile m = sample_model();
  m.tokens_per_window = 48;
  m.codebook_size = 16;
  m.streams = {{"layer 1", 16, 16}, {"layer 2", 16, 16}, {"layer 3", 8, 16}};
  REQUIRE(write_model_file(dir.file("r.model"), m).ok());
  Expected<ModelFile> back = read_model_file(dir.file("r.model"));
  REQUIRE_MESSAGE(back.ok(), (back.ok() ? "" : back.error().to_string()));
  CHECK(back->streams == m.streams);
  const ModelFile single = sample_model();  // no streams given: one stream of the header's shape
  REQUIRE(write_model_file(dir.file("s.model"), single).ok());
  CHECK(read_model_file(dir.file("s.model"))->streams == single_stream(16, 16));

  auto refused = [&](TokenStreams streams, const std::string& why) {
    ModelFile bad = m;
    bad.streams = std::move(streams);
    REQUIRE(write_model_file(dir.file("bad.model"), bad).ok());
    Expected<ModelFile> read = read_model_file(dir.file("bad.model"));
    REQUIRE_FALSE(read.ok());
    CHECK(read.error().to_string().find(dir.file("bad.model")) != std::string::npos);
    CHECK(read.error().message.find(why) != std::string::npos);
  };
  refused({{"layer 1", 16, 16}, {"layer 2", 16, 16}}, "the streams hold 32 tokens per window, the header says 48");
  refused({{"layer 1", 32, 16}, {"layer 2", 16, 16}, {"layer 3", 8, 16}}, "the largest stream's codebook is 32");
  // 4096 streams of 2^20 tokens add up past an int: refused as soon as they pass the header's count.
  refused(TokenStreams(4096, TokenStream{"huge", 16, 1 << 20}), "more than the 48 tokens per window");
}
