// Whether two skeletons are "the same skeleton" for features: whether a joint's local rotation means
// the same pose on both, so that clips of both can share one dataset or one model without retargeting.
#pragma once

#include <string>

#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok {
inline namespace skeleton {

/// What may differ between two recordings of one skeleton: bone lengths (another actor of the same
/// rig), within limits.
struct SkeletonCompareOptions {
  /// Largest angle between a joint's rest OFFSET direction on the two skeletons, degrees. Rigs that
  /// differ in rest pose (T-pose and A-pose arms: about 45 degrees) or in bone axes are further apart.
  double max_rest_angle_degrees = 30;
  /// Largest ratio between the two skeletons' total bone lengths (sum of joint OFFSET lengths); a
  /// skeleton in metres beside one in centimetres is 100 apart, inches and centimetres 2.54.
  double max_size_ratio = 2;
};

/// How `b` differs from `a` as a skeleton, in one sentence naming the first difference found; empty
/// when they are the same skeleton. Compared, End Sites aside: the joint names in order, each joint's
/// parent, each joint's rest direction (OFFSET, when both are longer than 1e-6 of the skeleton's
/// size) and the total size. Channels and End Sites are not compared. `a_name` and `b_name` name the
/// skeletons in the sentence ("'LArm' rests 90 degrees away from its direction in A.bvh ...").
std::string skeleton_difference(const Skeleton& a, const Skeleton& b, const std::string& a_name, const std::string& b_name,
                                const SkeletonCompareOptions& options = {});

}  // namespace skeleton
}  // namespace bvhtok
