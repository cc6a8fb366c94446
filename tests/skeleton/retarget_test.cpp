// Retargeting: joint maps found by name across skeleton families, and clips played by other
// skeletons (GENEA's, a BEAT-like one, an A-pose rig) with their bones along the source's bones.
#include <doctest/doctest.h>

#include <cmath>
#include <fstream>

#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/skeleton/forward_kinematics.hpp"
#include "bvhtok/skeleton/joint_map.hpp"
#include "bvhtok/skeleton/retarget.hpp"
#include "bvhtok/skeleton/rotation.hpp"
#include "test_support.hpp"

using namespace bvhtok;

namespace {

const std::string kTake = std::string(BVHTOK_REPO_DATA) + "/takes/trn/bvh/demo_000.bvh";  // Trinity skeleton, 20 fps

Bvh read(const std::string& path) {
  Expected<Bvh> bvh = read_bvh(path);
  REQUIRE_MESSAGE(bvh.ok(), (bvh.ok() ? "" : bvh.error().to_string()));
  return std::move(bvh).value();
}

// The first `frames` frames of a clip.
Bvh first_frames(Bvh bvh, int frames) {
  bvh.frames = frames;
  bvh.values.resize(static_cast<std::size_t>(frames) * bvh.skeleton.channel_count());
  return bvh;
}

// The clip's skeleton with no frames: its rest pose is the pose of its OFFSETs.
Bvh rest_of(const Bvh& bvh) {
  Bvh rest = bvh;
  rest.frames = 0;
  rest.values.clear();
  return rest;
}

Bvh retargeted(const Bvh& source, const Bvh& target, RetargetReport& report) {
  Expected<JointMap> map = match_joints(source.skeleton, target.skeleton);
  REQUIRE_MESSAGE(map.ok(), (map.ok() ? "" : map.error().to_string()));
  Expected<Bvh> out = retarget(source, target, *map, &report);
  REQUIRE_MESSAGE(out.ok(), (out.ok() ? "" : out.error().to_string()));
  return std::move(out).value();
}

double worst_bone(const RetargetReport& report) {
  double worst = 0;
  for (const BoneDirectionError& b : report.bones) worst = std::max(worst, b.max_degrees);
  return worst;
}

// The world direction from joint `from` to joint `to` at frame f.
Eigen::Vector3d direction(const WorldPoses& w, const Skeleton& s, int f, const std::string& from, const std::string& to) {
  return (w.positions[w.at(f, s.find(to))] - w.positions[w.at(f, s.find(from))]).normalized();
}

// Where a hand is relative to the shoulders, in lengths of its arm: across the body (> 0 on the
// left shoulder's side) and up from its shoulder.
struct Hand {
  double side = 0, height = 0;
};
Hand hand_relative(const WorldPoses& w, const Skeleton& s, int f, const std::string& arm, const std::string& forearm,
                   const std::string& hand, const std::string& left_arm, const std::string& right_arm) {
  auto at = [&](const std::string& name) { return w.positions[w.at(f, s.find(name))]; };
  const double length = (at(forearm) - at(arm)).norm() + (at(hand) - at(forearm)).norm();
  const Eigen::Vector3d centre = (at(left_arm) + at(right_arm)) / 2, across = (at(left_arm) - at(right_arm)).normalized();
  return {(at(hand) - centre).dot(across) / length, (at(hand).y() - at(arm).y()) / length};
}

double degrees_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return radians_to_degrees(std::acos(std::clamp(a.dot(b), -1.0, 1.0)));
}

}  // namespace

TEST_CASE("match_joints: Trinity onto GENEA (TWH) and BEAT names, by role and along chains") {
  const Bvh trinity = read(kTake);
  const Bvh genea = test::genea_skeleton();
  Expected<JointMap> map = match_joints(trinity.skeleton, genea.skeleton);
  REQUIRE_MESSAGE(map.ok(), (map.ok() ? "" : map.error().to_string()));
  CHECK(map->source_of("b_root") == "Hips");
  CHECK(map->source_of("b_r_arm") == "RightArm");
  CHECK(map->source_of("b_r_forearm") == "RightForeArm");
  CHECK(map->source_of("b_r_wrist") == "RightHand");
  CHECK(map->source_of("b_l_index2") == "LeftHandIndex2");
  CHECK(map->source_of("b_neck0") == "Neck");
  // The spine: four joints between hips and neck on both sides, in order.
  CHECK(map->source_of("b_spine0") == "Spine");
  CHECK(map->source_of("b_spine3") == "Spine3");
  CHECK(map->source_of("b_r_arm_twist") == "");  // Trinity has no twist joint
  CHECK(map->source_of("body_world") == "");

  const Bvh beat = test::beat_like_skeleton();
  map = match_joints(trinity.skeleton, beat.skeleton);
  REQUIRE(map.ok());
  CHECK(map->source_of("RArm1") == "RightForeArm");
  CHECK(map->source_of("LHandI2") == "LeftHandIndex2");
  CHECK(map->source_of("RHandT1") == "RightHandThumb1");
  CHECK(map->source_of("LHandP3") == "LeftHandPinky3");
  CHECK(map->source_of("Spine3") == "Spine3");
}

TEST_CASE("retarget onto the same skeleton: the clip itself, standing where the rest pose stands") {
  const Bvh source = first_frames(read(kTake), 40);
  RetargetReport report;
  const Bvh out = retargeted(source, rest_of(source), report);
  REQUIRE(out.frames == 40);
  const WorldPoses a = forward_kinematics(source), b = forward_kinematics(out);
  // The root starts at its rest position (the OFFSET) and moves as the source's root moves from frame 0.
  const Eigen::Vector3d shift = source.skeleton.node(0).offset - a.positions[a.at(0, 0)];
  CHECK((b.positions[b.at(0, 0)] - source.skeleton.node(0).offset).norm() < 1e-9);
  double worst = 0, worst_rotation = 0;
  for (std::size_t i = 0; i < a.positions.size(); ++i) {
    worst = std::max(worst, (a.positions[i] + shift - b.positions[i]).norm());
    worst_rotation = std::max(worst_rotation, a.rotations[i].angularDistance(b.rotations[i]));
  }
  CHECK(worst < 1e-6);
  CHECK(worst_rotation < 1e-9);
  CHECK(report.scale == doctest::Approx(1.0));
  CHECK(worst_bone(report) < 1e-4);
}

TEST_CASE("retarget a Trinity clip onto GENEA's skeleton, onto a BEAT-like one and back: bones along the source's") {
  const Bvh source = first_frames(read(kTake), 60);
  const Bvh genea = test::genea_skeleton();
  RetargetReport report;
  const Bvh on_genea = retargeted(source, genea, report);
  CHECK(on_genea.skeleton.size() == genea.skeleton.size());
  CHECK(report.bones.size() > 30);
  CAPTURE(worst_bone(report));
  CHECK(worst_bone(report) < 0.1);
  // Hands stay on their side of the body and at their height relative to the shoulders (in arm lengths).
  const WorldPoses s = forward_kinematics(source), g = forward_kinematics(on_genea);
  for (int f = 0; f < source.frames; f += 7) {
    CAPTURE(f);
    for (const auto& [src, tgt] : std::vector<std::pair<std::string, std::string>>{{"Left", "b_l_"}, {"Right", "b_r_"}}) {
      const Hand a = hand_relative(s, source.skeleton, f, src + "Arm", src + "ForeArm", src + "Hand", "LeftArm", "RightArm");
      const Hand b = hand_relative(g, genea.skeleton, f, tgt + "arm", tgt + "forearm", tgt + "wrist", "b_l_arm", "b_r_arm");
      CAPTURE(src);
      CHECK((a.side > 0) == (b.side > 0));
      CHECK(std::abs(a.height - b.height) < 0.1);
    }
  }
  // Back onto the Trinity skeleton: a round trip keeps every bone within 0.1 degree.
  RetargetReport back_report;
  const Bvh back = retargeted(on_genea, rest_of(source), back_report);
  JointMap same;
  for (const auto& pair : back_report.map.pairs) same.pairs.emplace_back(pair.first, pair.first);
  const std::vector<BoneDirectionError> round_trip = bone_direction_errors(source, back, same);
  double worst = 0;
  for (const BoneDirectionError& b : round_trip) worst = std::max(worst, b.max_degrees);
  CHECK(round_trip.size() > 20);
  CHECK(worst < 0.1);

  RetargetReport beat_report;
  const Bvh on_beat = retargeted(source, test::beat_like_skeleton(), beat_report);
  CHECK(on_beat.skeleton.joint_count() == 75);
  CHECK(worst_bone(beat_report) < 0.1);
}

TEST_CASE("a GENEA (TWH) clip onto the CMU skeleton and onto a Mixamo-style one: hands keep their side and height") {
  Bvh source = test::genea_skeleton();  // SYNTHETIC motion on GENEA's skeleton
  test::synthesise_smooth_motion(source, 45, 25.0, 3);
  Bvh cmu = rest_of(read(test::shared_file("assimp_cmu/01_01.bvh")));
  // Mixamo-style: the Trinity skeleton with Mixamo's "mixamorig:" namespace on every joint.
  Bvh mixamo = rest_of(read(kTake));
  Skeleton named;
  for (Joint j : mixamo.skeleton.nodes()) {
    if (!j.end_site) j.name = "mixamorig:" + j.name;
    named.add(j);
  }
  mixamo.skeleton = named;
  const WorldPoses s = forward_kinematics(source);
  for (const auto& [target, prefix] : std::vector<std::pair<const Bvh*, std::string>>{{&cmu, ""}, {&mixamo, "mixamorig:"}}) {
    CAPTURE(prefix);
    RetargetReport report;
    const Bvh out = retargeted(source, *target, report);
    CHECK(worst_bone(report) < 0.1);
    CHECK(report.map.source_of(prefix + "LeftForeArm") == "b_l_forearm");
    const WorldPoses o = forward_kinematics(out);
    for (int f = 0; f < source.frames; f += 11)
      for (const auto& [src, tgt] : std::vector<std::pair<std::string, std::string>>{{"b_l_", "Left"}, {"b_r_", "Right"}}) {
        CAPTURE(f);
        CAPTURE(tgt);
        const Hand a = hand_relative(s, source.skeleton, f, src + "arm", src + "forearm", src + "wrist", "b_l_arm", "b_r_arm");
        const Hand b = hand_relative(o, out.skeleton, f, prefix + tgt + "Arm", prefix + tgt + "ForeArm", prefix + tgt + "Hand",
                                     prefix + "LeftArm", prefix + "RightArm");
        CHECK((a.side > 0) == (b.side > 0));
        CHECK(std::abs(a.height - b.height) < 0.15);
      }
  }
}

TEST_CASE("retarget onto a rig whose rest pose is an A-pose: the rest difference is taken out") {
  const Bvh source = first_frames(read(kTake), 30);
  // The Trinity skeleton with its forearms and hands hanging 45 degrees down at rest.
  Bvh apose = rest_of(source);
  Skeleton rig;
  for (Joint j : apose.skeleton.nodes()) {
    for (const char* side : {"Left", "Right"})
      if (j.name == std::string(side) + "ForeArm" || j.name == std::string(side) + "Hand") {
        const double length = j.offset.norm(), x = j.offset.x() < 0 ? -1 : 1;
        j.offset = Eigen::Vector3d(x * length / std::sqrt(2.0), -length / std::sqrt(2.0), 0);
      }
    rig.add(j);
  }
  apose.skeleton = rig;
  RetargetReport report;
  const Bvh out = retargeted(source, apose, report);
  CAPTURE(worst_bone(report));
  CHECK(worst_bone(report) < 0.1);
  // The forearm bones follow the source's, not the rest pose's 45 degrees.
  const WorldPoses s = forward_kinematics(source), o = forward_kinematics(out);
  CHECK(degrees_between(direction(s, source.skeleton, 10, "LeftForeArm", "LeftHand"),
                        direction(o, apose.skeleton, 10, "LeftForeArm", "LeftHand")) < 0.1);
}

TEST_CASE("retarget scales the root's displacement by the skeletons' size: centimetres onto metres") {
  Bvh source = first_frames(read(kTake), 20);
  for (int f = 0; f < source.frames; ++f) source.frame(f)[0] += 2.0 * f;  // the root walks 2 cm a frame along x
  Bvh metres = rest_of(source);
  Skeleton rig;
  for (Joint j : metres.skeleton.nodes()) {
    j.offset *= 0.01;
    rig.add(j);
  }
  metres.skeleton = rig;
  RetargetReport report;
  const Bvh out = retargeted(source, metres, report);
  CHECK(report.scale == doctest::Approx(0.01));
  const WorldPoses o = forward_kinematics(out);
  const int hips = out.skeleton.find("Hips");
  CHECK((o.positions[o.at(10, hips)] - o.positions[o.at(0, hips)]).x() == doctest::Approx(0.2).epsilon(1e-6));
}

TEST_CASE("retarget with feet on the ground: the lowest foot as high as the source's, scaled") {
  Bvh source = test::genea_skeleton();  // SYNTHETIC motion on GENEA's skeleton, whose feet are b_l_foot, b_r_foot
  test::synthesise_smooth_motion(source, 30, 20.0, 5);
  const Bvh target = rest_of(read(kTake));
  Expected<JointMap> map = match_joints(source.skeleton, target.skeleton);
  REQUIRE(map.ok());
  RetargetOptions grounded;
  grounded.feet_on_ground = true;
  RetargetReport report, plain_report;
  Expected<Bvh> out = retarget(source, target, *map, &report, grounded);
  Expected<Bvh> plain = retarget(source, target, *map, &plain_report);
  REQUIRE(out.ok());
  REQUIRE(plain.ok());
  // Trinity's feet, in its file order (its toes have no GENEA joint, so they are not mapped).
  CHECK(report.contacts == std::vector<std::string>{"RightFoot", "LeftFoot"});
  CHECK(plain_report.contacts.empty());
  const WorldPoses s = forward_kinematics(source), o = forward_kinematics(*out), p = forward_kinematics(*plain);
  const Skeleton &ss = source.skeleton, &ts = out->skeleton;
  double plain_worst = 0;
  for (int f = 0; f < source.frames; ++f) {
    const double source_low = std::min(s.positions[s.at(f, ss.find("b_l_foot"))].y(), s.positions[s.at(f, ss.find("b_r_foot"))].y());
    const double low = std::min(o.positions[o.at(f, ts.find("LeftFoot"))].y(), o.positions[o.at(f, ts.find("RightFoot"))].y());
    const double plain_low = std::min(p.positions[p.at(f, ts.find("LeftFoot"))].y(), p.positions[p.at(f, ts.find("RightFoot"))].y());
    CAPTURE(f);
    CHECK(low == doctest::Approx(report.scale * source_low).epsilon(1e-9));
    plain_worst = std::max(plain_worst, std::abs(plain_low - report.scale * source_low));
  }
  CHECK(plain_worst > 1.0);  // without the correction the feet float or sink
  CHECK(worst_bone(report) < 0.1);  // the bones are unchanged
}

TEST_CASE("retarget refuses an output past the clip value limit before allocating it") {
  auto chain = [](int joints) {
    Skeleton s;
    for (int k = 0; k < joints; ++k) {
      Joint j;
      j.name = k == 0 ? "Hips" : k == 1 ? "Spine" : "j" + std::to_string(k);
      j.parent = k - 1;
      j.offset = Eigen::Vector3d(0, k == 0 ? 90 : 5, 0);
      j.channels = {Channel::Zrotation, Channel::Xrotation, Channel::Yrotation};
      if (k == 0) j.channels.insert(j.channels.begin(), {Channel::Xposition, Channel::Yposition, Channel::Zposition});
      s.add(j);
    }
    return s;
  };
  Bvh source;
  source.skeleton = chain(2);
  source.frames = 300000;  // 9 channels: 2.7 million values
  source.values.assign(static_cast<std::size_t>(source.frames) * 9, 0.0);
  source.set_frame_time(1.0 / 120);
  Bvh target;
  target.skeleton = chain(500);  // 1503 channels: 4.5e8 values out, past 2^27
  Expected<JointMap> map = match_joints(source.skeleton, target.skeleton);
  REQUIRE(map.ok());
  Expected<Bvh> out = retarget(source, target, *map);
  REQUIRE_FALSE(out.ok());
  CHECK(out.error().message.find("values of the retargeted clip (300000 frames x 1503 channels)") != std::string::npos);
}

TEST_CASE("joint maps from YAML: overrides and exclusions; bad maps name the joint") {
  const Bvh trinity = read(kTake);
  const Bvh genea = test::genea_skeleton();
  test::TempDir dir;
  auto map_file = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir.file(name)) << text;
    return dir.file(name);
  };
  Expected<JointMap> user = load_joint_map(map_file("ok.yaml", "map:\n  b_r_arm_twist: RightArm\n  b_head: null\n"));
  REQUIRE(user.ok());
  Expected<JointMap> map = match_joints(trinity.skeleton, genea.skeleton, *user, dir.file("ok.yaml"));
  REQUIRE_MESSAGE(map.ok(), (map.ok() ? "" : map.error().to_string()));
  CHECK(map->source_of("b_r_arm_twist") == "RightArm");
  CHECK(map->source_of("b_r_arm") == "");  // RightArm is taken by the user's pair; b_r_arm stays unmapped
  CHECK(map->source_of("b_head") == "");   // excluded, though the names match

  Expected<JointMap> unknown = load_joint_map(map_file("t.yaml", "map:\n  b_no_such: RightArm\n"));
  REQUIRE(unknown.ok());
  map = match_joints(trinity.skeleton, genea.skeleton, *unknown, dir.file("t.yaml"));
  REQUIRE_FALSE(map.ok());
  CHECK(map.error().file == dir.file("t.yaml"));
  CHECK(map.error().message == "maps 'b_no_such', but the target skeleton has no joint of that name");
  Expected<JointMap> no_source = load_joint_map(map_file("s.yaml", "map:\n  b_r_arm: RightWing\n"));
  REQUIRE(no_source.ok());
  map = match_joints(trinity.skeleton, genea.skeleton, *no_source, dir.file("s.yaml"));
  REQUIRE_FALSE(map.ok());
  CHECK(map.error().message == "maps 'b_r_arm' to 'RightWing', but the source skeleton has no joint of that name");
  // A child mapped above its parent.
  Expected<JointMap> upside = load_joint_map(map_file("u.yaml", "map:\n  b_r_arm: RightForeArm\n  b_r_forearm: RightArm\n"));
  REQUIRE(upside.ok());
  map = match_joints(trinity.skeleton, genea.skeleton, *upside, dir.file("u.yaml"));
  REQUIRE_FALSE(map.ok());
  CHECK(map.error().message.find("maps 'b_r_forearm' (below 'b_r_arm' in the target) to 'RightArm', which is not below "
                                 "'RightForeArm'") != std::string::npos);
  // Malformed files: line and column.
  Expected<JointMap> twice = load_joint_map(map_file("d.yaml", "map:\n  b_r_arm: RightArm\n  b_r_arm: LeftArm\n"));
  REQUIRE_FALSE(twice.ok());
  CHECK(twice.error().line == 3);
  CHECK(twice.error().message == "'b_r_arm' is mapped twice");
  Expected<JointMap> broken = load_joint_map(map_file("b.yaml", "map: [b_r_arm\n"));
  REQUIRE_FALSE(broken.ok());
  CHECK(broken.error().line >= 1);
  Expected<JointMap> other = load_joint_map(map_file("o.yaml", "joints: {}\n"));
  REQUIRE_FALSE(other.ok());
  CHECK(other.error().message.find("'map:'") != std::string::npos);
  CHECK_FALSE(load_joint_map(dir.file("missing.yaml")).ok());
  Expected<Bvh> nothing = retarget(trinity, genea, JointMap{});
  REQUIRE_FALSE(nothing.ok());
  CHECK(nothing.error().message.find("nothing to retarget") != std::string::npos);
}
