// Feature arrays: the 6D local rotation of every joint, every frame (the paper's T x J x D with D = 6),
// and optionally the root position; and back from features to a BVH clip. Layout in
// data-spec/features.md.
#pragma once

#include <string>
#include <vector>

#include "bvhtok/base/error.hpp"
#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok {
inline namespace motion {

/// Features of one clip. Joints are the skeleton's ROOT/JOINT nodes in skeleton (file) order; End
/// Sites are left out.
struct Features {
  int frames = 0;
  int joints = 0;
  std::vector<float> rotations_6d;     ///< frames x joints x 6: columns 0 and 1 of the local rotation matrix
  std::vector<float> root_positions;   ///< frames x 3, file units; empty unless requested
  std::vector<std::string> joint_names;
};

/// Features of `bvh`; with `root_positions`, also the local translation of the first ROOT.
Features features_from_bvh(const Bvh& bvh, bool root_positions = false);

/// A clip on `skeleton` (which must have features.joints ROOT/JOINT nodes) from 6D rotations; each
/// 6D vector is orthonormalised by Gram-Schmidt. The root translation comes from
/// `features.root_positions` when present, else from its OFFSET; other joints use their OFFSETs.
Expected<Bvh> bvh_from_features(const Skeleton& skeleton, const Features& features, double frame_time);

/// Writes the features as NumPy files: `path` gets the frames x joints x 6 float32 array, and when
/// root positions are present `<path without .npy>.root.npy` gets the frames x 3 array.
Status write_features(const std::string& path, const Features& features);

/// The path of the root-position file that belongs to the feature file `path`.
std::string root_positions_path(const std::string& path);

}  // namespace motion
}  // namespace bvhtok
