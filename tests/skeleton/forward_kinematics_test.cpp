// Forward kinematics on hand-checked chains and on the GENEA 2022 skeleton.
#include <doctest/doctest.h>

#include "bvhtok/skeleton/forward_kinematics.hpp"
#include "test_support.hpp"

using namespace bvhtok;

TEST_CASE("FK of a two-bone chain matches the hand computation") {
  const std::string text =
      "HIERARCHY\nROOT a\n{\nOFFSET 1 2 3\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
      "JOINT b\n{\nOFFSET 0 10 0\nCHANNELS 3 Zrotation Xrotation Yrotation\nEnd Site\n{\nOFFSET 0 5 0\n}\n}\n}\n"
      "MOTION\nFrames: 1\nFrame Time: 0.1\n"
      "100 0 0 90 0 0 0 0 -90\n";
  Expected<Bvh> bvh = parse_bvh(text, "chain.bvh");
  REQUIRE(bvh.ok());
  const WorldPoses world = forward_kinematics(*bvh);
  REQUIRE(world.nodes == 3);
  // The root's position channels replace its OFFSET.
  CHECK(world.positions[0].isApprox(Eigen::Vector3d(100, 0, 0)));
  // Root turned 90 degrees about Z: the child's offset (0, 10, 0) points along -X.
  CHECK((world.positions[1] - Eigen::Vector3d(90, 0, 0)).norm() < 1e-12);
  // b adds -90 about Y; the End Site's (0, 5, 0) is along b's Y axis, which is still world -X.
  CHECK((world.positions[2] - Eigen::Vector3d(85, 0, 0)).norm() < 1e-12);
  const Eigen::Matrix3d expected = axis_rotation_matrix(2, kPi / 2) * axis_rotation_matrix(1, -kPi / 2);
  CHECK(world.rotations[1].toRotationMatrix().isApprox(expected, 1e-12));
}

TEST_CASE("GENEA skeleton: position channels replace OFFSETs, so bone lengths equal OFFSET lengths") {
  Bvh bvh = test::genea_skeleton();
  REQUIRE(bvh.skeleton.joint_count() == 83);
  // SYNTHETIC smooth motion on every rotation channel (no real GENEA motion is available here).
  test::synthesise_smooth_motion(bvh, 60, 40.0);
  const WorldPoses world = forward_kinematics(bvh);
  int checked = 0;
  for (int f = 0; f < bvh.frames; ++f)
    for (int n = 0; n < bvh.skeleton.size(); ++n) {
      const Joint& j = bvh.skeleton.node(n);
      if (j.parent < 0) continue;
      const double bone = (world.positions[world.at(f, n)] - world.positions[world.at(f, j.parent)]).norm();
      REQUIRE(bone == doctest::Approx(j.offset.norm()).epsilon(1e-12).scale(1.0));
      ++checked;
    }
  CHECK(checked == 60 * 109);
  // And the skeleton is not the doubled one other tools produce: the head is at a human height.
  const int head = bvh.skeleton.find("b_head");
  REQUIRE(head >= 0);
  const WorldPoses rest = forward_kinematics(test::genea_skeleton());
  CHECK(rest.positions[rest.at(0, head)].y() == doctest::Approx(160).epsilon(0.1));
}

TEST_CASE("per-frame FK and whole-clip FK agree") {
  Bvh bvh = test::genea_skeleton();
  test::synthesise_smooth_motion(bvh, 10, 60.0, 5);
  const LocalPoses local = local_poses_from_channels(bvh);
  const WorldPoses all = forward_kinematics(bvh.skeleton.parents(), local);
  std::vector<Eigen::Quaterniond> q(static_cast<std::size_t>(local.nodes));
  std::vector<Eigen::Vector3d> p(q.size());
  forward_kinematics_frame(bvh.skeleton.parents(), &local.rotations[local.at(7, 0)], &local.translations[local.at(7, 0)],
                           q.data(), p.data());
  for (int n = 0; n < local.nodes; ++n) CHECK((p[static_cast<std::size_t>(n)] - all.positions[all.at(7, n)]).norm() < 1e-12);
}
