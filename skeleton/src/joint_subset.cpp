#include "bvhtok/skeleton/joint_subset.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <set>

#include "bvhtok/base/files.hpp"
#include "bvhtok/skeleton/forward_kinematics.hpp"
#include "bvhtok/skeleton/pose.hpp"

namespace bvhtok {
inline namespace skeleton {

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

// BEAT (v1): 75 joints; its upper body as trinity-upper's, with BEAT's names.
const std::vector<std::string> kBeatUpper = {"Spine", "Spine1", "Spine2", "Spine3", "Neck",  "Neck1", "Head", "RShoulder",
                                             "RArm",  "RArm1",  "RHand",  "LShoulder", "LArm", "LArm1", "LHand"};
const std::vector<std::string> kBeatLegs = {"RUpLeg", "RLeg", "RFoot", "RToeBase", "LUpLeg", "LLeg", "LFoot", "LToeBase"};

// The 18 finger joints of one BEAT hand ("R" or "L"), tips (M4, R4, P4, I4, T4) left to End Sites.
std::vector<std::string> beat_fingers(const std::string& side) {
  std::vector<std::string> out;
  const std::string hand = side + "Hand";
  for (int k = 1; k <= 3; ++k) out.push_back(hand + "M" + std::to_string(k));
  for (const char* finger : {"R", "P", "I"}) {
    out.push_back(hand + finger);
    for (int k = 1; k <= 3; ++k) out.push_back(hand + finger + std::to_string(k));
  }
  for (int k = 1; k <= 3; ++k) out.push_back(hand + "T" + std::to_string(k));
  return out;
}

std::vector<std::string> beat_subset(bool full_body, bool fingers) {
  std::vector<std::string> joints;
  if (full_body) joints.push_back("Hips");
  joints.insert(joints.end(), kBeatUpper.begin(), kBeatUpper.end());
  if (fingers)
    for (const char* side : {"R", "L"}) {
      const std::vector<std::string> f = beat_fingers(side);
      joints.insert(joints.end(), f.begin(), f.end());
    }
  if (full_body) joints.insert(joints.end(), kBeatLegs.begin(), kBeatLegs.end());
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
  if (name == "beat-upper") return JointSubset{"beat-upper", beat_subset(false, false)};
  if (name == "beat-upper-fingers") return JointSubset{"beat-upper-fingers", beat_subset(false, true)};
  if (name == "beat-full") return JointSubset{"beat-full", beat_subset(true, false)};
  if (name == "beat-full-fingers") return JointSubset{"beat-full-fingers", beat_subset(true, true)};
  return std::nullopt;
}

std::vector<std::string> joint_subset_preset_names() {
  return {"twh-upper", "twh-full", "trinity-upper", "trinity-full", "beat-upper", "beat-upper-fingers", "beat-full", "beat-full-fingers"};
}

Expected<JointSubset> load_joint_subset(const std::string& path) {
  std::ifstream in(path);
  if (!in) return file_error(path, "cannot open the joint subset file");
  remember_input(path);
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
  return general_error(
               "unknown joint subset '" + preset_or_path + "': not a preset (" + names + ") and no such YAML file");
}

Expected<PoseSubset> select_joint_poses(const Skeleton& source, const LocalPoses& local, const JointSubset& subset,
                                        const std::string& file_name) {
  const int count = source.size();
  Plan plan{std::vector<int>(count, -1), std::vector<int>(count, -1), std::vector<bool>(count, false)};

  std::vector<std::string> missing;
  std::set<std::string> seen;
  for (const std::string& name : subset.joints) {
    if (!seen.insert(name).second)
      return file_error(file_name, "joint subset '" + subset.name + "' lists '" + name + "' twice");
    const int index = source.find(name);
    if (index < 0) missing.push_back(name);
    else plan.kept[static_cast<std::size_t>(index)] = true;
  }
  if (!missing.empty()) {
    std::string list;
    for (const auto& m : missing) list += (list.empty() ? "" : ", ") + m;
    return file_error(file_name, "joint subset '" + subset.name + "' names " + std::to_string(missing.size()) +
                                      " joint(s) this skeleton does not have: " + list);
  }
  auto kept = [&](int n) { return plan.kept[static_cast<std::size_t>(n)]; };
  // In the subset: kept joints and the End Sites of kept joints.
  auto in_subset = [&](int n) { return kept(n) || (source.node(n).end_site && source.node(n).parent >= 0 && kept(source.node(n).parent)); };
  std::vector<int> roots;
  std::vector<bool> has_subset_child(static_cast<std::size_t>(count), false);
  for (int n = 0; n < count; ++n) {
    const int p = source.node(n).parent;
    plan.kept_ancestor[static_cast<std::size_t>(n)] = p < 0 ? -1 : (kept(p) ? p : plan.kept_ancestor[static_cast<std::size_t>(p)]);
    if (kept(n) && plan.kept_ancestor[static_cast<std::size_t>(n)] < 0) roots.push_back(n);
    if (in_subset(n) && plan.kept_ancestor[static_cast<std::size_t>(n)] >= 0)
      has_subset_child[static_cast<std::size_t>(plan.kept_ancestor[static_cast<std::size_t>(n)])] = true;
  }
  if (roots.size() > 1)
    return file_error(file_name, "joint subset '" + subset.name + "' does not form one tree: '" +
                                      source.node(roots[0]).name + "' and '" + source.node(roots[1]).name +
                                      "' have no common kept ancestor (add one, e.g. their parent)");

  // With no frames, the rest pose (identity rotations, OFFSETs) decides offsets and channels.
  const int frames = local.frames;
  const int samples = std::max(frames, 1);
  auto local_at = [&](int f, int n) -> Transform {
    if (frames == 0) return {Eigen::Quaterniond::Identity(), source.node(n).offset};
    return {local.rotations[local.at(f, n)], local.translations[local.at(f, n)]};
  };
  auto folded_path = [&](int n) {  // removed nodes between the kept ancestor and n, top-down
    std::vector<int> path;
    for (int p = source.node(n).parent; p >= 0 && !kept(p); p = source.node(p).parent) path.push_back(p);
    std::reverse(path.begin(), path.end());
    return path;
  };

  PoseSubset out;
  std::vector<std::vector<Transform>> composed;  // per subset node, per sample
  auto add = [&](Joint joint, int source_node, std::vector<Transform> transforms) {
    const int index = out.skeleton.add(std::move(joint));
    out.source_of.push_back(source_node);
    composed.push_back(std::move(transforms));
    return index;
  };
  for (int n = 0; n < count; ++n) {
    if (!in_subset(n)) continue;
    const Joint& joint = source.node(n);
    const std::vector<int> path = folded_path(n);
    std::vector<Transform> transforms(static_cast<std::size_t>(samples));
    bool rotation_moves = false, translation_moves = false;
    for (int f = 0; f < samples; ++f) {
      Transform t{Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero()};
      for (int p : path) t = compose(t, local_at(f, p));
      if (!path.empty() && t.first.vec().norm() > 1e-12) rotation_moves = true;
      t = compose(t, local_at(f, n));
      if (f > 0 && (t.second - transforms[0].second).norm() > 1e-9) translation_moves = true;
      transforms[static_cast<std::size_t>(f)] = t;
    }
    Joint copy = joint;
    const int ancestor = plan.kept_ancestor[static_cast<std::size_t>(n)];
    copy.parent = ancestor < 0 ? -1 : plan.new_index[static_cast<std::size_t>(ancestor)];
    if (!path.empty() && !joint.end_site) {
      // Folded: the offset is the composed translation of frame 0; add the channels the composition needs.
      copy.offset = transforms[0].second;
      copy.channels.clear();
      if (translation_moves || joint.has_position_channels())
        copy.channels = {Channel::Xposition, Channel::Yposition, Channel::Zposition};
      if (rotation_moves) {
        for (int axis : euler_axes(write_order(joint))) copy.channels.push_back(static_cast<Channel>(3 + axis));
      } else {
        for (Channel c : joint.rotation_channels()) copy.channels.push_back(c);
      }
    }
    const int index = add(copy, n, std::move(transforms));
    plan.new_index[static_cast<std::size_t>(n)] = index;
    if (joint.end_site || has_subset_child[static_cast<std::size_t>(n)]) continue;
    // A kept joint left without children ends in an End Site at the mean rest offset of its removed children.
    const std::vector<int> removed = source.children(n);
    if (removed.empty()) continue;
    Joint end;
    end.end_site = true;
    end.name = joint.name + "_End";
    end.parent = index;
    for (int r : removed) end.offset += source.node(r).offset;
    end.offset /= static_cast<double>(removed.size());
    add(end, -1, std::vector<Transform>(static_cast<std::size_t>(samples), Transform{Eigen::Quaterniond::Identity(), end.offset}));
  }

  out.poses = LocalPoses(frames, out.skeleton.size());
  for (int f = 0; f < frames; ++f)
    for (int i = 0; i < out.skeleton.size(); ++i) {
      const Transform& t = composed[static_cast<std::size_t>(i)][static_cast<std::size_t>(f)];
      out.poses.rotations[out.poses.at(f, i)] = t.first;
      out.poses.translations[out.poses.at(f, i)] = t.second;
    }
  return out;
}

LargeVector<double> subset_channels(const PoseSubset& subset, const Skeleton& source, const double* source_first_row) {
  // Hint for frame 0: the source's own values where a joint kept its channels unchanged.
  std::vector<double> hint(static_cast<std::size_t>(subset.skeleton.channel_count()), 0.0);
  if (source_first_row)
    for (int i = 0; i < subset.skeleton.size(); ++i) {
      const int s = subset.source_of[static_cast<std::size_t>(i)];
      const Joint& joint = subset.skeleton.node(i);
      if (s < 0 || joint.channels != source.node(s).channels) continue;
      for (std::size_t c = 0; c < joint.channels.size(); ++c)
        hint[static_cast<std::size_t>(joint.first_channel) + c] = source_first_row[source.node(s).first_channel + static_cast<int>(c)];
    }
  return channels_from_local_poses(subset.skeleton, subset.poses, hint.data());
}

Expected<Bvh> select_joints(const Bvh& bvh, const JointSubset& subset, const std::string& file_name) {
  Expected<PoseSubset> selected = select_joint_poses(bvh.skeleton, local_poses_from_channels(bvh), subset, file_name);
  if (!selected) return selected.error();
  Bvh out;
  out.frames = bvh.frames;
  out.frame_time = bvh.frame_time;
  out.frame_time_text = bvh.frame_time_text;
  out.values = subset_channels(*selected, bvh.skeleton, bvh.frames > 0 ? bvh.frame(0) : nullptr);
  out.skeleton = std::move(selected->skeleton);
  return out;
}

}  // namespace skeleton
}  // namespace bvhtok

namespace bvhtok {
inline namespace skeleton {

namespace {

// Lower case, without a "namespace:" prefix (Mixamo's "mixamorig:Hips"): to recognise a joint that a
// template spells differently.
std::string loose_name(std::string_view name) {
  const std::size_t colon = name.rfind(':');
  if (colon != std::string_view::npos) name.remove_prefix(colon + 1);
  std::string out(name);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string join_names(const std::vector<std::string>& names) {
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "'" : ", '") + n + "'";
  return list;
}

}  // namespace

Expected<Bvh> unfold_joints(const Bvh& modelled, const Bvh& full, const UnfoldOptions& options) {
  const Skeleton& ms = modelled.skeleton;
  const Skeleton& fs = full.skeleton;
  auto fail = [&](std::string message) { return file_error(options.template_name, std::move(message)); };
  if (ms.size() == 0 || ms.node(0).end_site) return fail("the modelled clip has no joints");

  // Each modelled joint's node in the full skeleton, and back.
  std::vector<int> full_of(static_cast<std::size_t>(ms.size()), -1), model_of(static_cast<std::size_t>(fs.size()), -1);
  std::vector<std::string> missing, renamed;
  for (int m = 0; m < ms.size(); ++m) {
    const Joint& joint = ms.node(m);
    if (joint.end_site) continue;
    if (joint.parent < 0 && m != 0)
      return fail("the modelled clip has several roots ('" + ms.node(0).name + "', '" + joint.name + "')");
    const int n = fs.find(joint.name);
    if (n >= 0) {
      full_of[static_cast<std::size_t>(m)] = n;
      model_of[static_cast<std::size_t>(n)] = m;
      continue;
    }
    const std::string loose = loose_name(joint.name);
    std::vector<std::string> alike;
    for (const Joint& candidate : fs.nodes())
      if (!candidate.end_site && loose_name(candidate.name) == loose) alike.push_back(candidate.name);
    if (alike.empty()) missing.push_back(joint.name);
    else renamed.push_back("'" + joint.name + "' (the template has " + join_names(alike) + ")");
  }
  if (!renamed.empty()) {
    std::string list;
    for (const auto& r : renamed) list += (list.empty() ? "" : ", ") + r;
    return fail("the template names " + std::to_string(renamed.size()) + " of the model's joints differently: " + list +
                "; joint names must match exactly");
  }
  if (!missing.empty())
    return fail("the template lacks " + std::to_string(missing.size()) + " joint(s) of the model: " + join_names(missing));
  for (int m = 1; m < ms.size(); ++m) {
    const int n = full_of[static_cast<std::size_t>(m)];
    if (n < 0) continue;
    const int above = full_of[static_cast<std::size_t>(ms.node(m).parent)];
    int p = fs.node(n).parent;
    while (p >= 0 && p != above) p = fs.node(p).parent;
    if (p < 0)
      return fail("in the template, '" + fs.node(n).name + "' is not below '" + fs.node(above).name + "' as in the model");
  }
  if (full.frames != modelled.frames)
    return fail("the template holds " + std::to_string(full.frames) + " frames for a clip of " +
                std::to_string(modelled.frames) + " (sample it at the clip's frames first)");

  Bvh out;
  out.skeleton = fs;
  out.frames = modelled.frames;
  out.frame_time = modelled.frame_time;
  out.frame_time_text = modelled.frame_time_text;
  out.values = full.values;  // every joint the model lacks keeps these
  if (out.frames == 0) return out;

  const WorldPoses target = forward_kinematics(modelled);
  const int root = full_of[0];
  const int nodes = fs.size();
  std::vector<Eigen::Quaterniond> template_rotation(static_cast<std::size_t>(nodes)), world_rotation(template_rotation);
  std::vector<Eigen::Vector3d> template_translation(static_cast<std::size_t>(nodes)), world_position(template_translation);
  // Previous frame's angles (radians, in write-order positions) of each modelled joint; frame 0: the template's.
  std::vector<Eigen::Vector3d> near(static_cast<std::size_t>(nodes), Eigen::Vector3d::Zero());
  for (int n = 0; n < nodes; ++n) {
    const Joint& joint = fs.node(n);
    const auto axes = euler_axes(write_order(joint));
    for (std::size_t c = 0; c < joint.channels.size(); ++c)
      for (int k = 0; k < 3; ++k)
        if (is_rotation(joint.channels[c]) && axes[static_cast<std::size_t>(k)] == axis_of(joint.channels[c]))
          near[static_cast<std::size_t>(n)][k] = degrees_to_radians(full.frame(0)[joint.first_channel + static_cast<int>(c)]);
  }

  for (int f = 0; f < out.frames; ++f) {
    double* row = out.frame(f);
    local_pose_from_row(fs, full.frame(f), template_rotation.data(), template_translation.data());
    Eigen::Quaterniond place_rotation = options.placement_rotation;
    Eigen::Vector3d place_translation = options.placement_translation;
    for (int n = 0; n < nodes; ++n) {
      const std::size_t s = static_cast<std::size_t>(n);
      const int parent = fs.node(n).parent;
      const Eigen::Quaterniond parent_rotation =
          parent < 0 ? Eigen::Quaterniond::Identity() : world_rotation[static_cast<std::size_t>(parent)];
      const Eigen::Vector3d parent_position = parent < 0 ? Eigen::Vector3d::Zero() : world_position[static_cast<std::size_t>(parent)];
      const int m = model_of[s];
      if (m < 0) {
        world_rotation[s] = parent_rotation * template_rotation[s];
        world_position[s] = parent_position + parent_rotation * template_translation[s];
        continue;
      }
      if (n == root && options.relative_to_root_parent) {  // the root's parent moves as the template says
        place_translation = parent_position + parent_rotation * place_translation;
        place_rotation = parent_rotation * place_rotation;
      }
      const std::size_t t = target.at(f, m);
      const Eigen::Quaterniond wanted_rotation = place_rotation * target.rotations[t];
      const Eigen::Vector3d wanted_position = place_rotation * target.positions[t] + place_translation;
      const Joint& joint = fs.node(n);
      const EulerOrder order = write_order(joint);
      const auto axes = euler_axes(order);
      near[s] = euler_from_matrix((parent_rotation.conjugate() * wanted_rotation).toRotationMatrix(), order, near[s]);
      const bool place = joint.has_position_channels() && (n != root || options.root_position);
      const Eigen::Vector3d wanted_translation = parent_rotation.conjugate() * (wanted_position - parent_position);
      Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();  // what the written channels say
      Eigen::Vector3d translation = template_translation[s];
      for (std::size_t c = 0; c < joint.channels.size(); ++c) {
        double& value = row[joint.first_channel + static_cast<int>(c)];
        const int axis = axis_of(joint.channels[c]);
        if (is_rotation(joint.channels[c])) {
          for (int k = 0; k < 3; ++k)
            if (axes[static_cast<std::size_t>(k)] == axis) value = radians_to_degrees(near[s][k]);
          rotation = rotation * axis_rotation_quaternion(axis, degrees_to_radians(value));
        } else if (place) {
          value = wanted_translation[axis];
          translation[axis] = value;
        }
      }
      world_rotation[s] = parent_rotation * rotation;
      world_position[s] = parent_position + parent_rotation * translation;
      if (n == root) place_translation += world_position[s] - wanted_position;  // follow the root where it could not go
    }
  }
  return out;
}

}  // namespace skeleton
}  // namespace bvhtok
