// A mannequin for a skeleton: a tapered capsule along every bone, sized by the body part it belongs to
// (skeleton/body_part.hpp), a head and a palm for each hand, every piece rigidly bound to one joint, so any
// skeleton has a body to watch in an engine, a video or the web player.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok {
inline namespace interchange {

/// A triangle mesh whose every vertex follows one joint (weight 1). Each triangle has its own three
/// vertices, listed in order (no index buffer needed), counter-clockwise seen from outside; the normals
/// are the smooth surface's (shading looks round).
struct RigidSkinnedMesh {
  std::vector<Eigen::Vector3f> positions;  ///< in the bind pose, scene units (metres)
  std::vector<Eigen::Vector3f> normals;    ///< unit, outward
  std::vector<std::uint16_t> joints;       ///< per vertex, the skeleton node it follows
};

/// The mannequin of `skeleton` posed at `bind_positions` (world position of every node, metres). With S the
/// figure's size (the largest extent of the bind pose: its height, or its arm span in a T-pose):
/// - a bone runs from each node's parent to the node (End Sites included: fingertips, toes) and follows the
///   parent; bones shorter than 0.1 % of S are left out, and so
///   are bones from a placement root (TWH's `body_world` on the floor);
/// - its capsule's radius at the start, as a fraction of S: torso 6 %, neck 2.7 %, clavicle 2.4 %, upper arm
///   2.6 %, forearm 2 %, finger 0.5 %, thigh 4.2 %, shin 3 %, foot 2 %, toe 1.6 %; it tapers towards the
///   end (to 70-95 %); a bone of no known part is 16 % of its length thick, within 0.4-3 % of S;
/// - the head is an ellipsoid (13.6 % of S tall, 10.6 % wide) above the head joint, following it; the
///   joints below the head (eyes, jaw, tongue) get nothing, they are inside it;
/// - each hand is a flat palm from the wrist to the finger roots (the wrist-to-finger bones give way to
///   it, the thumb's excepted), following the wrist.
/// Skeletons of more than 65535 nodes get no mesh (joint indices are 16-bit).
RigidSkinnedMesh build_mannequin(const Skeleton& skeleton, const std::vector<Eigen::Vector3d>& bind_positions);

/// A colour per vertex of `mesh` (linear RGB in [0, 1]) by the side its joint's name says
/// (skeleton/body_side.hpp): left blue-grey (0.62, 0.70, 0.86), right red-grey (0.86, 0.66, 0.60), the
/// others light grey (0.80, 0.80, 0.82), so a viewer can tell left from right.
std::vector<Eigen::Vector3f> mannequin_colours(const Skeleton& skeleton, const RigidSkinnedMesh& mesh);

}  // namespace interchange
}  // namespace bvhtok
