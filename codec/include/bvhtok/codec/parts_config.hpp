// The configuration of the body-part codec `parts` (after EMAGE: H. Liu et al., "EMAGE: Towards
// Unified Holistic Co-Speech Gesture Generation via Expressive Masked Audio Gesture Modeling", CVPR
// 2024, arXiv:2401.00374, which tokenizes face, upper body, hands and lower body apart; and the seed
// paper's future work): the feature joints split into groups, one inner codec per group. Schema in
// data-spec/codec-config.md ("parts"). No torch here.
#pragma once

#include <string>
#include <vector>

#include "bvhtok/base/error.hpp"

namespace bvhtok::codec {

/// One body part: a named group of feature joints, tokenized by its own inner codec.
struct BodyPartGroup {
  std::string name;                 ///< "torso", "left_arm", ...: its token stream's name
  std::vector<std::string> joints;  ///< feature joints, in the model's joint order
  bool root = false;                ///< this part also takes the root-motion features (exactly one part does)
};

/// Everything `parts` is configured by.
struct PartsConfig {
  std::string inner = "vqvae";  ///< the registered codec of every part (vqvae, fsq, rvq or a plugin's)
  std::string inner_config;     ///< its YAML config (a mapping), the same for every part; empty: its defaults
  /// Used when `parts` is empty. "arms-torso": each arm with its hand (clavicle to finger tips, by the
  /// joint names' side), the legs with the root motion when there are legs, the rest (spine, neck,
  /// head) as the torso; a group without joints is left out. Joint names are read by
  /// skeleton/body_part.hpp, so TWH, Trinity/Mixamo, CMU and BEAT skeletons all split.
  std::string preset = "arms-torso";
  std::vector<BodyPartGroup> parts;  ///< explicit groups: every feature joint in exactly one
  /// "sequential": the parts train one after another, on all compute threads; "together": all at
  /// once, each on its own thread with threads / parts compute threads (faster on many cores).
  std::string training = "sequential";
};

/// Parses `yaml` (empty: all defaults). Unknown keys and malformed values are errors naming the key and line.
Expected<PartsConfig> parse_parts_config(const std::string& yaml);

/// The config as YAML with the resolved groups written out (parse_parts_config reads it back).
std::string parts_config_yaml(const PartsConfig& config);

/// The groups for the feature `joints` (data-spec/dataset.md order): the explicit ones, checked (a
/// joint named by a part but not among the features, a feature joint in no part or in two, a part
/// without joints, not exactly one root part: errors naming the part and joint), or the preset's.
/// Each group's joints come out in the features' order.
Expected<std::vector<BodyPartGroup>> resolve_parts(const PartsConfig& config, const std::vector<std::string>& joints);

}  // namespace bvhtok::codec
