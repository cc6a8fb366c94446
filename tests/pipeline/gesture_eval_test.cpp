// bvhtok eval's pipeline in the library: the report's figures are the metrics' own, its JSON has
// every documented field, and bad clips are refused naming the file.
#include <doctest/doctest.h>

#include <nlohmann/json.hpp>

#include <cmath>

#include "bvhtok/metrics/metrics.hpp"
#include "bvhtok/motion/resample.hpp"
#include "bvhtok/pipeline/gesture_eval.hpp"
#include "bvhtok/skeleton/bvh_writer.hpp"
#include "bvhtok/skeleton/joint_subset.hpp"
#include "test_support.hpp"

using namespace bvhtok;

namespace {
const std::string kTake = std::string(BVHTOK_REPO_DATA) + "/takes/trn/bvh/demo_000.bvh";
const std::string kOther = std::string(BVHTOK_REPO_DATA) + "/takes/val/bvh/demo_001.bvh";
}  // namespace

TEST_CASE("evaluate_gestures: jerk, Hellinger distances, seams and diversity are the metrics' own figures") {
  GestureEvalRequest request;
  request.inputs = {kTake, kOther};
  request.references = {kOther};
  request.seam_every = 10;
  Expected<GestureEvalReport> report = evaluate_gestures(request);
  REQUIRE_MESSAGE(report.ok(), (report.ok() ? "" : report.error().to_string()));
  REQUIRE(report->inputs.size() == 2);
  Expected<Bvh> take = read_bvh(kTake);
  REQUIRE(take.ok());
  const metrics::JointPositions clip = metrics::joint_positions(*take);
  const GestureClipResult& first = report->inputs[0];
  CHECK(first.file == kTake);
  CHECK(first.jerk.mean == doctest::Approx(metrics::jerk(clip).mean));
  CHECK(first.acceleration.mean == doctest::Approx(metrics::acceleration(clip).mean));
  REQUIRE(first.seam.has_value());
  CHECK(first.seam->ratio == doctest::Approx(metrics::seam_jerk_ratio(clip, 10).ratio));
  REQUIRE(first.velocity_hellinger.has_value());
  CHECK(*first.velocity_hellinger > 0);
  // The reference against itself: distance 0.
  CHECK(*report->inputs[1].velocity_hellinger == doctest::Approx(0).epsilon(1e-12));
  REQUIRE(report->diversity.has_value());
  CHECK(*report->diversity > 0);
  CHECK_FALSE(first.beat_alignment.has_value());

  const nlohmann::json json = nlohmann::json::parse(gesture_report_json(request, *report));
  for (const char* key : {"units", "options", "references", "inputs", "diversity"}) CHECK(json.contains(key));
  CHECK_FALSE(json.contains("fgd"));
  CHECK(json["inputs"][0]["jerk"].get<double>() == doctest::Approx(first.jerk.mean));
  CHECK(json["inputs"][0]["seam_jerk_ratio"].get<double>() == doctest::Approx(first.seam->ratio));
  CHECK(json["options"]["seam_first"] == 10);
  const std::vector<preview::Chart> charts = gesture_report_charts(request, *report);
  REQUIRE(charts.size() == 3);
  CHECK(charts[0].series.size() == 3);  // two inputs and the reference
  CHECK(charts[2].categories == clip.names);
}

TEST_CASE("evaluate_gestures refuses a clip too short for jerk and clips of different skeletons, naming the file") {
  test::TempDir dir;
  Expected<Bvh> take = read_bvh(kTake);
  REQUIRE(take.ok());
  Bvh short_clip = *take;
  short_clip.frames = 3;
  short_clip.values.resize(static_cast<std::size_t>(3 * short_clip.skeleton.channel_count()));
  REQUIRE(write_bvh(dir.file("short.bvh"), short_clip).ok());
  GestureEvalRequest request;
  request.inputs = {kTake, dir.file("short.bvh")};
  Expected<GestureEvalReport> report = evaluate_gestures(request);
  REQUIRE_FALSE(report.ok());
  CHECK(report.error().file == dir.file("short.bvh"));
  CHECK(report.error().message.find("at least 4") != std::string::npos);

  Bvh other = test::genea_skeleton();
  test::synthesise_smooth_motion(other, 20, 10);
  REQUIRE(write_bvh(dir.file("genea.bvh"), other).ok());
  // References are pooled: they must share one joint set.
  request.inputs = {kTake};
  request.references = {kTake, dir.file("genea.bvh")};
  report = evaluate_gestures(request);
  REQUIRE_FALSE(report.ok());
  CHECK(report.error().file == dir.file("genea.bvh"));
  CHECK(report.error().message.find("references are pooled, so give references of one skeleton") != std::string::npos);
  // An input sharing no joint name with the references cannot be compared.
  request.inputs = {dir.file("genea.bvh")};
  request.references = {kTake};
  report = evaluate_gestures(request);
  REQUIRE_FALSE(report.ok());
  CHECK(report.error().message.find("shares no joint (by name) with the references") != std::string::npos);
  CHECK_FALSE(evaluate_gestures(GestureEvalRequest{}).ok());
}

TEST_CASE("evaluate_gestures over skeletons: diversity per joint set, references compared on the joints both have") {
  test::TempDir dir;
  Expected<Bvh> take = read_bvh(kTake);
  REQUIRE(take.ok());
  Bvh other = test::genea_skeleton();
  test::synthesise_smooth_motion(other, 40, 20);
  REQUIRE(write_bvh(dir.file("genea.bvh"), other).ok());
  // Diversity: the two Trinity takes together, the GENEA clip alone has no pair.
  GestureEvalRequest request;
  request.inputs = {kTake, dir.file("genea.bvh"), kOther};
  Expected<GestureEvalReport> report = evaluate_gestures(request);
  REQUIRE_MESSAGE(report.ok(), (report.ok() ? "" : report.error().to_string()));
  CHECK_FALSE(report->diversity.has_value());
  REQUIRE(report->diversity_groups.size() == 1);
  CHECK(report->diversity_groups[0].files == std::vector<std::string>{kTake, kOther});
  Expected<Bvh> other_take = read_bvh(kOther);
  REQUIRE(other_take.ok());
  const metrics::JointPositions a = metrics::joint_positions(*take), b = metrics::joint_positions(*other_take);
  CHECK(report->diversity_groups[0].diversity == doctest::Approx(metrics::diversity({&a, &b})));
  CHECK(report->notes.back().find("the inputs have 2 joint sets") != std::string::npos);
  // A reference of fewer joints: the input is compared on the joints both have, which the report lists.
  const std::optional<JointSubset> subset = joint_subset_preset("trinity-upper");
  REQUIRE(subset);
  Expected<Bvh> upper = select_joints(*other_take, *subset, kOther);
  REQUIRE(upper.ok());
  REQUIRE(write_bvh(dir.file("upper.bvh"), *upper).ok());
  request.inputs = {kTake};
  request.references = {dir.file("upper.bvh")};
  report = evaluate_gestures(request);
  REQUIRE_MESSAGE(report.ok(), (report.ok() ? "" : report.error().to_string()));
  const GestureClipResult& r = report->inputs[0];
  const metrics::JointPositions reference = metrics::joint_positions(*upper);
  CHECK(r.compared_joints == reference.names);  // the upper body's joints are all in the full take
  Expected<metrics::JointPositions> common = metrics::select_joint_positions(a, reference.names, kTake, "test");
  REQUIRE(common.ok());
  metrics::Histogram input_histogram(r.velocity.bins), reference_histogram(r.velocity.bins);
  metrics::accumulate(input_histogram, *common, 1);
  metrics::accumulate(reference_histogram, reference, 1);
  CHECK(*r.velocity_hellinger == doctest::Approx(metrics::hellinger_distance(input_histogram.counts, reference_histogram.counts)));
  CHECK_FALSE(report->pooled_velocity_hellinger.has_value());
  const nlohmann::json json = nlohmann::json::parse(gesture_report_json(request, *report));
  CHECK(json.at("inputs")[0].at("compared_joints").size() == reference.names.size());
}

TEST_CASE("evaluate_gestures: default histogram edges chosen from the references' motion; given edges kept") {
  GestureEvalRequest request;
  request.inputs = {kTake};
  request.references = {kOther};
  Expected<GestureEvalReport> report = evaluate_gestures(request);
  REQUIRE_MESSAGE(report.ok(), (report.ok() ? "" : report.error().to_string()));
  CHECK(report->bins_chosen_from == "the references");
  Expected<Bvh> other = read_bvh(kOther);
  REQUIRE(other.ok());
  const metrics::JointPositions reference = metrics::joint_positions(*other);
  const metrics::HistogramOptions velocity = metrics::bins_for_motion({&reference}, 1);
  CHECK(report->reference_velocity.bins.max == velocity.max);
  CHECK(report->inputs[0].velocity.bins.max == velocity.max);
  CHECK(report->reference_acceleration.bins.max == metrics::bins_for_motion({&reference}, 2).max);
  // The reference's speeds spread over the bins: about 1 % in the last, far from all in the first two.
  const std::vector<double> p = report->reference_velocity.probabilities();
  CHECK(p.back() < 0.02);
  CHECK(p[0] + p[1] < 0.5);
  const nlohmann::json json = nlohmann::json::parse(gesture_report_json(request, *report));
  CHECK(json["options"]["velocity_max"].get<double>() == velocity.max);
  CHECK(json["options"]["bins_chosen_from"] == "the references");
  CHECK(json["inputs"][0]["velocity_histogram"].get<std::vector<double>>() == report->inputs[0].velocity.counts);
  CHECK(json["inputs"][0]["acceleration_histogram"].size() == 50);
  CHECK(json["reference_histograms"]["velocity"].get<std::vector<double>>() == report->reference_velocity.counts);
  CHECK(json["reference_histograms"]["acceleration"].get<std::vector<double>>() == report->reference_acceleration.counts);
  CHECK(report->notes.front().find("chosen from the references") != std::string::npos);

  request.velocity_max = 500;
  request.acceleration_max = 10000;
  report = evaluate_gestures(request);
  REQUIRE(report.ok());
  CHECK(report->bins_chosen_from.empty());
  CHECK(report->reference_velocity.bins.max == 500);
  CHECK(nlohmann::json::parse(gesture_report_json(request, *report))["options"]["bins_chosen_from"] == "given");
  // Without references the inputs choose.
  request = GestureEvalRequest{};
  request.inputs = {kTake};
  report = evaluate_gestures(request);
  REQUIRE(report.ok());
  CHECK(report->bins_chosen_from == "the inputs");
}

TEST_CASE("evaluate_gestures at --fps: every clip resampled first, as resample_to_fps does; GENEA's 30 fps jerk") {
  // The 20 fps demo take measured at 30 fps gives the figures of the take converted to 30 fps.
  Expected<Bvh> take = read_bvh(kTake);
  REQUIRE(take.ok());
  REQUIRE(take->nominal_fps() == doctest::Approx(20));
  Expected<Bvh> at30 = resample_to_fps(*take, 30);
  REQUIRE(at30.ok());
  const metrics::JointPositions clip30 = metrics::joint_positions(*at30);
  GestureEvalRequest request;
  request.inputs = {kTake};
  request.references = {kOther};
  request.fps = 30;
  Expected<GestureEvalReport> report = evaluate_gestures(request);
  REQUIRE_MESSAGE(report.ok(), (report.ok() ? "" : report.error().to_string()));
  const GestureClipResult& r = report->inputs[0];
  CHECK(r.clip.fps == doctest::Approx(30));
  CHECK(r.clip.frames == at30->frames);
  CHECK(r.jerk.mean == doctest::Approx(metrics::jerk(clip30).mean).epsilon(1e-12));
  CHECK(r.acceleration.mean == doctest::Approx(metrics::acceleration(clip30).mean).epsilon(1e-12));
  // At its own 20 fps the jerk differs: finite differences over 1/20 s instead of 1/30 s.
  request.fps = 0;
  Expected<GestureEvalReport> own = evaluate_gestures(request);
  REQUIRE(own.ok());
  CHECK(own->inputs[0].clip.fps == doctest::Approx(20));
  CHECK(std::abs(own->inputs[0].jerk.mean - r.jerk.mean) > 1e-3 * r.jerk.mean);
  // The JSON says the rate measured at; a rate outside the limits is refused.
  const nlohmann::json json = nlohmann::json::parse(gesture_report_json(request, *own));
  CHECK(json.at("options").at("fps") == "each clip's own");
  request.fps = -5;
  Expected<GestureEvalReport> bad = evaluate_gestures(request);
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().message.find("the evaluation rate of -5 frames per second is outside") != std::string::npos);
}
