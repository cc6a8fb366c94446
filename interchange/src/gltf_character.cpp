#include "bvhtok/interchange/gltf_character.hpp"

#include <tiny_gltf.h>

#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "bvhtok/base/files.hpp"
#include "bvhtok/base/utf8.hpp"
#include "bvhtok/interchange/gltf_export.hpp"
#include "bvhtok/skeleton/forward_kinematics.hpp"
#include "bvhtok/skeleton/pose.hpp"
#include "bvhtok/skeleton/rotation.hpp"
#include "gltf_buffer.hpp"
#include "rest_skeleton.hpp"

namespace bvhtok {
inline namespace interchange {

namespace {

constexpr int kMaxCharacterJoints = 10000;

bool ends_with_glb(const std::string& path) {
  const std::string lower = ascii_lower(path);
  return lower.size() > 4 && lower.compare(lower.size() - 4, 4, ".glb") == 0;
}

std::string folder_of(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  return slash == std::string::npos ? "." : path.substr(0, slash);
}

Expected<tinygltf::Model> load_model(const std::string& path) {
  std::string bytes;
  if (Status s = read_file(path, bytes); !s) return s.error();
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string error, warning;
  const bool binary = bytes.size() >= 4 && bytes.compare(0, 4, "glTF") == 0;
  const bool ok = binary ? loader.LoadBinaryFromMemory(&model, &error, &warning, reinterpret_cast<const unsigned char*>(bytes.data()),
                                                       static_cast<unsigned>(bytes.size()), folder_of(path))
                         : loader.LoadASCIIFromString(&model, &error, &warning, bytes.data(), static_cast<unsigned>(bytes.size()),
                                                      folder_of(path));
  if (!ok) return file_error(path, "not a glTF file bvhtok can read: " + (error.empty() ? warning : error));
  return model;
}

Eigen::Affine3d node_transform(const tinygltf::Node& node) {
  Eigen::Affine3d m = Eigen::Affine3d::Identity();
  if (node.matrix.size() == 16) {
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) m.matrix()(r, c) = node.matrix[static_cast<std::size_t>(4 * c + r)];
    return m;
  }
  if (node.translation.size() == 3) m.translate(Eigen::Vector3d(node.translation[0], node.translation[1], node.translation[2]));
  if (node.rotation.size() == 4)
    m.rotate(Eigen::Quaterniond(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]).normalized());
  if (node.scale.size() == 3) m.scale(Eigen::Vector3d(node.scale[0], node.scale[1], node.scale[2]));
  return m;
}

// The parent node of every node (-1 for scene roots); an error unless the nodes form a forest.
Expected<std::vector<int>> node_parents(const tinygltf::Model& model, const std::string& path) {
  std::vector<int> parent(model.nodes.size(), -1);
  for (std::size_t n = 0; n < model.nodes.size(); ++n)
    for (int child : model.nodes[n].children) {
      if (child < 0 || static_cast<std::size_t>(child) >= model.nodes.size() || parent[static_cast<std::size_t>(child)] != -1)
        return file_error(path, "node " + std::to_string(n) + " lists child " + std::to_string(child) +
                                    ", which does not exist or has another parent: the nodes are not a tree");
      parent[static_cast<std::size_t>(child)] = static_cast<int>(n);
    }
  // A cycle never reaches a root: walk up from each node until a root or a node known to reach one
  // (every node is walked once: linear in the number of nodes).
  std::vector<char> state(model.nodes.size(), 0);  // 0 unknown, 1 on the current walk, 2 reaches a root
  for (std::size_t n = 0; n < model.nodes.size(); ++n) {
    std::vector<std::size_t> walk;
    int at = static_cast<int>(n);
    while (at >= 0 && state[static_cast<std::size_t>(at)] != 2) {
      if (state[static_cast<std::size_t>(at)] == 1)
        return file_error(path, "node " + std::to_string(at) + " is its own ancestor: the nodes form a cycle");
      state[static_cast<std::size_t>(at)] = 1;
      walk.push_back(static_cast<std::size_t>(at));
      at = parent[static_cast<std::size_t>(at)];
    }
    for (std::size_t w : walk) state[w] = 2;
  }
  return parent;
}

std::vector<Eigen::Affine3d> world_transforms(const tinygltf::Model& model, const std::vector<int>& parent) {
  std::vector<Eigen::Affine3d> world(model.nodes.size());
  std::vector<bool> done(model.nodes.size(), false);
  for (std::size_t n = 0; n < model.nodes.size(); ++n) {
    std::vector<int> chain;  // n and its ancestors not yet done, nearest first
    for (int at = static_cast<int>(n); at >= 0 && !done[static_cast<std::size_t>(at)]; at = parent[static_cast<std::size_t>(at)])
      chain.push_back(at);
    for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
      const std::size_t i = static_cast<std::size_t>(*it);
      const Eigen::Affine3d local = node_transform(model.nodes[i]);
      world[i] = parent[i] < 0 ? local : world[static_cast<std::size_t>(parent[i])] * local;
      done[i] = true;
    }
  }
  return world;
}

}  // namespace

Expected<GltfCharacter> read_gltf_character(const std::string& path) {
  Expected<tinygltf::Model> loaded = load_model(path);
  if (!loaded) return loaded.error();
  const tinygltf::Model& model = *loaded;
  if (model.skins.empty()) return file_error(path, "has no skin: a character needs a skeleton (a glTF skin with its joints)");
  std::size_t chosen = 0;
  for (std::size_t s = 1; s < model.skins.size(); ++s)
    if (model.skins[s].joints.size() > model.skins[chosen].joints.size()) chosen = s;
  const tinygltf::Skin& skin = model.skins[chosen];
  if (skin.joints.empty() || skin.joints.size() > static_cast<std::size_t>(kMaxCharacterJoints))
    return file_error(path, "skin " + std::to_string(chosen) + " has " + std::to_string(skin.joints.size()) +
                                " joints; a character has 1 to " + std::to_string(kMaxCharacterJoints));
  for (int j : skin.joints)
    if (j < 0 || static_cast<std::size_t>(j) >= model.nodes.size())
      return file_error(path, "skin " + std::to_string(chosen) + " names joint node " + std::to_string(j) + ", which does not exist");
  Expected<std::vector<int>> parents = node_parents(model, path);
  if (!parents) return parents.error();
  const std::vector<Eigen::Affine3d> world = world_transforms(model, *parents);
  for (int j : skin.joints)
    if (!world[static_cast<std::size_t>(j)].matrix().allFinite() || world[static_cast<std::size_t>(j)].linear().determinant() == 0)
      return file_error(path, "joint node " + std::to_string(j) + " has a transform that is not finite or not invertible (a zero scale)");

  GltfCharacter character;
  character.skin = skin.name.empty() ? "skin " + std::to_string(chosen) : skin.name;
  std::map<int, int> joint_of_node;
  for (std::size_t j = 0; j < skin.joints.size(); ++j) joint_of_node[skin.joints[j]] = static_cast<int>(j);
  std::vector<character_internal::RestJoint> joints;
  for (int node : skin.joints) {
    int ancestor = (*parents)[static_cast<std::size_t>(node)];  // the nearest ancestor among the joints
    while (ancestor >= 0 && !joint_of_node.count(ancestor)) ancestor = (*parents)[static_cast<std::size_t>(ancestor)];
    joints.push_back({model.nodes[static_cast<std::size_t>(node)].name, ancestor < 0 ? -1 : joint_of_node[ancestor],
                      world[static_cast<std::size_t>(node)]});
  }
  character_internal::RestSkeleton rest = character_internal::rest_skeleton(joints);
  character.rest = std::move(rest.rest);
  character.notes = std::move(rest.notes);
  for (int j : rest.joint_of_node) character.nodes.push_back(j < 0 ? -1 : skin.joints[static_cast<std::size_t>(j)]);
  return character;
}

Status write_gltf_onto_character(const std::string& output, const std::string& character_path, const GltfCharacter& character,
                                 const Bvh& clip, const std::string& animation_name) {
  if (!is_gltf_path(output)) return file_error(output, "a glTF file is named .glb (binary) or .gltf (JSON)");
  if (clip.skeleton.size() != character.rest.skeleton.size() || clip.skeleton.channel_count() != character.rest.skeleton.channel_count())
    return general_error("the clip is not on the character's skeleton (" + std::to_string(clip.skeleton.size()) + " nodes, not " +
                         std::to_string(character.rest.skeleton.size()) + "): retarget it onto the character first");
  Expected<tinygltf::Model> loaded = load_model(character_path);
  if (!loaded) return loaded.error();
  tinygltf::Model model = std::move(loaded).value();
  for (tinygltf::Buffer& b : model.buffers) b.uri.clear();  // all in the new file: the first in GLB's chunk, others embedded
  Expected<std::vector<int>> parents = node_parents(model, character_path);
  if (!parents) return parents.error();
  const std::vector<Eigen::Affine3d> world = world_transforms(model, *parents);
  for (int node : character.nodes)
    if (node >= static_cast<int>(model.nodes.size())) return file_error(character_path, "has changed since it was read");

  // Node-local transforms from the clip's world ones: local = world(parent node)^-1 * world(joint), the
  // parent node's world being its animated joint ancestor's times the static nodes in between.
  const Skeleton& skeleton = clip.skeleton;
  const WorldPoses posed = clip.frames > 0 ? forward_kinematics(clip) : WorldPoses{};
  Expected<std::vector<float>> times = gltf_internal::keyframe_times(clip.frames, clip.frame_time);
  if (!times) return Error{output, 0, 0, times.error().message};
  gltf_internal::BufferBuilder buffer(model);
  tinygltf::Animation animation;
  animation.name = animation_name;
  const int input = clip.frames > 0 ? buffer.add_floats(*times, 1, 0, true) : -1;
  for (int n = 0; n < skeleton.size() && clip.frames > 0; ++n) {
    const int node = character.nodes[static_cast<std::size_t>(n)];
    if (node < 0) continue;
    const int parent_node = (*parents)[static_cast<std::size_t>(node)];
    const int parent_joint = skeleton.node(n).parent;
    // The static part between the joint parent's world transform and the parent node's (identity when the
    // parent node is the parent joint; for a root, the parent node's whole world transform).
    const Eigen::Affine3d parent_rest = parent_node < 0 ? Eigen::Affine3d::Identity() : world[static_cast<std::size_t>(parent_node)];
    const Eigen::Affine3d between = parent_joint < 0 ? parent_rest
                                                     : world[static_cast<std::size_t>(character.nodes[static_cast<std::size_t>(parent_joint)])].inverse(Eigen::Affine) * parent_rest;
    std::vector<float> rotation, translation;
    Eigen::Quaterniond previous = Eigen::Quaterniond::Identity();
    for (int f = 0; f < clip.frames; ++f) {
      const Eigen::Matrix3d parent_world = parent_joint < 0 ? Eigen::Matrix3d::Identity() : posed.rotations[posed.at(f, parent_joint)].toRotationMatrix();
      const Eigen::Matrix3d parent_node_world = parent_world * between.rotation();
      gltf_internal::append_continuous(
          rotation, Eigen::Quaterniond(parent_node_world.transpose() * posed.rotations[posed.at(f, n)].toRotationMatrix()), previous);
      if (parent_joint < 0) {
        const Eigen::Vector3d local = parent_rest.inverse(Eigen::Affine) * posed.positions[posed.at(f, n)];
        translation.insert(translation.end(), {static_cast<float>(local.x()), static_cast<float>(local.y()), static_cast<float>(local.z())});
      }
    }
    gltf_internal::add_linear_channel(animation, input, buffer.add_floats(rotation, 4), node, "rotation");
    if (parent_joint < 0) gltf_internal::add_linear_channel(animation, input, buffer.add_floats(translation, 3), node, "translation");
  }
  if (clip.frames > 0) model.animations.insert(model.animations.begin(), animation);
  std::ostringstream out;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&model, out, !ends_with_glb(output), ends_with_glb(output)))
    return file_error(output, "tinygltf could not write the glTF");
  return write_file_atomically(output, std::move(out).str());
}

}  // namespace interchange
}  // namespace bvhtok
