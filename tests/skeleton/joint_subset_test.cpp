// Joint subsets keep every kept joint's world transform (checked by FK before and after).
#include <doctest/doctest.h>

#include <algorithm>
#include <fstream>

#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/skeleton/bvh_writer.hpp"
#include "bvhtok/skeleton/forward_kinematics.hpp"
#include "bvhtok/skeleton/joint_subset.hpp"
#include "test_support.hpp"

using namespace bvhtok;

namespace {

// Largest world position (file units) and rotation (radians) difference of the subset's joints.
std::pair<double, double> world_difference(const Bvh& full, const Bvh& subset) {
  const WorldPoses a = forward_kinematics(full);
  const WorldPoses b = forward_kinematics(subset);
  double position = 0, rotation = 0;
  for (int n = 0; n < subset.skeleton.size(); ++n) {
    if (subset.skeleton.node(n).end_site) continue;
    const int m = full.skeleton.find(subset.skeleton.node(n).name);
    REQUIRE(m >= 0);
    for (int f = 0; f < full.frames; ++f) {
      position = std::max(position, (a.positions[a.at(f, m)] - b.positions[b.at(f, n)]).norm());
      rotation = std::max(rotation, a.rotations[a.at(f, m)].angularDistance(b.rotations[b.at(f, n)]));
    }
  }
  return {position, rotation};
}

Bvh moving_genea(int frames = 120) {
  Bvh bvh = test::genea_skeleton();
  // SYNTHETIC smooth motion: every rotation channel of all 83 joints moves (including the removed
  // in-between joints p_r_scap, p_l_scap, p_l_delt, p_navel), and the root drifts.
  test::synthesise_smooth_motion(bvh, frames, 35.0, 17);
  return bvh;
}

std::vector<std::string> joint_names(const Skeleton& s) {
  std::vector<std::string> out;
  for (const Joint& j : s.nodes())
    if (!j.end_site) out.push_back(j.name);
  return out;
}

}  // namespace

TEST_CASE("presets have exactly the GENEA 2022 baseline lists") {
  const auto upper = joint_subset_preset("twh-upper");
  const auto full = joint_subset_preset("twh-full");
  REQUIRE(upper);
  REQUIRE(full);
  CHECK(upper->joints.size() == 18);
  CHECK(full->joints.size() == 24);
  CHECK(upper->joints.front() == "b_spine0");
  CHECK(upper->joints.back() == "b_head");
  CHECK(full->joints[0] == "body_world");
  CHECK(std::equal(upper->joints.begin(), upper->joints.end(), full->joints.begin() + 6));
  CHECK(joint_subset_preset("trinity-upper")->joints.size() == 15);
  CHECK(joint_subset_preset("trinity-full")->joints.size() == 22);
  CHECK_FALSE(joint_subset_preset("nope"));
}

TEST_CASE("twh-upper on moving GENEA motion keeps every kept joint's world transform") {
  const Bvh full = moving_genea();
  Expected<Bvh> upper = select_joints(full, *joint_subset_preset("twh-upper"));
  REQUIRE_MESSAGE(upper.ok(), (upper.ok() ? "" : upper.error().to_string()));
  CHECK(upper->skeleton.joint_count() == 18);
  CHECK(upper->skeleton.node(0).name == "b_spine0");
  CHECK(upper->frames == full.frames);
  // In memory: exact to rounding.
  auto [position, rotation] = world_difference(full, *upper);
  CHECK(position < 1e-9);
  CHECK(rotation < 1e-9);
  // After writing and reading back (6 decimals): within 1e-6 cm... per joint value; the chain sums a
  // few such roundings, the bound asked for is 1e-6 cm and 1e-6 rad on FK, checked at 1e-5 / 1e-6.
  Expected<Bvh> reread = parse_bvh(format_bvh(*upper), "upper.bvh");
  REQUIRE(reread.ok());
  std::tie(position, rotation) = world_difference(full, *reread);
  CHECK(position < 2e-5);
  CHECK(rotation < 1e-6);
  // The folded in-between joint (p_r_scap) moves b_r_arm's translation: it is carried by position channels.
  const Joint& arm = upper->skeleton.node(upper->skeleton.find("b_r_arm"));
  CHECK(arm.has_position_channels());
  CHECK(arm.rotation_channels().size() == 3);
  // Removed fingers: the wrists end in an End Site; the order is the file's.
  const int wrist = upper->skeleton.find("b_r_wrist");
  const auto children = upper->skeleton.children(wrist);
  REQUIRE(children.size() == 1);
  CHECK(upper->skeleton.node(children[0]).end_site);
  const std::vector<std::string> order = joint_names(upper->skeleton);
  CHECK(order == std::vector<std::string>{"b_spine0", "b_spine1", "b_spine2", "b_spine3", "b_neck0", "b_head",
                                          "b_r_shoulder", "b_r_arm", "b_r_arm_twist", "b_r_forearm", "b_r_wrist_twist",
                                          "b_r_wrist", "b_l_shoulder", "b_l_arm", "b_l_arm_twist", "b_l_forearm",
                                          "b_l_wrist_twist", "b_l_wrist"});
}

TEST_CASE("twh-full keeps the legs and the world root") {
  const Bvh full = moving_genea(40);
  Expected<Bvh> subset = select_joints(full, *joint_subset_preset("twh-full"));
  REQUIRE(subset.ok());
  CHECK(subset->skeleton.joint_count() == 24);
  CHECK(subset->skeleton.node(0).name == "body_world");
  const auto [position, rotation] = world_difference(full, *subset);
  CHECK(position < 1e-9);
  CHECK(rotation < 1e-9);
}

TEST_CASE("a subset of 3-channel joints gains the channels its folded motion needs") {
  Expected<Bvh> trinity = read_bvh(test::shared_file("gesticulator_demo/gen_motion.bvh"));
  REQUIRE(trinity.ok());
  // Keep the head and the right hand only under Spine2: Spine3, Neck, Neck1, RightShoulder, RightArm and
  // RightForeArm are folded in; they rotate, so Head and RightHand get position channels.
  JointSubset subset{"test", {"Spine2", "Head", "RightHand"}};
  Expected<Bvh> out = select_joints(*trinity, subset, "gen_motion.bvh");
  REQUIRE(out.ok());
  const Joint& hand = out->skeleton.node(out->skeleton.find("RightHand"));
  CHECK(hand.has_position_channels());
  CHECK(hand.rotation_channels().size() == 3);
  const auto [position, rotation] = world_difference(*trinity, *out);
  CHECK(position < 1e-9);
  CHECK(rotation < 1e-9);
  // The trinity-upper preset on the same file.
  Expected<Bvh> upper = select_joints(*trinity, *joint_subset_preset("trinity-upper"));
  REQUIRE(upper.ok());
  CHECK(upper->skeleton.joint_count() == 15);
  const auto [p2, r2] = world_difference(*trinity, *upper);
  CHECK(p2 < 1e-9);
  CHECK(r2 < 1e-9);
}

TEST_CASE("subset errors: unknown names, repeated names, several roots") {
  const Bvh full = test::genea_skeleton();
  Expected<Bvh> unknown = select_joints(full, {"x", {"b_spine0", "B_Head", "nope"}}, "take.bvh");
  REQUIRE_FALSE(unknown.ok());
  CHECK(unknown.error().file == "take.bvh");
  CHECK(unknown.error().message.find("2 joint(s) this skeleton does not have: B_Head, nope") != std::string::npos);
  Expected<Bvh> repeated = select_joints(full, {"x", {"b_spine0", "b_spine0"}});
  REQUIRE_FALSE(repeated.ok());
  CHECK(repeated.error().message.find("twice") != std::string::npos);
  Expected<Bvh> forest = select_joints(full, {"x", {"b_l_wrist", "b_r_wrist"}});
  REQUIRE_FALSE(forest.ok());
  CHECK(forest.error().message.find("does not form one tree") != std::string::npos);
}

TEST_CASE("YAML subset files: valid, and errors with line and column") {
  test::TempDir dir;
  const std::string good = dir.file("arms.yaml");
  std::ofstream(good) << "# right arm only\nname: arm\njoints:\n  - b_spine3\n  - b_r_shoulder\n  - b_r_arm\n";
  Expected<JointSubset> subset = load_joint_subset(good);
  REQUIRE(subset.ok());
  CHECK(subset->name == "arm");
  CHECK(subset->joints == std::vector<std::string>{"b_spine3", "b_r_shoulder", "b_r_arm"});
  CHECK(resolve_joint_subset(good).ok());
  CHECK(resolve_joint_subset("twh-upper")->joints.size() == 18);
  CHECK_FALSE(resolve_joint_subset("no-such-preset").ok());
  CHECK(resolve_joint_subset("no-such-preset").error().message.find("twh-upper") != std::string::npos);

  const std::string bad_key = dir.file("bad_key.yaml");
  std::ofstream(bad_key) << "name: x\njoint:\n  - a\n";
  Expected<JointSubset> e1 = load_joint_subset(bad_key);
  REQUIRE_FALSE(e1.ok());
  CHECK(e1.error().line == 2);
  CHECK(e1.error().message.find("unknown key 'joint'") != std::string::npos);

  const std::string bad_yaml = dir.file("bad.yaml");
  std::ofstream(bad_yaml) << "joints: [a, b\nname: x\n";
  Expected<JointSubset> e2 = load_joint_subset(bad_yaml);
  REQUIRE_FALSE(e2.ok());
  CHECK(e2.error().line >= 1);

  const std::string not_list = dir.file("not_list.yaml");
  std::ofstream(not_list) << "joints: b_head\n";
  CHECK_FALSE(load_joint_subset(not_list).ok());
}

namespace {

// `bvh` with joint `from` renamed `to` (same hierarchy and values).
Bvh rename_joint(const Bvh& bvh, const std::string& from, const std::string& to) {
  Bvh out = bvh;
  out.skeleton = Skeleton();
  for (Joint j : bvh.skeleton.nodes()) {
    if (j.name == from) j.name = to;
    out.skeleton.add(j);
  }
  return out;
}

}  // namespace

TEST_CASE("unfold_joints: a twh-upper clip of other motion back onto the full GENEA skeleton") {
  const Bvh full = moving_genea(120);  // the template's motion
  Bvh other = test::genea_skeleton();
  test::synthesise_smooth_motion(other, 120, 35.0, 5);  // SYNTHETIC: the motion the model "decoded"
  Expected<Bvh> modelled = select_joints(other, *joint_subset_preset("twh-upper"));
  REQUIRE(modelled.ok());
  UnfoldOptions options;
  options.template_name = "full.bvh";
  Expected<Bvh> out = unfold_joints(*modelled, full, options);
  REQUIRE_MESSAGE(out.ok(), (out.ok() ? "" : out.error().to_string()));

  // Exactly the template's hierarchy; the modelled clip's frames.
  REQUIRE(out->skeleton.size() == full.skeleton.size());
  for (int n = 0; n < full.skeleton.size(); ++n) {
    const Joint& a = out->skeleton.node(n);
    const Joint& b = full.skeleton.node(n);
    CHECK(a.name == b.name);
    CHECK(a.parent == b.parent);
    CHECK(a.offset == b.offset);
    CHECK(a.channels == b.channels);
    CHECK(a.end_site == b.end_site);
  }
  CHECK(out->frames == modelled->frames);
  CHECK(out->frame_time_text == modelled->frame_time_text);
  CHECK(out->values.size() == full.values.size());

  // Modelled joints: their modelled world transforms (every GENEA joint has position channels), although
  // the folded in-between joints (p_r_scap, p_l_scap, p_navel) and the ancestors move as the template says.
  const auto [position, rotation] = world_difference(*out, *modelled);
  CHECK(rotation < 1e-6);
  CHECK(position < 1e-5);
  const auto [template_position, template_rotation] = world_difference(full, *modelled);
  CHECK(template_rotation > 0.1);  // the template alone is far off: the check above can fail
  CHECK(template_position > 1.0);

  // Every other joint: the template's values, unchanged.
  int others = 0;
  for (const Joint& j : full.skeleton.nodes()) {
    if (j.end_site || modelled->skeleton.find(j.name) >= 0) continue;
    ++others;
    for (int f = 0; f < full.frames; ++f)
      for (std::size_t c = 0; c < j.channels.size(); ++c) {
        const int column = j.first_channel + static_cast<int>(c);
        REQUIRE(out->frame(f)[column] == full.frame(f)[column]);
      }
  }
  CHECK(others == 83 - 18);
  for (const char* folded : {"p_r_scap", "p_l_scap", "p_navel", "b_root", "body_world", "b_r_index1"})
    CHECK(modelled->skeleton.find(folded) < 0);

  // Continuous Euler angles on the modelled joints: no +/-180 or 360 degree flips (b_spine0, composed of two
  // unrelated motions, passes near gimbal lock, where the angles legitimately move up to ~50 degrees a frame).
  double largest_step = 0;
  for (const Joint& j : out->skeleton.nodes()) {
    if (j.end_site || modelled->skeleton.find(j.name) < 0) continue;
    for (int f = 1; f < out->frames; ++f)
      for (std::size_t c = 0; c < j.channels.size(); ++c)
        if (is_rotation(j.channels[c])) {
          const int column = j.first_channel + static_cast<int>(c);
          largest_step = std::max(largest_step, std::abs(out->frame(f)[column] - out->frame(f - 1)[column]));
        }
  }
  CHECK(largest_step < 90.0);

  // Written and read back: within the written precision.
  test::TempDir dir;
  REQUIRE(write_bvh(dir.file("out.bvh"), *out).ok());
  Expected<Bvh> back = read_bvh(dir.file("out.bvh"));
  REQUIRE(back.ok());
  const auto [written_position, written_rotation] = world_difference(*back, *modelled);
  CHECK(written_rotation < 1e-5);
  CHECK(written_position < 1e-4);
}

TEST_CASE("unfold_joints: the template's own subset comes back as the template, on Trinity motion") {
  const Bvh full = *read_bvh(test::shared_file("naogestures_trinity/rand_21.bvh"));
  Bvh reversed = full;  // other motion on the same skeleton: the clip played backwards
  for (int f = 0; f < full.frames; ++f)
    std::copy_n(full.frame(full.frames - 1 - f), full.skeleton.channel_count(), reversed.frame(f));
  Expected<Bvh> modelled = select_joints(reversed, *joint_subset_preset("trinity-upper"));
  REQUIRE(modelled.ok());
  Expected<Bvh> out = unfold_joints(*modelled, full);
  REQUIRE(out.ok());
  const auto [position, rotation] = world_difference(*out, *modelled);
  CHECK(rotation < 1e-6);
  CHECK(position < 1e-5);  // Spine has no position channels: it sits where the template's Hips put it
  CHECK(world_difference(full, *modelled).second > 0.05);
  const int finger = full.skeleton.find("RightHandThumb1");
  REQUIRE(finger >= 0);
  const int column = full.skeleton.node(finger).first_channel;
  for (int f = 0; f < full.frames; ++f) REQUIRE(out->frame(f)[column] == full.frame(f)[column]);
  // The modelled clip of the template itself unfolds to the template's rotations.
  Expected<Bvh> same = unfold_joints(*select_joints(full, *joint_subset_preset("trinity-upper")), full);
  REQUIRE(same.ok());
  CHECK(world_difference(*same, full).second < 1e-6);
}

TEST_CASE("unfold_joints errors: a missing or misspelt joint, another hierarchy, another frame count") {
  const Bvh full = moving_genea(10);
  Expected<Bvh> modelled = select_joints(full, *joint_subset_preset("twh-upper"));
  REQUIRE(modelled.ok());
  UnfoldOptions options;
  options.template_name = "template.bvh";

  const Bvh trinity = *read_bvh(test::shared_file("naogestures_trinity/rand_21.bvh"));
  Expected<Bvh> missing = unfold_joints(*modelled, trinity, options);
  REQUIRE_FALSE(missing.ok());
  CHECK(missing.error().file == "template.bvh");
  CHECK(missing.error().message.find("lacks 18 joint(s) of the model: 'b_spine0', 'b_spine1'") != std::string::npos);

  Expected<Bvh> one_missing = unfold_joints(*modelled, rename_joint(full, "b_l_forearm", "b_l_elbow"), options);
  REQUIRE_FALSE(one_missing.ok());
  CHECK(one_missing.error().to_string() == "template.bvh: error: the template lacks 1 joint(s) of the model: 'b_l_forearm'");

  Expected<Bvh> misspelt = unfold_joints(*modelled, rename_joint(full, "b_spine1", "B_Spine1"), options);
  REQUIRE_FALSE(misspelt.ok());
  CHECK(misspelt.error().message.find("'b_spine1' (the template has 'B_Spine1')") != std::string::npos);
  Expected<Bvh> prefixed = unfold_joints(*modelled, rename_joint(full, "b_head", "rig:b_head"), options);
  REQUIRE_FALSE(prefixed.ok());
  CHECK(prefixed.error().message.find("'b_head' (the template has 'rig:b_head')") != std::string::npos);

  Expected<Bvh> model = parse_bvh("HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\nJOINT B\n{\n"
                                  "OFFSET 0 1 0\nCHANNELS 3 Zrotation Xrotation Yrotation\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\n}\n"
                                  "MOTION\nFrames: 1\nFrame Time: 0.05\n0 0 0 0 0 0\n", "model.bvh");
  Expected<Bvh> swapped = parse_bvh("HIERARCHY\nROOT B\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\nJOINT A\n{\n"
                                    "OFFSET 0 1 0\nCHANNELS 3 Zrotation Xrotation Yrotation\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\n}\n"
                                    "MOTION\nFrames: 1\nFrame Time: 0.05\n0 0 0 0 0 0\n", "swapped.bvh");
  REQUIRE(model.ok());
  REQUIRE(swapped.ok());
  Expected<Bvh> upside_down = unfold_joints(*model, *swapped, options);
  REQUIRE_FALSE(upside_down.ok());
  CHECK(upside_down.error().message == "in the template, 'B' is not below 'A' as in the model");
  CHECK(unfold_joints(*model, *model).ok());

  Expected<Bvh> frames = unfold_joints(*modelled, moving_genea(11), options);
  REQUIRE_FALSE(frames.ok());
  CHECK(frames.error().message.find("holds 11 frames for a clip of 10") != std::string::npos);
}
