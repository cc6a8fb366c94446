// bvhtok eval's pipeline in the library: the report's figures are the metrics' own, its JSON has
// every documented field, and bad clips are refused naming the file.
#include <doctest/doctest.h>

#include <nlohmann/json.hpp>

#include "bvhtok/metrics/metrics.hpp"
#include "bvhtok/pipeline/gesture_eval.hpp"
#include "bvhtok/skeleton/bvh_writer.hpp"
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
  request.inputs = {kTake, dir.file("genea.bvh")};
  report = evaluate_gestures(request);
  REQUIRE_FALSE(report.ok());
  CHECK(report.error().file == dir.file("genea.bvh"));
  CHECK(report.error().message.find("one skeleton") != std::string::npos);
  CHECK_FALSE(evaluate_gestures(GestureEvalRequest{}).ok());
}
