// glTF 2.0 export of a clip (`bvhtok export`, `-o OUT.glb` elsewhere): the skeleton as a skin, the motion
// as one animation, optionally the mannequin (mannequin.hpp) skinned to it. Written through tinygltf.
// Specified in data-spec/gltf.md.
#pragma once

#include <cstddef>
#include <optional>
#include <string>

#include "bvhtok/base/error.hpp"
#include "bvhtok/interchange/scene_units.hpp"
#include "bvhtok/skeleton/skeleton.hpp"

namespace bvhtok {
inline namespace interchange {

/// The body exported with the skeleton.
enum class ExportMesh { Mannequin, None };

struct GltfExportOptions {
  ExportMesh mesh = ExportMesh::Mannequin;
  std::optional<double> metres_per_unit;  ///< metres per BVH unit; nullopt: guess_scene_units
  UpAxis up = UpAxis::Y;                  ///< the BVH file's up axis
  std::string animation_name = "motion";  ///< the glTF animation's name
  /// Rotation keys as normalized signed 16-bit integers (glTF core) instead of floats: half the animation's bytes,
  /// each quaternion component within 1/65534 (joint positions within about 0.1 mm on a 1.7 m figure); the web
  /// player uses it.
  bool quantized_rotations = false;
};

/// What an export wrote.
struct GltfExportReport {
  SceneUnits units;                 ///< the conversion used
  int joint_nodes = 0;              ///< nodes of the skin (joints and End Sites)
  int frames = 0;                   ///< keyframes of the animation (0: no animation, the rest pose only)
  int rotation_channels = 0;        ///< animated rotations (every joint)
  int translation_channels = 0;     ///< animated translations (the roots, and joints whose position channels move)
  int mesh_vertices = 0;            ///< 0 without a mesh
  std::size_t bytes = 0;            ///< size of the file written
};

/// The glTF of `clip`: binary GLB when `binary`, else JSON with the buffer embedded as a data URI.
/// Nodes: one per skeleton node with the BVH names (End Sites "<parent>_End"), in file order, then the
/// mesh node. Each node's rest transform is its translation at frame 0 (the OFFSET pose for 0 frames)
/// and no rotation; the skin's inverse bind matrices are those of that pose. Keyframe f is at time
/// f * frame_time seconds, interpolation LINEAR: a rotation channel on every joint, a translation
/// channel on each ROOT and on joints whose position channels move. Errors: a clip too long for
/// glTF's float times to stay increasing, a non-positive metres_per_unit.
Expected<std::string> gltf_bytes(const Bvh& clip, bool binary, const GltfExportOptions& options = {},
                                 GltfExportReport* report = nullptr);

/// gltf_bytes written to `path` atomically (a temporary, then rename): GLB for a `.glb` name, JSON for
/// `.gltf`; any other extension is an error.
Expected<GltfExportReport> write_gltf(const std::string& path, const Bvh& clip, const GltfExportOptions& options = {});

/// True for a path ending in .glb or .gltf (any case).
bool is_gltf_path(const std::string& path);

}  // namespace interchange
}  // namespace bvhtok
