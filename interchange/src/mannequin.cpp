#include "bvhtok/interchange/mannequin.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace bvhtok {
inline namespace interchange {

namespace {

constexpr int kSides = 8;
constexpr double kRadiusPerLength = 0.16, kMinRadius = 0.004, kMaxRadius = 0.03, kMinLength = 0.001;

double skeleton_size(const std::vector<Eigen::Vector3d>& points) {
  if (points.empty()) return 0;
  Eigen::Vector3d low = points[0], high = points[0];
  for (const Eigen::Vector3d& p : points) {
    low = low.cwiseMin(p);
    high = high.cwiseMax(p);
  }
  return (high - low).norm();
}

// Two unit vectors perpendicular to `direction` (unit) and to each other.
std::array<Eigen::Vector3d, 2> perpendiculars(const Eigen::Vector3d& direction) {
  const Eigen::Vector3d helper = std::abs(direction.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d u = direction.cross(helper).normalized();
  return {u, direction.cross(u)};
}

// One flat triangle, wound so that its normal points away from `inside`.
void add_triangle(RigidSkinnedMesh& mesh, Eigen::Vector3d a, Eigen::Vector3d b, const Eigen::Vector3d& c,
                  const Eigen::Vector3d& inside, std::uint16_t joint) {
  Eigen::Vector3d normal = (b - a).cross(c - a);
  if (normal.dot((a + b + c) / 3 - inside) < 0) {
    std::swap(a, b);
    normal = -normal;
  }
  const Eigen::Vector3f n = normal.normalized().cast<float>();
  for (const Eigen::Vector3d* p : std::initializer_list<const Eigen::Vector3d*>{&a, &b, &c}) {
    mesh.positions.push_back(p->cast<float>());
    mesh.normals.push_back(n);
    mesh.joints.push_back(joint);
  }
}

// A spindle from `start` to `end`: two cones meeting at a ring a fifth of the way along.
void add_spindle(RigidSkinnedMesh& mesh, const Eigen::Vector3d& start, const Eigen::Vector3d& end, double radius,
                 std::uint16_t joint) {
  const Eigen::Vector3d axis = end - start;
  const auto [u, v] = perpendiculars(axis.normalized());
  const Eigen::Vector3d centre = start + 0.2 * axis;
  std::array<Eigen::Vector3d, kSides> ring;
  for (int k = 0; k < kSides; ++k) {
    const double angle = 2 * 3.14159265358979323846 * k / kSides;
    ring[static_cast<std::size_t>(k)] = centre + radius * (std::cos(angle) * u + std::sin(angle) * v);
  }
  for (int k = 0; k < kSides; ++k) {
    const Eigen::Vector3d& a = ring[static_cast<std::size_t>(k)];
    const Eigen::Vector3d& b = ring[static_cast<std::size_t>((k + 1) % kSides)];
    add_triangle(mesh, a, b, start, centre, joint);
    add_triangle(mesh, a, b, end, centre, joint);
  }
}

}  // namespace

RigidSkinnedMesh build_mannequin(const Skeleton& skeleton, const std::vector<Eigen::Vector3d>& bind_positions) {
  RigidSkinnedMesh mesh;
  if (skeleton.size() > 65535 || bind_positions.size() != static_cast<std::size_t>(skeleton.size())) return mesh;
  const double size = skeleton_size(bind_positions);
  for (int n = 0; n < skeleton.size(); ++n) {
    const int parent = skeleton.node(n).parent;
    if (parent < 0) continue;
    const Eigen::Vector3d& start = bind_positions[static_cast<std::size_t>(parent)];
    const Eigen::Vector3d& end = bind_positions[static_cast<std::size_t>(n)];
    const double length = (end - start).norm();
    if (!(length > kMinLength * size)) continue;
    const double radius = std::clamp(kRadiusPerLength * length, kMinRadius * size, kMaxRadius * size);
    add_spindle(mesh, start, end, radius, static_cast<std::uint16_t>(parent));
  }
  return mesh;
}

}  // namespace interchange
}  // namespace bvhtok
