// Private to video/: one clip as a mannequin (interchange/mannequin.hpp) posed frame by frame in metres.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "bvhtok/base/error.hpp"
#include "bvhtok/interchange/mannequin.hpp"
#include "bvhtok/skeleton/forward_kinematics.hpp"
#include "bvhtok/video/scene_renderer.hpp"

namespace bvhtok {
inline namespace video {
namespace video_internal {

struct Figure {
  RigidSkinnedMesh mesh;                       ///< in the bind pose (every rotation 0), metres
  std::vector<Eigen::Vector3d> bind_positions; ///< per skeleton node, metres
  std::vector<Eigen::Vector3f> colours;        ///< per mesh vertex
  WorldPoses world;                            ///< every frame at the video rate, metres, laid out (offset applied)
};

/// The figure of `clip` (already at the video rate): metres from the clip's rest height, its start moved to
/// (x_offset, 0) on the floor plane (x, z), lower body held at frame 0 when `hold_lower_body`.
Figure make_figure(const Bvh& clip, double x_offset, bool hold_lower_body);

/// The figure's bind-pose mesh with its colours, every vertex following its skeleton node.
SkinnedMesh skinned_mesh(const Figure& figure);

/// Every skeleton node's rigid motion from the bind pose at `frame` (clamped to the last frame: a shorter clip
/// holds its last pose), into `out` (resized to the node count).
void joint_transforms(const Figure& figure, int frame, std::vector<JointTransform>& out);

/// Every node position of every frame (for framing the camera).
std::vector<Eigen::Vector3d> all_positions(const Figure& figure);

}  // namespace video_internal
}  // namespace video
}  // namespace bvhtok
