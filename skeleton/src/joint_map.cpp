#include "bvhtok/skeleton/joint_map.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <set>
#include <string_view>

#include "bvhtok/base/files.hpp"
#include "bvhtok/base/utf8.hpp"

namespace bvhtok {
inline namespace skeleton {

namespace {

// A name without a "prefix:" namespace, lower case: "mixamorig:LeftArm" -> "leftarm".
std::string plain_name(const std::string& name) {
  const std::size_t colon = name.rfind(':');
  return ascii_lower(std::string_view(name).substr(colon == std::string::npos ? 0 : colon + 1));
}

// The target and source nodes of the pair `t: s`; an error naming `map_name` when either is missing.
Expected<std::pair<int, int>> pair_nodes(const std::string& t, const std::string& s, const Skeleton& source, const Skeleton& target,
                                         const std::string& map_name) {
  const int ti = target.find(t), si = source.find(s);
  if (ti < 0) return file_error(map_name, "maps '" + t + "', but the target skeleton has no joint of that name");
  if (si < 0) return file_error(map_name, "maps '" + t + "' to '" + s + "', but the source skeleton has no joint of that name");
  return std::make_pair(ti, si);
}

// Humanoid roles and their spellings (plain names). Side-dependent spellings use {Side} (left /
// right), {S} (l / r) and {s} (l / r, for b_l_ and _l styles); all compared in lower case.
struct Role {
  std::string name;
  std::vector<std::string> spellings;
};

std::vector<Role> humanoid_roles() {
  std::vector<Role> roles = {{"hips", {"hips", "b_root", "pelvis", "hip"}},
                             {"neck", {"neck", "b_neck0", "neck_01"}},
                             {"head", {"head", "b_head"}}};
  const std::vector<std::pair<std::string, std::vector<std::string>>> sided = {
      {"shoulder", {"{side}shoulder", "b_{s}_shoulder", "{s}shoulder", "clavicle_{s}", "{side}collar"}},
      {"upper_arm", {"{side}arm", "b_{s}_arm", "{s}arm", "upperarm_{s}", "{side}uparm"}},
      {"lower_arm", {"{side}forearm", "b_{s}_forearm", "{s}arm1", "lowerarm_{s}", "{side}lowarm"}},
      {"hand", {"{side}hand", "b_{s}_wrist", "{s}hand", "hand_{s}"}},
      {"upper_leg", {"{side}upleg", "b_{s}_upleg", "{s}upleg", "thigh_{s}"}},
      {"lower_leg", {"{side}leg", "b_{s}_leg", "{s}leg", "calf_{s}"}},
      {"foot", {"{side}foot", "b_{s}_foot", "{s}foot", "foot_{s}"}},
      {"toes", {"{side}toebase", "b_{s}_toebase", "{s}toebase", "ball_{s}", "{side}toe"}}};
  const std::vector<std::pair<std::string, std::vector<std::string>>> fingers = {
      {"thumb", {"{side}handthumb#", "b_{s}_thumb#", "{s}handt#", "thumb_0#_{s}"}},
      {"index", {"{side}handindex#", "b_{s}_index#", "{s}handi#", "index_0#_{s}"}},
      {"middle", {"{side}handmiddle#", "b_{s}_middle#", "{s}handm#", "middle_0#_{s}"}},
      {"ring", {"{side}handring#", "b_{s}_ring#", "{s}handr#", "ring_0#_{s}"}},
      {"little", {"{side}handpinky#", "b_{s}_pinky#", "{s}handp#", "pinky_0#_{s}"}}};
  auto fill = [](std::string text, const std::string& side, const std::string& s, const std::string& digit) {
    for (auto [key, value] : std::vector<std::pair<std::string, std::string>>{{"{side}", side}, {"{s}", s}, {"#", digit}})
      for (std::size_t at; (at = text.find(key)) != std::string::npos;) text.replace(at, key.size(), value);
    return text;
  };
  for (const auto& [side, s] : std::vector<std::pair<std::string, std::string>>{{"left", "l"}, {"right", "r"}}) {
    for (const auto& [role, spellings] : sided) {
      Role r{s + "_" + role, {}};
      for (const std::string& spelling : spellings) r.spellings.push_back(fill(spelling, side, s, ""));
      roles.push_back(r);
    }
    for (const auto& [finger, spellings] : fingers)
      for (int k = 1; k <= 3; ++k) {
        Role r{s + "_" + finger + std::to_string(k), {}};
        for (const std::string& spelling : spellings) r.spellings.push_back(fill(spelling, side, s, std::to_string(k)));
        roles.push_back(r);
      }
  }
  return roles;
}

// The first joint (not End Site) of `s` whose plain name is one of the role's spellings, or -1.
int find_role(const Skeleton& s, const Role& role) {
  for (const std::string& spelling : role.spellings)
    for (int i = 0; i < s.size(); ++i)
      if (!s.node(i).end_site && plain_name(s.node(i).name) == spelling) return i;
  return -1;
}

bool is_ancestor(const Skeleton& s, int ancestor, int node) {
  for (int p = s.node(node).parent; p >= 0; p = s.node(p).parent)
    if (p == ancestor) return true;
  return false;
}

// The nearest ancestor of `node` in `mapped` (target index -> source index), or -1.
int nearest_mapped_ancestor(const Skeleton& s, int node, const std::map<int, int>& mapped) {
  for (int p = s.node(node).parent; p >= 0; p = s.node(p).parent)
    if (mapped.count(p)) return p;
  return -1;
}

// The joints strictly between `ancestor` and `node`, from the ancestor down.
std::vector<int> between(const Skeleton& s, int ancestor, int node) {
  std::vector<int> out;
  for (int p = s.node(node).parent; p >= 0 && p != ancestor; p = s.node(p).parent) out.push_back(p);
  std::reverse(out.begin(), out.end());
  return out;
}

// Maps the target joints between two mapped joints to the source joints between their images, by
// their order along the chain (the longer chain leaves some of its joints out).
void map_chains(const Skeleton& source, const Skeleton& target, std::map<int, int>& mapped, const std::set<int>& excluded) {
  const std::map<int, int> anchors = mapped;
  for (const auto& [t, s] : anchors) {
    const int a = nearest_mapped_ancestor(target, t, anchors);
    if (a < 0 || !is_ancestor(source, anchors.at(a), s)) continue;
    const std::vector<int> tc = between(target, a, t), sc = between(source, anchors.at(a), s);
    if (tc.empty() || sc.empty()) continue;
    const double n = static_cast<double>(tc.size()), m = static_cast<double>(sc.size());
    if (tc.size() >= sc.size()) {
      for (std::size_t k = 0; k < sc.size(); ++k) {
        const std::size_t i = static_cast<std::size_t>(std::lround((k + 1) / (m + 1) * (n + 1))) - 1;
        if (!excluded.count(tc[i])) mapped[tc[i]] = sc[k];
      }
    } else {
      for (std::size_t i = 0; i < tc.size(); ++i) {
        const std::size_t k = static_cast<std::size_t>(std::lround((i + 1) / (n + 1) * (m + 1))) - 1;
        if (!excluded.count(tc[i])) mapped[tc[i]] = sc[k];
      }
    }
  }
}

}  // namespace

std::string JointMap::source_of(const std::string& target_joint) const {
  for (const auto& [t, s] : pairs)
    if (t == target_joint) return s;
  return "";
}

Status check_joint_map(const JointMap& map, const Skeleton& source, const Skeleton& target, const std::string& map_name) {
  const std::string in = map_name.empty() ? "the joint map" : map_name;
  std::map<int, int> mapped;
  for (const auto& [t, s] : map.pairs) {
    Expected<std::pair<int, int>> nodes = pair_nodes(t, s, source, target, map_name);
    if (!nodes) return nodes.error();
    if (!mapped.insert(*nodes).second) return file_error(map_name, "maps '" + t + "' twice");
  }
  for (const auto& [t, s] : mapped) {
    const int a = nearest_mapped_ancestor(target, t, mapped);
    if (a < 0 || is_ancestor(source, mapped.at(a), s)) continue;
    return file_error(map_name, in + " maps '" + target.node(t).name + "' (below '" + target.node(a).name + "' in the target) to '" +
                                    source.node(s).name + "', which is not below '" + source.node(mapped.at(a)).name +
                                    "' (the source joint of '" + target.node(a).name +
                                    "'): a child mapped above or beside its parent breaks the hierarchy");
  }
  return {};
}

Expected<JointMap> match_joints(const Skeleton& source, const Skeleton& target, const JointMap& extra, const std::string& map_name) {
  std::map<int, int> mapped;
  std::set<int> excluded, used;
  for (const auto& [t, s] : extra.pairs) {
    if (s.empty() && target.find(t) >= 0) {
      excluded.insert(target.find(t));
      continue;
    }
    Expected<std::pair<int, int>> nodes = pair_nodes(t, s, source, target, map_name);
    if (!nodes) return nodes.error();
    mapped[nodes->first] = nodes->second;
    used.insert(nodes->second);
  }
  auto try_map = [&](int ti, int si) {
    if (ti < 0 || si < 0 || mapped.count(ti) || excluded.count(ti) || used.count(si)) return;
    mapped[ti] = si;
    used.insert(si);
  };
  for (int ti = 0; ti < target.size(); ++ti)
    if (!target.node(ti).end_site) try_map(ti, source.find(target.node(ti).name));
  for (const Role& role : humanoid_roles()) try_map(find_role(target, role), find_role(source, role));
  // Pairs found by name that break the hierarchy are dropped (a user map is checked, not mended).
  for (bool changed = true; changed;) {
    changed = false;
    for (auto it = mapped.begin(); it != mapped.end(); ++it) {
      const int a = nearest_mapped_ancestor(target, it->first, mapped);
      if (a < 0 || is_ancestor(source, mapped.at(a), it->second) || extra.source_of(target.node(it->first).name) != "") continue;
      mapped.erase(it);
      changed = true;
      break;
    }
  }
  map_chains(source, target, mapped, excluded);
  JointMap out;
  for (const auto& [t, s] : mapped) out.pairs.emplace_back(target.node(t).name, source.node(s).name);
  if (Status s = check_joint_map(out, source, target, map_name); !s) return s.error();
  return out;
}

Expected<JointMap> load_joint_map(const std::string& path) {
  std::ifstream in(path);
  if (!in) return file_error(path, "cannot open the joint map file");
  remember_input(path);
  auto at = [&](const YAML::Mark& mark, std::string message) { return Error{path, mark.line + 1, mark.column + 1, std::move(message)}; };
  try {
    const YAML::Node root = YAML::Load(in);
    if (!root.IsMap() || !root["map"]) return at(root.Mark(), "expected a mapping with 'map:' (target joint: source joint)");
    for (const auto& entry : root)
      if (entry.first.as<std::string>() != "map") return at(entry.first.Mark(), "unknown key '" + entry.first.as<std::string>() + "' (expected 'map')");
    const YAML::Node map = root["map"];
    if (!map.IsMap()) return at(map.Mark(), "'map' must be a mapping of target joint names to source joint names");
    JointMap out;
    std::set<std::string> seen;
    for (const auto& entry : map) {
      if (!entry.first.IsScalar() || !(entry.second.IsScalar() || entry.second.IsNull()))
        return at(entry.first.Mark(), "each entry must be 'target_joint: source_joint' (names, or null for unmapped)");
      const std::string target = entry.first.as<std::string>();
      if (!seen.insert(target).second) return at(entry.first.Mark(), "'" + target + "' is mapped twice");
      out.pairs.emplace_back(target, entry.second.IsNull() ? "" : entry.second.as<std::string>());
    }
    return out;
  } catch (const YAML::Exception& e) {
    return at(e.mark, e.msg);
  }
}

}  // namespace skeleton
}  // namespace bvhtok
