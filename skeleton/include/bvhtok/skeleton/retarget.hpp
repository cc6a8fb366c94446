// Retargeting: a clip of one skeleton played by another (the user's character), through a joint map
// (joint_map.hpp). Per mapped joint, the target's world bone direction follows the source's, its
// twist follows the source joint's rotation, and rest poses may differ (T-pose, A-pose, GENEA's rest,
// bones along other local axes). Specified in data-spec/retarget.md.
#pragma once

#include <string>
#include <vector>

#include "bvhtok/base/error.hpp"
#include "bvhtok/skeleton/joint_map.hpp"
#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok {
inline namespace skeleton {

/// How far one retargeted bone points from its source bone.
struct BoneDirectionError {
  std::string joint;        ///< the target joint at the bone's start
  std::string tip;          ///< where the bone ends: a mapped joint, or "(children)" for their centroid
  double mean_degrees = 0;  ///< angle between target and source world bone directions, mean over frames
  double max_degrees = 0;   ///< its maximum over frames
};

/// Choices of retarget beyond the joint map.
struct RetargetOptions {
  /// Keep the feet on the ground (y = 0, Y up): per frame the root is moved up or down so that the
  /// lowest contact joint of the target is as high as the lowest of their source joints, times the
  /// scale. Contact joints: the mapped joints without mapped descendants in the lowest fifth of the
  /// target's rest height range (the feet or toes of a full-body map). Needs position channels on the
  /// target's root; a map without such joints gets a note and no correction.
  bool feet_on_ground = false;
};

struct RetargetReport {
  JointMap map;                            ///< the pairs used
  double scale = 1;                        ///< root displacement scale: target / source limb length
  std::vector<BoneDirectionError> bones;   ///< one per mapped joint with a mapped bone tip, target order
  std::vector<std::string> notes;          ///< e.g. "the target root has no position channels"
  std::vector<std::string> contacts;       ///< with feet_on_ground: the contact joints used
};

/// `source` (any frames) on `target`'s skeleton, whose rest pose is its first frame (or, with 0
/// frames, the pose of its OFFSETs with rotations 0). The result has the target's hierarchy, the
/// source's frames and frame time. Per frame, in target order:
/// - a mapped joint j (source joint m) gets the world rotation
///   S * Rs(t) * Rs0^-1 * C * Rt0, where Rs(t) is m's world rotation, Rs0 and Rt0 the rest world
///   rotations of m and j, C the smallest rotation taking j's rest bone direction onto m's (so rest
///   poses may differ), and S the smallest rotation that then puts the bone exactly along the
///   source bone. A bone runs from a joint to its mapped descendants nearest it (their centroid when
///   several, as a hand's fingers); a joint with none keeps the rotation transfer only;
/// - an unmapped joint keeps its rest local rotation;
/// - translations keep the target's rest values, but the root: it moves by the source hips'
///   displacement since frame 0 times report.scale (the target's total rest length of the bones
///   between mapped joints over the source's: another size or another unit), when it has position
///   channels.
/// Errors: no pair at all, a map that check_joint_map refuses, or an output of more than
/// kMaxClipValues values (frames x the target's channels; base/limits.hpp), refused before any work.
Expected<Bvh> retarget(const Bvh& source, const Bvh& target, const JointMap& map, RetargetReport* report = nullptr,
                       const RetargetOptions& options = {});

/// retarget with the joints matched by name (match_joints), for tools that put a clip onto a
/// character in one step (`decode --target`, `generate --target`); errors name `target_name`.
Expected<Bvh> retarget_by_name(const Bvh& source, const Bvh& target, const std::string& target_name,
                               RetargetReport* report = nullptr, const RetargetOptions& options = {});

/// Per mapped bone (as retarget defines them), the angle between `result`'s and `source`'s world
/// bone directions at every frame (the same frame count), for checking a retargeted clip.
std::vector<BoneDirectionError> bone_direction_errors(const Bvh& source, const Bvh& result, const JointMap& map);

}  // namespace skeleton
}  // namespace bvhtok
