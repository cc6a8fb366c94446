// Feature arrays (6D rotations), their .npy files, and the way back to BVH.
#include <doctest/doctest.h>

#include <fstream>

#include "bvhtok/motion/features.hpp"
#include "bvhtok/motion/npy.hpp"
#include "bvhtok/base/files.hpp"
#include "bvhtok/skeleton/forward_kinematics.hpp"
#include "bvhtok/skeleton/joint_subset.hpp"
#include "test_support.hpp"

using namespace bvhtok;

TEST_CASE("features are the first two columns of each joint's local rotation, in skeleton order") {
  Expected<Bvh> bvh = read_bvh(test::shared_file("naogestures_trinity/rand_21.bvh"));
  REQUIRE(bvh.ok());
  const Features features = features_from_bvh(*bvh, true);
  CHECK(features.frames == 200);
  CHECK(features.joints == 57);
  CHECK(features.joint_names[0] == "Hips");
  REQUIRE(features.rotations_6d.size() == 200u * 57 * 6);
  REQUIRE(features.root_positions.size() == 200u * 3);
  const LocalPoses local = local_poses_from_channels(*bvh);
  const int spine = bvh->skeleton.find("RightForeArm");
  int joint_index = 0;
  for (int n = 0; n < spine; ++n) joint_index += bvh->skeleton.node(n).end_site ? 0 : 1;
  const Eigen::Matrix3d r = local.rotations[local.at(42, spine)].toRotationMatrix();
  const float* v = &features.rotations_6d[(42u * 57 + static_cast<unsigned>(joint_index)) * 6];
  for (int k = 0; k < 3; ++k) {
    CHECK(v[k] == doctest::Approx(r(k, 0)).epsilon(1e-6));
    CHECK(v[3 + k] == doctest::Approx(r(k, 1)).epsilon(1e-6));
  }
}

TEST_CASE("features -> BVH on the same skeleton reproduces the pose (float32 precision)") {
  Bvh full = test::genea_skeleton();
  test::synthesise_smooth_motion(full, 50, 50.0, 9);  // SYNTHETIC motion
  Expected<Bvh> upper = select_joints(full, *joint_subset_preset("twh-upper"));
  REQUIRE(upper.ok());
  const Features features = features_from_bvh(*upper, true);
  Expected<Bvh> back = bvh_from_features(upper->skeleton, features, upper->frame_time);
  REQUIRE(back.ok());
  const WorldPoses a = forward_kinematics(*upper);
  const WorldPoses b = forward_kinematics(*back);
  double position = 0, rotation = 0;
  for (int f = 0; f < upper->frames; ++f)
    for (int n = 0; n < a.nodes; ++n) {
      rotation = std::max(rotation, a.rotations[a.at(f, n)].angularDistance(b.rotations[b.at(f, n)]));
      if (upper->skeleton.node(n).parent < 0) position = std::max(position, (a.positions[a.at(f, n)] - b.positions[b.at(f, n)]).norm());
    }
  CHECK(rotation < 1e-5);
  CHECK(position < 1e-4);
  Features wrong = features;
  wrong.joints = 3;
  CHECK_FALSE(bvh_from_features(upper->skeleton, wrong, 0.05).ok());
}

TEST_CASE(".npy files: numpy's header layout, round trip, and rejection of bad files") {
  test::TempDir dir;
  const std::vector<float> data = {1.5f, -2.f, 3.25f, 0.f, 1e-7f, 42.f};
  const std::string path = dir.file("a.npy");
  REQUIRE(write_npy(path, {1, 2, 3}, data.data()).ok());
  std::string bytes;
  REQUIRE(read_file(path, bytes).ok());
  CHECK(bytes.compare(0, 6, "\x93NUMPY") == 0);
  const std::size_t header_len = static_cast<unsigned char>(bytes[8]) | (static_cast<unsigned char>(bytes[9]) << 8);
  CHECK((10 + header_len) % 64 == 0);
  CHECK(bytes.find("{'descr': '<f4', 'fortran_order': False, 'shape': (1, 2, 3), }") == 10);
  CHECK(bytes.size() == 10 + header_len + 6 * 4);
  Expected<NpyArray> back = read_npy(path);
  REQUIRE(back.ok());
  CHECK(back->shape == std::vector<std::size_t>{1, 2, 3});
  CHECK(back->data == data);
  REQUIRE(write_npy(dir.file("v.npy"), {6}, data.data()).ok());
  REQUIRE(read_file(dir.file("v.npy"), bytes).ok());
  CHECK(bytes.find("'shape': (6,)") != std::string::npos);

  REQUIRE(write_file_atomically(dir.file("bad.npy"), "not numpy").ok());
  CHECK(read_npy(dir.file("bad.npy")).error().message.find("bad magic") != std::string::npos);
  REQUIRE(read_file(path, bytes).ok());
  REQUIRE(write_file_atomically(dir.file("short.npy"), bytes.substr(0, bytes.size() - 3)).ok());
  CHECK(read_npy(dir.file("short.npy")).error().message.find("does not match shape") != std::string::npos);
  std::string int_array = bytes;
  int_array.replace(int_array.find("<f4"), 3, "<i4");
  REQUIRE(write_file_atomically(dir.file("int.npy"), int_array).ok());
  CHECK(read_npy(dir.file("int.npy")).error().message.find("unsupported dtype") != std::string::npos);
  std::string huge = bytes;
  huge.replace(huge.find("(1, 2, 3)"), 9, "(99999999999999999999, 9)");
  REQUIRE(write_file_atomically(dir.file("huge.npy"), huge).ok());
  CHECK_FALSE(read_npy(dir.file("huge.npy")).ok());
}

TEST_CASE("write_features writes the 6D array and, when asked, the root positions beside it") {
  test::TempDir dir;
  Expected<Bvh> bvh = read_bvh(test::shared_file("naogestures_trinity/rand_21.bvh"));
  REQUIRE(bvh.ok());
  const std::string path = dir.file("take.npy");
  REQUIRE(write_features(path, features_from_bvh(*bvh, true)).ok());
  CHECK(root_positions_path(path) == dir.file("take.root.npy"));
  Expected<NpyArray> rot = read_npy(path);
  Expected<NpyArray> root = read_npy(dir.file("take.root.npy"));
  REQUIRE(rot.ok());
  REQUIRE(root.ok());
  CHECK(rot->shape == std::vector<std::size_t>{200, 57, 6});
  CHECK(root->shape == std::vector<std::size_t>{200, 3});
}
