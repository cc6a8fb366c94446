// What the root of a joint subset carries (data-spec/dataset.md, "Root handling"):
//   keep      the removed ancestors' motion is folded into the subset root: world transforms are
//             unchanged (the default, as `convert` does);
//   fix       that motion is dropped: the root keeps only its own rotation relative to its original
//             parent, and its translation is held at frame 0's (the paper's fixed root; the GENEA
//             baseline's upper-body features are b_spine0 relative to b_root);
//   velocity  like keep, but for features the root's world motion becomes, per frame, its velocity
//             on the ground plane in its own heading frame, its height and its heading change, and
//             its rotation loses the heading; decode integrates the trajectory back.
// Up is +Y, the ground plane is XZ, the heading is the yaw of the root's +Z axis (BVH convention).
#pragma once

#include <optional>
#include <string_view>
#include <vector>

#include "bvhtok/skeleton/joint_subset.hpp"
#include "bvhtok/skeleton/pose.hpp"

namespace bvhtok {
inline namespace motion {

enum class RootMode { Keep, Fix, Velocity };

/// "keep", "fix", "velocity"; nullopt otherwise.
std::optional<RootMode> parse_root_mode(std::string_view name);
std::string_view root_mode_name(RootMode mode);

/// Number of per-frame root trajectory features a mode adds to the joint features (4 for velocity).
int root_feature_count(RootMode mode);

/// Applies `fix` to a subset made from `source` poses (keep and velocity leave the poses alone).
void apply_root_mode(PoseSubset& subset, const LocalPoses& source, RootMode mode);

/// The velocity representation of node 0's trajectory (which must be a root), frames x 4:
/// (vx, vz) in the heading frame of the frame (units per second; frame 0 is 0), height y (units),
/// yaw rate (radians per second; frame 0 is 0). Removes the heading from node 0's rotations.
std::vector<float> extract_root_velocity(LocalPoses& poses, double fps);

/// The inverse: node 0's rotation gets its heading back and its translation is integrated from the
/// trajectory, starting at (0, y0, 0) with heading 0. Equal to the original up to that rigid motion.
void integrate_root_velocity(LocalPoses& poses, const float* trajectory, double fps);

/// Yaw (radians, about +Y) of the heading of a rotation: the angle of its +Z axis on the XZ plane.
double heading_of(const Eigen::Quaterniond& rotation);

}  // namespace motion
}  // namespace bvhtok
