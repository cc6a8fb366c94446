// The model's feature matrix, the one layout every codec sees (data-spec/dataset.md, "windows.npy"): per
// frame, the 6D rotation (Zhou et al.: the first two columns of the local rotation matrix) of every
// ROOT/JOINT node of the cleaned skeleton in file order, then root_feature_count(mode) root features (in
// velocity mode vx, vz, height, yaw rate). P = 6 J + root_feature_count(mode). Not normalised here.
// The export features of `bvhtok convert --features` (features.hpp: T x J x 6 plus optional root
// positions) are another, simpler array for users; this file is what models read and write.
#pragma once

#include <string>
#include <vector>

#include "bvhtok/base/error.hpp"
#include "bvhtok/base/large_buffer.hpp"
#include "bvhtok/motion/root.hpp"
#include "bvhtok/skeleton/joint_subset.hpp"
#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok {
inline namespace motion {

/// frames x P features of cleaned poses (`fps`: their frame rate, for the root velocity); sets
/// `feature_size` to P and appends the feature joints' names, in order, to `joint_names`.
LargeVector<float> model_features(const PoseSubset& subset, RootMode mode, double fps, int& feature_size,
                                  std::vector<std::string>& joint_names);

/// A clip on `skeleton` from a feature matrix (frames x P, not normalised, in `skeleton`'s joint
/// order, P = 6 J + root_feature_count(mode)): rotations by Gram-Schmidt; with `velocity`, the root
/// path is integrated from its 4 trajectory features; otherwise the root stays at its OFFSET.
Expected<Bvh> bvh_from_feature_matrix(const Skeleton& skeleton, const float* features, int frames, int feature_size,
                                      RootMode mode, double fps);

}  // namespace motion
}  // namespace bvhtok
