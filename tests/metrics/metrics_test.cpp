// Gesture metrics (bvhtok::metrics) on constructed motion whose answers are known, and `bvhtok eval`.
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "bvhtok/audio/audio.hpp"
#include "bvhtok/metrics/beats.hpp"
#include "bvhtok/metrics/metrics.hpp"
#include "test_support.hpp"

namespace {

using namespace bvhtok;
using namespace bvhtok::metrics;

constexpr double kPi = 3.14159265358979323846;

// A clip of `joints` joints whose joint j follows position(f, j).
template <class F>
JointPositions make_clip(int frames, int joints, double fps, F position) {
  JointPositions clip;
  clip.frames = frames;
  clip.joints = joints;
  clip.fps = fps;
  for (int j = 0; j < joints; ++j) clip.names.push_back("j" + std::to_string(j));
  for (int f = 0; f < frames; ++f)
    for (int j = 0; j < joints; ++j) clip.positions.push_back(position(f, j));
  return clip;
}

// A circle of radius 10 at 0.5 Hz: constant speed, acceleration and jerk norms.
JointPositions circle(int frames, double fps) {
  return make_clip(frames, 2, fps, [fps](int f, int j) {
    const double w = 2 * kPi * 0.5, t = f / fps;
    return Eigen::Vector3d(10 * std::cos(w * t), 10 * std::sin(w * t), 5.0 * j);
  });
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("constant velocity: zero jerk and zero acceleration") {
  const JointPositions clip = make_clip(50, 3, 20.0, [](int f, int j) {
    return Eigen::Vector3d(1.0 + j + 2.5 * f, -3.0 * f, 0.5 * j * f);
  });
  const DerivativeStats a = acceleration(clip), jk = jerk(clip);
  CHECK(a.mean == doctest::Approx(0.0).epsilon(1e-9));
  CHECK(jk.mean == doctest::Approx(0.0).epsilon(1e-9));
  CHECK(a.samples == 48);
  CHECK(jk.samples == 47);
  REQUIRE(jk.per_joint.size() == 3);
  for (double v : jk.per_joint) CHECK(std::abs(v) < 1e-6);
  // Speed of joint 0: |(2.5, -3, 0)| * 20 units/s.
  const DerivativeStats v = derivative_stats(clip, 1);
  CHECK(v.per_joint[0] == doctest::Approx(std::sqrt(2.5 * 2.5 + 9.0) * 20.0));
}

TEST_CASE("constant acceleration: the known acceleration and zero jerk") {
  const double fps = 30.0;
  const Eigen::Vector3d accel(1.0, 2.0, 2.0);  // norm 3 units/s^2
  const JointPositions clip = make_clip(90, 2, fps, [&](int f, int j) -> Eigen::Vector3d {
    const double t = f / fps;
    return Eigen::Vector3d(j, 0, 0) + Eigen::Vector3d(4, 0, -1) * t + 0.5 * accel * t * t;
  });
  CHECK(acceleration(clip).mean == doctest::Approx(3.0).epsilon(1e-6));
  CHECK(acceleration(clip).per_joint[1] == doctest::Approx(3.0).epsilon(1e-6));
  CHECK(std::abs(jerk(clip).mean) < 1e-4);
  CHECK_THROWS_AS(derivative_stats(clip, 4), std::invalid_argument);
}

TEST_CASE("too short clips give zero samples") {
  const JointPositions clip = make_clip(3, 1, 20.0, [](int f, int) { return Eigen::Vector3d(f * f, 0, 0); });
  CHECK(jerk(clip).samples == 0);
  CHECK(jerk(clip).mean == 0.0);
  CHECK(acceleration(clip).samples == 1);
}

TEST_CASE("Hellinger distance: identical 0, disjoint 1") {
  CHECK(hellinger_distance({1, 2, 3, 0}, {1, 2, 3, 0}) == doctest::Approx(0.0));
  CHECK(hellinger_distance({1, 2, 3, 0}, {10, 20, 30, 0}) == doctest::Approx(0.0));  // normalised first
  CHECK(hellinger_distance({1, 1, 0, 0}, {0, 0, 5, 1}) == doctest::Approx(1.0));
  CHECK(hellinger_distance({1, 0}, {1, 1}) == doctest::Approx(std::sqrt(1.0 - std::sqrt(0.5))));
  CHECK(std::isnan(hellinger_distance({0, 0}, {1, 1})));
  CHECK_THROWS_AS(hellinger_distance({1}, {1, 1}), std::invalid_argument);
}

TEST_CASE("speed histograms: bins, overflow into the last bin, pooled clips") {
  // Joint 0 moves 1 unit per frame at 10 fps (10 units/s), joint 1 at 100 units/s (over max 50).
  const JointPositions clip = make_clip(11, 2, 10.0, [](int f, int j) { return Eigen::Vector3d(j == 0 ? f : 10.0 * f, 0, 0); });
  Histogram h(HistogramOptions{5, 50.0});  // bins of 10 units/s
  accumulate(h, clip, 1);
  CHECK(h.counts == std::vector<double>{0, 10, 0, 0, 10});
  CHECK(h.probabilities() == std::vector<double>{0, 0.5, 0, 0, 0.5});
  accumulate(h, clip, 1);
  CHECK(h.counts[1] == 20);
  Histogram same(HistogramOptions{5, 50.0});
  accumulate(same, clip, 1);
  CHECK(hellinger_distance(h.counts, same.counts) == doctest::Approx(0.0));
  CHECK_THROWS_AS(Histogram(HistogramOptions{0, 1.0}), std::invalid_argument);
}

TEST_CASE("bins_for_motion: the 99th percentile rounded up to 1, 2, 2.5 or 5 x 10^k, in any units") {
  // Joint j moves at (j + 1) units/s, j = 0 .. 99: the 99th percentile is 99 units/s.
  auto speeds = [](double scale) {
    return make_clip(11, 100, 10.0, [scale](int f, int j) { return Eigen::Vector3d(scale * (j + 1) * f / 10.0, 0, 0); });
  };
  const JointPositions cm = speeds(1), metres = speeds(0.01), faster = speeds(1.3);
  CHECK(bins_for_motion({&cm}, 1).max == doctest::Approx(100));
  CHECK(bins_for_motion({&cm}, 1).bins == 50);
  CHECK(bins_for_motion({&metres}, 1).max == doctest::Approx(1));
  CHECK(bins_for_motion({&faster}, 1).max == doctest::Approx(200));  // 128.7 -> 200
  CHECK(bins_for_motion({&cm}, 1, 20, 0.2).max == doctest::Approx(25));  // 20 -> 25
  CHECK(bins_for_motion({&cm}, 1, 20, 0.2).bins == 20);
  CHECK(bins_for_motion({&cm, &faster}, 1, 50, 0.25).max == doctest::Approx(50));  // pooled: 200 values, the 50th is 28.6
  CHECK(bins_for_motion({&cm}, 2).max == 1);  // constant velocity: no acceleration
  CHECK(bins_for_motion({}, 1).max == 1);
  CHECK_THROWS_AS(bins_for_motion({&cm}, 4), std::invalid_argument);
  CHECK_THROWS_AS(bins_for_motion({&cm}, 1, 0), std::invalid_argument);
  CHECK_THROWS_AS(bins_for_motion({&cm}, 1, 50, 0), std::invalid_argument);
}

TEST_CASE("seam jerk ratio: a step at every seam is > 1, smooth motion about 1") {
  const double fps = 20.0;
  const SeamRatio smooth = seam_jerk_ratio(circle(400, fps), 10);
  CHECK(smooth.ratio == doctest::Approx(1.0).epsilon(1e-6));
  CHECK(smooth.seam_samples > 0);
  CHECK(smooth.other_samples > 0);
  // Seam spacing 54 (e.g. 64-frame windows every 54): the same.
  CHECK(seam_jerk_ratio(circle(400, fps), 54).ratio == doctest::Approx(1.0).epsilon(1e-6));
  const JointPositions base = circle(400, fps);
  const JointPositions stepped = make_clip(400, 2, fps, [&](int f, int j) -> Eigen::Vector3d {
    return base.at(f, j) + Eigen::Vector3d(0.5 * (f / 10), 0, 0);  // a 0.5-unit jump before frames 10, 20, ...
  });
  CHECK(seam_jerk_ratio(stepped, 10).ratio > 2.0);
  // Near-seam samples with spacing 10: t in {s-4 .. s} for s = 10, 20, ...
  const JointPositions short_clip = circle(24, fps);  // jerk samples 0..20, seams at 10 and 20
  const SeamRatio s = seam_jerk_ratio(short_clip, 10);
  CHECK(s.seam_samples == 10);  // 6..10 and 16..20
  CHECK(s.other_samples == 11);
  CHECK_THROWS_AS(seam_jerk_ratio(short_clip, 0), std::invalid_argument);
  // A first seam elsewhere (bvhtok generate --stitch paper: 64, 118, ...): only the jumps there count.
  const JointPositions offset_steps = make_clip(400, 2, fps, [&](int f, int j) -> Eigen::Vector3d {
    return base.at(f, j) + Eigen::Vector3d(f >= 64 ? 0.5 * (1 + (f - 64) / 54) : 0.0, 0, 0);
  });
  CHECK(seam_jerk_ratio(offset_steps, 54, 64).ratio > 2.0);
  CHECK(seam_jerk_ratio(offset_steps, 54).ratio < seam_jerk_ratio(offset_steps, 54, 64).ratio);
  const SeamRatio at = seam_jerk_ratio_at(short_clip, {20, 10, 99, 0});
  CHECK(at.seam_samples == s.seam_samples);
  CHECK(at.ratio == doctest::Approx(s.ratio));
  CHECK_THROWS_AS(seam_jerk_ratio(short_clip, 10, -1), std::invalid_argument);
}

TEST_CASE("diversity: identical clips 0, shifted clips the shift") {
  const JointPositions a = circle(100, 20.0);
  const JointPositions b = make_clip(80, 2, 20.0, [&](int f, int j) -> Eigen::Vector3d {
    return a.at(f, j) + Eigen::Vector3d(3, 4, 0);
  });
  CHECK(diversity({&a, &a}) == doctest::Approx(0.0));
  CHECK(diversity({&a, &b}) == doctest::Approx(5.0));             // trimmed to 80 frames
  CHECK(diversity({&a, &a, &b}) == doctest::Approx(10.0 / 3.0));  // pairs: 0, 5, 5
  CHECK(std::isnan(diversity({&a})));
}

namespace {

// 10 s of 16 kHz silence with a short 1 kHz click (20 ms, decaying) at each time of `clicks` (seconds).
Audio clicks_audio(const std::vector<double>& clicks) {
  Audio audio;
  audio.sample_rate = 16000;
  audio.samples.assign(160000, 0.0f);
  for (double c : clicks) {
    const int start = static_cast<int>(std::lround(c * 16000));
    for (int i = 0; i < 320 && start + i < 160000; ++i)
      audio.samples[static_cast<std::size_t>(start + i)] =
          static_cast<float>(0.8 * std::exp(-i / 80.0) * std::sin(2 * kPi * 1000.0 * i / 16000.0));
  }
  return audio;
}

}  // namespace

TEST_CASE("beat alignment: motion beats at the clicks score about 1, far-off beats low") {
  // 200 frames at 20 fps of x = 10 sin(2 pi f / 40): the speed is lowest at frames 10, 30, ..., 190.
  const JointPositions clip = make_clip(200, 2, 20.0, [](int f, int j) {
    return Eigen::Vector3d(10 * std::sin(2 * kPi * f / 40.0), j, 0);
  });
  const std::vector<int> beats = motion_beats(clip);
  REQUIRE(beats.size() == 10);
  for (std::size_t k = 0; k < beats.size(); ++k) CHECK(beats[k] == 10 + 20 * static_cast<int>(k));

  std::vector<double> on_beat;
  for (int k = 0; k < 10; ++k) {
    on_beat.push_back(0.5 + k);  // frames 10, 30, ...
  }
  const test::TempDir dir;
  const std::string wav = dir.file("clicks.wav");
  REQUIRE(write_wav(wav, clicks_audio(on_beat)).ok());
  Expected<Audio> audio = read_audio_at(wav);
  REQUIRE(audio.ok());
  const std::vector<double> onsets = audio_onsets(*audio);
  REQUIRE(onsets.size() == 10);
  for (std::size_t k = 0; k < onsets.size(); ++k) CHECK(std::abs(onsets[k] - on_beat[k]) < 0.03);
  CHECK(beat_alignment(beats, clip.fps, onsets) > 0.98);

  std::vector<double> far;
  for (double t : on_beat) far.push_back(t + 0.5);  // every onset 10 frames from every beat
  CHECK(beat_alignment(beats, clip.fps, far) < 0.01);
  const std::vector<double> far_onsets = audio_onsets(clicks_audio(far));
  CHECK(beat_alignment(beats, clip.fps, far_onsets) < 0.05);
  CHECK(std::isnan(beat_alignment({}, 20.0, onsets)));
  CHECK(std::isnan(beat_alignment(beats, 20.0, {})));
  // Silence: no onsets.
  CHECK(audio_onsets(clicks_audio({})).empty());
}

TEST_CASE("joint_positions keeps the joints, not the End Sites") {
  Expected<Bvh> bvh = read_bvh(std::string(BVHTOK_REPO_DATA) + "/takes/trn/bvh/demo_000.bvh");
  REQUIRE(bvh.ok());
  const JointPositions clip = joint_positions(*bvh);
  CHECK(clip.frames == bvh->frames);
  CHECK(clip.joints == bvh->skeleton.joint_count());
  CHECK(clip.fps == doctest::Approx(20.0));
  CHECK(diversity({&clip, &clip}) == 0.0);
}

TEST_CASE("bvhtok eval: table and JSON on the demo take; bad input exits 1 naming file:line") {
  const std::string bvh = std::string(BVHTOK_REPO_DATA) + "/takes/trn/bvh/demo_000.bvh";
  const std::string wav = std::string(BVHTOK_REPO_DATA) + "/takes/trn/wav/demo_000.wav";
  const test::TempDir dir;
  const std::string json_path = dir.file("eval.json");
  const test::CliRun r = test::run_bvhtok("", "eval " + bvh + " " + bvh + " --reference " + bvh + " --audio " + wav +
                                                  " --seam-every 54 --json " + json_path);
  INFO(r.output);
  REQUIRE(r.code == 0);
  CHECK(r.output.find("jerk") != std::string::npos);
  CHECK(r.output.find("diversity") != std::string::npos);
  const nlohmann::json report = nlohmann::json::parse(read_text(json_path));
  REQUIRE(report["inputs"].size() == 2);
  const nlohmann::json& first = report["inputs"][0];
  CHECK(first["jerk"].get<double>() > 0);
  CHECK(first["acceleration"].get<double>() > 0);
  CHECK(first["velocity_hellinger"].get<double>() == doctest::Approx(0.0));
  CHECK(first["acceleration_hellinger"].get<double>() == doctest::Approx(0.0));
  CHECK(first["beat_alignment"].is_number());
  CHECK(first["seam_jerk_ratio"].is_number());
  CHECK(report["diversity"].get<double>() == 0.0);
  CHECK(report["audio"]["onsets"].get<int>() > 0);

  const std::string bad = dir.file("bad.bvh");
  std::ofstream(bad) << "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 zero\n";
  const test::CliRun b = test::run_bvhtok("", "eval " + bad);
  CHECK(b.code == 1);
  CHECK(b.output.find(bad + ":4:") != std::string::npos);
  CHECK(test::run_bvhtok("", "eval " + bvh + " --audio " + dir.file("missing.wav")).code == 1);
  CHECK(test::run_bvhtok("", "eval").code == 2);
  CHECK(test::run_bvhtok("", "eval " + bvh + " --json " + dir.file("no/such/dir/x.json")).code == 3);
  const test::CliRun help = test::run_bvhtok("", "eval --help");
  CHECK(help.code == 0);
  CHECK(help.output.find("Examples") != std::string::npos);
  CHECK(test::run_bvhtok("", "codec eval --help").code == 0);  // the codec's eval is still there
}
