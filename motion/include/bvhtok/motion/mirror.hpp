// Left/right mirroring, an augmentation: the clip reflected in the YZ plane (x -> -x), with the
// roles of left and right joints swapped. For joints whose names follow a left/right rule
// (skeleton/body_side.hpp: `b_l_`/`b_r_`, `Left`/`Right`, `left`/`right`, `l_`/`r_` first, `_L`/`_R` last) the
// mirrored joint J takes the reflected motion and OFFSET of its partner; unpaired joints (spine,
// head) take their own reflection. In channel terms, for every joint: Xposition negated, Xrotation
// kept, Yrotation and Zrotation negated (M R M with M = diag(-1, 1, 1)), values swapped with the
// partner. FK of the result is the reflection of the original's FK, joint for partner joint, as
// long as partners sit at corresponding places of the hierarchy.
#pragma once

#include <string>
#include <vector>

#include "bvhtok/base/error.hpp"
#include "bvhtok/skeleton/body_side.hpp"
#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok {
inline namespace motion {

/// For every node, its left/right partner (itself when unpaired; End Sites follow their parents).
/// Error when no joint pair is found (the skeleton has no naming rule bvhtok knows).
Expected<std::vector<int>> mirror_partners(const Skeleton& skeleton);

/// The mirrored clip (same hierarchy, names and channel layout).
Expected<Bvh> mirror_left_right(const Bvh& bvh);

}  // namespace motion
}  // namespace bvhtok
