#include "bvhtok/interchange/assimp_character.hpp"

#include <assimp/Importer.hpp>
#include <assimp/config.h>
#include <assimp/scene.h>

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <set>

#include "bvhtok/base/utf8.hpp"
#include "isolated_call.hpp"
#include "rest_skeleton.hpp"

namespace bvhtok {
inline namespace interchange {

namespace {

constexpr std::size_t kMaxCharacterJoints = 10000;

Eigen::Affine3d to_eigen(const aiMatrix4x4& m) {
  Eigen::Matrix4d e;
  e << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3, m.d4;
  return Eigen::Affine3d(e);
}

std::set<std::string> bone_names(const aiScene& scene) {
  std::set<std::string> names;
  for (unsigned m = 0; m < scene.mNumMeshes; ++m)
    for (unsigned b = 0; b < scene.mMeshes[m]->mNumBones; ++b) names.insert(scene.mMeshes[m]->mBones[b]->mName.C_Str());
  return names;
}

// Collects the joints depth first (without recursion): every bone node, and once below a bone every node
// without a mesh; each with its nearest joint ancestor and its world transform.
Status collect_joints(const aiNode* root, const std::set<std::string>& bones, const std::string& path,
                      std::vector<character_internal::RestJoint>& joints) {
  struct Visit {
    const aiNode* node;
    Eigen::Affine3d parent_world;
    int parent_joint;
  };
  std::vector<Visit> stack = {{root, Eigen::Affine3d::Identity(), -1}};
  while (!stack.empty()) {
    const Visit v = stack.back();
    stack.pop_back();
    const Eigen::Affine3d world = v.parent_world * to_eigen(v.node->mTransformation);
    int joint = v.parent_joint;
    const bool bone = bones.count(v.node->mName.C_Str()) > 0;
    if (bone || (v.parent_joint >= 0 && v.node->mNumMeshes == 0)) {
      if (!world.matrix().allFinite() || world.linear().determinant() == 0)
        return file_error(path, std::string("joint '") + v.node->mName.C_Str() + "' has a transform that is not finite or not invertible");
      if (joints.size() >= kMaxCharacterJoints)
        return file_error(path, "has more than " + std::to_string(kMaxCharacterJoints) + " joints");
      joints.push_back({v.node->mName.C_Str(), v.parent_joint, world});
      joint = static_cast<int>(joints.size()) - 1;
    }
    for (unsigned c = v.node->mNumChildren; c-- > 0;) stack.push_back({v.node->mChildren[c], world, joint});
  }
  return {};
}

}  // namespace

bool is_assimp_character_path(const std::string& path) {
  const std::string lower = ascii_lower(path);
  const auto ends = [&](const char* ext) { return lower.size() > 4 && lower.compare(lower.size() - 4, 4, ext) == 0; };
  return ends(".fbx") || ends(".dae");
}

namespace {

// The joints as bytes, for the trip from the child process: count, then per joint the name's length and bytes,
// the parent index and the 16 numbers of the world matrix (column-major), all in this machine's layout.
template <class T>
void append_raw(std::string& out, const T& value) {
  out.append(reinterpret_cast<const char*>(&value), sizeof value);
}

std::string serialise(const std::vector<character_internal::RestJoint>& joints) {
  std::string out;
  append_raw(out, static_cast<std::uint32_t>(joints.size()));
  for (const character_internal::RestJoint& j : joints) {
    append_raw(out, static_cast<std::uint32_t>(j.name.size()));
    out += j.name;
    append_raw(out, static_cast<std::int32_t>(j.parent));
    for (int k = 0; k < 16; ++k) append_raw(out, j.world.matrix().data()[k]);
  }
  return out;
}

class Reader {
 public:
  explicit Reader(const std::string& bytes) : bytes_(bytes) {}
  template <class T>
  bool raw(T& value) {
    if (bytes_.size() - at_ < sizeof value) return false;
    std::memcpy(&value, bytes_.data() + at_, sizeof value);
    at_ += sizeof value;
    return true;
  }
  bool text(std::size_t size, std::string& out) {
    if (bytes_.size() - at_ < size) return false;
    out.assign(bytes_, at_, size);
    at_ += size;
    return true;
  }
  bool done() const { return at_ == bytes_.size(); }

 private:
  const std::string& bytes_;
  std::size_t at_ = 0;
};

// The joints back, checked: parents before children, finite matrices, the counts the child promised.
Expected<std::vector<character_internal::RestJoint>> deserialise(const std::string& bytes, const std::string& path) {
  const Error broken = file_error(path, "the reader process sent a damaged skeleton");
  Reader in(bytes);
  std::uint32_t count = 0;
  if (!in.raw(count) || count == 0 || count > kMaxCharacterJoints) return broken;
  std::vector<character_internal::RestJoint> joints(count);
  for (std::uint32_t j = 0; j < count; ++j) {
    std::uint32_t length = 0;
    std::int32_t parent = 0;
    if (!in.raw(length) || !in.text(length, joints[j].name) || !in.raw(parent) || parent < -1 || parent >= static_cast<std::int32_t>(j))
      return broken;
    joints[j].parent = parent;
    for (int k = 0; k < 16; ++k)
      if (!in.raw(joints[j].world.matrix().data()[k])) return broken;
    if (!joints[j].world.matrix().allFinite()) return broken;
  }
  if (!in.done()) return broken;
  return joints;
}

// In the child process: assimp reads the file; the joints go back as bytes.
Expected<std::string> import_joints(const std::string& path) {
  Assimp::Importer importer;
  importer.SetPropertyBool(AI_CONFIG_IMPORT_FBX_PRESERVE_PIVOTS, false);  // no $AssimpFbx$ helper nodes between bones
  importer.SetPropertyBool(AI_CONFIG_IMPORT_FBX_READ_ANIMATIONS, false);
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_USE_COLLADA_NAMES, true);  // the name attribute, not the id
  importer.SetPropertyBool(AI_CONFIG_IMPORT_NO_SKELETON_MESHES, true);  // no made-up mesh "skinned" to every node
  importer.SetPropertyBool(AI_CONFIG_IMPORT_FBX_READ_TEXTURES, false);
  const aiScene* scene = importer.ReadFile(path, 0);
  if (!scene || !scene->mRootNode)
    return file_error(path, std::string("not a character file assimp can read: ") + importer.GetErrorString());
  const std::set<std::string> bones = bone_names(*scene);
  if (bones.empty()) return file_error(path, "has no skinned mesh: a character needs a skeleton (bones a mesh is skinned to)");
  std::vector<character_internal::RestJoint> joints;
  if (Status s = collect_joints(scene->mRootNode, bones, path, joints); !s) return s.error();
  if (joints.empty()) return file_error(path, "none of its bones is a node of the scene");
  return serialise(joints);
}

}  // namespace

Expected<Bvh> read_assimp_character(const std::string& path, std::vector<std::string>* notes) {
  // assimp is not hardened against hostile files (fuzzing found multi-gigabyte allocations from a few bytes):
  // it runs in a child process, bounded in time (120 s) and memory.
  struct stat info {};
  if (::access(path.c_str(), R_OK) != 0 || ::stat(path.c_str(), &info) != 0)
    return file_error(path, std::string("cannot open: ") + std::strerror(errno));
  isolated_internal::ChildLimits limits;  // 1 GiB and 200 bytes per byte of the file, at most 16 GiB of address space
  limits.address_space_bytes = std::min<unsigned long long>((1ull << 30) + 200ull * static_cast<unsigned long long>(info.st_size), 16ull << 30);
  Expected<std::string> bytes = isolated_internal::run_isolated([&] { return import_joints(path); }, path, "assimp", limits);
  if (!bytes) return bytes.error();
  Expected<std::vector<character_internal::RestJoint>> joints = deserialise(*bytes, path);
  if (!joints) return joints.error();
  character_internal::RestSkeleton rest = character_internal::rest_skeleton(*joints);
  if (notes) notes->insert(notes->end(), rest.notes.begin(), rest.notes.end());
  return std::move(rest.rest);
}

}  // namespace interchange
}  // namespace bvhtok
