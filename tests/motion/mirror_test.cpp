// Left/right mirroring: FK of the mirrored clip is the reflection of the original's.
#include <doctest/doctest.h>

#include "bvhtok/motion/mirror.hpp"
#include "bvhtok/skeleton/forward_kinematics.hpp"
#include "bvhtok/skeleton/joint_subset.hpp"
#include "test_support.hpp"

using namespace bvhtok;

namespace {
// max over frames and partner pairs of |M p(j) - p'(partner j)| and the rotation difference.
std::pair<double, double> reflection_error(const Bvh& original, const Bvh& mirrored, const std::vector<int>& partners,
                                           const std::vector<bool>& checked) {
  const WorldPoses a = forward_kinematics(original);
  const WorldPoses b = forward_kinematics(mirrored);
  const Eigen::Matrix3d m = Eigen::Vector3d(-1, 1, 1).asDiagonal();
  double position = 0, rotation = 0;
  for (int f = 0; f < original.frames; ++f)
    for (int n = 0; n < a.nodes; ++n) {
      if (!checked[static_cast<std::size_t>(n)]) continue;
      const int p = partners[static_cast<std::size_t>(n)];
      position = std::max(position, (m * a.positions[a.at(f, n)] - b.positions[b.at(f, p)]).norm());
      const Eigen::Matrix3d reflected = m * a.rotations[a.at(f, n)].toRotationMatrix() * m;
      rotation = std::max(rotation, Eigen::AngleAxisd(reflected.transpose() * b.rotations[b.at(f, p)].toRotationMatrix()).angle());
    }
  return {position, rotation};
}
}  // namespace

TEST_CASE("mirroring a Trinity clip reflects every joint onto its partner") {
  Expected<Bvh> clip = read_bvh(test::shared_file("gesticulator_demo/gen_motion.bvh"));
  REQUIRE(clip.ok());
  Expected<std::vector<int>> partners = mirror_partners(clip->skeleton);
  REQUIRE(partners.ok());
  const int left = clip->skeleton.find("LeftForeArm");
  const int right = clip->skeleton.find("RightForeArm");
  CHECK((*partners)[static_cast<std::size_t>(left)] == right);
  CHECK((*partners)[static_cast<std::size_t>(clip->skeleton.find("Spine"))] == clip->skeleton.find("Spine"));
  Expected<Bvh> mirrored = mirror_left_right(*clip);
  REQUIRE(mirrored.ok());
  const auto [position, rotation] =
      reflection_error(*clip, *mirrored, *partners, std::vector<bool>(static_cast<std::size_t>(clip->skeleton.size()), true));
  CHECK(position < 1e-9);
  CHECK(rotation < 1e-9);
  // Mirroring twice gives the original back exactly.
  Expected<Bvh> twice = mirror_left_right(*mirrored);
  REQUIRE(twice.ok());
  CHECK(twice->values == clip->values);
}

TEST_CASE("mirroring the GENEA upper body (synthetic motion) reflects every kept joint") {
  Bvh full = test::genea_skeleton();
  test::synthesise_smooth_motion(full, 30, 40.0, 21);  // SYNTHETIC motion
  Expected<Bvh> upper = select_joints(full, *joint_subset_preset("twh-upper"));
  REQUIRE(upper.ok());
  Expected<std::vector<int>> partners = mirror_partners(upper->skeleton);
  REQUIRE(partners.ok());
  Expected<Bvh> mirrored = mirror_left_right(*upper);
  REQUIRE(mirrored.ok());
  const auto [position, rotation] =
      reflection_error(*upper, *mirrored, *partners, std::vector<bool>(static_cast<std::size_t>(upper->skeleton.size()), true));
  CHECK(position < 1e-9);
  CHECK(rotation < 1e-9);
}

TEST_CASE("a skeleton without a left/right naming rule cannot be mirrored") {
  Expected<Bvh> bvh = read_bvh(std::string(BVHTOK_TEST_CORPUS) + "/accept/crlf.bvh");
  REQUIRE(bvh.ok());
  Expected<Bvh> mirrored = mirror_left_right(*bvh);
  REQUIRE_FALSE(mirrored.ok());
  CHECK(mirrored.error().message.find("no left/right joint pairs") != std::string::npos);
}
