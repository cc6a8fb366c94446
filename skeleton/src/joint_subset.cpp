#include "bvhtok/skeleton/joint_subset.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <fstream>
#include <set>

#include "bvhtok/skeleton/pose.hpp"

namespace bvhtok {

namespace {

const std::vector<std::string> kTwhUpper = {
    "b_spine0",     "b_spine1",  "b_spine2",        "b_spine3", "b_l_shoulder",  "b_l_arm",
    "b_l_arm_twist", "b_l_forearm", "b_l_wrist_twist", "b_l_wrist", "b_r_shoulder", "b_r_arm",
    "b_r_arm_twist", "b_r_forearm", "b_r_wrist_twist", "b_r_wrist", "b_neck0",      "b_head"};

std::vector<std::string> twh_full() {
  std::vector<std::string> joints = {"body_world", "b_root", "b_l_upleg", "b_l_leg", "b_r_upleg", "b_r_leg"};
  joints.insert(joints.end(), kTwhUpper.begin(), kTwhUpper.end());
  return joints;
}

const std::vector<std::string> kTrinityUpper = {
    "Spine",        "Spine1",   "Spine2",       "Spine3",      "Neck",     "Neck1",   "Head",     "RightShoulder",
    "RightArm",     "RightForeArm", "RightHand", "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand"};

std::vector<std::string> trinity_full() {
  std::vector<std::string> joints = {"Hips"};
  joints.insert(joints.end(), kTrinityUpper.begin(), kTrinityUpper.end());
  for (const char* j : {"RightUpLeg", "RightLeg", "RightFoot", "LeftUpLeg", "LeftLeg", "LeftFoot"}) joints.push_back(j);
  return joints;
}

using Transform = std::pair<Eigen::Quaterniond, Eigen::Vector3d>;

Transform compose(const Transform& a, const Transform& b) { return {a.first * b.first, a.second + a.first * b.second}; }

// What happens to each source node.
struct Plan {
  std::vector<int> kept_ancestor;   // nearest kept proper ancestor of each node, -1 if none
  std::vector<int> new_index;       // index in the subset skeleton, -1 if removed
  std::vector<bool> kept;
};

}  // namespace

std::optional<JointSubset> joint_subset_preset(std::string_view name) {
  if (name == "twh-upper") return JointSubset{"twh-upper", kTwhUpper};
  if (name == "twh-full") return JointSubset{"twh-full", twh_full()};
  if (name == "trinity-upper") return JointSubset{"trinity-upper", kTrinityUpper};
  if (name == "trinity-full") return JointSubset{"trinity-full", trinity_full()};
  return std::nullopt;
}

std::vector<std::string> joint_subset_preset_names() { return {"twh-upper", "twh-full", "trinity-upper", "trinity-full"}; }

Expected<JointSubset> load_joint_subset(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Error{path, 0, 0, "cannot open the joint subset file"};
  auto at = [&](const YAML::Mark& mark, std::string message) {
    return Error{path, mark.line + 1, mark.column + 1, std::move(message)};
  };
  try {
    const YAML::Node root = YAML::Load(in);
    if (!root.IsMap()) return at(root.Mark(), "expected a mapping with 'joints:' (a list of joint names)");
    JointSubset subset;
    for (const auto& entry : root) {
      const std::string key = entry.first.as<std::string>();
      if (key == "name") {
        subset.name = entry.second.as<std::string>();
      } else if (key == "joints") {
        if (!entry.second.IsSequence()) return at(entry.second.Mark(), "'joints' must be a list of joint names");
        for (const auto& joint : entry.second) {
          if (!joint.IsScalar()) return at(joint.Mark(), "each entry of 'joints' must be a joint name");
          subset.joints.push_back(joint.as<std::string>());
        }
      } else {
        return at(entry.first.Mark(), "unknown key '" + key + "': expected 'name' or 'joints'");
      }
    }
    if (subset.joints.empty()) return at(root.Mark(), "the subset lists no joints ('joints:' is missing or empty)");
    if (subset.name.empty()) subset.name = path;
    return subset;
  } catch (const YAML::Exception& e) {
    return at(e.mark, e.msg);
  }
}

Expected<JointSubset> resolve_joint_subset(const std::string& preset_or_path) {
  if (auto preset = joint_subset_preset(preset_or_path)) return *preset;
  if (std::ifstream(preset_or_path)) return load_joint_subset(preset_or_path);
  std::string names;
  for (const auto& n : joint_subset_preset_names()) names += (names.empty() ? "" : ", ") + n;
  return Error{"", 0, 0,
               "unknown joint subset '" + preset_or_path + "': not a preset (" + names + ") and no such YAML file"};
}

Expected<Bvh> select_joints(const Bvh& bvh, const JointSubset& subset, const std::string& file_name) {
  const Skeleton& source = bvh.skeleton;
  const int count = source.size();
  Plan plan{std::vector<int>(count, -1), std::vector<int>(count, -1), std::vector<bool>(count, false)};

  std::vector<std::string> missing;
  std::set<std::string> seen;
  for (const std::string& name : subset.joints) {
    if (!seen.insert(name).second)
      return Error{file_name, 0, 0, "joint subset '" + subset.name + "' lists '" + name + "' twice"};
    const int index = source.find(name);
    if (index < 0) missing.push_back(name);
    else plan.kept[index] = true;
  }
  if (!missing.empty()) {
    std::string list;
    for (const auto& m : missing) list += (list.empty() ? "" : ", ") + m;
    return Error{file_name, 0, 0, "joint subset '" + subset.name + "' names " + std::to_string(missing.size()) +
                                      " joint(s) this skeleton does not have: " + list};
  }
  std::vector<int> roots;
  for (int n = 0; n < count; ++n) {
    const int p = source.node(n).parent;
    plan.kept_ancestor[n] = p < 0 ? -1 : (plan.kept[p] ? p : plan.kept_ancestor[p]);
    if (plan.kept[n] && plan.kept_ancestor[n] < 0) roots.push_back(n);
  }
  if (roots.size() > 1)
    return Error{file_name, 0, 0, "joint subset '" + subset.name + "' does not form one tree: '" +
                                      source.node(roots[0]).name + "' and '" + source.node(roots[1]).name +
                                      "' have no common kept ancestor (add one, e.g. their parent)"};

  // Composed local transform of each kept joint relative to its kept ancestor, every frame. With no
  // frames, the rest pose (identity rotations, OFFSETs) stands in for frame 0.
  const LocalPoses local = bvh.frames > 0 ? local_poses_from_channels(bvh) : LocalPoses(0, count);
  const int frames = bvh.frames;
  auto local_at = [&](int f, int n) -> Transform {
    if (frames == 0) return {Eigen::Quaterniond::Identity(), source.node(n).offset};
    return {local.rotations[local.at(f, n)], local.translations[local.at(f, n)]};
  };
  auto folded_path = [&](int n) {  // removed nodes between the kept ancestor and n, top-down
    std::vector<int> path;
    for (int p = source.node(n).parent; p >= 0 && !plan.kept[p]; p = source.node(p).parent) path.push_back(p);
    std::reverse(path.begin(), path.end());
    return path;
  };

  Skeleton out;
  std::vector<std::vector<Transform>> composed;  // per new node, per frame (frames == 0: one rest entry)
  std::vector<int> source_of;                    // source node of each new node (-1 for a made End Site)
  const int samples = std::max(frames, 1);
  for (int n = 0; n < count; ++n) {
    const Joint& joint = source.node(n);
    const bool keep_end_site = joint.end_site && joint.parent >= 0 && plan.kept[joint.parent];
    if (!plan.kept[n] && !keep_end_site) continue;
    const std::vector<int> path = folded_path(n);
    std::vector<Transform> transforms(static_cast<std::size_t>(samples));
    bool rotation_moves = false, translation_moves = false;
    for (int f = 0; f < samples; ++f) {
      Transform t{Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero()};
      for (int p : path) t = compose(t, local_at(f, p));
      if (!path.empty() && t.first.vec().norm() > 1e-12) rotation_moves = true;
      t = compose(t, local_at(f, n));
      if ((t.second - transforms[0].second).norm() > 1e-9 && f > 0) translation_moves = true;
      transforms[static_cast<std::size_t>(f)] = t;
    }
    Joint copy = joint;
    copy.parent = plan.kept_ancestor[n] < 0 ? -1 : plan.new_index[plan.kept_ancestor[n]];
    if (!path.empty() && !joint.end_site) {
      // Folded: offset is the composed rest of frame 0; add the channels the composition needs.
      copy.offset = transforms[0].second;
      std::vector<Channel> channels;
      if (translation_moves || joint.has_position_channels())
        channels = {Channel::Xposition, Channel::Yposition, Channel::Zposition};
      if (rotation_moves) {
        for (int axis : euler_axes(write_order(joint))) channels.push_back(static_cast<Channel>(3 + axis));
      } else {
        for (Channel c : joint.rotation_channels()) channels.push_back(c);
      }
      copy.channels = channels;
    }
    plan.new_index[n] = out.add(copy);
    composed.push_back(std::move(transforms));
    source_of.push_back(n);
  }
  // Kept joints left without children end in an End Site at the mean rest offset of their removed children.
  Skeleton with_ends;
  std::vector<std::vector<Transform>> final_composed;
  std::vector<int> final_source;
  std::vector<int> remap(static_cast<std::size_t>(out.size()), -1);
  for (int i = 0; i < out.size(); ++i) {
    Joint joint = out.node(i);
    if (joint.parent >= 0) joint.parent = remap[static_cast<std::size_t>(joint.parent)];
    remap[static_cast<std::size_t>(i)] = with_ends.add(joint);
    final_composed.push_back(composed[static_cast<std::size_t>(i)]);
    final_source.push_back(source_of[static_cast<std::size_t>(i)]);
    if (joint.end_site || !out.children(i).empty()) continue;
    const std::vector<int> removed = source.children(source_of[static_cast<std::size_t>(i)]);
    if (removed.empty()) continue;
    Joint end;
    end.end_site = true;
    end.name = joint.name + "_End";
    end.parent = remap[static_cast<std::size_t>(i)];
    end.offset.setZero();
    for (int r : removed) end.offset += source.node(r).offset;
    end.offset /= static_cast<double>(removed.size());
    with_ends.add(end);
    final_composed.emplace_back(static_cast<std::size_t>(samples),
                                Transform{Eigen::Quaterniond::Identity(), end.offset});
    final_source.push_back(-1);
  }

  Bvh result;
  result.skeleton = std::move(with_ends);
  result.frames = frames;
  result.frame_time = bvh.frame_time;
  result.frame_time_text = bvh.frame_time_text;
  LocalPoses poses(frames, result.skeleton.size());
  for (int f = 0; f < frames; ++f)
    for (int i = 0; i < result.skeleton.size(); ++i) {
      const Transform& t = final_composed[static_cast<std::size_t>(i)][static_cast<std::size_t>(f)];
      poses.rotations[poses.at(f, i)] = t.first;
      poses.translations[poses.at(f, i)] = t.second;
    }
  // Hint for frame 0: the source's own values where a joint kept its channels unchanged.
  std::vector<double> hint(static_cast<std::size_t>(result.skeleton.channel_count()), 0.0);
  if (frames > 0)
    for (int i = 0; i < result.skeleton.size(); ++i) {
      const int s = final_source[static_cast<std::size_t>(i)];
      const Joint& joint = result.skeleton.node(i);
      if (s < 0 || joint.channels != source.node(s).channels) continue;
      for (std::size_t c = 0; c < joint.channels.size(); ++c)
        hint[static_cast<std::size_t>(joint.first_channel) + c] = bvh.frame(0)[source.node(s).first_channel + c];
    }
  result.values = channels_from_local_poses(result.skeleton, poses, frames > 0 ? hint.data() : nullptr);
  return result;
}

}  // namespace bvhtok
