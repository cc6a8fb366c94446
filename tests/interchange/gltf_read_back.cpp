#include "gltf_read_back.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>

namespace bvhtok::test {

tinygltf::Model parse_gltf(const std::string& bytes, bool binary) {
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string error, warning;
  const bool ok = binary ? loader.LoadBinaryFromMemory(&model, &error, &warning, reinterpret_cast<const unsigned char*>(bytes.data()),
                                                       static_cast<unsigned>(bytes.size()))
                         : loader.LoadASCIIFromString(&model, &error, &warning, bytes.data(), static_cast<unsigned>(bytes.size()), "");
  REQUIRE_MESSAGE(ok, "tinygltf: " << error << warning);
  return model;
}

std::vector<float> accessor_floats(const tinygltf::Model& model, int index) {
  const tinygltf::Accessor& accessor = model.accessors.at(static_cast<std::size_t>(index));
  const bool shorts = accessor.componentType == TINYGLTF_COMPONENT_TYPE_SHORT && accessor.normalized;
  REQUIRE((accessor.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT || shorts));
  const tinygltf::BufferView& view = model.bufferViews.at(static_cast<std::size_t>(accessor.bufferView));
  const std::vector<unsigned char>& buffer = model.buffers.at(static_cast<std::size_t>(view.buffer)).data;
  const std::size_t width = static_cast<std::size_t>(tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(accessor.type)));
  std::vector<float> values(accessor.count * width);
  const std::size_t start = view.byteOffset + accessor.byteOffset;
  if (!shorts) {
    REQUIRE(start + values.size() * sizeof(float) <= buffer.size());
    std::memcpy(values.data(), buffer.data() + start, values.size() * sizeof(float));
    return values;
  }
  // Normalized signed shorts (glTF 2.0, "Animations"): max(c / 32767, -1).
  std::vector<std::int16_t> raw(values.size());
  REQUIRE(start + raw.size() * sizeof(std::int16_t) <= buffer.size());
  std::memcpy(raw.data(), buffer.data() + start, raw.size() * sizeof(std::int16_t));
  for (std::size_t i = 0; i < raw.size(); ++i) values[i] = std::max(static_cast<float>(raw[i]) / 32767.0f, -1.0f);
  return values;
}

std::map<std::string, Eigen::Vector3d> world_positions_at_key(const tinygltf::Model& model, int key) {
  const std::size_t count = model.nodes.size();
  std::vector<Eigen::Vector3d> translation(count, Eigen::Vector3d::Zero());
  std::vector<Eigen::Quaterniond> rotation(count, Eigen::Quaterniond::Identity());
  std::vector<int> parent(count, -1);
  for (std::size_t n = 0; n < count; ++n) {
    const tinygltf::Node& node = model.nodes[n];
    if (node.translation.size() == 3) translation[n] = {node.translation[0], node.translation[1], node.translation[2]};
    if (node.rotation.size() == 4) rotation[n] = Eigen::Quaterniond(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]);
    for (int child : node.children) parent[static_cast<std::size_t>(child)] = static_cast<int>(n);
  }
  if (key >= 0 && !model.animations.empty()) {
    const tinygltf::Animation& animation = model.animations[0];
    for (const tinygltf::AnimationChannel& channel : animation.channels) {
      const std::vector<float> out = accessor_floats(model, animation.samplers.at(static_cast<std::size_t>(channel.sampler)).output);
      const std::size_t n = static_cast<std::size_t>(channel.target_node), k = static_cast<std::size_t>(key);
      if (channel.target_path == "translation") translation[n] = {out.at(3 * k), out.at(3 * k + 1), out.at(3 * k + 2)};
      if (channel.target_path == "rotation") rotation[n] = Eigen::Quaterniond(out.at(4 * k + 3), out.at(4 * k), out.at(4 * k + 1), out.at(4 * k + 2));
    }
  }
  // Parents first: nodes are composed in an order where each parent is done before its children.
  std::vector<Eigen::Affine3d> world(count, Eigen::Affine3d::Identity());
  std::vector<bool> done(count, false);
  std::map<std::string, Eigen::Vector3d> positions;
  for (std::size_t pass = 0; pass < count; ++pass)
    for (std::size_t n = 0; n < count; ++n) {
      if (done[n] || (parent[n] >= 0 && !done[static_cast<std::size_t>(parent[n])])) continue;
      Eigen::Affine3d local = Eigen::Affine3d::Identity();
      local.translate(translation[n]).rotate(rotation[n].normalized());
      world[n] = parent[n] < 0 ? local : world[static_cast<std::size_t>(parent[n])] * local;
      done[n] = true;
      positions[model.nodes[n].name] = world[n].translation();
    }
  return positions;
}

}  // namespace bvhtok::test
