#include "bvhtok/skeleton/body_part.hpp"

#include <initializer_list>

#include "bvhtok/base/utf8.hpp"

namespace bvhtok {
inline namespace skeleton {

namespace {

bool has_any(const std::string& name, std::initializer_list<const char*> words) {
  for (const char* word : words)
    if (name.find(word) != std::string::npos) return true;
  return false;
}

// The name in lower case, without a "prefix:" namespace (Mixamo's "mixamorig:").
std::string bare_lower_name(std::string_view joint_name) {
  const std::size_t colon = joint_name.rfind(':');
  return ascii_lower(colon == std::string_view::npos ? joint_name : joint_name.substr(colon + 1));
}

}  // namespace

std::string_view body_part_name(BodyPart part) {
  switch (part) {
    case BodyPart::Torso: return "torso";
    case BodyPart::Neck: return "neck";
    case BodyPart::Head: return "head";
    case BodyPart::Face: return "face";
    case BodyPart::Clavicle: return "clavicle";
    case BodyPart::UpperArm: return "upper_arm";
    case BodyPart::Forearm: return "forearm";
    case BodyPart::Hand: return "hand";
    case BodyPart::Finger: return "finger";
    case BodyPart::Thigh: return "thigh";
    case BodyPart::Shin: return "shin";
    case BodyPart::Foot: return "foot";
    case BodyPart::Toe: return "toe";
    case BodyPart::Placement: return "placement";
    case BodyPart::Other: return "other";
  }
  return "other";
}

BodyPart body_part_of_name(std::string_view joint_name) {
  const std::string name = bare_lower_name(joint_name);
  if (has_any(name, {"thumb", "index", "middle", "ring", "pinky", "little", "finger"})) return BodyPart::Finger;
  if (has_any(name, {"hand", "wrist", "palm"})) return BodyPart::Hand;
  if (has_any(name, {"forearm", "lowerarm", "elbow"})) return BodyPart::Forearm;
  if (has_any(name, {"clavicle", "collar", "shoulder", "scap", "delt"})) return BodyPart::Clavicle;
  if (has_any(name, {"arm", "humerus"})) return BodyPart::UpperArm;
  if (has_any(name, {"toe"})) return BodyPart::Toe;
  if (has_any(name, {"foot", "ankle"})) return BodyPart::Foot;
  if (has_any(name, {"upleg", "upperleg", "thigh"})) return BodyPart::Thigh;
  if (has_any(name, {"leg", "knee", "calf", "shin"})) return BodyPart::Shin;
  if (has_any(name, {"hips", "pelvis", "root", "spine", "chest", "back", "abdomen", "torso", "navel", "waist"})) return BodyPart::Torso;
  if (has_any(name, {"hip"})) return BodyPart::Thigh;  // LHipJoint, hip_l: the thigh's root
  if (has_any(name, {"neck"})) return BodyPart::Neck;
  if (has_any(name, {"head", "skull"})) return BodyPart::Head;
  if (has_any(name, {"eye", "jaw", "teeth", "tongue", "brow", "lip", "nose", "ear", "cheek"})) return BodyPart::Face;
  return BodyPart::Other;
}

std::vector<BodyPart> body_parts(const Skeleton& skeleton) {
  std::vector<BodyPart> parts(static_cast<std::size_t>(skeleton.size()), BodyPart::Other);
  for (int n = 0; n < skeleton.size(); ++n) {  // parents come before their children
    const Joint& joint = skeleton.node(n);
    const std::size_t at = static_cast<std::size_t>(n);
    if (joint.parent < 0) {
      const bool placement = has_any(bare_lower_name(joint.name), {"world", "reference", "trajectory", "ground"});
      parts[at] = placement ? BodyPart::Placement : BodyPart::Torso;  // else hips, pelvis, root, or a character's "Armature"
      continue;
    }
    const BodyPart parent = parts[static_cast<std::size_t>(joint.parent)];
    if (parent == BodyPart::Head || parent == BodyPart::Face) parts[at] = BodyPart::Face;
    else if (joint.end_site || bare_lower_name(joint.name).find("twist") != std::string::npos) parts[at] = parent;
    else parts[at] = body_part_of_name(joint.name);
  }
  return parts;
}

}  // namespace skeleton
}  // namespace bvhtok
