// Offscreen OpenGL drawing of the mannequin scene through EGL on Mesa (llvmpipe without a GPU): meshes with
// per-vertex colours under soft studio light (a sky/ground hemisphere and a key light), over a floor with soft
// contact shadows, 4x multisampled, read back as RGB images.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "bvhtok/base/error.hpp"
#include "bvhtok/preview/image.hpp"

namespace bvhtok {
inline namespace video {

/// Triangles in world coordinates (metres, Y up), three vertices each, counter-clockwise seen from outside.
struct ColouredMesh {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> normals;  ///< unit
  std::vector<Eigen::Vector3f> colours;  ///< linear RGB in [0, 1]
};

/// A perspective camera: world -> clip space.
struct Camera3d {
  Eigen::Matrix4f view_projection = Eigen::Matrix4f::Identity();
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

  /// Draws `floor` and `meshes` seen by `camera` on a light background into `out` (resized to the context's
  /// size; rows top to bottom).
  Status render(const std::vector<ColouredMesh>& meshes, const Camera3d& camera, const Floor& floor, preview::Image& out);
  /// "llvmpipe (LLVM 15.0.6, 256 bits)" or the GPU's name.
  const std::string& renderer_name() const;

 private:
  struct State;
  explicit SceneRenderer(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace video
}  // namespace bvhtok
