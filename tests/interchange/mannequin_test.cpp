// The mannequin (interchange/mannequin.hpp): capsules that follow the joint a bone starts at, smooth outward
// normals, limbs sized by body part, a head and palms, and a body for every skeleton we read.
#include "bvhtok/interchange/mannequin.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

#include "bvhtok/skeleton/forward_kinematics.hpp"
#include "test_support.hpp"

using namespace bvhtok;

namespace {

// Distance from `p` to the segment a-b, and the closest point on it.
double segment_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b, Eigen::Vector3d* closest = nullptr) {
  const Eigen::Vector3d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  const Eigen::Vector3d q = a + t * ab;
  if (closest) *closest = q;
  return (p - q).norm();
}

std::vector<Eigen::Vector3d> rest_positions(const Bvh& bvh) {
  const WorldPoses fk = forward_kinematics(bvh);
  return std::vector<Eigen::Vector3d>(fk.positions.begin(), fk.positions.begin() + bvh.skeleton.size());
}

double figure_size(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d low = points[0], high = points[0];
  for (const Eigen::Vector3d& p : points) {
    low = low.cwiseMin(p);
    high = high.cwiseMax(p);
  }
  return (high - low).maxCoeff();
}

// Every triangle counter-clockwise seen from its normals' side, every normal unit length.
void check_winding_and_normals(const RigidSkinnedMesh& mesh) {
  REQUIRE(mesh.positions.size() % 3 == 0);
  REQUIRE(mesh.normals.size() == mesh.positions.size());
  REQUIRE(mesh.joints.size() == mesh.positions.size());
  int bad = 0;
  for (std::size_t v = 0; v < mesh.positions.size(); v += 3) {
    const Eigen::Vector3f a = mesh.positions[v], b = mesh.positions[v + 1], c = mesh.positions[v + 2];
    const Eigen::Vector3f geometric = (b - a).cross(c - a);
    const Eigen::Vector3f average = mesh.normals[v] + mesh.normals[v + 1] + mesh.normals[v + 2];
    if (!(geometric.dot(average) > 0)) ++bad;
    for (std::size_t k = 0; k < 3; ++k)
      if (std::abs(mesh.normals[v + k].norm() - 1.0f) > 1e-4f || !mesh.positions[v + k].allFinite()) ++bad;
  }
  CHECK(bad == 0);
}

// The largest distance of a joint's vertices from its bone (the joint to `child`): the capsule's radius.
double bone_radius(const RigidSkinnedMesh& mesh, const std::vector<Eigen::Vector3d>& at, int joint, int child) {
  double radius = 0;
  for (std::size_t v = 0; v < mesh.positions.size(); ++v)
    if (mesh.joints[v] == joint)
      radius = std::max(radius, segment_distance(mesh.positions[v].cast<double>(), at[static_cast<std::size_t>(joint)], at[static_cast<std::size_t>(child)]));
  return radius;
}

int vertices_on(const RigidSkinnedMesh& mesh, int joint) {
  return static_cast<int>(std::count(mesh.joints.begin(), mesh.joints.end(), static_cast<std::uint16_t>(joint)));
}

}  // namespace

TEST_CASE("mannequin: a capsule per bone on the joint it starts at, smooth normals pointing away from the bone") {
  Skeleton chain;
  Joint hips;
  hips.name = "Hips";
  hips.channels = {Channel::Xrotation, Channel::Yrotation, Channel::Zrotation};
  chain.add(hips);
  Joint spine = hips;
  spine.name = "Spine";
  spine.parent = 0;
  spine.offset = {0, 1, 0};
  chain.add(spine);
  Joint tip;
  tip.name = "Spine_End";
  tip.parent = 1;
  tip.end_site = true;
  tip.offset = {0, 0.5, 0};
  chain.add(tip);
  const std::vector<Eigen::Vector3d> at = {{0, 0, 0}, {0, 1, 0}, {0, 1.5, 0}};
  const RigidSkinnedMesh mesh = build_mannequin(chain, at);
  REQUIRE(mesh.positions.size() == 2 * (4 * 3 * 12) * 3);  // two torso capsules of 4 x 3 cap rings x 12 sides triangles
  check_winding_and_normals(mesh);
  const double radius = 0.06 * 1.5;  // torso: 6 % of the figure's size (1.5)
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    const int joint = mesh.joints[v];
    REQUIRE((joint == 0 || joint == 1));
    Eigen::Vector3d closest;
    const Eigen::Vector3d p = mesh.positions[v].cast<double>();
    const double distance = segment_distance(p, at[static_cast<std::size_t>(joint)], at[static_cast<std::size_t>(joint + 1)], &closest);
    CHECK(distance <= radius + 1e-6);
    CHECK(distance >= 0.92 * radius * std::cos(3.14159265 / 12) - 1e-6);  // tapers to 92 %; the sides are chords
    CHECK(mesh.normals[v].cast<double>().dot(p - closest) > 0);  // outward
  }
  CHECK(bone_radius(mesh, at, 0, 1) == doctest::Approx(radius).epsilon(1e-5));
}

TEST_CASE("mannequin on the GENEA (TWH) skeleton: limbs sized by body part, a head, palms, nothing for the face or the world node") {
  const Bvh twh = test::genea_skeleton();
  const std::vector<Eigen::Vector3d> at = rest_positions(twh);
  const RigidSkinnedMesh mesh = build_mannequin(twh.skeleton, at);
  check_winding_and_normals(mesh);
  const double size = figure_size(at);
  auto node = [&](const char* name) {
    const int n = twh.skeleton.find(name);
    REQUIRE_MESSAGE(n >= 0, name);
    return n;
  };
  auto radius = [&](const char* joint, const char* child) { return bone_radius(mesh, at, node(joint), node(child)) / size; };
  CHECK(radius("b_l_arm_twist", "b_l_forearm") == doctest::Approx(0.026).epsilon(1e-3));
  CHECK(radius("b_r_forearm", "b_r_wrist_twist") == doctest::Approx(0.020).epsilon(1e-3));
  CHECK(radius("b_l_index1", "b_l_index2") == doctest::Approx(0.005).epsilon(1e-3));
  CHECK(radius("b_r_upleg", "b_r_leg") == doctest::Approx(0.042).epsilon(1e-3));
  CHECK(radius("b_l_leg", "b_l_foot_twist") == doctest::Approx(0.030).epsilon(1e-3));
  CHECK(radius("b_spine1", "b_spine2") == doctest::Approx(0.060).epsilon(1e-3));
  // Nothing inside the head, nothing for the world node from the floor up to the hips.
  for (const char* hidden : {"b_jaw", "b_l_eye", "b_tongue2", "b_head_null", "body_world"}) {
    CAPTURE(hidden);
    CHECK(vertices_on(mesh, node(hidden)) == 0);
  }
  // The head: above the neck, 13.6 % of the size tall.
  const int head = node("b_head");
  REQUIRE(vertices_on(mesh, head) > 100);
  double top = -1e9, bottom = 1e9;
  for (std::size_t v = 0; v < mesh.positions.size(); ++v)
    if (mesh.joints[v] == head) {
      top = std::max(top, static_cast<double>(mesh.positions[v].y()));
      bottom = std::min(bottom, static_cast<double>(mesh.positions[v].y()));
    }
  CHECK((top - bottom) / size == doctest::Approx(0.136).epsilon(0.05));
  CHECK(bottom > at[static_cast<std::size_t>(node("b_neck0"))].y());
  // The palms: on the wrists, reaching from the wrist towards the finger roots.
  for (const char* side : {"l", "r"}) {
    const int wrist = node(("b_" + std::string(side) + "_wrist").c_str());
    const int middle = node(("b_" + std::string(side) + "_middle1").c_str());
    REQUIRE(vertices_on(mesh, wrist) > 50);
    const Eigen::Vector3d w = at[static_cast<std::size_t>(wrist)], m = at[static_cast<std::size_t>(middle)];
    double reach = 0;
    for (std::size_t v = 0; v < mesh.positions.size(); ++v)
      if (mesh.joints[v] == wrist) reach = std::max(reach, (mesh.positions[v].cast<double>() - w).dot((m - w).normalized()));
    CHECK(reach >= 0.9 * (m - w).norm());
  }
}

TEST_CASE("mannequin: a body for every skeleton we read, within a triangle budget") {
  Bvh beat = test::beat_like_skeleton();
  test::synthesise_smooth_motion(beat, 1, 0);
  for (const char* file : {"genea2022_skeleton/genea2022_baseline_pipe_skeleton_restpose_1frame.bvh", "naogestures_trinity/rand_21.bvh",
                           "assimp_cmu/01_01.bvh", "pymo_demo/AV_8Walk_Meredith_HVHA_Rep1.bvh", ""}) {
    const std::string name = file;
    CAPTURE(name);
    const Bvh bvh = *file ? test::read_shared_bvh(file) : beat;
    const std::vector<Eigen::Vector3d> at = rest_positions(bvh);
    const RigidSkinnedMesh mesh = build_mannequin(bvh.skeleton, at);
    check_winding_and_normals(mesh);
    const std::size_t triangles = mesh.positions.size() / 3;
    MESSAGE(name << ": " << bvh.skeleton.size() << " nodes, " << triangles << " triangles");
    CHECK(triangles > 1000);
    CHECK(triangles < 12000);
    for (std::uint16_t joint : mesh.joints) REQUIRE(joint < bvh.skeleton.size());
  }
}
