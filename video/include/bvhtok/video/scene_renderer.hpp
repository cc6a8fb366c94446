// Offscreen OpenGL drawing of the mannequin scene through EGL on Mesa (llvmpipe without a GPU): meshes with
// per-vertex colours under soft studio light (a sky/ground hemisphere and a key light), over a floor with soft
// contact shadows, read back as RGB images. The figures are skinned on the GPU (bind-pose meshes uploaded once,
// joint transforms per frame) and 4x multisampled; the floor (it fades into the background: no edge to smooth)
// is shaded once per camera into a cached image, and per frame only the squares under the figures' shadows are
// shaded again.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "bvhtok/base/error.hpp"
#include "bvhtok/preview/image.hpp"

namespace bvhtok {
inline namespace video {

/// One figure's triangles in its bind pose (metres, Y up), three vertices each, counter-clockwise seen from
/// outside; every vertex follows one joint rigidly (the figure is posed on the GPU from joint transforms).
struct SkinnedMesh {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> normals;  ///< unit
  std::vector<Eigen::Vector3f> colours;  ///< linear RGB in [0, 1]
  std::vector<std::uint16_t> joints;     ///< per vertex, the index of the joint transform it follows
};

/// A rigid joint motion: a bind-pose point p is drawn at linear() * p + translation() (rotation and translation).
using JointTransform = Eigen::Matrix<float, 3, 4>;

/// A perspective camera: world -> clip space, and where it stands.
struct Camera3d {
  Eigen::Matrix4f view_projection = Eigen::Matrix4f::Identity();
  Eigen::Vector3f eye = Eigen::Vector3f::Zero();  ///< world position, metres
};

/// The floor under the figures: a square at height `y`, and a soft shadow under each of `contacts` (x, z).
struct Floor {
  float y = 0;
  float half_extent = 5;                  ///< metres from the centre to each edge
  Eigen::Vector2f centre{0, 0};           ///< (x, z)
  std::vector<Eigen::Vector2f> contacts;  ///< (x, z) of each figure's root, at most 16
  float shadow_radius = 0.35f;            ///< metres
};

class SceneRenderer {
 public:
  /// An offscreen width x height context. Errors: no EGL display or OpenGL 3.3 context (the message says what
  /// to install), a size past the GPU's limits.
  static Expected<SceneRenderer> create(int width, int height);
  SceneRenderer(SceneRenderer&&) noexcept;
  SceneRenderer& operator=(SceneRenderer&&) noexcept;
  ~SceneRenderer();

  /// Uploads the figures' bind-pose meshes once (they replace any earlier ones). Errors: a joint index past
  /// what the GPU can hold.
  Status set_figures(const std::vector<SkinnedMesh>& figures);
  /// Draws `floor` and the figures of set_figures, figure i posed by `poses[i]` (one transform per joint index
  /// of its mesh), seen by `camera` on a light background into `out` (resized to the context's size; rows top
  /// to bottom). Errors: `poses` not one list per figure, or a list shorter than the mesh's joints need.
  Status render(const std::vector<std::vector<JointTransform>>& poses, const Camera3d& camera, const Floor& floor, preview::Image& out);
  /// "llvmpipe (LLVM 15.0.6, 256 bits)" or the GPU's name.
  const std::string& renderer_name() const;

 private:
  struct State;
  explicit SceneRenderer(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace video
}  // namespace bvhtok
