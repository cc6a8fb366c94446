// Body parts by joint name: which part of a human body a skeleton's joint belongs to, for the skeletons
// users have (GENEA/TWH `b_l_forearm`, Trinity and Mixamo `LeftForeArm`, CMU `LeftUpLeg`/`LThumb`, BEAT,
// Unreal `lowerarm_l`). The mannequin sizes its limbs by it; the video holds the legs still by it.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok {
inline namespace skeleton {

/// A part of the body. A bone belongs to the part of the joint it starts at (the joint that turns it).
enum class BodyPart {
  Torso,     ///< root, hips, pelvis, spine, chest, back, navel
  Neck,
  Head,
  Face,      ///< joints below the head (eyes, jaw, tongue): inside the head
  Clavicle,  ///< shoulder, clavicle, collar, scapula, deltoid helpers
  UpperArm,
  Forearm,
  Hand,      ///< hand, wrist
  Finger,    ///< thumb, index, middle, ring, pinky/little, finger
  Thigh,
  Shin,      ///< leg, knee, calf, shin
  Foot,      ///< foot, ankle
  Toe,
  Placement, ///< a root that places the body (world, reference, trajectory, ground): not part of it
  Other,     ///< a name no rule knows
};

/// True for the legs' parts: thigh, shin, foot, toe.
inline bool is_leg(BodyPart part) {
  return part == BodyPart::Thigh || part == BodyPart::Shin || part == BodyPart::Foot || part == BodyPart::Toe;
}

/// "torso", "upper_arm", ... (lower case, for messages and reports).
std::string_view body_part_name(BodyPart part);

/// The part a joint name says (letter case and a `prefix:` namespace ignored; finger words are tried
/// before hand words, so `LeftHandIndex1` is a finger; `forearm`/`lowerarm` before `arm`; `upleg`/`thigh`
/// before `leg`; `hip` alone is the thigh's root, `hips` the torso).
BodyPart body_part_of_name(std::string_view joint_name);

/// The part of every node of `skeleton`: a root is the Torso, or Placement when its name says world,
/// reference, trajectory or ground (TWH's `body_world`); the others by name (body_part_of_name);
/// a node named `..._twist` takes its parent's part (a twist joint sits inside the limb); every node below
/// a Head node is Face; an End Site takes its parent's part.
std::vector<BodyPart> body_parts(const Skeleton& skeleton);

}  // namespace skeleton
}  // namespace bvhtok
