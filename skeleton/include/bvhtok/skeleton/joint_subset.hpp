// Joint subsets: keep some joints of a skeleton, with every kept joint's world transform unchanged.
//
// - Removed joints between kept ones (GENEA's p_r_scap, p_l_scap, p_l_delt, p_navel) are folded into
//   the kept child: its new local transform is the product of the removed ones' and its own. When
//   the folded translation moves over time the child carries it through position channels; when the
//   folded rotation is not the identity it gets three rotation channels.
// - The subset's root absorbs the motion of all removed ancestors (world transform unchanged).
// - A kept joint left with no children gets one End Site at the mean rest offset of its removed
//   children (a hand without fingers ends at the centre of the finger roots). Its own End Sites stay.
// - Joint order: the order of the source file's hierarchy (depth first), whatever the order of the
//   list. The list must name existing joints exactly (case-sensitive) and form one tree.
// Presets and the YAML file format are in data-spec/joint-subsets.md.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "bvhtok/base/error.hpp"
#include "bvhtok/skeleton/pose.hpp"
#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok {
inline namespace skeleton {

/// A named list of joint names.
struct JointSubset {
  std::string name;
  std::vector<std::string> joints;
};

/// The built-in presets: "twh-upper" (GENEA 2022 upper body, 18 joints), "twh-full" (GENEA 2022 full
/// body, 24), "trinity-upper" (GENEA 2020 / Trinity upper body, 15), "trinity-full" (Trinity, 22),
/// and BEAT (v1)'s skeleton: "beat-upper" (15), "beat-upper-fingers" (51), "beat-full" (24),
/// "beat-full-fingers" (60). Lists in data-spec/joint-subsets.md.
std::optional<JointSubset> joint_subset_preset(std::string_view name);
/// Names of all presets, for help texts.
std::vector<std::string> joint_subset_preset_names();

/// Reads a subset from a YAML file: `name:` (optional) and `joints:` (a list of names).
Expected<JointSubset> load_joint_subset(const std::string& path);

/// A preset name, or else the path of a YAML file.
Expected<JointSubset> resolve_joint_subset(const std::string& preset_or_path);

/// A subset on local poses, for pipelines that already hold them (resample, then select, then write):
/// the subset skeleton with its channels decided, its poses, and for each subset node the source
/// node it came from (-1 for an End Site made for a joint that lost its children).
struct PoseSubset {
  Skeleton skeleton;
  LocalPoses poses;
  std::vector<int> source_of;
};

/// The subset of `poses` (frames x source.size()); with 0 frames the rest pose decides offsets.
Expected<PoseSubset> select_joint_poses(const Skeleton& source, const LocalPoses& poses, const JointSubset& subset,
                                        const std::string& file_name = "");

/// Channel values of a PoseSubset, continuous from frame to frame; frame 0 is chosen nearest the
/// source's first row (degrees, `source` layout) for joints that kept their channels. May be null.
LargeVector<double> subset_channels(const PoseSubset& subset, const Skeleton& source, const double* source_first_row);

/// The clip restricted to `subset`. Errors (naming `file_name`) for unknown or repeated names and
/// for a list that does not form one tree.
Expected<Bvh> select_joints(const Bvh& bvh, const JointSubset& subset, const std::string& file_name = "");

/// The way back from a subset: unfold_joints puts a clip on a subset skeleton (a "modelled" clip, e.g.
/// decoded by a codec) onto the full skeleton it was cut from. How the modelled clip's frame relates
/// to the full skeleton's world:
struct UnfoldOptions {
  /// false: the modelled clip's world is the full skeleton's world (root mode `keep`); true: it is, frame
  /// by frame, the world frame of the full-skeleton parent of the modelled root, as the template moves
  /// it (root mode `fix`, whose root rotation is relative to its original parent).
  bool relative_to_root_parent = false;
  /// A rigid placement applied to the modelled clip first (modelled world -> that frame): p -> R p + t.
  Eigen::Quaterniond placement_rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d placement_translation = Eigen::Vector3d::Zero();
  /// true: the modelled root goes to its modelled position, through its position channels in the full
  /// skeleton. false: it keeps the full clip's translation and the modelled clip follows it (for
  /// motion whose root position carries nothing, as decoded `keep` and `fix` features).
  bool root_position = true;
  /// Names the full clip (the template file) in errors.
  std::string template_name;
};

/// `modelled` unfolded onto `full`, a clip of the full skeleton holding the values the joints the
/// model lacks should take at the modelled clip's frames (the template sampled at those frames; same
/// frame count). The result has exactly `full`'s hierarchy (names, offsets, channel orders, End Sites)
/// and `modelled`'s frames and frame time. Per frame, in full-skeleton order:
/// - a joint the modelled clip lacks keeps `full`'s channel values, unchanged: in-between joints folded
///   into their kept child, ancestors of the modelled root, fingers, End Sites;
/// - a modelled joint gets the local rotation that gives it its modelled world rotation (after the
///   placement above): local = inverse(parent's world in the result) * world; written in its own
///   channel order, the Euler solution nearest the previous frame's (frame 0: nearest `full`'s);
/// - if it has position channels there, the local translation that puts it at its modelled world
///   position (file units), as far as its position channels reach (the modelled root: only with
///   `root_position`); otherwise `full`'s translation. After the root, the placement follows the
///   root's actual position, so positions relative to the root are the modelled ones.
/// So every modelled joint with three rotation channels in `full` has its modelled world rotation
/// (to rounding, about 1e-12 rad in memory). A joint with fewer gets the angles of its axes only;
/// its children are solved against what was written.
/// Errors (naming options.template_name): `full` lacks a modelled joint (all missing names listed;
/// one whose name differs only in case or a "namespace:" prefix is named with its template spelling),
/// a modelled joint that is not below its modelled parent in `full`, several modelled roots, or frame
/// counts that differ.
Expected<Bvh> unfold_joints(const Bvh& modelled, const Bvh& full, const UnfoldOptions& options = {});

}  // namespace skeleton
}  // namespace bvhtok
