// FBX and Collada characters through assimp: the Mixamo-like test characters (tests/data/characters/, made by
// Blender from a bvhtok GLB) read as the same skeleton as that GLB; a clip retargeted onto them; bad files refused.
#include <doctest/doctest.h>

#include <fstream>

#include "bvhtok/interchange/assimp_character.hpp"
#include "bvhtok/interchange/character_file.hpp"
#include "bvhtok/interchange/gltf_export.hpp"
#include "bvhtok/skeleton/forward_kinematics.hpp"
#include "bvhtok/skeleton/retarget.hpp"
#include "test_support.hpp"

using namespace bvhtok;

namespace {

std::string character(const char* name) { return std::string(BVHTOK_TEST_DATA) + "/characters/" + name; }

// The skeleton the test characters were made from: the bvh-python file's first frame, exported as GLB and
// read back (metres), as the character files were made.
Bvh glb_character(const test::TempDir& dir) {
  Expected<Bvh> source = read_bvh(test::shared_file("bvh_python_tests/test_freebvh.bvh"));
  REQUIRE(source.ok());
  source->frames = 1;
  source->values.resize(static_cast<std::size_t>(source->skeleton.channel_count()));
  REQUIRE(write_gltf(dir.file("mixamo.glb"), *source).ok());
  Expected<Bvh> glb = read_character_skeleton(dir.file("mixamo.glb"));
  REQUIRE(glb.ok());
  return std::move(glb).value();
}

}  // namespace

TEST_CASE("FBX and Collada characters: the Mixamo joints, each where the GLB they were made from puts it") {
  const test::TempDir dir;
  const Bvh glb = glb_character(dir);
  const WorldPoses expected = forward_kinematics(glb);
  // Blender wrote the FBX in the pose of the clip's first frame (its current pose when exporting), the
  // Collada file in the GLB's rest pose (the bind pose: no rotations).
  Expected<Bvh> source = read_bvh(test::shared_file("bvh_python_tests/test_freebvh.bvh"));
  REQUIRE(source.ok());
  const WorldPoses first_frame = forward_kinematics(*source);
  struct Case {
    const char* file;
    double metres_per_unit;
    bool posed;
  };
  for (const Case& c : {Case{"mixamo_like.fbx", 0.01, true}, Case{"mixamo_like.dae", 1.0, false}}) {
    CAPTURE(c.file);
    Expected<Bvh> read = read_assimp_character(character(c.file));
    REQUIRE_MESSAGE(read.ok(), (read.ok() ? "" : read.error().to_string()));
    CHECK(read->frames == 1);
    CHECK(read->skeleton.find("mixamorig:Hips") == 0);
    const WorldPoses fk = forward_kinematics(*read);
    int compared = 0;
    double worst = 0;
    for (int n = 0; n < glb.skeleton.size(); ++n) {
      if (glb.skeleton.node(n).end_site) continue;
      const int m = read->skeleton.find(glb.skeleton.node(n).name);
      if (m < 0 || (c.posed && source->skeleton.find(glb.skeleton.node(n).name) < 0)) continue;
      const Eigen::Vector3d want = c.posed ? Eigen::Vector3d(0.01 * first_frame.positions[first_frame.at(0, source->skeleton.find(glb.skeleton.node(n).name))])
                                           : expected.positions[expected.at(0, n)];
      worst = std::max(worst, (c.metres_per_unit * fk.positions[fk.at(0, m)] - want).norm());
      ++compared;
    }
    MESSAGE(std::string(c.file) << ": " << compared << " joints compared, largest distance " << worst << " m");
    CHECK(compared >= 55);  // the 55 BVH joints (and, in the rest pose, the GLB's End Site nodes)
    CHECK(worst < 1e-4);
    Expected<Bvh> dispatched = read_character_skeleton(character(c.file));
    REQUIRE(dispatched.ok());
    CHECK(dispatched->skeleton.size() == read->skeleton.size());
  }
}

TEST_CASE("a Trinity clip retargeted onto the FBX character: the bones follow the source's") {
  Expected<Bvh> target = read_character_skeleton(character("mixamo_like.fbx"));
  REQUIRE(target.ok());
  Expected<Bvh> clip = read_bvh(test::shared_file("naogestures_trinity/rand_21.bvh"));
  REQUIRE(clip.ok());
  RetargetReport report;
  Expected<Bvh> out = retarget_by_name(*clip, *target, "mixamo_like.fbx", &report);
  REQUIRE_MESSAGE(out.ok(), (out.ok() ? "" : out.error().to_string()));
  CHECK(report.map.pairs.size() > 40);
  CHECK(report.scale == doctest::Approx(0.95).epsilon(0.05));  // both in centimetres, about the same size
  double worst = 0;
  for (const BoneDirectionError& b : report.bones) worst = std::max(worst, b.max_degrees);
  CHECK(worst < 1e-3);
}

TEST_CASE("read_assimp_character refuses what is not a character, naming the file") {
  const test::TempDir dir;
  {
    std::ofstream(dir.file("noise.fbx")) << "Kaydara FBX Binary  \x00\x1a\x00 garbage that is not an FBX body";
    std::ofstream(dir.file("mesh.dae")) << R"(<?xml version="1.0"?><COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
<asset><up_axis>Y_UP</up_axis></asset><library_visual_scenes><visual_scene id="s"><node id="a" name="a"/></visual_scene></library_visual_scenes>
<scene><instance_visual_scene url="#s"/></scene></COLLADA>)";
  }
  Expected<Bvh> noise = read_assimp_character(dir.file("noise.fbx"));
  REQUIRE_FALSE(noise.ok());
  CHECK(noise.error().file == dir.file("noise.fbx"));
  CHECK(noise.error().message.find("not a character file assimp can read") != std::string::npos);
  Expected<Bvh> mesh = read_assimp_character(dir.file("mesh.dae"));
  REQUIRE_FALSE(mesh.ok());
  CHECK_MESSAGE(mesh.error().message.find("has no skinned mesh") != std::string::npos, mesh.error().message);
  CHECK_FALSE(read_assimp_character(dir.file("missing.fbx")).ok());
  CHECK(is_assimp_character_path("A.FBX"));
  CHECK_FALSE(is_assimp_character_path("a.glb"));
}
