#include "bvhtok/interchange/gltf_export.hpp"

#include <tiny_gltf.h>

#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <sstream>

#include "bvhtok/base/files.hpp"
#include "bvhtok/base/utf8.hpp"
#include "bvhtok/interchange/mannequin.hpp"
#include "bvhtok/skeleton/pose.hpp"
#include "gltf_buffer.hpp"

namespace bvhtok {
inline namespace interchange {

namespace {

using gltf_internal::BufferBuilder;

// A clip's local transforms in scene units: p_scene = s * U * p_file applied at the roots.
struct SceneClip {
  int frames = 0, nodes = 0;
  std::vector<Eigen::Quaterniond> rotations;   // [f * nodes + n]
  std::vector<Eigen::Vector3d> translations;   // [f * nodes + n], metres
  std::vector<Eigen::Vector3d> bind_translations;  // per node: frame 0 (the OFFSETs for 0 frames), metres
};

SceneClip scene_clip(const Bvh& clip, const SceneUnits& units) {
  const Skeleton& skeleton = clip.skeleton;
  SceneClip out;
  out.frames = clip.frames;
  out.nodes = skeleton.size();
  const Eigen::Quaterniond up = up_rotation(units.up);
  const double s = units.metres_per_unit;
  const auto to_scene = [&](int node, Eigen::Quaterniond& r, Eigen::Vector3d& t) {
    if (skeleton.node(node).parent >= 0) {
      t *= s;
      return;
    }
    r = up * r;
    t = s * (up * t);
  };
  if (clip.frames > 0) {
    const LocalPoses poses = local_poses_from_channels(clip);
    out.rotations.assign(poses.rotations.begin(), poses.rotations.end());
    out.translations.assign(poses.translations.begin(), poses.translations.end());
    for (int f = 0; f < clip.frames; ++f)
      for (int n = 0; n < out.nodes; ++n) to_scene(n, out.rotations[poses.at(f, n)], out.translations[poses.at(f, n)]);
    out.bind_translations.assign(out.translations.begin(), out.translations.begin() + out.nodes);
  } else {
    for (int n = 0; n < out.nodes; ++n) {
      Eigen::Quaterniond r = Eigen::Quaterniond::Identity();
      Eigen::Vector3d t = skeleton.node(n).offset;
      to_scene(n, r, t);
      out.bind_translations.push_back(t);
    }
  }
  return out;
}

// The bind pose: every node at its frame-0 translation, roots turned to Y up, no other rotation.
struct BindPose {
  std::vector<Eigen::Affine3d> world;  // per node
};

BindPose bind_pose(const Skeleton& skeleton, const SceneClip& clip, const SceneUnits& units) {
  BindPose bind;
  for (int n = 0; n < skeleton.size(); ++n) {
    Eigen::Affine3d local = Eigen::Affine3d::Identity();
    local.translate(clip.bind_translations[static_cast<std::size_t>(n)]);
    const int parent = skeleton.node(n).parent;
    if (parent < 0) local.rotate(up_rotation(units.up));
    bind.world.push_back(parent < 0 ? local : bind.world[static_cast<std::size_t>(parent)] * local);
  }
  return bind;
}

void add_nodes(tinygltf::Model& model, const Skeleton& skeleton, const SceneClip& clip, const SceneUnits& units) {
  tinygltf::Scene scene;
  for (int n = 0; n < skeleton.size(); ++n) {
    const Joint& joint = skeleton.node(n);
    tinygltf::Node node;
    node.name = joint.name;
    const Eigen::Vector3d& t = clip.bind_translations[static_cast<std::size_t>(n)];
    node.translation = {t.x(), t.y(), t.z()};
    if (joint.parent < 0) {
      const Eigen::Quaterniond up = up_rotation(units.up);
      if (units.up != UpAxis::Y) node.rotation = {up.x(), up.y(), up.z(), up.w()};
      scene.nodes.push_back(n);
    } else {
      model.nodes[static_cast<std::size_t>(joint.parent)].children.push_back(n);
    }
    model.nodes.push_back(node);
  }
  model.scenes.push_back(scene);
  model.defaultScene = 0;
}

int add_skin(tinygltf::Model& model, BufferBuilder& buffer, const Skeleton& skeleton, const BindPose& bind) {
  tinygltf::Skin skin;
  skin.name = "skeleton";
  std::vector<float> inverse_binds;
  int roots = 0;
  for (int n = 0; n < skeleton.size(); ++n) {
    skin.joints.push_back(n);
    if (skeleton.node(n).parent < 0) {
      ++roots;
      skin.skeleton = n;
    }
    const Eigen::Matrix4d inverse = bind.world[static_cast<std::size_t>(n)].inverse(Eigen::Affine).matrix();
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) inverse_binds.push_back(static_cast<float>(r == 3 ? (c == 3 ? 1.0 : 0.0) : inverse(r, c)));
  }
  if (roots != 1) skin.skeleton = -1;
  skin.inverseBindMatrices = buffer.add_floats(inverse_binds, 16);
  model.skins.push_back(skin);
  return static_cast<int>(model.skins.size()) - 1;
}

// The mannequin as a mesh node at the scene root (glTF wants skinned meshes there, untransformed).
int add_mannequin(tinygltf::Model& model, BufferBuilder& buffer, const Skeleton& skeleton, const BindPose& bind, int skin) {
  std::vector<Eigen::Vector3d> positions;
  for (const Eigen::Affine3d& w : bind.world) positions.push_back(w.translation());
  const RigidSkinnedMesh mesh = build_mannequin(skeleton, positions);
  if (mesh.positions.empty()) return 0;
  const std::vector<Eigen::Vector3f> tints = mannequin_colours(skeleton, mesh);
  // Vertices shared between triangles are stored once (same position, normal and joint; the colour follows the
  // joint), the triangles as indices: about a fifth of the bytes of one vertex per corner.
  std::vector<float> xyz, normals, colours, weights;
  std::vector<std::uint16_t> joints;
  std::vector<std::uint32_t> indices;
  std::map<std::array<std::uint32_t, 7>, std::uint32_t> index_of;
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    std::array<std::uint32_t, 7> key{};
    std::memcpy(key.data(), mesh.positions[v].data(), 12);
    std::memcpy(key.data() + 3, mesh.normals[v].data(), 12);
    key[6] = mesh.joints[v];
    const auto [at, added] = index_of.emplace(key, static_cast<std::uint32_t>(index_of.size()));
    indices.push_back(at->second);
    if (!added) continue;
    for (int c = 0; c < 3; ++c) {
      xyz.push_back(mesh.positions[v][c]);
      normals.push_back(mesh.normals[v][c]);
      colours.push_back(tints[v][c]);
    }
    joints.insert(joints.end(), {mesh.joints[v], 0, 0, 0});
    weights.insert(weights.end(), {1.0f, 0.0f, 0.0f, 0.0f});
  }
  const std::size_t vertices = index_of.size();
  tinygltf::Primitive primitive;
  primitive.mode = TINYGLTF_MODE_TRIANGLES;
  primitive.attributes["POSITION"] = buffer.add_floats(xyz, 3, TINYGLTF_TARGET_ARRAY_BUFFER, true);
  primitive.attributes["NORMAL"] = buffer.add_floats(normals, 3, TINYGLTF_TARGET_ARRAY_BUFFER);
  primitive.attributes["COLOR_0"] = buffer.add_floats(colours, 3, TINYGLTF_TARGET_ARRAY_BUFFER);  // left/right tints
  primitive.attributes["JOINTS_0"] = buffer.add(joints.data(), joints.size() * sizeof(std::uint16_t), vertices,
                                                TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_VEC4, TINYGLTF_TARGET_ARRAY_BUFFER);
  primitive.attributes["WEIGHTS_0"] = buffer.add_floats(weights, 4, TINYGLTF_TARGET_ARRAY_BUFFER);
  if (vertices <= 65535) {
    const std::vector<std::uint16_t> short_indices(indices.begin(), indices.end());
    primitive.indices = buffer.add(short_indices.data(), short_indices.size() * sizeof(std::uint16_t), short_indices.size(),
                                   TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_SCALAR, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  } else {
    primitive.indices = buffer.add(indices.data(), indices.size() * sizeof(std::uint32_t), indices.size(),
                                   TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  }
  tinygltf::Material material;
  material.name = "mannequin";
  material.pbrMetallicRoughness.baseColorFactor = {1.0, 1.0, 1.0, 1.0};  // the colour is COLOR_0's
  material.pbrMetallicRoughness.metallicFactor = 0.0;
  material.pbrMetallicRoughness.roughnessFactor = 0.8;
  model.materials.push_back(material);
  primitive.material = static_cast<int>(model.materials.size()) - 1;
  tinygltf::Mesh gltf_mesh;
  gltf_mesh.name = "mannequin";
  gltf_mesh.primitives.push_back(primitive);
  model.meshes.push_back(gltf_mesh);
  tinygltf::Node node;
  node.name = "mannequin";
  node.mesh = static_cast<int>(model.meshes.size()) - 1;
  node.skin = skin;
  model.nodes.push_back(node);
  model.scenes[0].nodes.push_back(static_cast<int>(model.nodes.size()) - 1);
  return static_cast<int>(vertices);
}

bool translation_moves(const SceneClip& clip, int node) {
  const Eigen::Vector3d& first = clip.translations[static_cast<std::size_t>(node)];
  for (int f = 1; f < clip.frames; ++f) {
    const Eigen::Vector3d& t = clip.translations[static_cast<std::size_t>(f) * clip.nodes + node];
    if (((t - first).array().abs() > 1e-9 * (1 + first.array().abs())).any()) return true;
  }
  return false;
}

Status add_animation(tinygltf::Model& model, BufferBuilder& buffer, const Bvh& bvh, const SceneClip& clip,
                     const GltfExportOptions& options, GltfExportReport& report) {
  if (clip.frames == 0) return {};
  Expected<std::vector<float>> times = gltf_internal::keyframe_times(clip.frames, bvh.frame_time);
  if (!times) return times.error();
  tinygltf::Animation animation;
  animation.name = options.animation_name;
  const int input = buffer.add_floats(*times, 1, 0, true);
  for (int n = 0; n < clip.nodes; ++n) {
    const Joint& joint = bvh.skeleton.node(n);
    if (joint.end_site) continue;
    std::vector<float> rotation;
    Eigen::Quaterniond previous = Eigen::Quaterniond::Identity();
    for (int f = 0; f < clip.frames; ++f)
      gltf_internal::append_continuous(rotation, clip.rotations[static_cast<std::size_t>(f) * clip.nodes + n], previous);
    const int output = options.quantized_rotations ? buffer.add_normalized_shorts(rotation, 4) : buffer.add_floats(rotation, 4);
    gltf_internal::add_linear_channel(animation, input, output, n, "rotation");
    ++report.rotation_channels;
    if (joint.parent >= 0 && !translation_moves(clip, n)) continue;
    std::vector<float> translation;
    for (int f = 0; f < clip.frames; ++f) {
      const Eigen::Vector3d& t = clip.translations[static_cast<std::size_t>(f) * clip.nodes + n];
      translation.insert(translation.end(), {static_cast<float>(t.x()), static_cast<float>(t.y()), static_cast<float>(t.z())});
    }
    gltf_internal::add_linear_channel(animation, input, buffer.add_floats(translation, 3), n, "translation");
    ++report.translation_channels;
  }
  model.animations.push_back(animation);
  report.frames = clip.frames;
  return {};
}

}  // namespace

bool is_gltf_path(const std::string& path) {
  const std::string lower = ascii_lower(path);
  const auto ends = [&](const char* ext) {
    const std::size_t n = std::char_traits<char>::length(ext);
    return lower.size() > n && lower.compare(lower.size() - n, n, ext) == 0;
  };
  return ends(".glb") || ends(".gltf");
}

Expected<std::string> gltf_bytes(const Bvh& clip, bool binary, const GltfExportOptions& options, GltfExportReport* report_out) {
  GltfExportReport report;
  if (options.metres_per_unit) {
    if (!(*options.metres_per_unit > 0) || !std::isfinite(*options.metres_per_unit))
      return general_error("the scale must be a positive number of metres per BVH unit, not " + shortest_decimal(*options.metres_per_unit));
    report.units = SceneUnits{*options.metres_per_unit, options.up, "given (--scale)"};
  } else {
    report.units = guess_scene_units(clip.skeleton, options.up);
  }
  const SceneClip scene = scene_clip(clip, report.units);
  const BindPose bind = bind_pose(clip.skeleton, scene, report.units);
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "bvhtok";
  BufferBuilder buffer(model);
  add_nodes(model, clip.skeleton, scene, report.units);
  const int skin = add_skin(model, buffer, clip.skeleton, bind);
  report.joint_nodes = clip.skeleton.size();
  if (options.mesh == ExportMesh::Mannequin) report.mesh_vertices = add_mannequin(model, buffer, clip.skeleton, bind, skin);
  if (Status s = add_animation(model, buffer, clip, scene, options, report); !s) return s.error();
  std::ostringstream out;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&model, out, !binary, binary)) return general_error("tinygltf could not write the glTF");
  std::string bytes = std::move(out).str();
  report.bytes = bytes.size();
  if (report_out) *report_out = report;
  return bytes;
}

Expected<GltfExportReport> write_gltf(const std::string& path, const Bvh& clip, const GltfExportOptions& options) {
  if (!is_gltf_path(path)) return file_error(path, "a glTF file is named .glb (binary) or .gltf (JSON)");
  const std::string lower = ascii_lower(path);
  GltfExportReport report;
  Expected<std::string> bytes = gltf_bytes(clip, lower.compare(lower.size() - 4, 4, ".glb") == 0, options, &report);
  if (!bytes) return Error{path, 0, 0, bytes.error().message};
  if (Status s = write_file_atomically(path, *bytes); !s) return s.error();
  return report;
}

}  // namespace interchange
}  // namespace bvhtok
