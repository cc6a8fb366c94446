#include "bvhtok/interchange/mannequin.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "bvhtok/base/utf8.hpp"
#include "bvhtok/skeleton/body_part.hpp"
#include "bvhtok/skeleton/body_side.hpp"

namespace bvhtok {
inline namespace interchange {

namespace {

constexpr double kPi = 3.14159265358979323846;

// One part's capsule: radius at the bone's start (a fraction of the figure's size), the end's radius as a
// fraction of the start's, and the tessellation (sides around, rings per end cap).
struct CapsuleShape {
  double radius;
  double end_ratio;
  int sides;
  int cap_rings;
};

CapsuleShape capsule_shape(BodyPart part) {
  switch (part) {
    case BodyPart::Torso: return {0.060, 0.92, 12, 3};
    case BodyPart::Neck: return {0.027, 0.95, 10, 2};
    case BodyPart::Clavicle: return {0.024, 0.90, 10, 2};
    case BodyPart::UpperArm: return {0.026, 0.80, 10, 2};
    case BodyPart::Forearm: return {0.020, 0.75, 10, 2};
    case BodyPart::Finger: return {0.0050, 0.85, 6, 1};
    case BodyPart::Thigh: return {0.042, 0.78, 10, 2};
    case BodyPart::Shin: return {0.030, 0.70, 10, 2};
    case BodyPart::Foot: return {0.020, 0.80, 8, 2};
    case BodyPart::Toe: return {0.016, 0.80, 8, 1};
    default: return {0.0, 1.0, 8, 1};  // Other: sized by its length (other_radius)
  }
}

// A bone of no known part: 16 % of its length, within 0.4 % .. 3 % of the figure's size.
double other_radius(double length, double size) { return std::clamp(0.16 * length, 0.004 * size, 0.03 * size); }

// The figure's size: the largest extent of its bind pose (its height, or its arm span in a T-pose).
double figure_size(const std::vector<Eigen::Vector3d>& points) {
  if (points.empty()) return 0;
  Eigen::Vector3d low = points[0], high = points[0];
  for (const Eigen::Vector3d& p : points) {
    low = low.cwiseMin(p);
    high = high.cwiseMax(p);
  }
  return (high - low).maxCoeff();
}

// A unit vector perpendicular to `direction` (unit).
Eigen::Vector3d any_perpendicular(const Eigen::Vector3d& direction) {
  const Eigen::Vector3d helper = std::abs(direction.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return direction.cross(helper).normalized();
}

// `v` without its component along `axis` (unit), normalised; `fallback` when that leaves nothing.
Eigen::Vector3d perpendicular_part(const Eigen::Vector3d& v, const Eigen::Vector3d& axis, const Eigen::Vector3d& fallback) {
  const Eigen::Vector3d p = v - v.dot(axis) * axis;
  return p.norm() > 1e-9 ? Eigen::Vector3d(p.normalized()) : fallback;
}

// A ring of a surface of revolution about the local z axis: its height, radius and the surface normal's
// axial and radial components there.
struct Ring {
  double z, radius, normal_z, normal_radial;
};

// The surface through `rings` (from one pole to the other), `sides` around, placed by p = origin + axes * p_local;
// normals by the inverse transpose of `axes`. Degenerate triangles at the poles are left out; each triangle
// is wound counter-clockwise seen from where its normals point.
void add_revolution(RigidSkinnedMesh& mesh, const Eigen::Vector3d& origin, const Eigen::Matrix3d& axes, const std::vector<Ring>& rings,
                    int sides, std::uint16_t joint) {
  const Eigen::Matrix3d normal_map = axes.inverse().transpose();
  auto vertex = [&](const Ring& ring, int k, Eigen::Vector3d& position, Eigen::Vector3d& normal) {
    const double angle = 2 * kPi * k / sides, c = std::cos(angle), s = std::sin(angle);
    position = origin + axes * Eigen::Vector3d(ring.radius * c, ring.radius * s, ring.z);
    normal = (normal_map * Eigen::Vector3d(ring.normal_radial * c, ring.normal_radial * s, ring.normal_z)).normalized();
  };
  for (std::size_t i = 0; i + 1 < rings.size(); ++i)
    for (int k = 0; k < sides; ++k) {
      Eigen::Vector3d p[4], n[4];
      vertex(rings[i], k, p[0], n[0]);
      vertex(rings[i], k + 1, p[1], n[1]);
      vertex(rings[i + 1], k + 1, p[2], n[2]);
      vertex(rings[i + 1], k, p[3], n[3]);
      for (const std::array<int, 3>& t : {std::array<int, 3>{0, 1, 2}, std::array<int, 3>{0, 2, 3}}) {
        int a = t[0], b = t[1];
        const int c = t[2];
        Eigen::Vector3d geometric = (p[b] - p[a]).cross(p[c] - p[a]);
        if (geometric.norm() < 1e-12) continue;  // a pole
        if (geometric.dot(n[a] + n[b] + n[c]) < 0) std::swap(a, b);
        for (int v : {a, b, c}) {
          mesh.positions.push_back(p[v].cast<float>());
          mesh.normals.push_back(n[v].cast<float>());
          mesh.joints.push_back(joint);
        }
      }
    }
}

// A tapered capsule from `start` (radius r0) to `end` (radius r1), half spheres at both ends.
void add_capsule(RigidSkinnedMesh& mesh, const Eigen::Vector3d& start, const Eigen::Vector3d& end, double r0, double r1,
                 const CapsuleShape& shape, std::uint16_t joint) {
  const Eigen::Vector3d along = end - start;
  const double length = along.norm();
  const Eigen::Vector3d w = along / length, u = any_perpendicular(w), v = w.cross(u);
  Eigen::Matrix3d axes;
  axes << u, v, w;
  std::vector<Ring> rings;
  const int n = shape.cap_rings;
  for (int i = 0; i <= n; ++i) {  // the start's half sphere, from its pole to its equator
    const double theta = 0.5 * kPi * i / n;
    rings.push_back({-r0 * std::cos(theta), r0 * std::sin(theta), -std::cos(theta), std::sin(theta)});
  }
  for (int i = 0; i <= n; ++i) {  // the end's, from its equator to its pole
    const double theta = 0.5 * kPi + 0.5 * kPi * i / n;
    rings.push_back({length - r1 * std::cos(theta), r1 * std::sin(theta), -std::cos(theta), std::sin(theta)});
  }
  add_revolution(mesh, start, axes, rings, shape.sides, joint);
}

// An ellipsoid at `centre` with semi-axes radii[k] along the orthonormal `directions` columns.
void add_ellipsoid(RigidSkinnedMesh& mesh, const Eigen::Vector3d& centre, const Eigen::Matrix3d& directions,
                   const Eigen::Vector3d& radii, int sides, int bands, std::uint16_t joint) {
  std::vector<Ring> rings;
  for (int i = 0; i <= bands; ++i) {
    const double theta = kPi * i / bands;
    rings.push_back({-std::cos(theta), std::sin(theta), -std::cos(theta), std::sin(theta)});
  }
  add_revolution(mesh, centre, directions * radii.asDiagonal(), rings, sides, joint);
}

bool is_thumb(const std::string& name) { return ascii_lower(name).find("thumb") != std::string::npos; }

// Builds the mannequin: one method per special part (head, palm), capsules for the rest.
class MannequinBuilder {
 public:
  MannequinBuilder(const Skeleton& skeleton, const std::vector<Eigen::Vector3d>& bind)
      : skeleton_(skeleton), bind_(bind), parts_(body_parts(skeleton)), size_(figure_size(bind)) {}

  RigidSkinnedMesh build() {
    for (int n = 0; n < skeleton_.size(); ++n) {
      const int parent = skeleton_.node(n).parent;
      if (parent < 0) continue;
      const BodyPart part = part_of(parent);
      if (part == BodyPart::Face || part == BodyPart::Placement) continue;  // inside the head; not the body
      if (part == BodyPart::Head && part_of(skeleton_.node(parent).parent) != BodyPart::Head) continue;  // the head shape replaces it
      if (part == BodyPart::Hand && !is_thumb(skeleton_.node(n).name)) continue;  // the palm replaces it
      add_bone(parent, n, part == BodyPart::Hand ? BodyPart::Finger : part);
    }
    for (int n = 0; n < skeleton_.size(); ++n) {
      const int parent = skeleton_.node(n).parent;
      if (part_of(n) == BodyPart::Head && part_of(parent) != BodyPart::Head) add_head(n);
      if (part_of(n) == BodyPart::Hand && part_of(parent) != BodyPart::Hand && !skeleton_.node(n).end_site) add_palm(n);
    }
    return std::move(mesh_);
  }

 private:
  BodyPart part_of(int node) const { return node < 0 ? BodyPart::Other : parts_[static_cast<std::size_t>(node)]; }
  const Eigen::Vector3d& at(int node) const { return bind_[static_cast<std::size_t>(node)]; }
  std::uint16_t joint(int node) const { return static_cast<std::uint16_t>(node); }

  void add_bone(int start, int end, BodyPart part) {
    const double length = (at(end) - at(start)).norm();
    if (!(length > 0.001 * size_)) return;
    const CapsuleShape shape = capsule_shape(part);
    const double r0 = part == BodyPart::Other ? other_radius(length, size_) : shape.radius * size_;
    add_capsule(mesh_, at(start), at(end), r0, r0 * shape.end_ratio, shape, joint(start));
  }

  // The direction from `node`'s parent to `node`, or +Y at a root or a zero-length bone.
  Eigen::Vector3d incoming(int node) const {
    const int parent = skeleton_.node(node).parent;
    const Eigen::Vector3d d = parent < 0 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d(at(node) - at(parent));
    return d.norm() > 1e-9 ? Eigen::Vector3d(d.normalized()) : Eigen::Vector3d::UnitY();
  }

  // The head: an ellipsoid 13.6 % of the figure's size tall and 10.6 % wide, its base at the head joint, its long axis along
  // the neck (or towards the head's End Site when that lies within 45 degrees of it).
  void add_head(int head) {
    Eigen::Vector3d up = incoming(head);
    for (int child : skeleton_.children(head)) {
      const Eigen::Vector3d d = at(child) - at(head);
      if (d.norm() > 0.02 * size_ && d.normalized().dot(up) > 0.7 && body_part_of_name(skeleton_.node(child).name) != BodyPart::Face)
        up = d.normalized();
    }
    const Eigen::Vector3d side = any_perpendicular(up), front = up.cross(side);
    Eigen::Matrix3d directions;
    directions << side, front, up;
    const Eigen::Vector3d radii = size_ * Eigen::Vector3d(0.053, 0.053, 0.068);  // round about its long axis
    add_ellipsoid(mesh_, at(head) + 0.05 * size_ * up, directions, radii, 12, 8, joint(head));
  }

  // The palm: a flat ellipsoid from the wrist to the finger roots (the thumb's left out), as wide as the
  // spread of the finger roots (at least 4.4 % of the figure's size); without fingers, towards its one
  // child or End Site, or along the forearm.
  void add_palm(int wrist) {
    std::vector<int> fingers;
    Eigen::Vector3d thumb = Eigen::Vector3d::Zero();
    for (int child : skeleton_.children(wrist)) {
      if (is_thumb(skeleton_.node(child).name)) thumb = at(child) - at(wrist);
      else if ((at(child) - at(wrist)).norm() > 0.005 * size_) fingers.push_back(child);
    }
    Eigen::Vector3d knuckles = Eigen::Vector3d::Zero();
    for (int f : fingers) knuckles += at(f);
    Eigen::Vector3d along = fingers.empty() ? Eigen::Vector3d(0.055 * size_ * incoming(wrist)) : Eigen::Vector3d(knuckles / fingers.size() - at(wrist));
    double length = std::clamp(along.norm(), 0.03 * size_, 0.08 * size_);
    const Eigen::Vector3d axis = along.norm() > 1e-9 ? Eigen::Vector3d(along.normalized()) : incoming(wrist);
    Eigen::Vector3d across = perpendicular_part(thumb, axis, any_perpendicular(axis));
    double spread = 0;
    for (int a : fingers)
      for (int b : fingers)
        if ((at(a) - at(b)).norm() > spread) {
          spread = (at(a) - at(b)).norm();
          across = perpendicular_part(at(a) - at(b), axis, across);
        }
    Eigen::Matrix3d directions;
    directions << across, axis.cross(across), axis;
    const double half_width = std::max(0.6 * spread, 0.022 * size_);
    const Eigen::Vector3d radii(half_width, 0.011 * size_, 0.55 * length);
    add_ellipsoid(mesh_, at(wrist) + 0.5 * length * axis, directions, radii, 10, 6, joint(wrist));
  }

  const Skeleton& skeleton_;
  const std::vector<Eigen::Vector3d>& bind_;
  std::vector<BodyPart> parts_;
  double size_;
  RigidSkinnedMesh mesh_;
};

}  // namespace

RigidSkinnedMesh build_mannequin(const Skeleton& skeleton, const std::vector<Eigen::Vector3d>& bind_positions) {
  if (skeleton.size() > 65535 || bind_positions.size() != static_cast<std::size_t>(skeleton.size())) return {};
  return MannequinBuilder(skeleton, bind_positions).build();
}

std::vector<Eigen::Vector3f> mannequin_colours(const Skeleton& skeleton, const RigidSkinnedMesh& mesh) {
  std::vector<Eigen::Vector3f> by_node;
  for (int n = 0; n < skeleton.size(); ++n) {
    switch (body_side_of_name(skeleton.node(n).name)) {
      case BodySide::Left: by_node.emplace_back(0.62f, 0.70f, 0.86f); break;
      case BodySide::Right: by_node.emplace_back(0.86f, 0.66f, 0.60f); break;
      default: by_node.emplace_back(0.80f, 0.80f, 0.82f);
    }
  }
  std::vector<Eigen::Vector3f> colours;
  colours.reserve(mesh.joints.size());
  for (std::uint16_t joint : mesh.joints) colours.push_back(by_node.at(joint));
  return colours;
}

}  // namespace interchange
}  // namespace bvhtok
