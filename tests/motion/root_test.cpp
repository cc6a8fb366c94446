// Root handling: keep, fix, velocity (and integrating the velocity back).
#include <doctest/doctest.h>

#include "bvhtok/motion/root.hpp"
#include "bvhtok/skeleton/forward_kinematics.hpp"
#include "test_support.hpp"

using namespace bvhtok;

TEST_CASE("velocity representation integrates back to the trajectory up to the first frame's placement") {
  // A root walking a curve while turning (SYNTHETIC): heading 0.3 rad/s, speed 50 cm/s forward.
  const double fps = 20;
  LocalPoses poses(100, 1);
  Eigen::Vector3d p(10, 90, -5);
  double yaw = 0.4;
  for (int f = 0; f < poses.frames; ++f) {
    const Eigen::Quaterniond heading(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()));
    const Eigen::Quaterniond lean(Eigen::AngleAxisd(0.1 * std::sin(f * 0.2), Eigen::Vector3d::UnitX()));
    poses.rotations[poses.at(f, 0)] = heading * lean;
    poses.translations[poses.at(f, 0)] = p + Eigen::Vector3d(0, 3 * std::sin(f * 0.3), 0);
    p += heading * Eigen::Vector3d(0, 0, 50.0 / fps);
    yaw += 0.3 / fps;
  }
  LocalPoses encoded = poses;
  const std::vector<float> trajectory = extract_root_velocity(encoded, fps);
  REQUIRE(trajectory.size() == 400);
  CHECK(trajectory[4 * 10 + 1] == doctest::Approx(50.0).epsilon(1e-3));  // forward speed in the heading frame
  // Sideways: the step was taken along the previous frame's heading, 0.015 rad to the left of this one.
  CHECK(trajectory[4 * 10 + 0] == doctest::Approx(-50.0 * std::sin(0.3 / fps)).epsilon(1e-3));
  CHECK(trajectory[4 * 10 + 3] == doctest::Approx(0.3).epsilon(1e-3));   // yaw rate
  CHECK(std::abs(heading_of(encoded.rotations[encoded.at(50, 0)])) < 1e-9);  // heading removed
  LocalPoses decoded = encoded;
  integrate_root_velocity(decoded, trajectory.data(), fps);
  // Align: the decoded path starts at x = z = 0 with heading 0; the original at p0 with yaw 0.4.
  const Eigen::Quaterniond start(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY()));
  const Eigen::Vector3d origin = poses.translations[0];
  for (int f = 0; f < poses.frames; ++f) {
    Eigen::Vector3d aligned = start * decoded.translations[decoded.at(f, 0)];
    aligned.x() += origin.x();
    aligned.z() += origin.z();
    aligned.y() = decoded.translations[decoded.at(f, 0)].y();
    REQUIRE((aligned - poses.translations[poses.at(f, 0)]).norm() < 1e-3);  // float32 trajectory
    REQUIRE((start * decoded.rotations[decoded.at(f, 0)]).angularDistance(poses.rotations[poses.at(f, 0)]) < 1e-5);
  }
}

TEST_CASE("fix keeps the root's own rotation relative to its original parent and holds its translation") {
  Bvh full = test::genea_skeleton();
  test::synthesise_smooth_motion(full, 20, 30.0, 8);  // SYNTHETIC motion
  const LocalPoses source = local_poses_from_channels(full);
  Expected<PoseSubset> subset = select_joint_poses(full.skeleton, source, *joint_subset_preset("twh-upper"));
  REQUIRE(subset.ok());
  PoseSubset fixed = *subset;
  apply_root_mode(fixed, source, RootMode::Fix);
  const int spine0 = full.skeleton.find("b_spine0");
  for (int f = 0; f < 20; ++f) {
    CHECK(fixed.poses.rotations[fixed.poses.at(f, 0)].angularDistance(source.rotations[source.at(f, spine0)]) < 1e-12);
    CHECK((fixed.poses.translations[fixed.poses.at(f, 0)] - source.translations[source.at(0, spine0)]).norm() < 1e-12);
    // Other joints are untouched.
    CHECK(fixed.poses.rotations[fixed.poses.at(f, 3)].angularDistance(subset->poses.rotations[subset->poses.at(f, 3)]) < 1e-12);
  }
  PoseSubset kept = *subset;
  apply_root_mode(kept, source, RootMode::Keep);
  CHECK(kept.poses.rotations[5].angularDistance(subset->poses.rotations[5]) == 0.0);
  CHECK(parse_root_mode("velocity") == RootMode::Velocity);
  CHECK_FALSE(parse_root_mode("hips"));
  CHECK(root_feature_count(RootMode::Velocity) == 4);
  CHECK(root_feature_count(RootMode::Fix) == 0);
}
