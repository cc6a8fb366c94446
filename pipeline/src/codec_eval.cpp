#include "bvhtok/pipeline/codec_eval.hpp"
#include "bvhtok/base/json_text.hpp"

#include <nlohmann/json.hpp>

#include <cmath>

#include "bvhtok/motion/dataset_reader.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/skeleton/forward_kinematics.hpp"

namespace bvhtok {
inline namespace pipeline {

namespace {

// Local poses of one frame of features on `skeleton` (root at its OFFSET, so FK is root-aligned).
void frame_poses(const Skeleton& skeleton, const std::vector<int>& joints, const float* row, std::vector<Eigen::Quaterniond>& q,
                 std::vector<Eigen::Vector3d>& t) {
  for (int n = 0; n < skeleton.size(); ++n) {
    q[static_cast<std::size_t>(n)] = Eigen::Quaterniond::Identity();
    t[static_cast<std::size_t>(n)] = skeleton.node(n).offset;
  }
  for (std::size_t j = 0; j < joints.size(); ++j) {
    Vector6d v;
    for (int k = 0; k < 6; ++k) v[k] = row[j * 6 + static_cast<std::size_t>(k)];
    q[static_cast<std::size_t>(joints[j])] = Eigen::Quaterniond(matrix_from_sixd(v));
  }
}

}  // namespace

Expected<CodecEvaluation> evaluate_codec(const ModelFile& model, const Codec& codec, const std::string& dataset,
                                         const std::string& split, int streams) {
  Expected<DatasetWindows> data = load_dataset_windows(dataset);
  if (!data) return data.error();
  if (data->features != model.feature_size || data->frames != model.window_frames || data->joints != model.joints)
    return file_error(dataset, "this dataset's windows do not match the model (another joint subset, rate or window?)");
  std::vector<float> windows;
  if (split == "val" || split == "all") windows = data->validation;
  if (split == "trn" || split == "all") windows.insert(windows.end(), data->train.begin(), data->train.end());
  if (split != "val" && split != "trn" && split != "all") return general_error("split must be val, trn or all");
  if (windows.empty()) return file_error(dataset, "no windows in split '" + split + "'");
  return evaluate_codec_on_windows(model, codec, std::move(windows), streams);
}

Expected<CodecEvaluation> evaluate_codec_on_windows(const ModelFile& model, const Codec& codec, std::vector<float> windows,
                                                   int streams) {
  const TokenStreams all_streams = codec.streams();
  const int kept = streams < 0 ? static_cast<int>(all_streams.size()) : streams;
  if (kept < 1 || kept > static_cast<int>(all_streams.size()))
    return general_error("cannot decode " + std::to_string(kept) + " of the codec's " + describe_streams(all_streams));
  if (kept < static_cast<int>(all_streams.size()) && !codec.decodes_stream_prefixes())
    return general_error("codec '" + codec.name() + "' decodes only all of its " + describe_streams(all_streams));
  const std::size_t size = static_cast<std::size_t>(model.window_frames) * static_cast<std::size_t>(model.feature_size);
  CodecEvaluation out;
  out.windows = size ? windows.size() / size : 0;
  if (out.windows == 0 || out.windows * size != windows.size())
    return general_error("evaluation needs whole windows of " + std::to_string(model.window_frames) + " x " +
                               std::to_string(model.feature_size) + " values");
  TensorView view;
  view.shape = {static_cast<std::int64_t>(out.windows), model.window_frames, model.feature_size};
  view.data = windows.data();
  Expected<Tensor> encoded = codec.encode(view);
  if (!encoded) return encoded.error();
  Expected<Tensor> tokens = first_stream_columns(*encoded, stream_tokens(all_streams, kept));
  Expected<Tensor> decoded = codec.decode(tokens->view());
  if (!decoded) return decoded.error();
  denormalise_features(windows, model.mean, model.std);
  denormalise_features(decoded->f32, model.mean, model.std);

  Expected<Bvh> skeleton = parse_bvh(model.skeleton_bvh, "model skeleton");
  if (!skeleton) return skeleton.error();
  const Skeleton& s = skeleton->skeleton;
  std::vector<int> joints;
  for (int n = 0; n < s.size(); ++n)
    if (!s.node(n).end_site) joints.push_back(n);
  out.joints = model.joints;
  out.angle_degrees.assign(joints.size(), 0.0);
  out.position_cm.assign(joints.size(), 0.0);
  const std::vector<int> parents = s.parents();
  std::vector<Eigen::Quaterniond> qa(static_cast<std::size_t>(s.size())), qb(qa), wa(qa), wb(qa);
  std::vector<Eigen::Vector3d> ta(static_cast<std::size_t>(s.size())), tb(ta), pa(ta), pb(ta);
  const std::size_t frames = out.windows * static_cast<std::size_t>(model.window_frames);
  const std::size_t p = static_cast<std::size_t>(model.feature_size);
  for (std::size_t f = 0; f < frames; ++f) {
    frame_poses(s, joints, &windows[f * p], qa, ta);
    frame_poses(s, joints, &decoded->f32[f * p], qb, tb);
    forward_kinematics_frame(parents, qa.data(), ta.data(), wa.data(), pa.data());
    forward_kinematics_frame(parents, qb.data(), tb.data(), wb.data(), pb.data());
    for (std::size_t j = 0; j < joints.size(); ++j) {
      const std::size_t n = static_cast<std::size_t>(joints[j]);
      out.angle_degrees[j] += radians_to_degrees(qa[n].angularDistance(qb[n])) / static_cast<double>(frames);
      out.position_cm[j] += (pa[n] - pb[n]).norm() / static_cast<double>(frames);
    }
  }
  for (std::size_t j = 0; j < joints.size(); ++j) {
    out.mean_angle_degrees += out.angle_degrees[j] / static_cast<double>(joints.size());
    out.mean_position_cm += out.position_cm[j] / static_cast<double>(joints.size());
  }
  const TokenStreams used(all_streams.begin(), all_streams.begin() + kept);
  const std::vector<StreamCodeUsage> usage = stream_code_usage(used, tokens->view());
  for (std::size_t k = 0; k < usage.size(); ++k) out.streams.push_back({used[k], usage[k].codes_used, usage[k].perplexity});
  out.codebook_size = used.front().codebook_size;
  out.codes_used = usage.front().codes_used;
  out.perplexity = usage.front().perplexity;
  return out;
}

std::string evaluation_json(const CodecEvaluation& e) {
  nlohmann::json per_joint = nlohmann::json::array();
  for (std::size_t j = 0; j < e.joints.size(); ++j)
    per_joint.push_back({{"joint", e.joints[j]}, {"angle_degrees", e.angle_degrees[j]}, {"position_cm", e.position_cm[j]}});
  nlohmann::json out = {{"windows", e.windows}, {"mean_angle_degrees", e.mean_angle_degrees},
                              {"mean_position_cm", e.mean_position_cm}, {"codes_used", e.codes_used},
                              {"codebook_size", e.codebook_size}, {"perplexity", e.perplexity}, {"joints", per_joint}};
  nlohmann::json streams = nlohmann::json::array();
  for (const CodecEvaluation::Stream& s : e.streams)
    streams.push_back({{"name", s.stream.name}, {"codebook_size", s.stream.codebook_size},
                       {"tokens_per_window", s.stream.tokens_per_window}, {"codes_used", s.codes_used}, {"perplexity", s.perplexity}});
  out["streams"] = streams;
  return json_text(out, 1) + "\n";
}

}  // namespace pipeline
}  // namespace bvhtok
