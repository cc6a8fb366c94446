// Left and right by joint name: which side of the body a joint's name says, and the name of its partner on
// the other side. Mirroring pairs joints by it (motion/mirror.hpp); pictures and the mannequin tint by it.
#pragma once

#include <string>

namespace bvhtok {
inline namespace skeleton {

/// Which side of the body a joint name says.
enum class BodySide { Centre, Left, Right };

/// The side by the left/right spellings: `_l_`/`_r_` anywhere, `Left`/`Right`, `left`/`right`, `l_`/`r_` as a
/// prefix, `_L`/`_R` as a suffix (tried in that order); Centre when none applies.
BodySide body_side_of_name(const std::string& name);

/// The name with the first of those spellings swapped for the other side's (`b_l_arm` -> `b_r_arm`,
/// `LeftHand` -> `RightHand`), or "" when no spelling applies.
std::string left_right_partner_name(const std::string& name);

}  // namespace skeleton
}  // namespace bvhtok
