// The plugin registry: loading the example codec, refusing wrong versions and foreign libraries,
// and the codec interface exercised end to end through the example.
#include <doctest/doctest.h>

#include <filesystem>
#include <random>
#include <sstream>

#include "bvhtok/plugins/registry.hpp"
#include "test_support.hpp"

using namespace bvhtok;

namespace {

// Windows of smooth SYNTHETIC signals: (n, 64, 12), a few prototype curves with noise.
Tensor synthetic_windows(int n, unsigned seed) {
  Tensor t = Tensor::floats({n, 64, 12});
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 0.02f);
  std::uniform_int_distribution<int> prototype(0, 3);
  for (int w = 0; w < n; ++w) {
    const int k = prototype(rng);
    for (int f = 0; f < 64; ++f)
      for (int p = 0; p < 12; ++p)
        t.f32[static_cast<std::size_t>((w * 64 + f) * 12 + p)] =
            static_cast<float>(std::sin(0.05 * f * (k + 1) + p)) + noise(rng);
  }
  return t;
}

double mean_abs_difference(const Tensor& a, const Tensor& b) {
  double sum = 0;
  for (std::size_t i = 0; i < a.f32.size(); ++i) sum += std::abs(a.f32[i] - b.f32[i]);
  return sum / static_cast<double>(a.f32.size());
}

}  // namespace

TEST_CASE("the example kmeans plugin loads, and its codec trains, encodes, decodes, saves and loads") {
  Registry& registry = Registry::instance();
  if (!registry.find_codec("kmeans"))  // another test case may have loaded it already
    REQUIRE_MESSAGE(registry.load_plugin(BVHTOK_KMEANS_PLUGIN).ok(), BVHTOK_KMEANS_PLUGIN);
  const CodecEntry* entry = registry.find_codec("kmeans");
  REQUIRE(entry != nullptr);
  CHECK(entry->origin == BVHTOK_KMEANS_PLUGIN);
  // The same library file again (under its path or a link to it) is loaded once: nothing changes.
  const std::size_t count = registry.codecs().size();
  CHECK(registry.load_plugin(BVHTOK_KMEANS_PLUGIN).ok());
  CHECK(registry.codecs().size() == count);
  // A copy of it (another file) would register "kmeans" twice: refused, registry unchanged, and the
  // copy is unloaded without taking the first one's code with it (this once crashed).
  const test::TempDir scratch;
  const std::string copy_path = scratch.file("copy_of_kmeans.so");
  std::filesystem::copy_file(BVHTOK_KMEANS_PLUGIN, copy_path);
  Status twice = registry.load_plugin(copy_path);
  REQUIRE_FALSE(twice.ok());
  CHECK(twice.error().message.find("already provides") != std::string::npos);
  CHECK(registry.codecs().size() == count);

  Expected<std::unique_ptr<Codec>> codec = entry->create("codebook_size: 16\nchunk: 4\n", {64, 12, {}, {}});
  REQUIRE(codec.ok());
  CHECK((*codec)->tokens_per_window() == 16);
  CHECK((*codec)->codebook_size() == 16);
  const Tensor train = synthetic_windows(200, 1);
  std::vector<double> errors;
  TrainOptions options;
  options.steps = 20;
  options.seed = 7;
  Status trained = (*codec)->train({train.view(), Tensor::floats({0, 64, 12}).view()}, options,
                                   [&](const CodecTrainProgress& p) { errors.push_back(p.reconstruction); });
  REQUIRE(trained.ok());
  REQUIRE(errors.size() == 20);
  CHECK(errors.back() <= errors.front());
  Expected<Tensor> tokens = (*codec)->encode(train.view());
  REQUIRE(tokens.ok());
  CHECK(tokens->shape == std::vector<std::int64_t>{200, 16});
  for (std::int32_t t : tokens->i32) REQUIRE((t >= 0 && t < 16));
  Expected<Tensor> decoded = (*codec)->decode(tokens->view());
  REQUIRE(decoded.ok());
  CHECK(decoded->shape == std::vector<std::int64_t>{200, 64, 12});
  CHECK(mean_abs_difference(*decoded, train) < 0.2);  // the signals have amplitude ~0.7

  // save -> load into a fresh codec gives identical outputs.
  std::stringstream state;
  REQUIRE((*codec)->save(state).ok());
  Expected<std::unique_ptr<Codec>> copy = entry->create((*codec)->config_yaml(), {64, 12, {}, {}});
  REQUIRE(copy.ok());
  REQUIRE((*copy)->load(state).ok());
  CHECK((*copy)->encode(train.view())->i32 == tokens->i32);
  CHECK((*copy)->decode(tokens->view())->f32 == decoded->f32);

  // Bad input is an error, not a crash.
  CHECK_FALSE((*codec)->encode(Tensor::floats({2, 32, 12}).view()).ok());
  Tensor bad = Tensor::ints({1, 16});
  bad.i32[3] = 99;
  CHECK_FALSE((*codec)->decode(bad.view()).ok());
  CHECK_FALSE(entry->create("colours: 3\n", {64, 12, {}, {}}).ok());
  CHECK_FALSE(entry->create("", {30, 12, {}, {}}).ok());  // 30 frames is not a multiple of the chunk
}

TEST_CASE("plugins with another interface version, foreign libraries and missing files are refused") {
  Registry& registry = Registry::instance();
  Status wrong = registry.load_plugin(BVHTOK_WRONG_VERSION_PLUGIN);
  REQUIRE_FALSE(wrong.ok());
  CHECK(wrong.error().file == BVHTOK_WRONG_VERSION_PLUGIN);
  CHECK(wrong.error().message.find("built for interface version " + std::to_string(kPluginInterfaceVersion + 98) +
                                   "; this bvhtok has version " + std::to_string(kPluginInterfaceVersion)) !=
        std::string::npos);
  Status foreign = registry.load_plugin(BVHTOK_NOT_A_PLUGIN);
  REQUIRE_FALSE(foreign.ok());
  CHECK(foreign.error().message.find("not a bvhtok plugin") != std::string::npos);
  Status missing = registry.load_plugin("/nonexistent/libplugin.so");
  REQUIRE_FALSE(missing.ok());
  CHECK(missing.error().message.find("cannot load plugin") != std::string::npos);
  CHECK(registry.load_plugin_directories("/nonexistent:").ok());  // missing directories are skipped
}

TEST_CASE("tensors describe themselves") {
  const Tensor t = Tensor::floats({2, 3});
  CHECK(t.view().numel() == 6);
  CHECK(t.view().describe() == "(2, 3) float32");
  CHECK(Tensor::ints({4}).view().describe() == "(4) int32");
}
