// Local poses: the flat, index-ordered form of a clip used by the hot loops (FK, resampling,
// subsets, features). For every frame and every node (joints and End Sites, in Skeleton order) a
// unit quaternion and a translation relative to the parent, in file units.
//
// From channels: the translation is the OFFSET with each position channel replacing the component it
// names (GENEA files carry constant position channels equal to the OFFSET on every joint); the
// rotation is the product of the rotation channels in file order (intrinsic), degrees -> radians.
// The local transform maps child coordinates to parent ones: p_parent = rotation * p_child + translation.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "bvhtok/skeleton/rotation.hpp"
#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok {
inline namespace skeleton {

/// frames x nodes local transforms, frame-major.
struct LocalPoses {
  int frames = 0;
  int nodes = 0;
  LargeVector<Eigen::Quaterniond> rotations;   ///< [f * nodes + n], unit quaternions
  LargeVector<Eigen::Vector3d> translations;   ///< [f * nodes + n], file units

  LocalPoses() = default;
  /// frames x nodes entries, left uninitialised: the caller writes every one.
  LocalPoses(int frames, int nodes);
  std::size_t at(int frame, int node) const { return static_cast<std::size_t>(frame) * nodes + node; }
};

/// Local transforms of every frame of `bvh`.
LocalPoses local_poses_from_channels(const Bvh& bvh);

/// Local transforms of one frame row (`row` holds skeleton.channel_count() values) into `rotations`
/// and `translations`, each with room for skeleton.size() entries.
void local_pose_from_row(const Skeleton& skeleton, const double* row, Eigen::Quaterniond* rotations,
                         Eigen::Vector3d* translations);

/// The rotation order used to write a joint's rotation back to channels: its three rotation channels
/// when it has three; otherwise its axes completed with the missing ones in X, Y, Z order (for no
/// rotation channel at all: ZXY). See `channels_for_rotation`.
EulerOrder write_order(const Joint& joint);

/// Channel values (degrees, file units) for `poses` on `skeleton`, one row per frame. Each joint's
/// rotation is converted to Euler angles in its own channel order, choosing each frame the solution
/// nearest the previous frame (and for frame 0 nearest `first_row_hint`, a row of the same skeleton,
/// when given) so that angles stay continuous. Position channels receive the translation components.
/// Joints must carry channels able to express their pose: a joint with fewer than three rotation
/// channels gets only the angles of its axes (exact when the pose rotates about those axes only).
LargeVector<double> channels_from_local_poses(const Skeleton& skeleton, const LocalPoses& poses,
                                              const double* first_row_hint = nullptr);

}  // namespace skeleton
}  // namespace bvhtok
