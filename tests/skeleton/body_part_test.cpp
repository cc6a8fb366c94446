// Body parts by joint name (skeleton/body_part.hpp) on the spellings of the skeleton families users have,
// and on the GENEA (TWH) and CMU files' hierarchies.
#include "bvhtok/skeleton/body_part.hpp"

#include <doctest/doctest.h>

#include "test_support.hpp"

using namespace bvhtok;

TEST_CASE("body_part_of_name knows the spellings of TWH, Trinity/Mixamo, CMU, BEAT and Unreal") {
  struct Case {
    const char* name;
    BodyPart part;
  };
  for (const Case& c : {Case{"b_spine2", BodyPart::Torso}, Case{"Hips", BodyPart::Torso}, Case{"LowerBack", BodyPart::Torso},
                        Case{"pelvis", BodyPart::Torso}, Case{"p_navel", BodyPart::Torso}, Case{"b_neck0", BodyPart::Neck},
                        Case{"Neck1", BodyPart::Neck}, Case{"b_head", BodyPart::Head}, Case{"mixamorig:Head", BodyPart::Head},
                        Case{"b_jaw", BodyPart::Face}, Case{"b_l_eye", BodyPart::Face}, Case{"b_r_shoulder", BodyPart::Clavicle},
                        Case{"p_l_scap", BodyPart::Clavicle}, Case{"clavicle_l", BodyPart::Clavicle}, Case{"LeftShoulder", BodyPart::Clavicle},
                        Case{"b_l_arm", BodyPart::UpperArm}, Case{"LeftArm", BodyPart::UpperArm}, Case{"upperarm_r", BodyPart::UpperArm},
                        Case{"b_r_forearm", BodyPart::Forearm}, Case{"mixamorig:LeftForeArm", BodyPart::Forearm},
                        Case{"lowerarm_l", BodyPart::Forearm}, Case{"b_l_wrist", BodyPart::Hand}, Case{"RightHand", BodyPart::Hand},
                        Case{"hand_r", BodyPart::Hand}, Case{"mixamorig:LeftHandIndex1", BodyPart::Finger}, Case{"LThumb", BodyPart::Finger},
                        Case{"LeftFingerBase", BodyPart::Finger}, Case{"b_r_pinky3", BodyPart::Finger}, Case{"RightHandRing2", BodyPart::Finger},
                        Case{"LeftUpLeg", BodyPart::Thigh}, Case{"thigh_l", BodyPart::Thigh}, Case{"LHipJoint", BodyPart::Thigh},
                        Case{"b_l_leg", BodyPart::Shin}, Case{"calf_r", BodyPart::Shin}, Case{"RightFoot", BodyPart::Foot},
                        Case{"RightForeFoot", BodyPart::Foot}, Case{"LeftToeBase", BodyPart::Toe}, Case{"Prop", BodyPart::Other}}) {
    CAPTURE(c.name);
    CHECK(body_part_name(body_part_of_name(c.name)) == body_part_name(c.part));
  }
}

TEST_CASE("body_parts: roots are the torso or a placement node, twist joints take their parent's part, the face is below the head") {
  const Bvh twh = test::genea_skeleton();
  const std::vector<BodyPart> parts = body_parts(twh.skeleton);
  REQUIRE(parts.size() == static_cast<std::size_t>(twh.skeleton.size()));
  auto part = [&](const char* name) {
    const int n = twh.skeleton.find(name);
    REQUIRE_MESSAGE(n >= 0, name);
    return body_part_name(parts[static_cast<std::size_t>(n)]);
  };
  CHECK(part("body_world") == "placement");  // a root that places the body
  CHECK(part("b_root") == "torso");
  CHECK(part("b_l_arm_twist") == "upper_arm");
  CHECK(part("b_r_wrist_twist") == "forearm");
  CHECK(part("b_l_foot_twist") == "shin");
  CHECK(part("b_head_null") == "face");
  CHECK(part("b_tongue3") == "face");
  CHECK(part("b_l_thumb1") == "finger");
  for (int n = 0; n < twh.skeleton.size(); ++n)
    if (twh.skeleton.node(n).end_site) {
      CAPTURE(twh.skeleton.node(n).name);
      CHECK(parts[static_cast<std::size_t>(n)] == parts[static_cast<std::size_t>(twh.skeleton.node(n).parent)]);
    }
  int other = 0;
  for (BodyPart p : parts) other += p == BodyPart::Other;
  CHECK(other == 0);  // every TWH joint has a part

  const Bvh cmu = test::read_shared_bvh("assimp_cmu/01_01.bvh");
  const std::vector<BodyPart> cmu_parts = body_parts(cmu.skeleton);
  int cmu_other = 0;
  for (BodyPart p : cmu_parts) cmu_other += p == BodyPart::Other;
  CHECK(cmu_other == 0);
}
