#include "bvhtok/codec/parts_config.hpp"

#include <algorithm>
#include <map>
#include <sstream>

#include "bvhtok/base/yaml_config.hpp"
#include "bvhtok/skeleton/body_part.hpp"
#include "bvhtok/skeleton/body_side.hpp"

namespace bvhtok::codec {

namespace {

const char* const kConfigName = "parts codec config";

Error config_error(const YAML::Mark& mark, const std::string& message) { return config::error_at(kConfigName, mark, message); }

bool is_arm(BodyPart part) {
  return part == BodyPart::Clavicle || part == BodyPart::UpperArm || part == BodyPart::Forearm || part == BodyPart::Hand ||
         part == BodyPart::Finger;
}

// The "arms-torso" groups of `joints`.
std::vector<BodyPartGroup> arms_and_torso(const std::vector<std::string>& joints) {
  BodyPartGroup torso{"torso", {}, false}, left{"left_arm", {}, false}, right{"right_arm", {}, false}, legs{"lower_body", {}, true};
  for (const std::string& joint : joints) {
    const BodyPart part = body_part_of_name(joint);
    const BodySide side = body_side_of_name(joint);
    if (is_arm(part) && side == BodySide::Left) left.joints.push_back(joint);
    else if (is_arm(part) && side == BodySide::Right) right.joints.push_back(joint);
    else if (is_leg(part)) legs.joints.push_back(joint);
    else torso.joints.push_back(joint);
  }
  if (legs.joints.empty()) torso.root = true;  // an upper-body model: the torso carries the root motion
  std::vector<BodyPartGroup> groups;
  for (BodyPartGroup* g : {&torso, &left, &right, &legs})
    if (!g->joints.empty()) groups.push_back(std::move(*g));
  if (!groups.empty() && std::none_of(groups.begin(), groups.end(), [](const BodyPartGroup& g) { return g.root; }))
    groups.front().root = true;
  return groups;
}

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

}  // namespace

Expected<PartsConfig> parse_parts_config(const std::string& yaml) {
  PartsConfig c;
  try {
    const YAML::Node root = YAML::Load(yaml);
    if (!root || root.IsNull()) return c;
    if (!root.IsMap()) return config_error(root.Mark(), "the parts codec config must be a YAML mapping");
    for (const auto& item : root) {
      const std::string key = item.first.as<std::string>();
      const YAML::Node& value = item.second;
      if (key == "inner") {
        c.inner = value.as<std::string>();
      } else if (key == "inner_config") {
        if (!value.IsMap() && !value.IsNull()) return config_error(value.Mark(), "inner_config must be a mapping (the inner codec's config)");
        if (value.IsMap() && value.size() > 0) {  // an empty mapping is the defaults, as no inner_config
          YAML::Emitter out;
          out << value;
          c.inner_config = std::string(out.c_str()) + "\n";
        }
      } else if (key == "preset") {
        c.preset = value.as<std::string>();
        if (c.preset != "arms-torso") return config_error(value.Mark(), "unknown preset '" + c.preset + "' (known: arms-torso)");
      } else if (key == "training") {
        c.training = value.as<std::string>();
        if (c.training != "sequential" && c.training != "together")
          return config_error(value.Mark(), "training must be sequential or together, not '" + c.training + "'");
      } else if (key == "parts") {
        if (!value.IsSequence() || value.size() == 0) return config_error(value.Mark(), "parts must be a list of parts");
        for (const YAML::Node& node : value) {
          if (!node.IsMap()) return config_error(node.Mark(), "a part is a mapping with name, joints and optionally root");
          BodyPartGroup g;
          for (const auto& field : node) {
            const std::string name = field.first.as<std::string>();
            if (name == "name") g.name = field.second.as<std::string>();
            else if (name == "joints") g.joints = field.second.as<std::vector<std::string>>();
            else if (name == "root") g.root = field.second.as<bool>();
            else return config_error(field.first.Mark(), "unknown key 'parts." + name + "' (known: name, joints, root)");
          }
          if (g.name.empty()) return config_error(node.Mark(), "a part needs a name");
          c.parts.push_back(std::move(g));
        }
      } else {
        return config_error(item.first.Mark(), "unknown key '" + key + "' (known: inner, inner_config, preset, parts, training)");
      }
    }
  } catch (const YAML::Exception& e) {
    return config_error(e.mark, e.msg);
  }
  if (c.inner.empty() || c.inner == "parts") return general_error(std::string(kConfigName) + ": inner must name another codec");
  return c;
}

std::string parts_config_yaml(const PartsConfig& c) {
  YAML::Emitter out;
  out << YAML::BeginMap << YAML::Key << "inner" << YAML::Value << c.inner;
  out << YAML::Key << "inner_config" << YAML::Value;
  const YAML::Node inner = YAML::Load(c.inner_config);
  if (inner && inner.IsMap() && inner.size() > 0) out << inner;
  else out << YAML::Flow << YAML::BeginMap << YAML::EndMap;
  out << YAML::Key << "preset" << YAML::Value << c.preset;
  out << YAML::Key << "training" << YAML::Value << c.training;
  if (!c.parts.empty()) {
    out << YAML::Key << "parts" << YAML::Value << YAML::BeginSeq;
    for (const BodyPartGroup& g : c.parts)
      out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << g.name << YAML::Key << "joints" << YAML::Value << YAML::Flow
          << g.joints << YAML::Key << "root" << YAML::Value << g.root << YAML::EndMap;
    out << YAML::EndSeq;
  }
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

Expected<std::vector<BodyPartGroup>> resolve_parts(const PartsConfig& config, const std::vector<std::string>& joints) {
  if (joints.empty()) return general_error("the parts codec needs the names of the feature joints (none were given)");
  std::vector<BodyPartGroup> groups = config.parts.empty() ? arms_and_torso(joints) : config.parts;
  std::map<std::string, std::string> owner;  // joint -> part
  int roots = 0;
  for (BodyPartGroup& g : groups) {
    if (g.joints.empty()) return general_error("part '" + g.name + "' has no joints");
    roots += g.root;
    for (const std::string& joint : g.joints) {
      if (std::find(joints.begin(), joints.end(), joint) == joints.end())
        return general_error("part '" + g.name + "' names joint '" + joint + "', which the features do not have (they have: " +
                             joined(joints) + ")");
      if (!owner.emplace(joint, g.name).second)
        return general_error("joint '" + joint + "' is in two parts, '" + owner[joint] + "' and '" + g.name + "'");
    }
    std::sort(g.joints.begin(), g.joints.end(), [&](const std::string& a, const std::string& b) {
      return std::find(joints.begin(), joints.end(), a) < std::find(joints.begin(), joints.end(), b);
    });
  }
  for (const std::string& joint : joints)
    if (!owner.count(joint)) return general_error("joint '" + joint + "' is in no part: every feature joint needs one");
  if (roots != 1)
    return general_error("exactly one part must take the root motion (root: true), not " + std::to_string(roots));
  for (std::size_t a = 0; a < groups.size(); ++a)
    for (std::size_t b = a + 1; b < groups.size(); ++b)
      if (groups[a].name == groups[b].name) return general_error("two parts are named '" + groups[a].name + "'");
  return groups;
}

}  // namespace bvhtok::codec
