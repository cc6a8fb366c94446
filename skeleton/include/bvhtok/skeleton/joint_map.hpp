// Joint maps: which joint of a source skeleton drives each joint of a target skeleton, for
// retargeting (retarget.hpp). Found by name for the skeletons users have (GENEA/TWH, Trinity, CMU,
// Mixamo, BEAT, Unreal-style names), or read from a YAML file; schema in data-spec/retarget.md.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "bvhtok/base/error.hpp"
#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok {
inline namespace skeleton {

/// Target joint name -> source joint name, one pair per mapped target joint, in target order.
struct JointMap {
  std::vector<std::pair<std::string, std::string>> pairs;
  /// The source joint mapped to `target_joint`, or "" when it is not mapped.
  std::string source_of(const std::string& target_joint) const;
};

/// The map found by name: a target joint whose exact name the source has maps to it; the others by
/// humanoid role (hips, neck, head, shoulders, arms, forearms, hands, legs, feet, toes, three joints
/// of each finger), each role known by its spellings in the skeleton families above (a "prefix:"
/// namespace such as Mixamo's "mixamorig:" and letter case ignored); then the joints between two
/// mapped joints of a chain (the spine, a neck of two joints, twist joints) by their order along it.
/// Every pair keeps the hierarchy: a mapped target joint's mapped ancestors map to its source
/// joint's ancestors. `extra` (from a YAML map) comes first and wins over anything found by name.
Expected<JointMap> match_joints(const Skeleton& source, const Skeleton& target, const JointMap& extra = {},
                                const std::string& map_name = "");

/// Reads a YAML map file: `map:` a mapping of target joint name -> source joint name (a source of
/// `null` or "" leaves that target joint unmapped even when a name would match it).
Expected<JointMap> load_joint_map(const std::string& path);

/// Checks `map` against the skeletons: every target and source name exists (the first missing one is
/// named, with `map_name`), no target joint is mapped twice, and mapped joints keep the hierarchy (a
/// target joint mapped below a mapped target ancestor must be mapped below that ancestor's source
/// joint, so a child mapped above its parent is refused, naming both).
Status check_joint_map(const JointMap& map, const Skeleton& source, const Skeleton& target, const std::string& map_name);

}  // namespace skeleton
}  // namespace bvhtok
