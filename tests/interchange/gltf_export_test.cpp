// glTF export: the animation read back (tinygltf) and posed equals bvhtok's FK; the Khronos glTF-Validator
// finds nothing wrong; three.js's GLTFLoader plays it in headless Chromium; units, the mannequin, the CLI.
#include <doctest/doctest.h>
#define STB_IMAGE_IMPLEMENTATION
#include <stb/stb_image.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "bvhtok/base/files.hpp"
#include "bvhtok/base/base64.hpp"
#include "bvhtok/interchange/gltf_export.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/skeleton/forward_kinematics.hpp"
#include "gltf_read_back.hpp"
#include "test_support.hpp"

using namespace bvhtok;

namespace {


std::string node_name(const Skeleton& skeleton, int n) { return skeleton.node(n).name; }

// Largest distance, over every node, between the glTF posed at key `frame` and bvhtok's FK of that frame
// in scene units (metres, Y up).
double max_fk_difference(const Bvh& clip, const tinygltf::Model& model, int frame, const SceneUnits& units) {
  const WorldPoses fk = forward_kinematics(clip);
  const std::map<std::string, Eigen::Vector3d> posed = test::world_positions_at_key(model, frame);
  double worst = 0;
  for (int n = 0; n < clip.skeleton.size(); ++n) {
    const auto it = posed.find(node_name(clip.skeleton, n));
    REQUIRE_MESSAGE(it != posed.end(), "no glTF node " << node_name(clip.skeleton, n));
    const Eigen::Vector3d expected = units.metres_per_unit * (up_rotation(units.up) * fk.positions[fk.at(frame, n)]);
    worst = std::max(worst, (it->second - expected).norm());
  }
  return worst;
}

std::string export_bytes(const Bvh& clip, bool binary, const GltfExportOptions& options, GltfExportReport* report = nullptr) {
  Expected<std::string> bytes = gltf_bytes(clip, binary, options, report);
  REQUIRE_MESSAGE(bytes.ok(), (bytes.ok() ? "" : bytes.error().to_string()));
  return std::move(bytes).value();
}

std::string node_tools() { return BVHTOK_NODE_TOOLS; }

// The validator's report on `path` (tests/interchange/validate_gltf.js).
nlohmann::json validate(const std::string& path) {
  const test::CliRun run = test::run_shell("NODE_PATH=" + node_tools() + " node " + std::string(BVHTOK_TEST_SOURCE) +
                                           "/interchange/validate_gltf.js " + path + " 2>&1");
  REQUIRE_MESSAGE(run.code == 0, "gltf-validator did not run (scripts/install-deps.sh installs it into " << node_tools()
                                                                                                      << "): " << run.output);
  return nlohmann::json::parse(run.output);
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  REQUIRE(out.good());
}

}  // namespace

TEST_CASE("glTF export: every node's world position at several frames, posed from the file, equals bvhtok's FK in metres") {
  struct Case {
    const char* file;
    UpAxis up;
  };
  for (const Case& c : {Case{"naogestures_trinity/rand_21.bvh", UpAxis::Y}, Case{"assimp_cmu/01_01.bvh", UpAxis::Y},
                        Case{"pymo_demo/AV_8Walk_Meredith_HVHA_Rep1.bvh", UpAxis::Y}, Case{"bvh_python_tests/test_freebvh.bvh", UpAxis::Z}}) {
    CAPTURE(c.file);
    const Bvh clip = test::read_shared_bvh(c.file);
    GltfExportOptions options;
    options.up = c.up;
    GltfExportReport report;
    const std::string bytes = export_bytes(clip, true, options, &report);
    const tinygltf::Model model = test::parse_gltf(bytes, true);
    CHECK(report.frames == clip.frames);
    CHECK(report.rotation_channels == clip.skeleton.joint_count());
    CHECK(report.translation_channels >= 1);
    REQUIRE(model.animations.size() == 1);
    CHECK(model.skins.at(0).joints.size() == static_cast<std::size_t>(clip.skeleton.size()));
    const std::vector<float> times = test::accessor_floats(model, model.animations[0].samplers.at(0).input);
    REQUIRE(times.size() == static_cast<std::size_t>(clip.frames));
    CHECK(times.back() == doctest::Approx((clip.frames - 1) * clip.frame_time).epsilon(1e-6));
    for (int frame : {0, clip.frames / 3, clip.frames - 1}) {
      CAPTURE(frame);
      CHECK(max_fk_difference(clip, model, frame, report.units) < 1e-5);
    }
    // The rest pose (no animation applied) is the bind pose: the inverse bind matrices undo it exactly.
    const std::map<std::string, Eigen::Vector3d> rest = test::world_positions_at_key(model, -1);
    const std::vector<float> inverse_binds = test::accessor_floats(model, model.skins[0].inverseBindMatrices);
    for (int n = 0; n < clip.skeleton.size(); ++n) {
      const Eigen::Map<const Eigen::Matrix4f> inverse(inverse_binds.data() + 16 * n);
      const Eigen::Vector3d p = rest.at(node_name(clip.skeleton, n));
      CHECK((inverse.cast<double>() * p.homogeneous()).head<3>().norm() < 1e-5);
    }
  }
}

TEST_CASE("glTF export: units from the rest height (GENEA cm, CMU scaled to 1.7 m, metres); --scale and Z up obeyed") {
  const Bvh genea = test::genea_skeleton();
  const SceneUnits cm = guess_scene_units(genea.skeleton, UpAxis::Y);
  CHECK(cm.metres_per_unit == 0.01);
  CHECK(cm.chosen_from.find("cm") != std::string::npos);
  const Bvh cmu = test::read_shared_bvh("assimp_cmu/01_01.bvh");
  const SceneUnits scaled = guess_scene_units(cmu.skeleton, UpAxis::Y);
  CHECK(scaled.metres_per_unit * rest_height(cmu.skeleton, UpAxis::Y) == doctest::Approx(1.7));
  Bvh metres = genea;
  Skeleton small;
  for (Joint j : genea.skeleton.nodes()) {
    j.offset *= 0.01;
    small.add(j);
  }
  metres.skeleton = small;
  CHECK(guess_scene_units(metres.skeleton, UpAxis::Y).metres_per_unit == 1);
  // A Z-up file turned: its up axis (file z) becomes glTF's +y.
  Bvh zup = genea;
  Skeleton turned;
  for (Joint j : genea.skeleton.nodes()) {
    j.offset = Eigen::Vector3d(j.offset.x(), -j.offset.z(), j.offset.y());
    turned.add(j);
  }
  zup.skeleton = turned;
  CHECK(rest_height(zup.skeleton, UpAxis::Z) == doctest::Approx(rest_height(genea.skeleton, UpAxis::Y)));
  CHECK((up_rotation(UpAxis::Z) * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitY()).norm() < 1e-12);
  GltfExportOptions options;
  options.metres_per_unit = 0.5;
  GltfExportReport report;
  export_bytes(genea, false, options, &report);
  CHECK(report.units.metres_per_unit == 0.5);
  options.metres_per_unit = -1;
  Expected<std::string> refused = gltf_bytes(genea, false, options);
  REQUIRE_FALSE(refused.ok());
  CHECK(refused.error().message.find("positive") != std::string::npos);
}

TEST_CASE("glTF export: a 0-frame skeleton is its OFFSET pose without animation; JSON and GLB hold the same model") {
  Expected<Bvh> zero = read_bvh(test::shared_file("genea2022_skeleton/genea2022_baseline_pipe_skeleton_0frames.bvh"));
  REQUIRE(zero.ok());
  GltfExportReport report;
  const tinygltf::Model json = test::parse_gltf(export_bytes(*zero, false, {}, &report), false);
  CHECK(report.frames == 0);
  CHECK(json.animations.empty());
  CHECK(json.nodes.size() == static_cast<std::size_t>(zero->skeleton.size()) + 1);  // + the mannequin
  const std::map<std::string, Eigen::Vector3d> rest = test::world_positions_at_key(json, -1);
  std::vector<Eigen::Vector3d> offsets_world;
  for (int n = 0; n < zero->skeleton.size(); ++n) {
    const Joint& j = zero->skeleton.node(n);
    offsets_world.push_back(j.parent < 0 ? j.offset : offsets_world[static_cast<std::size_t>(j.parent)] + j.offset);
    CHECK((rest.at(j.name) - 0.01 * offsets_world.back()).norm() < 1e-9);
  }
  const tinygltf::Model glb = test::parse_gltf(export_bytes(*zero, true, {}), true);
  CHECK(glb.nodes.size() == json.nodes.size());
  CHECK(glb.accessors.size() == json.accessors.size());
  CHECK(glb.buffers.at(0).data == json.buffers.at(0).data);
}

TEST_CASE("quantized rotations: normalized 16-bit keys, half the animation's bytes, joints within 0.2 mm of FK, valid glTF") {
  const test::TempDir dir;
  const Bvh clip = test::read_shared_bvh("naogestures_trinity/rand_21.bvh");
  GltfExportOptions options;
  GltfExportReport floats_report, shorts_report;
  const std::string floats = export_bytes(clip, true, options, &floats_report);
  options.quantized_rotations = true;
  const std::string shorts = export_bytes(clip, true, options, &shorts_report);
  const tinygltf::Model model = test::parse_gltf(shorts, true);
  const tinygltf::AnimationSampler& rotation = model.animations.at(0).samplers.at(0);
  CHECK(model.accessors.at(static_cast<std::size_t>(rotation.output)).componentType == TINYGLTF_COMPONENT_TYPE_SHORT);
  CHECK(model.accessors.at(static_cast<std::size_t>(rotation.output)).normalized);
  const double rotation_bytes = 16.0 * clip.frames * shorts_report.rotation_channels;
  MESSAGE("GLB " << floats.size() << " -> " << shorts.size() << " bytes");
  CHECK(static_cast<double>(floats.size() - shorts.size()) == doctest::Approx(rotation_bytes / 2).epsilon(0.02));  // the JSON changes a little too
  for (int frame : {0, clip.frames / 2, clip.frames - 1}) {
    CAPTURE(frame);
    CHECK(max_fk_difference(clip, model, frame, shorts_report.units) < 2e-4);
  }
  REQUIRE(write_file_atomically(dir.file("q.glb"), shorts).ok());
  const nlohmann::json report = validate(dir.file("q.glb"));
  CAPTURE(report.dump());
  CHECK(report["errors"] == 0);
  CHECK(report["warnings"] == 0);
}

TEST_CASE("the Khronos glTF-Validator reports no error and no warning on what bvhtok exports") {
  const test::TempDir dir;
  struct Case {
    const char* file;
    const char* output;
    ExportMesh mesh;
    UpAxis up;
  };
  const Bvh beat = [] {
    Bvh b = test::beat_like_skeleton();
    test::synthesise_smooth_motion(b, 30, 40);
    return b;
  }();
  for (const Case& c : {Case{"naogestures_trinity/rand_21.bvh", "trinity.glb", ExportMesh::Mannequin, UpAxis::Y},
                        Case{"assimp_cmu/01_01.bvh", "cmu.gltf", ExportMesh::Mannequin, UpAxis::Z},
                        Case{"genea2022_skeleton/genea2022_baseline_pipe_skeleton_0frames.bvh", "genea.glb", ExportMesh::Mannequin, UpAxis::Y},
                        Case{"", "beat.glb", ExportMesh::Mannequin, UpAxis::Y},
                        Case{"pymo_demo/AV_8Walk_Meredith_HVHA_Rep1.bvh", "pymo.gltf", ExportMesh::None, UpAxis::Y}}) {
    CAPTURE(c.output);
    const Bvh clip = *c.file ? test::read_shared_bvh(c.file) : beat;
    GltfExportOptions options;
    options.mesh = c.mesh;
    options.up = c.up;
    REQUIRE(write_gltf(dir.file(c.output), clip, options).ok());
    const nlohmann::json report = validate(dir.file(c.output));
    CAPTURE(report.dump());
    CHECK(report["errors"] == 0);
    CHECK(report["warnings"] == 0);
    CHECK(report["info"]["hasSkins"] == true);
    CHECK(report["info"]["animationCount"] == (clip.frames > 0 ? 1 : 0));
    CHECK(report["info"]["totalVertexCount"].get<int>() > (c.mesh == ExportMesh::Mannequin ? 1000 : -1));
    if (c.mesh == ExportMesh::None) CHECK(report["info"]["totalVertexCount"] == 0);
  }
}

TEST_CASE("three.js's GLTFLoader plays the GLB in headless Chromium: bone positions equal bvhtok's FK, the mannequin is drawn") {
  const test::TempDir dir;
  const Bvh clip = test::read_shared_bvh("naogestures_trinity/rand_21.bvh");
  GltfExportReport report;
  const std::string glb = export_bytes(clip, true, {}, &report);
  const int frame = 120;  // 6 s into the clip: three.js samples at exactly that key
  const float time = static_cast<float>(frame * clip.frame_time);
  {
    const std::string base64 = base64_encode(glb);
    char probe_time[64];
    std::snprintf(probe_time, sizeof probe_time, "%.9g", static_cast<double>(time));
    write_text(dir.file("probe.js"), "var GLB_BASE64 = \"" + base64 + "\";\nvar PROBE_TIME = " + probe_time + ";\n");
  }
  std::string page;
  REQUIRE(read_file(std::string(BVHTOK_TEST_SOURCE) + "/interchange/three_probe.html", page).ok());
  write_text(dir.file("probe.html"), page);
  REQUIRE_MESSAGE(test::run_shell("command -v chromium").code == 0, "chromium is not installed: run scripts/install-deps.sh");
  const std::string chromium = "timeout 120 chromium --headless --no-sandbox --disable-gpu --no-first-run --disable-dev-shm-usage "
                               "--allow-file-access-from-files --enable-unsafe-swiftshader --use-angle=swiftshader "
                               "--virtual-time-budget=10000 --user-data-dir=" + dir.file("profile") + " ";
  const test::CliRun dom = test::run_shell(chromium + "--dump-dom file://" + dir.file("probe.html") + " 2>/dev/null");
  REQUIRE(dom.code == 0);
  const std::size_t start = dom.output.find("<div id=\"result\" style=\"display:none\">");
  REQUIRE(start != std::string::npos);
  const std::size_t begin = dom.output.find('>', start) + 1, end = dom.output.find("</div>", begin);
  const std::string text = dom.output.substr(begin, end - begin);
  REQUIRE_MESSAGE((!text.empty() && text[0] == '{'), text.substr(0, 300));
  const nlohmann::json result = nlohmann::json::parse(text);
  CHECK(result["skinned"] == 1);
  CHECK(result["drawn"] == "yes");
  CHECK(result["duration"].get<double>() == doctest::Approx((clip.frames - 1) * clip.frame_time).epsilon(1e-5));
  const WorldPoses fk = forward_kinematics(clip);
  int compared = 0;
  double worst = 0;
  for (int n = 0; n < clip.skeleton.size(); ++n) {
    const std::string name = node_name(clip.skeleton, n);
    if (!result["positions"].contains(name)) continue;
    const auto& p = result["positions"][name];
    const Eigen::Vector3d three(p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
    worst = std::max(worst, (three - report.units.metres_per_unit * fk.positions[fk.at(frame, n)]).norm());
    ++compared;
  }
  MESSAGE("three.js: " << compared << " bones compared, largest difference " << worst << " m");
  CHECK(compared == clip.skeleton.size());
  CHECK(worst < 1e-4);
  const test::CliRun shot =
      test::run_shell(chromium + "--window-size=480,480 --screenshot=" + dir.file("shot.png") + " file://" + dir.file("probe.html") + " 2>/dev/null");
  REQUIRE(shot.code == 0);
  int w = 0, h = 0, channels = 0;
  unsigned char* pixels = stbi_load(dir.file("shot.png").c_str(), &w, &h, &channels, 3);
  REQUIRE(pixels != nullptr);
  int body = 0;
  for (int i = 0; i < w * h; ++i) {
    const unsigned char* p = pixels + 3 * i;
    const bool grey = std::abs(p[0] - p[1]) < 24 && std::abs(p[1] - p[2]) < 24;
    const bool shaded = grey && p[0] < 200 && p[0] > 20;
    if (shaded) ++body;  // shaded mannequin, not the white background
  }
  stbi_image_free(pixels);
  MESSAGE("screenshot " << w << "x" << h << ": " << body << " mannequin pixels");
  CHECK(body > 2000);
}
