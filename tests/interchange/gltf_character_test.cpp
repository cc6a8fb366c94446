// glTF characters: the skin read as a skeleton, a clip retargeted onto it and written into a copy of the
// character file, posed from that file = FK of the retargeted clip; bad character files refused.
#include <doctest/doctest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "bvhtok/base/files.hpp"
#include "bvhtok/interchange/character_file.hpp"
#include "bvhtok/interchange/gltf_character.hpp"
#include "bvhtok/interchange/gltf_export.hpp"
#include "bvhtok/skeleton/forward_kinematics.hpp"
#include "bvhtok/skeleton/retarget.hpp"
#include "gltf_read_back.hpp"
#include "test_support.hpp"

using namespace bvhtok;

namespace {

// A Mixamo-named character as a GLB (the bvh-python test file exported with the mannequin).
std::string mixamo_character(const test::TempDir& dir) {
  const std::string path = dir.file("mixamo.glb");
  REQUIRE(write_gltf(path, test::read_shared_bvh("bvh_python_tests/test_freebvh.bvh")).ok());
  return path;
}

std::string read_bytes(const std::string& path) {
  std::string bytes;
  REQUIRE(read_file(path, bytes).ok());
  return bytes;
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

}  // namespace

TEST_CASE("read_gltf_character: the skin's joints with their names, posed where the file's nodes put them") {
  const test::TempDir dir;
  const std::string path = mixamo_character(dir);
  Expected<GltfCharacter> character = read_gltf_character(path);
  REQUIRE_MESSAGE(character.ok(), (character.ok() ? "" : character.error().to_string()));
  const Bvh source = test::read_shared_bvh("bvh_python_tests/test_freebvh.bvh");
  // Every source node is a skin joint (End Sites included), in file order; leaves gain an End Site.
  const Skeleton& skeleton = character->rest.skeleton;
  CHECK(skeleton.joint_count() == source.skeleton.size());
  CHECK(skeleton.find("mixamorig:Hips") == 0);
  CHECK(skeleton.find("mixamorig:LeftHandIndex1") >= 0);
  CHECK(character->rest.frames == 1);
  const tinygltf::Model model = test::parse_gltf(read_bytes(path), true);
  const std::map<std::string, Eigen::Vector3d> rest = test::world_positions_at_key(model, -1);
  const WorldPoses fk = forward_kinematics(character->rest);
  for (int n = 0; n < skeleton.size(); ++n) {
    if (skeleton.node(n).end_site) continue;
    CAPTURE(skeleton.node(n).name);
    CHECK((fk.positions[fk.at(0, n)] - rest.at(skeleton.node(n).name)).norm() < 1e-9);
    CHECK(model.nodes.at(static_cast<std::size_t>(character->nodes[static_cast<std::size_t>(n)])).name == skeleton.node(n).name);
  }
  Expected<Bvh> same = read_character_skeleton(path);
  REQUIRE(same.ok());
  CHECK(same->skeleton.size() == skeleton.size());
}

TEST_CASE("write_gltf_onto_character: a Trinity clip on the Mixamo character, posed from the new file = FK of the retargeted clip") {
  const test::TempDir dir;
  const std::string path = mixamo_character(dir);
  Expected<GltfCharacter> character = read_gltf_character(path);
  REQUIRE(character.ok());
  const Bvh clip = test::read_shared_bvh("naogestures_trinity/rand_21.bvh");
  RetargetReport report;
  Expected<Bvh> on_character = retarget_by_name(clip, character->rest, path, &report);
  REQUIRE_MESSAGE(on_character.ok(), (on_character.ok() ? "" : on_character.error().to_string()));
  CHECK(report.map.pairs.size() > 40);
  const std::string output = dir.file("talking.glb");
  REQUIRE(write_gltf_onto_character(output, path, *character, *on_character, "talk").ok());
  const tinygltf::Model model = test::parse_gltf(read_bytes(output), true);
  const tinygltf::Model original = test::parse_gltf(read_bytes(path), true);
  CHECK(model.meshes.size() == original.meshes.size());  // the character's own mesh is kept
  CHECK(model.nodes.size() == original.nodes.size());
  REQUIRE(model.animations.size() == 2);  // the new one first, the file's own after it
  CHECK(model.animations[0].name == "talk");
  const WorldPoses fk = forward_kinematics(*on_character);
  for (int frame : {0, on_character->frames / 2, on_character->frames - 1}) {
    const std::map<std::string, Eigen::Vector3d> posed = test::world_positions_at_key(model, frame);
    double worst = 0;
    for (int n = 0; n < on_character->skeleton.size(); ++n) {
      if (character->nodes[static_cast<std::size_t>(n)] < 0) continue;
      worst = std::max(worst, (posed.at(on_character->skeleton.node(n).name) - fk.positions[fk.at(frame, n)]).norm());
    }
    CAPTURE(frame);
    CHECK(worst < 1e-5);
  }
  // The clip must be on the character's skeleton.
  CHECK_FALSE(write_gltf_onto_character(dir.file("wrong.glb"), path, *character, clip, "x").ok());
}

TEST_CASE("read_gltf_character refuses files that are not a character, naming the file and the reason") {
  const test::TempDir dir;
  write_text(dir.file("noise.glb"), "glTF\x02\x00\x00\x00 not really");
  Expected<GltfCharacter> noise = read_gltf_character(dir.file("noise.glb"));
  REQUIRE_FALSE(noise.ok());
  CHECK(noise.error().file == dir.file("noise.glb"));
  CHECK(noise.error().message.find("not a glTF file") != std::string::npos);
  write_text(dir.file("noskin.gltf"), R"({"asset":{"version":"2.0"},"nodes":[{"name":"a"}],"scenes":[{"nodes":[0]}]})");
  Expected<GltfCharacter> no_skin = read_gltf_character(dir.file("noskin.gltf"));
  REQUIRE_FALSE(no_skin.ok());
  CHECK(no_skin.error().message.find("has no skin") != std::string::npos);
  write_text(dir.file("cycle.gltf"),
             R"({"asset":{"version":"2.0"},"nodes":[{"name":"a","children":[1]},{"name":"b","children":[0]}],"skins":[{"joints":[0,1]}]})");
  Expected<GltfCharacter> cycle = read_gltf_character(dir.file("cycle.gltf"));
  REQUIRE_FALSE(cycle.ok());
  CHECK_MESSAGE(cycle.error().message.find("cycle") != std::string::npos, cycle.error().message);
  write_text(dir.file("badjoint.gltf"), R"({"asset":{"version":"2.0"},"nodes":[{"name":"a"}],"skins":[{"joints":[0,7]}]})");
  Expected<GltfCharacter> bad = read_gltf_character(dir.file("badjoint.gltf"));
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().message.find("does not exist") != std::string::npos);
  CHECK_FALSE(read_gltf_character(dir.file("missing.glb")).ok());
}
