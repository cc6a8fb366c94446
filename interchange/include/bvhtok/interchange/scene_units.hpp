// From BVH's units and up axis to glTF's: metres, Y up, right-handed (+Z forward). A BVH file says
// neither its unit nor its up axis; GENEA's is centimetres and Y up, CMU's (cgspeed) about 5.6 cm
// and Y up, some exporters' Z up. Specified in data-spec/gltf.md.
#pragma once

#include <Eigen/Geometry>
#include <string>

#include "bvhtok/skeleton/forward_kinematics.hpp"
#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok {
inline namespace interchange {

/// The axis that points up in a BVH file. glTF's is always +Y.
enum class UpAxis { Y, Z };

/// How file coordinates become glTF scene coordinates: p_scene = metres_per_unit * (up_rotation * p_file).
struct SceneUnits {
  double metres_per_unit = 0.01;  ///< metres per BVH file unit (0.01 for centimetres)
  UpAxis up = UpAxis::Y;          ///< the file's up axis
  std::string chosen_from;        ///< how metres_per_unit was decided, for reports ("--scale", "height 170 -> cm")
};

/// The rotation that turns the file's up axis into +Y, keeping the frame right-handed: identity for
/// Y up; for Z up -90 degrees about X ((x, y, z) -> (x, z, -y)).
Eigen::Quaterniond up_rotation(UpAxis up);

/// The height of the skeleton in its OFFSET pose (every rotation 0) along `up`, in file units: the
/// distance between its lowest and highest node, End Sites included.
double rest_height(const Skeleton& skeleton, UpAxis up);

/// metres_per_unit guessed from the rest height: of metres (1), centimetres (0.01), millimetres
/// (0.001) and inches (0.0254), the unit that makes the height nearest a person's 1.7 m, if that puts
/// it within 1.0 .. 2.3 m (an adult); otherwise the factor that makes it exactly 1.7 m (CMU's 1/0.45 inch unit,
/// a character of another size). A skeleton with no height (one node) gets 0.01.
SceneUnits guess_scene_units(const Skeleton& skeleton, UpAxis up);

/// How far to raise a figure (in `world`'s units, Y up) so that it stands on the floor y = 0: for a skeleton
/// with legs (skeleton/body_part.hpp), its lowest node over every frame of `world` ends 1.5 % of its height
/// (the frames' vertical extent) above the floor, the thickness of a foot; clips whose root sits at the
/// origin, with the feet below it, stand up. 0 for a skeleton without legs (it stays where it is).
double standing_lift(const Skeleton& skeleton, const WorldPoses& world);

}  // namespace interchange
}  // namespace bvhtok
