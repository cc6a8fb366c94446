#include "figure.hpp"

#include <algorithm>

#include "bvhtok/interchange/scene_units.hpp"
#include "bvhtok/skeleton/body_part.hpp"
#include "bvhtok/skeleton/pose.hpp"
#include "bvhtok/base/utf8.hpp"

namespace bvhtok {
inline namespace video {
namespace video_internal {

namespace {

// Hips (every root) and legs at their frame-0 rotation, roots at their frame-0 translation.
void hold_lower_body(const Skeleton& skeleton, LocalPoses& poses) {
  const std::vector<BodyPart> parts = body_parts(skeleton);
  for (int n = 0; n < skeleton.size(); ++n) {
    const bool root = skeleton.node(n).parent < 0;
    if (!root && !is_leg(parts[static_cast<std::size_t>(n)])) continue;
    for (int f = 1; f < poses.frames; ++f) {
      poses.rotations[poses.at(f, n)] = poses.rotations[poses.at(0, n)];
      if (root) poses.translations[poses.at(f, n)] = poses.translations[poses.at(0, n)];
    }
  }
}

}  // namespace

Figure make_figure(const Bvh& clip, double x_offset, bool hold_lower) {
  const Skeleton& skeleton = clip.skeleton;
  const double metres = guess_scene_units(skeleton, UpAxis::Y).metres_per_unit;
  LocalPoses poses = local_poses_from_channels(clip);
  if (hold_lower) hold_lower_body(skeleton, poses);
  Figure figure;
  figure.world = forward_kinematics(skeleton.parents(), poses);
  const Eigen::Vector3d start = figure.world.positions[0];
  const double lift = standing_lift(skeleton, figure.world);
  for (std::size_t i = 0; i < figure.world.positions.size(); ++i)
    figure.world.positions[i] = metres * (figure.world.positions[i] - Eigen::Vector3d(start.x(), 0, start.z())) + Eigen::Vector3d(x_offset, lift * metres, 0);
  for (int n = 0; n < skeleton.size(); ++n) {
    const Joint& j = skeleton.node(n);
    const Eigen::Vector3d p = j.parent < 0 ? Eigen::Vector3d(metres * j.offset) : Eigen::Vector3d(figure.bind_positions[static_cast<std::size_t>(j.parent)] + metres * j.offset);
    figure.bind_positions.push_back(p);
  }
  figure.mesh = build_mannequin(skeleton, figure.bind_positions);
  figure.colours = mannequin_colours(skeleton, figure.mesh);
  return figure;
}

SkinnedMesh skinned_mesh(const Figure& figure) {
  return SkinnedMesh{figure.mesh.positions, figure.mesh.normals, figure.colours, figure.mesh.joints};
}

void joint_transforms(const Figure& figure, int frame, std::vector<JointTransform>& out) {
  const int f = std::min(frame, figure.world.frames - 1);
  out.resize(figure.bind_positions.size());
  for (std::size_t n = 0; n < out.size(); ++n) {
    const int node = static_cast<int>(n);
    const Eigen::Matrix3d r = figure.world.rotations[figure.world.at(f, node)].toRotationMatrix();
    out[n].leftCols<3>() = r.cast<float>();
    out[n].col(3) = (figure.world.positions[figure.world.at(f, node)] - r * figure.bind_positions[n]).cast<float>();
  }
}

std::vector<Eigen::Vector3d> all_positions(const Figure& figure) {
  return std::vector<Eigen::Vector3d>(figure.world.positions.begin(), figure.world.positions.end());
}

}  // namespace video_internal
}  // namespace video
}  // namespace bvhtok
