// Windows straight from clips: every n-th window held out, or each clip's tail held out in time.
#include <doctest/doctest.h>

#include "bvhtok/motion/clip_windows.hpp"
#include "test_support.hpp"

using namespace bvhtok;

namespace {
DatasetOptions trinity_upper() {
  DatasetOptions options;
  options.joints = *joint_subset_preset("trinity-upper");
  return options;
}
}  // namespace

TEST_CASE("a clip's last 20 % held out: training windows every 4 frames before it, held-out ones every 10 after it") {
  const std::string clip = test::shared_file("gesticulator_demo/gen_motion.bvh");  // 520 frames at 20 fps
  const DatasetOptions options = trinity_upper();
  Expected<CleanedFeatures> clean = clean_features(clip, options);
  REQUIRE(clean.ok());
  Expected<DatasetWindows> w = windows_from_clips({clip}, options, TimeSplit{});
  REQUIRE_MESSAGE(w.ok(), (w.ok() ? "" : w.error().to_string()));
  const long long frames = clean->frames, boundary = frames - std::llround(0.2 * frames);
  CHECK(w->train_count == static_cast<std::size_t>((boundary - 64) / 4 + 1));
  REQUIRE(frames - boundary >= 64);
  REQUIRE(w->validation_count == static_cast<std::size_t>((frames - boundary - 64) / 10 + 1));
  // The first held-out window is the clip from the boundary on, normalised with the training statistics.
  const std::size_t p = static_cast<std::size_t>(w->features);
  for (std::size_t k = 0; k < p; ++k) {
    const float raw = clean->features[static_cast<std::size_t>(boundary) * p + k];
    CHECK(w->validation[k] == doctest::Approx((raw - w->mean[k]) / w->std[k]).epsilon(1e-5));
  }
  // Training windows end before the boundary: the last one starts at most 64 frames before it.
  const std::size_t last = (w->train_count - 1) * 64 * p;
  const std::size_t start = static_cast<std::size_t>((boundary - 64) / 4 * 4);
  CHECK(w->train[last] == doctest::Approx((clean->features[start * p] - w->mean[0]) / w->std[0]).epsilon(1e-5));

  CHECK_FALSE(windows_from_clips({clip}, options, TimeSplit{1.0, 4, 10}).ok());
  CHECK_FALSE(windows_from_clips({clip}, options, TimeSplit{0.2, 0, 10}).ok());
  Expected<DatasetWindows> none_held = windows_from_clips({clip}, options, TimeSplit{0.0, 4, 10});
  REQUIRE(none_held.ok());
  CHECK(none_held->validation_count == 0);
  // A clip whose tail is shorter than a window gives training windows only.
  Expected<DatasetWindows> short_clip = windows_from_clips({test::shared_file("naogestures_trinity/rand_21.bvh")}, options, TimeSplit{});
  REQUIRE(short_clip.ok());
  CHECK(short_clip->validation_count == 0);
  CHECK(short_clip->train_count == (160 - 64) / 4 + 1);
}
