#include "bvhtok/pipeline/gesture_eval.hpp"
#include "bvhtok/base/json_text.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "bvhtok/audio/audio.hpp"
#include "bvhtok/base/limits.hpp"
#include "bvhtok/metrics/beats.hpp"
#include "bvhtok/motion/resample.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"

namespace bvhtok {
inline namespace pipeline {

namespace {

using nlohmann::ordered_json;

// A clip; an error for fewer than 4 frames (no jerk).
Expected<Bvh> read_clip(const std::string& path, const std::function<void(const Error&)>& warn) {
  BvhReadOptions read;
  read.on_warning = warn;
  Expected<Bvh> bvh = read_bvh(path, read);
  if (bvh && bvh->frames < 4)
    return file_error(path, "the clip has " + std::to_string(bvh->frames) + " frames; the metrics need at least 4");
  return bvh;
}

// The joint positions the metrics measure: of the clip at request.fps when it is set (resampled
// first), else at its own rate.
Expected<metrics::JointPositions> measured_positions(const Bvh& bvh, const std::string& path, const GestureEvalRequest& request) {
  metrics::JointPositions all;
  if (request.fps <= 0) {
    all = metrics::joint_positions(bvh);
  } else {
    Expected<Bvh> resampled = resample_to_fps(bvh, request.fps);
    if (!resampled) return file_error(path, resampled.error().message);
    if (resampled->frames < 4)
      return file_error(path, "the clip has " + std::to_string(resampled->frames) + " frames at " + shortest_decimal(request.fps) +
                                  " fps; the metrics need at least 4");
    all = metrics::joint_positions(*resampled);
    all.fps = request.fps;  // the frames are at exactly k / fps (the file's Frame Time is 1 / fps rounded to 7 decimals)
  }
  if (request.joints.empty()) return all;
  return metrics::select_joint_positions(all, request.joints, path, request.joints_source);
}

// The Hellinger distances of every input's histograms summed against the reference's.
void pool_hellinger(GestureEvalReport& report) {
  std::vector<double> velocity(report.reference_velocity.counts.size(), 0.0), acceleration(report.reference_acceleration.counts.size(), 0.0);
  for (const GestureClipResult& r : report.inputs) {
    for (std::size_t i = 0; i < velocity.size(); ++i) velocity[i] += r.velocity.counts[i];
    for (std::size_t i = 0; i < acceleration.size(); ++i) acceleration[i] += r.acceleration_histogram.counts[i];
  }
  report.pooled_velocity_hellinger = metrics::hellinger_distance(velocity, report.reference_velocity.counts);
  report.pooled_acceleration_hellinger = metrics::hellinger_distance(acceleration, report.reference_acceleration.counts);
}

// GENEA 2022's joints: the target_joints list of genea_numerical_evaluations/bvh2npy.py, upper and lower
// body with fingers (58 names; the script's comment says 56).
const std::vector<std::string>& genea2022_joints() {
  static const std::vector<std::string> joints = {
      "p_r_scap", "p_l_scap", "body_world", "b_root", "b_l_upleg", "b_l_leg", "b_r_upleg", "b_r_leg", "b_spine0", "b_spine1",
      "b_spine2", "b_spine3", "b_l_shoulder", "b_l_arm", "b_l_arm_twist", "b_l_forearm", "b_l_wrist_twist", "b_l_wrist",
      "b_l_pinky1", "b_l_pinky2", "b_l_pinky3", "b_l_ring1", "b_l_ring2", "b_l_ring3", "b_l_middle1", "b_l_middle2",
      "b_l_middle3", "b_l_index1", "b_l_index2", "b_l_index3", "b_l_thumb0", "b_l_thumb1", "b_l_thumb2", "b_l_thumb3",
      "b_r_shoulder", "b_r_arm", "b_r_arm_twist", "b_r_forearm", "b_r_wrist_twist", "b_r_wrist", "b_r_thumb0", "b_r_thumb1",
      "b_r_thumb2", "b_r_thumb3", "b_r_pinky1", "b_r_pinky2", "b_r_pinky3", "b_r_middle1", "b_r_middle2", "b_r_middle3",
      "b_r_ring1", "b_r_ring2", "b_r_ring3", "b_r_index1", "b_r_index2", "b_r_index3", "b_neck0", "b_head"};
  return joints;
}

const std::vector<GestureEvalPreset>& presets() {
  static const std::vector<GestureEvalPreset> all = {
      {"genea2022", "GENEA 2022's numerical evaluation: 30 fps, its 58 joints, 980 bins of 0.05 units/s up to 49", 30.0,
       genea2022_joints(), {980, 49.0}, {980, 49.0}, {30, 60, 90}}};
  return all;
}

ordered_json by_chunk_length(const std::vector<int>& chunk_frames, const std::vector<double>& values) {
  ordered_json out = ordered_json::object();
  for (std::size_t i = 0; i < values.size(); ++i) out[std::to_string(chunk_frames[i])] = values[i];
  return out;
}

ordered_json per_joint(const metrics::JointPositions& clip, const std::vector<double>& values) {
  ordered_json out = ordered_json::object();
  for (std::size_t j = 0; j < values.size(); ++j) out[clip.names[j]] = values[j];
  return out;
}

// Reads the references' positions and FGD features. References must share one joint set.
Status measure_references(const GestureEvalRequest& request, const std::function<void(const Error&)>& warn,
                          FgdFeatureSet& reference_features,
                          std::vector<metrics::JointPositions>& references) {
  for (const std::string& path : request.references) {
    Expected<Bvh> bvh = read_clip(path, warn);
    if (!bvh) return bvh.error();
    Expected<metrics::JointPositions> positions = measured_positions(*bvh, path, request);
    if (!positions) return positions.error();
    const metrics::JointPositions& clip = *positions;
    if (request.fgd) {
      Expected<std::vector<Eigen::MatrixXd>> features = request.fgd->features(*bvh, path);
      if (!features) return features.error();
      reference_features.append(*features);
    }
    if (!references.empty() && clip.names != references.front().names)
      return file_error(path, "has " + std::to_string(clip.joints) + " joints, another set than " + request.references.front() +
                                  "'s " + std::to_string(references.front().joints) +
                                  ": references are pooled, so give references of one skeleton");
    references.push_back(std::move(positions).value());
  }
  return {};
}

// The histogram bins: the request's edges, or for an edge of 0 bins_for_motion of the references (of
// the inputs without references); every histogram of the report is made with them, and the
// references are accumulated into the pooled ones.
void set_histogram_bins(const GestureEvalRequest& request, const std::vector<metrics::JointPositions>& references,
                        GestureEvalReport& report) {
  std::vector<const metrics::JointPositions*> motion;
  for (const metrics::JointPositions& clip : references) motion.push_back(&clip);
  if (motion.empty())
    for (const GestureClipResult& r : report.inputs) motion.push_back(&r.clip);
  auto bins = [&](double edge, int order) {
    return edge > 0 ? metrics::HistogramOptions{request.bins, edge} : metrics::bins_for_motion(motion, order, request.bins);
  };
  const metrics::HistogramOptions velocity = bins(request.velocity_max, 1), acceleration = bins(request.acceleration_max, 2);
  if (!(request.velocity_max > 0 && request.acceleration_max > 0)) {
    report.bins_chosen_from = references.empty() ? "the inputs" : "the references";
    report.notes.push_back("histograms of " + std::to_string(request.bins) + " bins up to " + shortest_decimal(velocity.max) +
                           " units/s and " + shortest_decimal(acceleration.max) + " units/s^2, chosen from " +
                           report.bins_chosen_from + " (99th percentiles, rounded up; --velocity-max and --acceleration-max "
                           "fix them)");
  }
  report.reference_velocity = metrics::Histogram(velocity);
  report.reference_acceleration = metrics::Histogram(acceleration);
  for (GestureClipResult& r : report.inputs) {
    r.velocity = metrics::Histogram(velocity);
    r.acceleration_histogram = metrics::Histogram(acceleration);
  }
  for (const metrics::JointPositions& clip : references) {
    metrics::accumulate(report.reference_velocity, clip, 1);
    metrics::accumulate(report.reference_acceleration, clip, 2);
  }
}

// A note when the FGD model's rate or chunk lengths are not the applied preset's.
void note_fgd_model_against_preset(const GestureEvalRequest& request, const FgdModelFile& model, GestureEvalReport& report) {
  const GestureEvalPreset* preset = request.preset.empty() ? nullptr : find_gesture_eval_preset(request.preset);
  if (!preset || (model.fps == preset->fps && model.chunk_frames == preset->fgd_chunk_frames)) return;
  auto lengths = [](const std::vector<int>& frames) {
    std::string out;
    for (int f : frames) out += (out.empty() ? "" : ", ") + std::to_string(f);
    return out;
  };
  report.notes.push_back("the FGD model's chunks are " + lengths(model.chunk_frames) + " frames at " + shortest_decimal(model.fps) +
                         " fps, not the " + preset->name + " preset's " + lengths(preset->fgd_chunk_frames) + " at " +
                         shortest_decimal(preset->fps) + " fps: train it with `bvhtok eval train-fgd --preset " + preset->name +
                         "` for comparable FGD");
}

// The names of `a` that `b` has too, in a's order.
std::vector<std::string> common_joints(const std::vector<std::string>& a, const std::vector<std::string>& b) {
  std::vector<std::string> out;
  for (const std::string& name : a)
    if (std::find(b.begin(), b.end(), name) != b.end()) out.push_back(name);
  return out;
}

// The Hellinger distances of an input whose joints differ from the references', on the joints both
// have: both sides' histograms over those joints only.
Status compare_on_common_joints(const GestureEvalRequest& request, const std::vector<metrics::JointPositions>& references,
                                GestureClipResult& r) {
  r.compared_joints = common_joints(r.clip.names, references.front().names);
  if (r.compared_joints.empty())
    return file_error(r.file, "shares no joint (by name) with the references, so its histograms cannot be compared with theirs");
  metrics::Histogram input_velocity(r.velocity.bins), input_acceleration(r.acceleration_histogram.bins);
  metrics::Histogram reference_velocity(r.velocity.bins), reference_acceleration(r.acceleration_histogram.bins);
  Expected<metrics::JointPositions> input = metrics::select_joint_positions(r.clip, r.compared_joints, r.file, "the references");
  if (!input) return input.error();
  metrics::accumulate(input_velocity, *input, 1);
  metrics::accumulate(input_acceleration, *input, 2);
  for (std::size_t k = 0; k < references.size(); ++k) {
    Expected<metrics::JointPositions> reference =
        metrics::select_joint_positions(references[k], r.compared_joints, request.references[k], "the input");
    if (!reference) return reference.error();
    metrics::accumulate(reference_velocity, *reference, 1);
    metrics::accumulate(reference_acceleration, *reference, 2);
  }
  r.velocity_hellinger = metrics::hellinger_distance(input_velocity.counts, reference_velocity.counts);
  r.acceleration_hellinger = metrics::hellinger_distance(input_acceleration.counts, reference_acceleration.counts);
  return {};
}

// Diversity among the inputs of each joint set: one value when they all share one, else per group.
void measure_diversity(GestureEvalReport& report) {
  std::vector<std::vector<const GestureClipResult*>> groups;
  for (const GestureClipResult& r : report.inputs) {
    auto same = std::find_if(groups.begin(), groups.end(), [&](const auto& g) { return g.front()->clip.names == r.clip.names; });
    if (same == groups.end()) groups.push_back({&r});
    else same->push_back(&r);
  }
  for (const auto& group : groups) {
    if (group.size() < 2) continue;
    std::vector<const metrics::JointPositions*> clips;
    DiversityGroup d;
    for (const GestureClipResult* r : group) {
      clips.push_back(&r->clip);
      d.files.push_back(r->file);
    }
    d.joints = group.front()->clip.joints;
    d.diversity = metrics::diversity(clips);
    report.diversity_groups.push_back(std::move(d));
  }
  if (groups.size() == 1 && !report.diversity_groups.empty()) {
    report.diversity = report.diversity_groups.front().diversity;
    report.diversity_groups.clear();
  } else if (groups.size() > 1) {
    report.notes.push_back("the inputs have " + std::to_string(groups.size()) +
                           " joint sets: diversity is measured among the inputs of each (clips of different skeletons "
                           "have no pairwise joint distance)");
  }
}

// Everything measured of one input clip but FGD and the distances to the references.
void measure_input(const GestureEvalRequest& request, const std::vector<double>& onsets, GestureClipResult& r) {
  r.jerk = metrics::jerk(r.clip);
  r.acceleration = metrics::acceleration(r.clip);
  metrics::accumulate(r.velocity, r.clip, 1);
  metrics::accumulate(r.acceleration_histogram, r.clip, 2);
  if (request.seam_every > 0) r.seam = metrics::seam_jerk_ratio(r.clip, request.seam_every, request.seam_first);
  if (!request.audio.empty()) {
    const std::vector<int> beats = metrics::motion_beats(r.clip);
    r.beat_alignment = metrics::beat_alignment(beats, r.clip.fps, onsets);
    r.motion_beats = beats.size();
  }
}

}  // namespace

const GestureEvalPreset* find_gesture_eval_preset(const std::string& name) {
  for (const GestureEvalPreset& p : presets())
    if (p.name == name) return &p;
  return nullptr;
}

std::vector<std::string> gesture_eval_preset_names() {
  std::vector<std::string> names;
  for (const GestureEvalPreset& p : presets()) names.push_back(p.name);
  return names;
}

void apply_gesture_eval_preset(const GestureEvalPreset& preset, GestureEvalRequest& request) {
  request.fps = preset.fps;
  request.joints = preset.joints;
  request.joints_source = "the " + preset.name + " preset";
  request.bins = preset.velocity_bins.bins;
  request.velocity_max = preset.velocity_bins.max;
  request.acceleration_max = preset.acceleration_bins.max;
  request.preset = preset.name;
}

Expected<GestureEvalReport> evaluate_gestures(const GestureEvalRequest& request, const std::function<void(const Error&)>& warn) {
  if (request.inputs.empty()) return general_error("no BVH clips to evaluate");
  if (request.fgd && request.references.empty()) return general_error("FGD compares with reference motion: give references");
  for (double edge : {request.velocity_max, request.acceleration_max})
    if (!(edge >= 0) || !std::isfinite(edge))
      return general_error("a histogram's upper edge must be a finite number above 0 (or 0: chosen from the motion)");
  if (request.bins < 1 || request.bins > 100000) return general_error("histograms need 1 to 100000 bins");
  if (request.fps != 0)
    if (Status s = check_frame_rate(request.fps, "the evaluation rate"); !s) return s.error();
  const metrics::HistogramOptions unset{1, 1.0};  // until set_histogram_bins has seen the motion
  GestureEvalReport report{{}, metrics::Histogram(unset), metrics::Histogram(unset), 0, {}, {}, {},
                           std::nullopt, {}, {}, std::nullopt, std::nullopt};
  std::vector<FgdFeatureSet> input_features(request.inputs.size());
  FgdFeatureSet pooled_features, reference_features;
  for (const std::string& path : request.inputs) {
    Expected<Bvh> bvh = read_clip(path, warn);
    if (!bvh) return bvh.error();
    Expected<metrics::JointPositions> positions = measured_positions(*bvh, path, request);
    if (!positions) return positions.error();
    GestureClipResult r{path, std::move(positions).value(), {}, {}, metrics::Histogram(unset),
                        metrics::Histogram(unset), std::nullopt, std::nullopt, {}, std::nullopt, std::nullopt, 0, {}};
    if (request.fgd) {  // each input's features are computed once, for its own FGD and the pooled one
      Expected<std::vector<Eigen::MatrixXd>> features = request.fgd->features(*bvh, path);
      if (!features) return features.error();
      input_features[report.inputs.size()].append(*features);
      pooled_features.append(*features);
    }
    report.inputs.push_back(std::move(r));
  }
  std::vector<metrics::JointPositions> references;
  if (Status s = measure_references(request, warn, reference_features, references); !s) return s.error();
  set_histogram_bins(request, references, report);
  std::vector<double> onsets;
  if (!request.audio.empty()) {
    Expected<Audio> audio = read_audio_at(request.audio);
    if (!audio) return audio.error();
    onsets = metrics::audio_onsets(*audio);
    report.audio_onsets = onsets.size();
  }
  if (request.fgd) {
    const FgdModelFile& model = request.fgd->model();
    report.chunk_frames = model.chunk_frames;
    note_fgd_model_against_preset(request, model, report);
    for (std::size_t i = 0; i < model.chunk_frames.size(); ++i) {
      const long rows = static_cast<long>(reference_features.by_length[i].rows());
      report.reference_chunks.push_back(rows);
      if (rows <= model.feature_size)
        report.notes.push_back("the reference has " + std::to_string(rows) + " chunks of " + std::to_string(model.chunk_frames[i]) +
                               " frames for " + std::to_string(model.feature_size) +
                               " features: too few for a full-rank covariance, so that FGD is a rough estimate (use more "
                               "reference motion)");
    }
    report.pooled_fgd = fgd_per_chunk_length(pooled_features, reference_features);
  }
  bool all_match = true;
  for (std::size_t i = 0; i < report.inputs.size(); ++i) {
    GestureClipResult& r = report.inputs[i];
    measure_input(request, onsets, r);
    if (!references.empty() && r.clip.names == references.front().names) {
      r.velocity_hellinger = metrics::hellinger_distance(r.velocity.counts, report.reference_velocity.counts);
      r.acceleration_hellinger = metrics::hellinger_distance(r.acceleration_histogram.counts, report.reference_acceleration.counts);
    } else if (!references.empty()) {
      if (Status s = compare_on_common_joints(request, references, r); !s) return s.error();
      report.notes.push_back(r.file + " has other joints than the references: its Hellinger distances compare the " +
                             std::to_string(r.compared_joints.size()) + " joints both have (of its " +
                             std::to_string(r.clip.joints) + " and their " + std::to_string(references.front().joints) + ")");
      all_match = false;
    }
    if (request.fgd) r.fgd = fgd_per_chunk_length(input_features[i], reference_features);
  }
  if (!references.empty() && all_match) pool_hellinger(report);
  else if (!references.empty())
    report.notes.push_back("no pooled Hellinger distances: the inputs' joint sets differ from the references'");
  measure_diversity(report);
  return report;
}

std::string gesture_report_json(const GestureEvalRequest& request, const GestureEvalReport& report) {
  ordered_json out;
  out["units"] = {{"position", "file units (cm for GENEA)"}, {"jerk", "units/s^3"}, {"acceleration", "units/s^2"},
                  {"diversity", "units"}};
  out["options"] = {{"bins", request.bins}, {"velocity_max", report.reference_velocity.bins.max},
                    {"acceleration_max", report.reference_acceleration.bins.max},
                    {"bins_chosen_from", report.bins_chosen_from.empty() ? "given" : report.bins_chosen_from},
                    {"seam_every", request.seam_every},
                    {"seam_first", request.seam_first > 0 ? request.seam_first : request.seam_every},
                    {"fps", request.fps > 0 ? ordered_json(request.fps) : ordered_json("each clip's own")},
                    {"joints", request.joints.empty() ? ordered_json("all") : ordered_json(request.joints)}};
  out["references"] = request.references;
  if (!request.references.empty())
    out["reference_histograms"] = {{"velocity", report.reference_velocity.counts}, {"acceleration", report.reference_acceleration.counts}};
  if (!request.audio.empty()) out["audio"] = {{"file", request.audio}, {"onsets", report.audio_onsets}};
  if (request.fgd) {
    ordered_json reference_chunks = ordered_json::object();
    for (std::size_t i = 0; i < report.chunk_frames.size(); ++i)
      reference_chunks[std::to_string(report.chunk_frames[i])] = report.reference_chunks[i];
    out["fgd_model"] = {{"file", request.fgd_file}, {"embedder", request.fgd->model().embedder},
                        {"chunk_frames", report.chunk_frames}, {"reference_chunks", reference_chunks}};
  }
  ordered_json inputs = ordered_json::array();
  for (const GestureClipResult& r : report.inputs) {
    ordered_json entry = {{"file", r.file}, {"frames", r.clip.frames}, {"fps", r.clip.fps}, {"joints", r.clip.joints},
                          {"jerk", r.jerk.mean}, {"acceleration", r.acceleration.mean},
                          {"jerk_per_joint", per_joint(r.clip, r.jerk.per_joint)},
                          {"acceleration_per_joint", per_joint(r.clip, r.acceleration.per_joint)},
                          {"velocity_histogram", r.velocity.counts},
                          {"acceleration_histogram", r.acceleration_histogram.counts}};
    if (r.velocity_hellinger) {
      entry["velocity_hellinger"] = *r.velocity_hellinger;
      entry["acceleration_hellinger"] = *r.acceleration_hellinger;
      if (!r.compared_joints.empty()) entry["compared_joints"] = r.compared_joints;
    }
    if (request.fgd) entry["fgd"] = by_chunk_length(report.chunk_frames, r.fgd);
    if (r.seam) {
      entry["seam_jerk_ratio"] = r.seam->ratio;
      entry["seam_jerk"] = r.seam->seam;
      entry["non_seam_jerk"] = r.seam->elsewhere;
    }
    if (r.beat_alignment) {
      entry["beat_alignment"] = *r.beat_alignment;
      entry["motion_beats"] = r.motion_beats;
    }
    inputs.push_back(std::move(entry));
  }
  out["inputs"] = std::move(inputs);
  if (request.fgd) out["fgd"] = by_chunk_length(report.chunk_frames, report.pooled_fgd);
  if (report.diversity) out["diversity"] = *report.diversity;
  if (!report.diversity_groups.empty()) {
    ordered_json groups = ordered_json::array();
    for (const DiversityGroup& g : report.diversity_groups)
      groups.push_back({{"files", g.files}, {"joints", g.joints}, {"diversity", g.diversity}});
    out["diversity_groups"] = groups;
  }
  if (report.pooled_velocity_hellinger)
    out["pooled"] = {{"velocity_hellinger", *report.pooled_velocity_hellinger},
                     {"acceleration_hellinger", *report.pooled_acceleration_hellinger}};
  return json_text(out, 2) + "\n";
}

std::vector<preview::Chart> gesture_report_charts(const GestureEvalRequest& request, const GestureEvalReport& report) {
  preview::Chart speed, acceleration, jerk;
  speed.title = "JOINT SPEED (UNITS/S)";
  speed.x_max = report.reference_velocity.bins.max;
  acceleration.title = "JOINT ACCELERATION (UNITS/S^2)";
  acceleration.x_max = report.reference_acceleration.bins.max;
  jerk.kind = preview::Chart::Kind::Bars;
  jerk.title = "MEAN JERK PER JOINT (UNITS/S^3)";
  jerk.categories = report.inputs.front().clip.names;
  for (const GestureClipResult& r : report.inputs) {
    const std::string name = std::filesystem::path(r.file).filename().string();
    speed.series.push_back({name, r.velocity.counts});
    acceleration.series.push_back({name, r.acceleration_histogram.counts});
    jerk.series.push_back({name, r.jerk.per_joint});
  }
  if (!request.references.empty()) {
    speed.series.push_back({"reference", report.reference_velocity.counts});
    acceleration.series.push_back({"reference", report.reference_acceleration.counts});
  }
  return {speed, acceleration, jerk};
}

}  // namespace pipeline
}  // namespace bvhtok
