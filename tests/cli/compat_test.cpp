// Files written by an earlier bvhtok still load and give the same results: the model, token, prior and
// FGD files in tests/data/compat were written by commit 14e8fdd (before the module reorganisation;
// tests/data/compat/README.md says how), with what that commit's program printed and wrote from them.
#include <doctest/doctest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "bvhtok/base/files.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "test_support.hpp"

using namespace bvhtok;

#ifdef BVHTOK_WITH_TORCH
namespace {

std::string compat(const std::string& name) { return std::string(BVHTOK_TEST_DATA) + "/compat/" + name; }
std::string repo(const std::string& name) { return std::string(BVHTOK_REPO_DATA) + "/" + name; }

// The largest difference of two BVH clips' channel values (and that they have one shape).
double max_difference(const std::string& a_path, const std::string& b_path) {
  Expected<Bvh> a = read_bvh(a_path), b = read_bvh(b_path);
  REQUIRE_MESSAGE(a.ok(), (a.ok() ? "" : a.error().to_string()));
  REQUIRE_MESSAGE(b.ok(), (b.ok() ? "" : b.error().to_string()));
  REQUIRE(a->frames == b->frames);
  REQUIRE(a->values.size() == b->values.size());
  double worst = 0;
  for (std::size_t i = 0; i < a->values.size(); ++i) worst = std::max(worst, std::abs(a->values[i] - b->values[i]));
  return worst;
}

std::string text_of(const std::string& path) {
  std::string text;
  REQUIRE(read_file(path, text).ok());
  return text;
}

}  // namespace

TEST_CASE("an old model and token file: tokenize gives the same tokens, decode the same motion") {
  test::TempDir dir;
  test::CliRun r = test::run_bvhtok("", "tokenize " + repo("takes/trn/bvh/demo_000.bvh") + " --model " + compat("demo.model") +
                                            " -o " + dir.file("t.tokens"));
  REQUIRE_MESSAGE(r.code == 0, r.output);
  const nlohmann::json now = nlohmann::json::parse(text_of(dir.file("t.tokens")));
  const nlohmann::json then = nlohmann::json::parse(text_of(compat("demo_000.tokens")));
  CHECK(now.at("tokens") == then.at("tokens"));
  CHECK(now.at("model_id") == then.at("model_id"));
  r = test::run_bvhtok("", "decode " + compat("demo_000.tokens") + " --model " + compat("demo.model") + " -o " + dir.file("d.bvh"));
  REQUIRE_MESSAGE(r.code == 0, r.output);
  CHECK(max_difference(dir.file("d.bvh"), compat("demo_000_decoded.bvh")) < 1e-3);
}

TEST_CASE("an old prior file: generate with the same seed gives the same gestures") {
  test::TempDir dir;
  const test::CliRun r = test::run_bvhtok(
      "", "generate --codec " + compat("demo.model") + " --prior " + compat("demo.prior") + " --audio " +
              repo("takes/val/wav/demo_001.wav") + " --transcript " + repo("takes/val/tsv/demo_001.tsv") + " --seed 1 -o " +
              dir.file("g.bvh"));
  REQUIRE_MESSAGE(r.code == 0, r.output);
  CHECK(max_difference(dir.file("g.bvh"), compat("generated.bvh")) < 1e-3);
}

TEST_CASE("an old FGD model file: the same FGD of the same clips") {
  test::TempDir dir;
  const test::CliRun r = test::run_bvhtok("", "eval " + compat("demo_000_decoded.bvh") + " --reference " + repo("takes") + " --fgd " +
                                                  compat("demo.fgd") + " --json " + dir.file("fgd.json"));
  REQUIRE_MESSAGE(r.code == 0, r.output);
  const nlohmann::json now = nlohmann::json::parse(text_of(dir.file("fgd.json")));
  const nlohmann::json then = nlohmann::json::parse(text_of(compat("fgd.json")));
  REQUIRE(then.at("fgd").size() == 1);
  for (const auto& [chunk, value] : then.at("fgd").items())
    CHECK(now.at("fgd").at(chunk).get<double>() == doctest::Approx(value.get<double>()).epsilon(1e-6));
  CHECK(now.at("inputs").at(0).at("jerk").get<double>() == doctest::Approx(then.at("inputs").at(0).at("jerk").get<double>()));
}
#endif
