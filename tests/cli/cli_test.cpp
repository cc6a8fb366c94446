// The bvhtok program end to end: exit codes, messages, outputs, and nothing left behind on error.
#include <doctest/doctest.h>

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <regex>
#include <thread>
#include <fstream>
#include <map>

#include <nlohmann/json.hpp>

#include "bvhtok/audio/audio.hpp"
#include "bvhtok/base/cpu_features.hpp"
#include "bvhtok/base/files.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/skeleton/bvh_writer.hpp"
#include "bvhtok/skeleton/forward_kinematics.hpp"
#include "test_support.hpp"

using namespace bvhtok;
namespace fs = std::filesystem;

namespace {

using Run = test::CliRun;
Run run_with(const std::string& env, const std::string& args) { return test::run_bvhtok(env, args); }
Run run(const std::string& args) { return run_with("", args); }

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

std::size_t files_in(const fs::path& dir) {
  std::size_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir)) n += e.is_regular_file();
  return n;
}

// A GENEA-skeleton clip with SYNTHETIC motion, written to `path` (30 fps, 0.0333333).
void write_synthetic_genea(const std::string& path, int frames) {
  Bvh bvh = test::genea_skeleton();
  test::synthesise_smooth_motion(bvh, frames, 30.0, 4);
  REQUIRE(write_bvh(path, bvh).ok());
}

}  // namespace

TEST_CASE("--help teaches every command, and a bad command line exits 2") {
  const Run help = run("--help");
  CHECK(help.code == 0);
  for (const char* part : {"info", "convert", "from-features", "subsets", "clean", "dataset", "codec", "tokenize", "decode",
                           "prior", "generate", "render", "view", "eval", "plugins", "retarget", "export", "video", "Exit codes"})
    CHECK(contains(help.output, part));
  for (const char* cmd : {"info", "convert", "from-features", "subsets", "codec train", "prior train", "generate", "render",
                          "view", "eval", "eval train-fgd", "tokenize", "decode", "retarget", "export", "video", "dataset build"}) {
    const Run sub = run(std::string(cmd) + " --help");
    CAPTURE(cmd);
    CHECK(sub.code == 0);
    CHECK(contains(sub.output, "Example"));
  }
  CHECK(run("").code == 2);
  CHECK(run("frobnicate").code == 2);
  CHECK(run("convert").code == 2);
  // A missing input is an input error (exit 1, "cannot open"), told before any work.
  const Run missing = run("convert /nonexistent.bvh -o x.bvh");
  CHECK(missing.code == 1);
  CHECK(contains(missing.output, "error: input: cannot open /nonexistent.bvh: No such file or directory"));
}

TEST_CASE("info prints the summary; a malformed file gives file:line:column and exit 1") {
  const Run info = run(test::shared_file("naogestures_trinity/rand_21.bvh"));
  CHECK(info.code == 2);  // a file is not a command
  const Run ok = run("info " + test::shared_file("naogestures_trinity/rand_21.bvh"));
  CHECK(ok.code == 0);
  CHECK(contains(ok.output, "joints:      57 (+14 End Sites), root Hips"));
  CHECK(contains(ok.output, "frames:      200"));
  CHECK(contains(ok.output, "20 fps"));
  CHECK(contains(ok.output, "RightForeArm"));
  const std::string bad = std::string(BVHTOK_TEST_CORPUS) + "/reject/row_too_few.bvh";
  const Run failed = run("info " + bad);
  CHECK(failed.code == 1);
  CHECK(contains(failed.output, bad + ":20:"));
  CHECK(contains(failed.output, ": error: too few values"));
  const Run strict = run("info --strict " + std::string(BVHTOK_TEST_CORPUS) + "/accept/frames_mismatch_more_rows.bvh");
  CHECK(strict.code == 1);
  const Run lenient = run("info " + std::string(BVHTOK_TEST_CORPUS) + "/accept/frames_mismatch_more_rows.bvh");
  CHECK(lenient.code == 0);
  CHECK(contains(lenient.output, ": warning: 'Frames: 1' but the file has 2 data rows"));
}

TEST_CASE("convert: 30 fps GENEA to 20 fps twh-upper with features that numpy opens") {
  test::TempDir dir;
  const std::string in = dir.file("take.bvh");
  write_synthetic_genea(in, 301);
  const Run r = run("convert " + in + " -o " + dir.file("out/upper.bvh") + " --fps 20 --joints twh-upper --features " +
                    dir.file("out/upper.npy") + " --root-position");
  REQUIRE_MESSAGE(r.code == 0, r.output);
  Expected<Bvh> out = read_bvh(dir.file("out/upper.bvh"));
  REQUIRE(out.ok());
  CHECK(out->frames == 201);
  CHECK(out->skeleton.joint_count() == 18);
  CHECK(out->frame_time_text == "0.0500000");
  // numpy opens the feature files (Debian's python3-numpy, installed by scripts/install-deps.sh).
  const std::string py = "/usr/bin/python3 -c \"import numpy as np; a = np.load('" + dir.file("out/upper.npy") +
                         "'); r = np.load('" + dir.file("out/upper.root.npy") +
                         "'); print(a.shape, a.dtype, r.shape, bool(np.isfinite(a).all()))\"";
  FILE* pipe = popen(py.c_str(), "r");
  REQUIRE(pipe);
  char line[256] = {0};
  const bool got = std::fgets(line, sizeof line, pipe) != nullptr;
  pclose(pipe);
  REQUIRE(got);
  CHECK(std::string(line) == "(201, 18, 6) float32 (201, 3) True\n");

  // And back: features + skeleton -> BVH.
  const Run back = run("from-features " + dir.file("out/upper.npy") + " --skeleton " + dir.file("out/upper.bvh") +
                       " -o " + dir.file("back.bvh"));
  REQUIRE_MESSAGE(back.code == 0, back.output);
  Expected<Bvh> rebuilt = read_bvh(dir.file("back.bvh"));
  REQUIRE(rebuilt.ok());
  CHECK(rebuilt->frames == 201);
  CHECK(rebuilt->frame_time_text == "0.0500000");
}

TEST_CASE("convert leaves no output when the input is bad or the output cannot be written") {
  test::TempDir dir;
  const std::string bad = std::string(BVHTOK_TEST_CORPUS) + "/reject/value_not_number.bvh";
  const Run r = run("convert " + bad + " -o " + dir.file("x.bvh") + " --features " + dir.file("x.npy"));
  CHECK(r.code == 1);
  CHECK(contains(r.output, bad + ":20:5: error:"));
  CHECK(files_in(dir.path) == 0);

  const std::string good = test::shared_file("naogestures_trinity/rand_21.bvh");
  fs::create_directory(dir.file("occupied"));
  const Run blocked = run("convert " + good + " -o " + dir.file("occupied"));
  CHECK(blocked.code == 3);
  CHECK(files_in(dir.path) == 0);  // no temporary file left beside it

  const Run unknown = run("convert " + good + " -o " + dir.file("y.bvh") + " --joints no-such-subset");
  CHECK(unknown.code == 2);
  CHECK(contains(unknown.output, "unknown joint subset 'no-such-subset'"));
  const Run missing_joints = run("convert " + good + " -o " + dir.file("y.bvh") + " --joints twh-upper");
  CHECK(missing_joints.code == 1);
  CHECK(contains(missing_joints.output, "does not have: b_spine0"));
  const Run decimate = run("convert " + good + " -o " + dir.file("y.bvh") + " --fps 15 --resample decimate");
  CHECK(decimate.code == 1);
  CHECK(contains(decimate.output, "integer ratio"));
  CHECK(files_in(dir.path) == 0);
}

TEST_CASE("convert a directory: every file, same relative paths, failures reported, others written") {
  test::TempDir dir;
  fs::create_directories(dir.file("in/trn"));
  write_synthetic_genea(dir.file("in/trn/a.bvh"), 31);
  write_synthetic_genea(dir.file("in/b.bvh"), 61);
  fs::copy_file(std::string(BVHTOK_TEST_CORPUS) + "/reject/row_too_many.bvh", dir.file("in/trn/broken.bvh"));
  std::ofstream(dir.file("in/notes.txt")) << "not motion\n";
  const Run r = run("convert " + dir.file("in") + " -o " + dir.file("out") + " --fps 20 --joints twh-full --features " +
                    dir.file("feat") + " --jobs 2");
  CHECK(r.code == 1);
  CHECK(contains(r.output, "broken.bvh:20:"));
  CHECK(contains(r.output, "convert  3/3 files"));
  CHECK(contains(r.output, "1 of 3 files failed"));
  CHECK(fs::exists(dir.file("out/trn/a.bvh")));
  CHECK(fs::exists(dir.file("out/b.bvh")));
  CHECK_FALSE(fs::exists(dir.file("out/trn/broken.bvh")));
  CHECK(fs::exists(dir.file("feat/trn/a.npy")));
  CHECK(fs::exists(dir.file("feat/b.npy")));
  CHECK(files_in(dir.file("out")) == 2);
  Expected<Bvh> b = read_bvh(dir.file("out/b.bvh"));
  REQUIRE(b.ok());
  CHECK(b->frames == 41);
  CHECK(b->skeleton.joint_count() == 24);
}

TEST_CASE("subsets lists presets and resolves YAML files") {
  const Run list = run("subsets");
  CHECK(list.code == 0);
  CHECK(contains(list.output, "twh-upper (18 joints)"));
  CHECK(contains(list.output, "twh-full (24 joints)"));
  const Run one = run("subsets twh-upper");
  CHECK(one.code == 0);
  CHECK(contains(one.output, "b_r_wrist_twist"));
  CHECK(run("subsets nothing-like-it").code == 1);
}

TEST_CASE("dataset build on BEAT's speaker folders: 120 fps takes of two speakers, counted; a second rig refused") {
  test::TempDir dir;
  const fs::path beat = dir.path / "beat";
  for (const auto& [speaker, name] : std::vector<std::pair<std::string, std::string>>{{"2", "2_scott_0_1_1"}, {"4", "4_lawrence_0_1_1"}}) {
    fs::create_directories(beat / speaker);
    Bvh bvh = test::beat_like_skeleton();  // SYNTHETIC: BEAT's joint names, made-up offsets, sine motion
    test::synthesise_smooth_motion(bvh, 481, 15.0);
    REQUIRE(write_bvh((beat / speaker / (name + ".bvh")).string(), bvh).ok());
    Audio audio;
    audio.sample_rate = 16000;
    audio.samples.assign(4 * 16000, 0.1f);
    REQUIRE(write_wav((beat / speaker / (name + ".wav")).string(), audio).ok());
  }
  const Run built = run("dataset build " + beat.string() + " -o " + dir.file("ds") + " --joints beat-upper-fingers");
  REQUIRE_MESSAGE(built.code == 0, built.output);
  CHECK(contains(built.output, "takes:   2 built (0 with speech, 2 with audio but no transcript) of 2 speakers, 0 skipped"));
  CHECK(contains(built.output, "windows: 4 kept, 0 dropped"));  // 4 s at 20 fps: 81 frames, windows at 0 and 10
  CHECK(contains(built.output, "306 features each"));          // 51 joints x 6
  // A third take whose left arm rests pointing down: another rig, refused naming both files.
  Bvh apose = test::beat_like_skeleton();
  Skeleton rig;
  for (Joint j : apose.skeleton.nodes()) {
    if (j.name == "LArm") j.offset = Eigen::Vector3d(0, -13, 0);
    rig.add(j);
  }
  apose.skeleton = rig;
  test::synthesise_smooth_motion(apose, 481, 15.0);
  fs::create_directories(beat / "5");
  REQUIRE(write_bvh((beat / "5" / "5_stewart_0_1_1.bvh").string(), apose).ok());
  const Run mixed = run("dataset build " + beat.string() + " -o " + dir.file("mixed") + " --joints beat-upper --motion-only");
  CHECK(mixed.code == 1);
  CHECK(contains(mixed.output, "5_stewart_0_1_1.bvh: error: its skeleton (after the joint subset) is not the one of " +
                                   (beat / "2" / "2_scott_0_1_1.bvh").string()));
  CHECK(contains(mixed.output, "'LArm' rests 90 degrees away"));
  CHECK(contains(mixed.output, "give --retarget-to SKELETON.bvh to retarget them onto one skeleton"));
  CHECK_FALSE(fs::exists(dir.file("mixed")));
  // With --retarget-to, the other rig's take is retargeted onto the first take's skeleton while building.
  const Run retargeted = run("dataset build " + beat.string() + " -o " + dir.file("mixed") + " --joints beat-upper --motion-only " +
                             "--retarget-to " + (beat / "2" / "2_scott_0_1_1.bvh").string());
  REQUIRE_MESSAGE(retargeted.code == 0, retargeted.output);
  CHECK(contains(retargeted.output, "5_stewart_0_1_1.bvh: note: retargeted onto "));
  CHECK(contains(retargeted.output, "takes:   3 built (motion only)"));
}

TEST_CASE("retarget: a Trinity take onto GENEA's skeleton; the printed map read back gives the same clip; bad input refused") {
  test::TempDir dir;
  const std::string take = std::string(BVHTOK_REPO_DATA) + "/takes/trn/bvh/demo_000.bvh";
  const std::string genea = test::shared_file("genea2022_skeleton/genea2022_baseline_pipe_skeleton_restpose_1frame.bvh");
  const Run done = run("retarget " + take + " --to " + genea + " -o " + dir.file("on_genea.bvh"));
  REQUIRE_MESSAGE(done.code == 0, done.output);
  CHECK(contains(done.output, "200 frames of " + take));
  CHECK(contains(done.output, "51 of 83 target joints mapped"));
  CHECK(contains(done.output, "bone directions: 38 bones, mean "));
  const Run grounded = run("retarget " + take + " --to " + genea + " -o " + dir.file("grounded.bvh") + " --feet-on-ground");
  REQUIRE_MESSAGE(grounded.code == 0, grounded.output);
  CHECK(contains(grounded.output, "feet on the ground: b_r_foot, b_l_foot"));
  Expected<Bvh> out = read_bvh(dir.file("on_genea.bvh"));
  REQUIRE(out.ok());
  CHECK(out->frames == 200);
  CHECK(out->skeleton.joint_count() == 83);
  const Run printed = run("retarget " + take + " --to " + genea + " --print-map");
  REQUIRE(printed.code == 0);
  CHECK(contains(printed.output, "  b_r_wrist: RightHand\n"));
  CHECK(contains(printed.output, "  # body_world: (unmapped: keeps its rest pose)\n"));
  REQUIRE(write_file_atomically(dir.file("map.yaml"), printed.output).ok());
  REQUIRE(run("retarget " + take + " --to " + genea + " --map " + dir.file("map.yaml") + " -o " + dir.file("again.bvh")).code == 0);
  std::string a, b;
  REQUIRE(read_file(dir.file("on_genea.bvh"), a).ok());
  REQUIRE(read_file(dir.file("again.bvh"), b).ok());
  CHECK(a == b);
  // glTF out: onto a BVH character with the mannequin; onto a glTF character into a copy of its file.
  const Run glb = run("retarget " + take + " --to " + genea + " -o " + dir.file("on_genea.glb"));
  REQUIRE_MESSAGE(glb.code == 0, glb.output);
  REQUIRE(run("export " + genea + " -o " + dir.file("genea.glb") + " --mesh none").code == 0);
  const Run character = run("retarget " + take + " --to " + dir.file("genea.glb") + " -o " + dir.file("genea_talking.gltf"));
  REQUIRE_MESSAGE(character.code == 0, character.output);
  CHECK(contains(character.output, "target joints mapped"));
  std::string gltf_text;
  REQUIRE(read_file(dir.file("genea_talking.gltf"), gltf_text).ok());
  const nlohmann::json gltf = nlohmann::json::parse(gltf_text);
  CHECK(gltf["animations"].size() == 2);
  CHECK(gltf["animations"][0]["name"] == "demo_000");
  // An FBX character (the Mixamo-like test file, centimetres): BVH on its skeleton.
  const Run fbx = run("retarget " + take + " --to " + std::string(BVHTOK_TEST_DATA) + "/characters/mixamo_like.fbx -o " +
                      dir.file("on_fbx.bvh"));
  REQUIRE_MESSAGE(fbx.code == 0, fbx.output);
  CHECK(contains(fbx.output, "52 of 70 target joints mapped"));
  // Bad input: another output format, the input as output, a map naming a missing joint, a target that is not BVH.
  const Run fbx_out = run("retarget " + take + " --to " + genea + " -o " + dir.file("x.fbx"));
  CHECK(fbx_out.code == 2);
  CHECK(contains(fbx_out.output, "retarget writes BVH (OUT.bvh) or glTF (OUT.glb, OUT.gltf)"));
  REQUIRE(write_file_atomically(dir.file("noise.glb"), std::string("glTF\x02\0\0\0junk", 12)).ok());
  const Run noise = run("retarget " + take + " --to " + dir.file("noise.glb") + " -o " + dir.file("x.glb"));
  CHECK(noise.code == 1);
  CHECK(contains(noise.output, dir.file("noise.glb") + ": error: not a glTF file"));
  CHECK_FALSE(fs::exists(dir.file("x.glb")));
  CHECK(run("retarget " + take + " --to " + genea + " -o " + take).code == 3);
  REQUIRE(write_file_atomically(dir.file("bad.yaml"), "map:\n  b_r_wrist: RightPaw\n").ok());
  const Run bad = run("retarget " + take + " --to " + genea + " --map " + dir.file("bad.yaml") + " -o " + dir.file("x.bvh"));
  CHECK(bad.code == 1);
  CHECK(contains(bad.output, dir.file("bad.yaml") + ": error: maps 'b_r_wrist' to 'RightPaw', but the source skeleton has no joint"));
  REQUIRE(write_file_atomically(dir.file("not.bvh"), "HIERARCHY\nROOT Hips\n{\n").ok());
  const Run truncated = run("retarget " + take + " --to " + dir.file("not.bvh") + " -o " + dir.file("x.bvh"));
  CHECK(truncated.code == 1);
  CHECK(contains(truncated.output, dir.file("not.bvh") + ":"));
  CHECK_FALSE(fs::exists(dir.file("x.bvh")));
}

TEST_CASE("export: a take as GLB and glTF, units reported; bad names and values refused, nothing written") {
  test::TempDir dir;
  const std::string take = std::string(BVHTOK_REPO_DATA) + "/takes/trn/bvh/demo_000.bvh";
  const Run glb = run("export " + take + " -o " + dir.file("t.glb"));
  REQUIRE_MESSAGE(glb.code == 0, glb.output);
  CHECK(contains(glb.output, "71 joint nodes, 200 frames (57 rotation and 1 translation channels), mannequin of "));
  CHECK(contains(glb.output, "units: 0.01 m per BVH unit (rest height 155.2 units: cm (1.55 m)), Y up -> glTF Y up"));
  std::string bytes;
  REQUIRE(read_file(dir.file("t.glb"), bytes).ok());
  CHECK(bytes.compare(0, 4, "glTF") == 0);
  const Run gltf = run("export " + take + " -o " + dir.file("t.gltf") + " --mesh none --fps 10 --scale 0.02 --up z");
  REQUIRE_MESSAGE(gltf.code == 0, gltf.output);
  CHECK(contains(gltf.output, "100 frames"));
  CHECK(contains(gltf.output, "no mesh"));
  CHECK(contains(gltf.output, "0.02 m per BVH unit (given (--scale)), Z up"));
  REQUIRE(read_file(dir.file("t.gltf"), bytes).ok());
  CHECK(nlohmann::json::parse(bytes)["asset"]["version"] == "2.0");
  CHECK(run("export " + take + " -o " + dir.file("t.fbx")).code == 2);
  CHECK(run("export " + take + " -o " + dir.file("u.glb") + " --scale 0").code == 2);
  CHECK(run("export " + take + " -o " + dir.file("u.glb") + " --mesh cube").code == 2);
  CHECK(run("export " + dir.file("missing.bvh") + " -o " + dir.file("u.glb")).code == 1);
  CHECK(run("export " + take + " -o " + dir.file("no/such/u.glb")).code == 3);
  CHECK_FALSE(fs::exists(dir.file("u.glb")));
  CHECK(contains(run("export --help").output, "Blender (File > Import > glTF 2.0"));
}

TEST_CASE("dataset build and info on the demo takes; clean reports spans") {
  test::TempDir dir;
  const std::string takes = std::string(BVHTOK_REPO_DATA) + "/takes";
  const std::string out = dir.file("ds");
  const Run build = run("dataset build " + takes + " -o " + out + " --joints trinity-upper");
  REQUIRE_MESSAGE(build.code == 0, build.output);
  CHECK(contains(build.output, "takes:   2 built of 2 speakers, 0 skipped"));
  CHECK(contains(build.output, "dataset  2/2 takes"));
  CHECK(fs::exists(out + "/windows.npy"));
  const Run again = run("dataset build " + takes + " -o " + out + " --joints trinity-upper");
  CHECK(again.code == 3);
  CHECK(contains(again.output, "already exists (use --force to replace it)"));
  const Run info = run("dataset info " + out);
  CHECK(info.code == 0);
  CHECK(contains(info.output, "format version 1"));
  CHECK(contains(info.output, "trn 1  val 1"));
  CHECK(contains(info.output, "words per kept window"));
  CHECK(run("dataset info " + dir.path.string()).code == 1);  // no index.json
  CHECK(run("dataset build " + takes + " -o " + dir.file("x") + " --joints twh-upper").code == 1);  // wrong skeleton
  CHECK_FALSE(fs::exists(dir.file("x")));

  const Run clean = run("clean " + takes + "/trn/bvh/demo_000.bvh --transcript " + takes + "/trn/tsv/demo_000.tsv -o " +
                        dir.file("clean.bvh") + " --joints trinity-upper --root fix");
  REQUIRE_MESSAGE(clean.code == 0, clean.output);
  CHECK(contains(clean.output, "200 frames at 20 fps"));
  CHECK(contains(clean.output, "kept spans cover"));
  Expected<Bvh> cleaned = read_bvh(dir.file("clean.bvh"));
  REQUIRE(cleaned.ok());
  CHECK(cleaned->skeleton.joint_count() == 15);
  // A space-separated transcript: the CLI names its own flag, --tsv-spaces, which then reads it.
  std::ofstream(dir.file("spaces.tsv")) << "0.5 1.0 hello\n1.2 1.8 there\n";
  const Run spaces = run("clean " + takes + "/trn/bvh/demo_000.bvh --transcript " + dir.file("spaces.tsv") + " -o " +
                         dir.file("spaces.bvh") + " --joints trinity-upper");
  CHECK(spaces.code == 1);
  CHECK(contains(spaces.output, "spaces.tsv:1:4: error: fields are separated by spaces, not tabs (some tools write this); "
                                "use --tsv-spaces to accept it"));
  CHECK(run("clean " + takes + "/trn/bvh/demo_000.bvh --transcript " + dir.file("spaces.tsv") + " -o " + dir.file("spaces.bvh") +
            " --joints trinity-upper --tsv-spaces").code == 0);
  for (const char* cmd : {"dataset build --help", "dataset info --help", "clean --help"}) CHECK(run(cmd).code == 0);
}

namespace {
// A GENEA TSV as a Praat TextGrid (short text format) with one interval tier `tier` (silences between
// the lines as empty intervals) and a point tier, the way the Montreal Forced Aligner lays it out.
std::string textgrid_from_tsv(const std::string& tsv_path, const std::string& tier) {
  std::ifstream in(tsv_path);
  std::vector<std::string> items;
  double at = 0;
  for (std::string line; std::getline(in, line);) {
    const std::size_t a = line.find('\t'), b = line.find('\t', a + 1);
    const std::string start = line.substr(0, a), end = line.substr(a + 1, b - a - 1);
    if (std::stod(start) > at) items.push_back(std::to_string(at) + "\n" + start + "\n\"\"\n");
    items.push_back(start + "\n" + end + "\n\"" + line.substr(b + 1) + "\"\n");
    at = std::stod(end);
  }
  std::string out = "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\n0\n" + std::to_string(at) +
                    "\n<exists>\n2\n\"IntervalTier\"\n\"" + tier + "\"\n0\n" + std::to_string(at) + "\n" +
                    std::to_string(items.size()) + "\n";
  for (const std::string& item : items) out += item;
  return out + "\"TextTier\"\n\"beats\"\n0\n" + std::to_string(at) + "\n1\n0.5\n\"beat\"\n";
}

std::string bytes_of(const std::string& path) {
  std::string out;
  REQUIRE(read_file(path, out).ok());
  return out;
}
}  // namespace

TEST_CASE("TextGrid transcripts: clean and dataset build give what the same words in TSV give; --textgrid-tier") {
  test::TempDir dir;
  const std::string takes = std::string(BVHTOK_REPO_DATA) + "/takes";
  // The demo takes with each TSV replaced by the same words as a TextGrid.
  fs::copy(takes, dir.file("grid_takes"), fs::copy_options::recursive);
  for (const char* split_take : {"trn/tsv/demo_000", "val/tsv/demo_001"}) {
    const std::string tsv = dir.file("grid_takes/") + split_take + ".tsv";
    std::ofstream(dir.file("grid_takes/") + split_take + ".TextGrid") << textgrid_from_tsv(tsv, "words");
    fs::remove(tsv);
  }
  const std::string bvh = takes + "/trn/bvh/demo_000.bvh", grid = dir.file("grid_takes/trn/tsv/demo_000.TextGrid");
  const Run from_tsv = run("clean " + bvh + " --transcript " + takes + "/trn/tsv/demo_000.tsv -o " + dir.file("tsv.bvh") +
                           " --joints trinity-upper");
  const Run from_grid = run("clean " + bvh + " --transcript " + grid + " -o " + dir.file("grid.bvh") + " --joints trinity-upper");
  REQUIRE_MESSAGE(from_grid.code == 0, from_grid.output);
  REQUIRE(from_tsv.code == 0);
  CHECK(contains(from_grid.output, "kept spans cover"));
  CHECK(bytes_of(dir.file("grid.bvh")) == bytes_of(dir.file("tsv.bvh")));
  const Run built_tsv = run("dataset build " + takes + " -o " + dir.file("ds_tsv") + " --joints trinity-upper");
  const Run built_grid = run("dataset build " + dir.file("grid_takes") + " -o " + dir.file("ds_grid") + " --joints trinity-upper");
  REQUIRE_MESSAGE(built_grid.code == 0, built_grid.output);
  REQUIRE(built_tsv.code == 0);
  CHECK(contains(built_grid.output, "takes:   2 built of 2 speakers, 0 skipped"));
  for (const char* file : {"windows.npy", "word_ids.npy", "vocab.json"})
    CHECK_MESSAGE(bytes_of(dir.file("ds_grid/") + file) == bytes_of(dir.file("ds_tsv/") + file), file);
  // Words in a tier of another name: the only interval tier is taken; with a second interval tier the
  // choice is refused, the tiers listed and the flag named, and --textgrid-tier makes it.
  const std::string ortho = textgrid_from_tsv(takes + "/trn/tsv/demo_000.tsv", "ortho");
  std::ofstream(dir.file("ortho.TextGrid")) << ortho;
  const std::string clean_ortho = "clean " + bvh + " -o " + dir.file("o.bvh") + " --joints trinity-upper --transcript ";
  REQUIRE(run(clean_ortho + dir.file("ortho.TextGrid")).code == 0);
  CHECK(bytes_of(dir.file("o.bvh")) == bytes_of(dir.file("tsv.bvh")));
  std::string two = ortho;
  two.replace(two.find("<exists>\n2\n"), 11, "<exists>\n3\n");
  two += "\"IntervalTier\"\n\"phones\"\n0\n1\n1\n0\n1\n\"AH\"\n";
  std::ofstream(dir.file("two.TextGrid")) << two;
  const Run ambiguous = run(clean_ortho + dir.file("two.TextGrid"));
  CHECK(ambiguous.code == 1);
  CHECK_MESSAGE(contains(ambiguous.output, "two.TextGrid: error: has no tier named 'words' and 2 interval tiers; its tiers: "
                                           "'ortho' (intervals), 'beats' (points), 'phones' (intervals): choose one with "
                                           "--textgrid-tier NAME"),
                ambiguous.output);
  fs::remove(dir.file("o.bvh"));
  REQUIRE(run(clean_ortho + dir.file("two.TextGrid") + " --textgrid-tier ortho").code == 0);
  CHECK(bytes_of(dir.file("o.bvh")) == bytes_of(dir.file("tsv.bvh")));
  const Run points = run(clean_ortho + dir.file("two.TextGrid") + " --textgrid-tier beats");
  CHECK(points.code == 1);
  CHECK(contains(points.output, "tier 'beats' is a TextTier (points), not intervals of words"));
}

TEST_CASE("codec train, tokenize and decode through a plugin; clear errors without it") {
  test::TempDir dir;
  const std::string takes = std::string(BVHTOK_REPO_DATA) + "/takes";
  const std::string clip = takes + "/trn/bvh/demo_000.bvh";
  const std::string plugin = std::string(" --plugin ") + BVHTOK_KMEANS_PLUGIN;
  REQUIRE(run("dataset build " + takes + " -o " + dir.file("ds") + " --joints trinity-upper").code == 0);
  const Run missing = run("codec train --dataset " + dir.file("ds") + " --codec kmeans -o " + dir.file("m.model"));
  CHECK(missing.code == 1);
  CHECK(contains(missing.output, "no codec named 'kmeans' is registered"));
  const Run train = run("codec train --dataset " + dir.file("ds") + " --codec kmeans --steps 10 -o " + dir.file("m.model") + plugin);
  REQUIRE_MESSAGE(train.code == 0, train.output);
  CHECK(contains(train.output, "step 10/10"));
  CHECK(contains(train.output, "codec kmeans, 10 steps, 16 tokens per window of 64 frames"));
  // A codec that cannot synchronise ranks refuses a data-parallel job; the launcher reports the failing rank.
  const Run parallel = run("codec train --dataset " + dir.file("ds") + " --codec kmeans --steps 10 --nproc 2 -o " +
                           dir.file("p.model") + plugin);
  CHECK(parallel.code == 1);
  CHECK(contains(parallel.output, "kmeans trains on one process only (started as rank"));
  CHECK(contains(parallel.output, "exited with code 1"));
  CHECK_FALSE(fs::exists(dir.file("p.model")));
  // Without --threads the ranks share the cores; a --threads beyond them runs as asked, with a warning.
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  const unsigned shared = std::max(1u, cores / 2);
  CHECK(contains(parallel.output, ", " + std::to_string(shared) + " compute thread" + (shared == 1 ? " each" : "s each")));
  CHECK_FALSE(contains(train.output, "warning: --threads"));
  const Run crowded = run("codec train --dataset " + dir.file("ds") + " --codec kmeans --steps 10 --threads " +
                          std::to_string(cores + 1) + " -o " + dir.file("c.model") + plugin);
  CHECK(crowded.code == 0);
  CHECK(contains(crowded.output, "warning: --threads " + std::to_string(cores + 1) + " asks for more compute threads than the " +
                                     std::to_string(cores) + " cores here"));
  const Run crowded_ranks = run("codec train --dataset " + dir.file("ds") + " --codec kmeans --steps 10 --nproc 2 --threads " +
                                std::to_string(cores) + " -o " + dir.file("q.model") + plugin);
  CHECK(contains(crowded_ranks.output, "warning: --threads " + std::to_string(cores) + " x --nproc 2 asks for more"));
  CHECK(contains(crowded_ranks.output, ", " + std::to_string(cores) + " compute thread"));
  const Run tokenize = run("tokenize " + clip + " --model " + dir.file("m.model") + " -o " + dir.file("t.tokens") + plugin);
  REQUIRE_MESSAGE(tokenize.code == 0, tokenize.output);
  CHECK(contains(tokenize.output, "15 windows x 16 tokens (200 frames at 20 fps)"));
  const Run decode = run("decode " + dir.file("t.tokens") + " --model " + dir.file("m.model") + " -o " + dir.file("d.bvh") + plugin);
  REQUIRE_MESSAGE(decode.code == 0, decode.output);
  Expected<Bvh> decoded = read_bvh(dir.file("d.bvh"));
  REQUIRE(decoded.ok());
  CHECK(decoded->frames == 200);
  const Run eval = run("codec eval --model " + dir.file("m.model") + " --dataset " + dir.file("ds") + " --json " +
                       dir.file("eval.json") + plugin);
  REQUIRE_MESSAGE(eval.code == 0, eval.output);
  CHECK(contains(eval.output, "codes used"));
  CHECK(fs::exists(dir.file("eval.json")));
  const Run foreign = run("decode " + dir.file("t.tokens") + " --model " + clip + " -o " + dir.file("x.bvh") + plugin);
  CHECK(foreign.code == 1);
  CHECK(contains(foreign.output, "not a bvhtok model file"));
  CHECK_FALSE(fs::exists(dir.file("x.bvh")));
}

TEST_CASE("decode --template: the template's full skeleton, modelled joints decoded, the others the template's") {
  test::TempDir dir;
  const std::string takes = std::string(BVHTOK_REPO_DATA) + "/takes";
  const std::string clip = takes + "/trn/bvh/demo_000.bvh";
  const std::string plugin = std::string(" --plugin ") + BVHTOK_KMEANS_PLUGIN;
  REQUIRE(run("dataset build " + takes + " -o " + dir.file("ds") + " --joints trinity-upper").code == 0);
  const Run train = run("codec train --dataset " + dir.file("ds") + " --codec kmeans --steps 10 -o " + dir.file("m.model") + plugin);
  REQUIRE_MESSAGE(train.code == 0, train.output);
  REQUIRE(run("tokenize " + clip + " --model " + dir.file("m.model") + " -o " + dir.file("t.tokens") + plugin).code == 0);
  const std::string decode = "decode " + dir.file("t.tokens") + " --model " + dir.file("m.model") + plugin + " -o ";
  REQUIRE(run(decode + dir.file("d.bvh")).code == 0);
  const Run unfolded = run(decode + dir.file("full.bvh") + " --template " + clip);
  REQUIRE_MESSAGE(unfolded.code == 0, unfolded.output);
  CHECK(contains(unfolded.output, "200 frames at 20 fps, 57 joints"));

  Expected<Bvh> decoded = read_bvh(dir.file("d.bvh"));
  Expected<Bvh> full = read_bvh(dir.file("full.bvh"));
  Expected<Bvh> original = read_bvh(clip);
  REQUIRE(decoded.ok());
  REQUIRE(full.ok());
  REQUIRE(original.ok());
  CHECK(decoded->skeleton.joint_count() == 15);
  REQUIRE(full->skeleton.size() == original->skeleton.size());
  for (int n = 0; n < full->skeleton.size(); ++n) {
    CHECK(full->skeleton.node(n).name == original->skeleton.node(n).name);
    CHECK(full->skeleton.node(n).channels == original->skeleton.node(n).channels);
    CHECK((full->skeleton.node(n).offset - original->skeleton.node(n).offset).norm() < 1e-9);
  }
  CHECK(full->frames == decoded->frames);
  CHECK(full->frame_time_text == decoded->frame_time_text);
  // Modelled joints: the decoded world rotations (within the written precision of both files).
  const WorldPoses a = forward_kinematics(*decoded), b = forward_kinematics(*full);
  double rotation = 0;
  for (int n = 0; n < decoded->skeleton.size(); ++n) {
    if (decoded->skeleton.node(n).end_site) continue;
    const int m = full->skeleton.find(decoded->skeleton.node(n).name);
    REQUIRE(m >= 0);
    for (int f = 0; f < full->frames; ++f) rotation = std::max(rotation, a.rotations[a.at(f, n)].angularDistance(b.rotations[b.at(f, m)]));
  }
  CHECK(rotation < 1e-5);
  // Other joints (fingers, Hips, feet): the template's values (it is at 20 fps already).
  double other = 0;
  for (const Joint& j : original->skeleton.nodes()) {
    if (j.end_site || decoded->skeleton.find(j.name) >= 0) continue;
    for (int f = 0; f < full->frames; ++f)
      for (std::size_t c = 0; c < j.channels.size(); ++c) {
        const int column = j.first_channel + static_cast<int>(c);
        other = std::max(other, std::abs(full->frame(f)[column] - original->frame(f)[column]));
      }
  }
  CHECK(other < 1e-6);

  // A malformed template: file and line; a template of another skeleton: the missing joints and the file.
  const std::string bad = std::string(BVHTOK_TEST_CORPUS) + "/reject/row_too_few.bvh";
  const Run malformed = run(decode + dir.file("x.bvh") + " --template " + bad);
  CHECK(malformed.code == 1);
  CHECK(contains(malformed.output, bad + ":20:"));
  const std::string genea = test::shared_file("genea2022_skeleton/genea2022_baseline_pipe_skeleton_0frames.bvh");
  const Run foreign = run(decode + dir.file("x.bvh") + " --template " + genea);
  CHECK(foreign.code == 1);
  CHECK(contains(foreign.output, genea + ": error: the template lacks 15 joint(s) of the model: 'Spine', 'Spine1'"));
  CHECK_FALSE(fs::exists(dir.file("x.bvh")));
  CHECK(run(decode + dir.file("x.bvh") + " --template /nonexistent.bvh").code == 1);
  const Run help = run("decode --help");
  CHECK(help.code == 0);
  CHECK(contains(help.output, "--template"));
  CHECK(contains(help.output, "--template take.bvh"));
}

#ifdef BVHTOK_WITH_TORCH
TEST_CASE("commands without a model never load libtorch; the built-in codecs load on demand") {
  const std::string clip = std::string(BVHTOK_REPO_DATA) + "/takes/trn/bvh/demo_000.bvh";
  const Run info = run_with("LD_DEBUG=libs", "info --summary " + clip);
  REQUIRE(info.code == 0);
  CHECK(!contains(info.output, "libtorch"));
  const Run plugins = run_with("LD_DEBUG=libs", "plugins");
  REQUIRE(plugins.code == 0);
  CHECK(contains(plugins.output, "libtorch"));
  const Run listed = run("plugins");
  CHECK(contains(listed.output, "vqvae"));
  CHECK(contains(listed.output, "fsq"));
  CHECK(contains(listed.output, "built-in: "));
  CHECK(contains(listed.output, "fgd-conv"));
}

namespace {
// The GENEA skeleton in its rest pose, translated along x by A sin(2 pi f t) for `frames` frames at
// 30 fps: every joint moves as the root does, so GENEA's formulas need only x(t).
void write_swaying_clip(const std::string& path, double amplitude, double hertz, int frames) {
  Bvh bvh = test::genea_skeleton();
  const std::vector<double> rest(bvh.values.begin(), bvh.values.begin() + bvh.skeleton.channel_count());
  bvh.set_frame_time(1.0 / 30);
  bvh.frames = frames;
  bvh.values.clear();
  for (int f = 0; f < frames; ++f) {
    std::vector<double> row = rest;
    row[0] = rest[0] + amplitude * std::sin(2 * 3.14159265358979323846 * hertz * f / 30.0);  // body_world Xposition
    bvh.values.insert(bvh.values.end(), row.begin(), row.end());
  }
  REQUIRE(write_bvh(path, bvh).ok());
}
}  // namespace

TEST_CASE("eval --preset genea2022 gives what GENEA's formulas give, written in numpy; Hellinger pooled over inputs") {
  test::TempDir dir;
  const int frames = 150;
  write_swaying_clip(dir.file("a.bvh"), 10, 0.5, frames);
  write_swaying_clip(dir.file("c.bvh"), 6, 0.9, frames);
  write_swaying_clip(dir.file("ref.bvh"), 15, 0.4, frames);
  const Run evaluated = run("eval " + dir.file("a.bvh") + " " + dir.file("c.bvh") + " --reference " + dir.file("ref.bvh") +
                            " --preset genea2022 --json " + dir.file("e.json"));
  REQUIRE_MESSAGE(evaluated.code == 0, evaluated.output);
  CHECK(contains(evaluated.output, "Hellinger (all inputs pooled, against the pooled reference)"));
  // GENEA's definitions (data-spec/metrics.md, "Presets"): positions at 30 fps; jerk and acceleration the mean norm of
  // the 3rd / 2nd difference times 30^3 / 30^2; speed |p[t+1] - p[t]| * 30 in bins np.arange(0, 49 + 0.05, 0.05) per
  // joint, summed over the 58 joints and over a system's clips; Hellinger sqrt(1 - sum sqrt(p q)) of the normalised
  // histograms. Accelerations above 49 go to the last bin (bvhtok's rule; GENEA's np.histogram drops them).
  const std::string script = R"PY(
import json, sys
import numpy as np
report = json.load(open(sys.argv[1]))
T, fps, joints = 150, 30, 58
def x(path):  # the root's x position channel, as the BVH file holds it (every joint moves with it)
    lines = open(path).read().split("Frame Time:")[1].strip().split("\n")[1:]
    return np.array([float(line.split()[0]) for line in lines])
bins = np.arange(0, 49 + 0.05, 0.05)
assert len(bins) == 981
def hist(values, clip):
    return joints * np.histogram(np.clip(values, 0, 49) if clip else values, bins=bins)[0].astype(float)
def speed(p): return np.abs(np.diff(p)) * fps
def accel(p): return np.abs(np.diff(p, 2)) * fps ** 2
def hellinger(p, q):
    p, q = p / p.sum(), q / q.sum()
    return np.sqrt(max(0.0, 1 - np.sum(np.sqrt(p * q))))
folder = sys.argv[1].rsplit("/", 1)[0]
clips = {name: x(folder + "/" + name) for name in ("a.bvh", "c.bvh")}
ref = x(folder + "/ref.bvh")
assert all(len(p) == T for p in clips.values()) and len(ref) == T
worst = 0.0
for entry in report["inputs"]:
    p = clips[entry["file"].split("/")[-1]]
    jerk = np.mean(np.abs(np.diff(p, 3))) * fps ** 3
    acc = np.mean(accel(p))
    assert entry["joints"] == joints and entry["fps"] == 30 and entry["frames"] == T, entry
    for got, want in [(entry["jerk"], jerk), (entry["acceleration"], acc),
                      (entry["velocity_hellinger"], hellinger(hist(speed(p), False), hist(speed(ref), False))),
                      (entry["acceleration_hellinger"], hellinger(hist(accel(p), True), hist(accel(ref), True)))]:
        worst = max(worst, abs(got - want) / max(abs(want), 1e-12))
pooled_v = hellinger(sum(hist(speed(p), False) for p in clips.values()), hist(speed(ref), False))
pooled_a = hellinger(sum(hist(accel(p), True) for p in clips.values()), hist(accel(ref), True))
worst = max(worst, abs(report["pooled"]["velocity_hellinger"] - pooled_v) / pooled_v,
            abs(report["pooled"]["acceleration_hellinger"] - pooled_a) / pooled_a)
assert report["options"]["fps"] == 30 and len(report["options"]["joints"]) == joints
print("worst relative difference %.3g" % worst)
assert worst < 1e-6, worst
print("numpy agrees")
)PY";
  std::ofstream(dir.file("genea.py")) << script;
  const test::CliRun numpy = test::run_shell("/usr/bin/python3 " + dir.file("genea.py") + " " + dir.file("e.json") + " 2>&1");
  CHECK_MESSAGE(contains(numpy.output, "numpy agrees"), numpy.output);
  // The preset fixes the rate and the bins: giving them too is a command-line error; a clip lacking a joint is refused.
  CHECK(run("eval " + dir.file("a.bvh") + " --preset genea2022 --fps 20").code == 2);
  CHECK(run("eval " + dir.file("a.bvh") + " --preset genea2023").code == 2);
  const Run trinity = run("eval " + std::string(BVHTOK_REPO_DATA) + "/takes/trn/bvh/demo_000.bvh --preset genea2022");
  CHECK(trinity.code == 1);
  CHECK(contains(trinity.output, "has no joint named 'p_r_scap', one of the genea2022 preset's joints (58)"));
}

TEST_CASE("eval train-fgd and eval --fgd: FGD 0 against itself, > 0 against other motion; torch only with --fgd") {
  test::TempDir dir;
  const std::string takes = std::string(BVHTOK_REPO_DATA) + "/takes";
  const std::string a = takes + "/trn/bvh/demo_000.bvh", b = takes + "/val/bvh/demo_001.bvh";
  REQUIRE(write_file_atomically(dir.file("fgd.yaml"), "network: {width: 16, feature_size: 8}\ntraining: {batch_size: 16}\n").ok());
  const Run trained = run("eval train-fgd " + takes + " --joints trinity-upper --chunks 30,60 --steps 40 --threads 1 --config " +
                          dir.file("fgd.yaml") + " -o " + dir.file("m.fgd"));
  REQUIRE_MESSAGE(trained.code == 0, trained.output);
  CHECK(contains(trained.output, "read 2 clip(s)"));
  CHECK(contains(trained.output, "step 40/40"));
  CHECK(contains(trained.output, "chunks of 30, 60 frames, 8 features"));

  const Run evaluated = run("eval " + a + " " + b + " --reference " + a + " --fgd " + dir.file("m.fgd") + " --json " + dir.file("e.json"));
  REQUIRE_MESSAGE(evaluated.code == 0, evaluated.output);
  CHECK(contains(evaluated.output, "fgd30@20fps"));  // chunk frames at the model's rate
  CHECK(contains(evaluated.output, "FGD (all inputs pooled"));
  std::string text;
  REQUIRE(read_file(dir.file("e.json"), text).ok());
  const nlohmann::json report = nlohmann::json::parse(text);
  CHECK(report["inputs"][0]["fgd"]["30"].get<double>() < 1e-6);
  CHECK(report["inputs"][1]["fgd"]["30"].get<double>() > 0.01);
  CHECK(report["inputs"][1]["fgd"]["60"].get<double>() > 0.01);
  CHECK(report["fgd_model"]["reference_chunks"]["30"].get<int>() == 12);  // 200 frames at 20 fps: starts 0, 15, .., 165

  const Run without = run_with("LD_DEBUG=libs", "eval " + a);
  CHECK(without.code == 0);
  CHECK(!contains(without.output, "libtorch"));
  CHECK(run("eval " + a + " --fgd " + dir.file("m.fgd")).code == 2);  // no reference
  REQUIRE(write_file_atomically(dir.file("broken.fgd"), "BVHTOKFG").ok());
  const Run broken = run("eval " + a + " --reference " + a + " --fgd " + dir.file("broken.fgd"));
  CHECK(broken.code == 1);
  CHECK(contains(broken.output, "broken.fgd"));
  const Run genea = run("eval train-fgd " + takes + " --joints twh-upper --steps 1 -o " + dir.file("x.fgd"));
  CHECK(genea.code == 1);
  CHECK(contains(genea.output, "lacks the joint(s)"));
  CHECK(!std::filesystem::exists(dir.file("x.fgd")));
}

TEST_CASE("eval train-fgd --preset genea2022: 30 fps, chunks of 30, 60, 90 frames, the 58 joints; eval notes another model") {
  test::TempDir dir;
  for (const char* name : {"a.bvh", "b.bvh", "ref.bvh"}) write_swaying_clip(dir.file(name), 8, 0.6, 150);
  REQUIRE(write_file_atomically(dir.file("fgd.yaml"), "network: {width: 8, feature_size: 4}\ntraining: {batch_size: 4}\n").ok());
  const std::string clips = dir.file("a.bvh") + " " + dir.file("b.bvh") + " " + dir.file("ref.bvh");
  const std::string common = " --steps 3 --threads 1 --config " + dir.file("fgd.yaml");
  const Run trained = run("eval train-fgd " + clips + " --preset genea2022 -o " + dir.file("genea.fgd") + common);
  REQUIRE_MESSAGE(trained.code == 0, trained.output);
  CHECK(contains(trained.output, "58 joints at 30 fps, chunks of 30, 60, 90 frames"));
  const Run other = run("eval train-fgd " + clips + " -o " + dir.file("other.fgd") + common);
  REQUIRE_MESSAGE(other.code == 0, other.output);
  CHECK(contains(other.output, "at 20 fps, chunks of 30, 60, 90 frames"));
  const std::string eval = "eval " + dir.file("a.bvh") + " --reference " + dir.file("ref.bvh") + " --preset genea2022 --fgd ";
  const Run matching = run(eval + dir.file("genea.fgd"));
  REQUIRE_MESSAGE(matching.code == 0, matching.output);
  CHECK(contains(matching.output, "fgd30@30fps"));
  CHECK(!contains(matching.output, "train it with"));
  const Run mismatched = run(eval + dir.file("other.fgd"));
  REQUIRE_MESSAGE(mismatched.code == 0, mismatched.output);
  CHECK(contains(mismatched.output, "the FGD model's chunks are 30, 60, 90 frames at 20 fps, not the genea2022 preset's 30, 60, 90 "
                                    "at 30 fps: train it with `bvhtok eval train-fgd --preset genea2022`"));
  // The preset fixes the rate, the chunks and the joints.
  for (const char* extra : {" --fps 30", " --chunks 30", " --joints twh-upper"})
    CHECK(run("eval train-fgd " + clips + " --preset genea2022 -o " + dir.file("x.fgd") + extra).code == 2);
  CHECK(run("eval train-fgd " + clips + " --preset genea2099 -o " + dir.file("x.fgd")).code == 2);
  CHECK(!std::filesystem::exists(dir.file("x.fgd")));
}

TEST_CASE("codec train --codec vqvae: checkpoints, --resume to the same model, tokenize, decode, eval") {
  test::TempDir dir;
  const std::string takes = std::string(BVHTOK_REPO_DATA) + "/takes";
  const std::string clip = takes + "/trn/bvh/demo_000.bvh";
  REQUIRE(run("dataset build " + takes + " -o " + dir.file("ds") + " --joints trinity-upper").code == 0);
  REQUIRE(write_file_atomically(dir.file("tiny.yaml"), "network: {width: 32, code_dim: 16}\nvq: {codebook_size: 16}\n"
                                                       "training: {batch_size: 8, warmup_steps: 0}\n").ok());
  const std::string train = "codec train --dataset " + dir.file("ds") + " --codec vqvae --config " + dir.file("tiny.yaml") +
                            " --threads 1 --seed 4 --checkpoint-every 10 ";
  REQUIRE(write_file_atomically(dir.file("bad.yaml"), "network:\n  widht: 3\n").ok());
  const Run bad = run("codec train --dataset " + dir.file("ds") + " --codec vqvae --config " + dir.file("bad.yaml") + " -o " +
                      dir.file("bad.model"));
  CHECK(bad.code == 1);
  CHECK(contains(bad.output, dir.file("bad.yaml") + ":2:3: error: unknown key 'network.widht'"));
  CHECK(!std::filesystem::exists(dir.file("bad.model")));
  const Run straight = run(train + "--steps 20 -o " + dir.file("straight.model"));
  REQUIRE_MESSAGE(straight.code == 0, straight.output);
  CHECK(contains(straight.output, "codec vqvae, 20 steps, 16 tokens per window of 64 frames, codebook 16"));
  CHECK(contains(straight.output, "step 20/20"));
  // A run of 10 steps leaves its checkpoint; resuming it to 20 gives the same model, byte for byte.
  const Run half = run(train + "--steps 10 -o " + dir.file("half.model"));
  REQUIRE_MESSAGE(half.code == 0, half.output);
  REQUIRE(std::filesystem::exists(dir.file("half.model.ckpt")));
  const Run resumed = run("codec train --dataset " + dir.file("ds") + " --resume " + dir.file("half.model.ckpt") +
                          " --threads 1 --steps 20 -o " + dir.file("resumed.model"));
  REQUIRE_MESSAGE(resumed.code == 0, resumed.output);
  std::string a, b;
  REQUIRE(read_file(dir.file("straight.model"), a).ok());
  REQUIRE(read_file(dir.file("resumed.model"), b).ok());
  CHECK(a == b);
  // The run's own command with --resume (its --config again, written another way) continues it too;
  // another config is refused, naming the first value that differs.
  REQUIRE(write_file_atomically(dir.file("same.yaml"), "vq:\n  codebook_size: 16\nnetwork: {code_dim: 16, width: 32}\n"
                                                       "training: {warmup_steps: 0, batch_size: 8}\n").ok());
  const Run again = run("codec train --dataset " + dir.file("ds") + " --codec vqvae --config " + dir.file("same.yaml") +
                        " --threads 1 --seed 4 --resume " + dir.file("half.model.ckpt") + " --steps 20 -o " + dir.file("again.model"));
  REQUIRE_MESSAGE(again.code == 0, again.output);
  std::string c;
  REQUIRE(read_file(dir.file("again.model"), c).ok());
  CHECK(a == c);
  REQUIRE(write_file_atomically(dir.file("other.yaml"), "network: {width: 32, code_dim: 16}\nvq: {codebook_size: 32}\n").ok());
  const Run changed = run("codec train --dataset " + dir.file("ds") + " --config " + dir.file("other.yaml") + " --resume " +
                          dir.file("half.model.ckpt") + " --steps 20 -o " + dir.file("x.model"));
  CHECK(changed.code == 1);
  CHECK(contains(changed.output, "the given config differs from the checkpoint's: `vq.codebook_size: 32` where the checkpoint has "
                                 "`vq.codebook_size: 16`"));
  CHECK(!std::filesystem::exists(dir.file("x.model")));
  const Run finished = run("codec train --dataset " + dir.file("ds") + " --resume " + dir.file("straight.model") + " -o " +
                           dir.file("x.model"));
  CHECK(finished.code == 1);
  CHECK(contains(finished.output, "holds no training state"));
  const Run other = run("codec train --dataset " + dir.file("ds") + " --codec fsq --resume " + dir.file("half.model.ckpt") +
                        " -o " + dir.file("x.model"));
  CHECK(other.code == 1);
  CHECK(contains(other.output, "not 'fsq'"));

  const Run tokenize = run("tokenize " + clip + " --model " + dir.file("straight.model") + " -o " + dir.file("t.tokens"));
  REQUIRE_MESSAGE(tokenize.code == 0, tokenize.output);
  const Run decode = run("decode " + dir.file("t.tokens") + " --model " + dir.file("straight.model") + " -o " + dir.file("d.bvh"));
  REQUIRE_MESSAGE(decode.code == 0, decode.output);
  CHECK(read_bvh(dir.file("d.bvh")).ok());
  const Run onto = run("decode " + dir.file("t.tokens") + " --model " + dir.file("straight.model") + " -o " + dir.file("d83.bvh") +
                       " --template " + clip + " --target " +
                       test::shared_file("genea2022_skeleton/genea2022_baseline_pipe_skeleton_restpose_1frame.bvh"));
  REQUIRE_MESSAGE(onto.code == 0, onto.output);
  CHECK(contains(onto.output, "83 joints"));
  // A glTF character as the target: its skin's joints (GENEA's 83 and its 27 End Sites, all skin joints).
  const std::string genea_glb = dir.file("genea.glb");
  REQUIRE(run("export " + test::shared_file("genea2022_skeleton/genea2022_baseline_pipe_skeleton_restpose_1frame.bvh") + " -o " +
              genea_glb).code == 0);
  const Run onto_glb = run("decode " + dir.file("t.tokens") + " --model " + dir.file("straight.model") + " -o " + dir.file("dg.bvh") +
                           " --template " + clip + " --target " + genea_glb);
  REQUIRE_MESSAGE(onto_glb.code == 0, onto_glb.output);
  Expected<Bvh> on_glb = read_bvh(dir.file("dg.bvh"));
  REQUIRE(on_glb.ok());
  CHECK(on_glb->skeleton.joint_count() == 110);
  CHECK(on_glb->skeleton.find("b_r_wrist") >= 0);
  const Run eval = run("codec eval --model " + dir.file("straight.model") + " --dataset " + dir.file("ds") + " --json " +
                       dir.file("e.json"));
  REQUIRE_MESSAGE(eval.code == 0, eval.output);
  CHECK(contains(eval.output, "codes used"));
  CHECK(std::filesystem::exists(dir.file("e.json")));
}
TEST_CASE("codec train --codec rvq: a stream per layer, tokenize --streams 0..K, decode a prefix, eval per layer, numpy reads it") {
  test::TempDir dir;
  const std::string takes = std::string(BVHTOK_REPO_DATA) + "/takes";
  const std::string clip = takes + "/trn/bvh/demo_000.bvh";
  REQUIRE(run("dataset build " + takes + " -o " + dir.file("ds") + " --joints trinity-upper").code == 0);
  REQUIRE(write_file_atomically(dir.file("tiny.yaml"), "network: {width: 32, code_dim: 16}\nvq: {codebook_size: 16}\n"
                                                       "residual: {layers: 3}\ntraining: {batch_size: 8, warmup_steps: 0}\n").ok());
  const Run train = run("codec train --dataset " + dir.file("ds") + " --codec rvq --config " + dir.file("tiny.yaml") +
                        " --threads 1 --steps 20 -o " + dir.file("r.model"));
  REQUIRE_MESSAGE(train.code == 0, train.output);
  CHECK(contains(train.output, "codec rvq, 20 steps, 48 tokens per window of 64 frames, codebook 16"));
  CHECK(std::regex_search(train.output, std::regex("codes used [0-9]+ [0-9]+ [0-9]+  perplexity [0-9]+ [0-9]+ [0-9]+")));

  const Run all = run("tokenize " + clip + " --model " + dir.file("r.model") + " -o " + dir.file("all.tokens"));
  REQUIRE_MESSAGE(all.code == 0, all.output);
  CHECK(contains(all.output, "x 48 tokens"));
  const Run coarse = run("tokenize " + clip + " --model " + dir.file("r.model") + " --streams 0..1 -o " + dir.file("coarse.tokens"));
  REQUIRE_MESSAGE(coarse.code == 0, coarse.output);
  CHECK(contains(coarse.output, "x 32 tokens"));
  CHECK(contains(coarse.output, "2 streams: layer 1 16 x 16, layer 2 16 x 16 of 3"));
  for (const char* bad : {"0..3", "1..2", "two", "0..", "0..-1"}) {
    CAPTURE(bad);
    const Run refused = run("tokenize " + clip + " --model " + dir.file("r.model") + " --streams " + bad + " -o " + dir.file("x.tokens"));
    CHECK(refused.code == 2);
    CHECK(contains(refused.output, "--streams"));
  }
  CHECK(!std::filesystem::exists(dir.file("x.tokens")));
  // numpy reads the layout data-spec/tokens.md gives: (windows, streams, tokens per stream), layer 1 the same in both files.
  const test::CliRun numpy = test::run_shell(
      "/usr/bin/python3 -c \"import json, numpy as np, sys; a, c = (json.load(open(p)) for p in sys.argv[1:3]); "
      "t = np.array(a['tokens'], dtype=np.int32).reshape(len(a['tokens']), len(a['streams']), -1); "
      "u = np.array(c['tokens'], dtype=np.int32).reshape(len(c['tokens']), len(c['streams']), -1); "
      "assert t.shape[1:] == (3, 16) and u.shape[1:] == (2, 16), (t.shape, u.shape); "
      "assert (t[:, :2] == u).all(); assert t.max() < 16; print('numpy ok', t.shape)\" " +
      dir.file("all.tokens") + " " + dir.file("coarse.tokens") + " 2>&1");
  CHECK_MESSAGE(numpy.code == 0, numpy.output);
  CHECK(contains(numpy.output, "numpy ok"));

  for (const char* file : {"all", "coarse"}) {
    const Run decode = run("decode " + dir.file(std::string(file) + ".tokens") + " --model " + dir.file("r.model") + " -o " +
                           dir.file(std::string(file) + ".bvh"));
    REQUIRE_MESSAGE(decode.code == 0, decode.output);
    CHECK(read_bvh(dir.file(std::string(file) + ".bvh")).ok());
  }
  // A token outside layer 2's codebook is an error naming the window and the stream.
  std::string text;
  REQUIRE(read_file(dir.file("coarse.tokens"), text).ok());
  const std::size_t row = text.find("\"tokens\":[[");
  REQUIRE(row != std::string::npos);
  std::size_t at = row + 11;
  for (int comma = 0; comma < 20; ++comma) at = text.find(',', at) + 1;  // the 21st token: layer 2's fifth
  text.replace(at, text.find(',', at) - at, "99");
  REQUIRE(write_file_atomically(dir.file("bad.tokens"), text).ok());
  const Run bad = run("decode " + dir.file("bad.tokens") + " --model " + dir.file("r.model") + " -o " + dir.file("bad.bvh"));
  CHECK(bad.code == 1);
  CHECK(contains(bad.output, "window 0 holds token 99 in stream 'layer 2', outside the codebook of 16"));
  CHECK(!std::filesystem::exists(dir.file("bad.bvh")));

  const Run eval = run("codec eval --model " + dir.file("r.model") + " --dataset " + dir.file("ds") + " --streams 0..1 --json " +
                       dir.file("e.json"));
  REQUIRE_MESSAGE(eval.code == 0, eval.output);
  CHECK(contains(eval.output, "layer 1: codes used"));
  CHECK(contains(eval.output, "layer 2: codes used"));
  CHECK(!contains(eval.output, "layer 3: codes used"));
  std::string report;
  REQUIRE(read_file(dir.file("e.json"), report).ok());
  CHECK(contains(report, "\"name\": \"layer 2\""));
}

TEST_CASE("motion without speech: --motion-only builds windows a codec trains on; prior train refuses them") {
  test::TempDir dir;
  const std::string takes = std::string(BVHTOK_REPO_DATA) + "/takes";
  // Plain motion capture: a folder of BVH files, nothing else.
  fs::create_directory(dir.file("mocap"));
  fs::copy_file(takes + "/trn/bvh/demo_000.bvh", dir.file("mocap/a.bvh"));
  fs::copy_file(takes + "/val/bvh/demo_001.bvh", dir.file("mocap/b.bvh"));
  const Run speechless = run("dataset build " + dir.file("mocap") + " -o " + dir.file("none") + " --joints trinity-upper");
  CHECK(speechless.code == 1);
  CHECK(contains(speechless.output, "no take has audio, so no window has speech to learn from: use --motion-only"));
  CHECK_FALSE(fs::exists(dir.file("none")));
  const Run built = run("dataset build " + dir.file("mocap") + " -o " + dir.file("ds") + " --joints trinity-upper --motion-only");
  REQUIRE_MESSAGE(built.code == 0, built.output);
  CHECK(contains(built.output, "takes:   2 built (motion only), 0 skipped"));
  CHECK(contains(built.output, "windows: 46 kept, 0 dropped, 90 features each"));  // every window: no word filter
  CHECK(fs::exists(dir.file("ds/windows.npy")));
  for (const char* absent : {"audio.npy", "word_ids.npy", "vocab.json"}) CHECK_FALSE(fs::exists(dir.file("ds/") + absent));
  const Run info = run("dataset info " + dir.file("ds"));
  REQUIRE(info.code == 0);
  CHECK(contains(info.output, "parts:     motion only (no audio, no words: for a codec, not a prior)"));
  // numpy reads the windows; the index says which files exist.
  const test::CliRun numpy = test::run_shell(
      "/usr/bin/python3 -c \"import numpy, json, sys; d = sys.argv[1]; w = numpy.load(d + '/windows.npy'); "
      "i = json.load(open(d + '/index.json')); print(w.shape, sorted(i['files']), i['options']['motion_only'])\" " + dir.file("ds"));
  CHECK_MESSAGE(contains(numpy.output, "(46, 64, 90) ['mean', 'std', 'windows'] True"), numpy.output);
  REQUIRE(write_file_atomically(dir.file("codec.yaml"), "network: {width: 32, code_dim: 16}\nvq: {codebook_size: 16}\n"
                                                        "training: {batch_size: 8, warmup_steps: 0}\n").ok());
  const Run codec = run("codec train --dataset " + dir.file("ds") + " --codec vqvae --config " + dir.file("codec.yaml") +
                        " --threads 1 --steps 5 --checkpoint-every 0 -o " + dir.file("m.model"));
  REQUIRE_MESSAGE(codec.code == 0, codec.output);
  const Run tokens = run("tokenize " + dir.file("mocap/a.bvh") + " --model " + dir.file("m.model") + " -o " + dir.file("a.tokens"));
  REQUIRE_MESSAGE(tokens.code == 0, tokens.output);
  const Run measured = run("codec eval --model " + dir.file("m.model") + " --dataset " + dir.file("ds"));
  REQUIRE_MESSAGE(measured.code == 0, measured.output);
  CHECK(contains(measured.output, "codes used"));
  REQUIRE(write_file_atomically(dir.file("prior.yaml"), "transformer: {layers: 1, heads: 2, width: 32}\n").ok());
  const Run prior = run("prior train --dataset " + dir.file("ds") + " --codec " + dir.file("m.model") + " --config " +
                        dir.file("prior.yaml") + " --threads 1 --steps 5 -o " + dir.file("p.prior"));
  CHECK(prior.code == 1);
  CHECK_MESSAGE(contains(prior.output, "index.json: error: the dataset holds motion only (no audio.npy, word_ids.npy or "
                                       "vocab.json), and a prior learns gestures from speech"),
                prior.output);
  CHECK_FALSE(fs::exists(dir.file("p.prior")));
}

TEST_CASE("every built-in codec end to end: codec train, prior train over its token streams, generate with blending") {
  test::TempDir dir;
  const std::string takes = std::string(BVHTOK_REPO_DATA) + "/takes";
  const std::string wav = takes + "/val/wav/demo_001.wav";
  REQUIRE(run("dataset build " + takes + " -o " + dir.file("ds") + " --joints trinity-upper").code == 0);
  const std::string network = "network: {width: 32, code_dim: 16}\ntraining: {batch_size: 8, warmup_steps: 0}\n";
  const std::map<std::string, std::string> configs = {
      {"fsq", network + "fsq: {levels: [4, 4]}\n"},
      {"rvq", network + "vq: {codebook_size: 16}\nresidual: {layers: 3}\n"},
      {"parts", "inner: vqvae\ninner_config: {network: {width: 32, code_dim: 16}, vq: {codebook_size: 16},"
                " training: {batch_size: 8, warmup_steps: 0}}\n"}};
  const std::map<std::string, std::string> streams = {
      {"fsq", "16 tokens per window over codebook 16"}, {"rvq", "48 tokens per window over codebook 16"},
      {"parts", "48 tokens per window over codebook 16"}};
  REQUIRE(write_file_atomically(dir.file("prior.yaml"), "transformer: {layers: 1, heads: 2, width: 32}\n"
                                                        "audio: {channels: [4, 4, 8, 8]}\n"
                                                        "text: {embedding_dim: 8, channels: 8, output_dim: 8}\n"
                                                        "training: {batch_size: 8, validate_every: 5, warmup_steps: 0}\n").ok());
  for (const auto& [name, config] : configs) {
    CAPTURE(name);
    REQUIRE(write_file_atomically(dir.file(name + ".yaml"), config).ok());
    const Run codec = run("codec train --dataset " + dir.file("ds") + " --codec " + name + " --config " + dir.file(name + ".yaml") +
                          " --threads 1 --steps 10 --checkpoint-every 0 -o " + dir.file(name + ".model"));
    REQUIRE_MESSAGE(codec.code == 0, codec.output);
    const Run prior = run("prior train --dataset " + dir.file("ds") + " --codec " + dir.file(name + ".model") + " --config " +
                          dir.file("prior.yaml") + " --threads 1 --steps 10 --checkpoint-every 0 -o " + dir.file(name + ".prior"));
    REQUIRE_MESSAGE(prior.code == 0, prior.output);
    CHECK(contains(prior.output, streams.at(name)));
    const Run generate = run("generate --codec " + dir.file(name + ".model") + " --prior " + dir.file(name + ".prior") + " --audio " +
                             wav + " --seed 3 -o " + dir.file(name + ".bvh"));
    REQUIRE_MESSAGE(generate.code == 0, generate.output);
    Expected<Bvh> bvh = read_bvh(dir.file(name + ".bvh"));
    REQUIRE(bvh.ok());
    Expected<Audio> audio = read_audio(wav);
    REQUIRE(audio.ok());
    CHECK(std::abs(bvh->frames * bvh->frame_time - audio->duration()) < 0.1);
  }
  // generate --precision bf16 decodes with every part's codec in bfloat16 (refused without the instructions).
  const std::string parts_generate = "generate --codec " + dir.file("parts.model") + " --prior " + dir.file("parts.prior") +
                                     " --audio " + wav + " --seed 3 --precision bf16 -o " + dir.file("parts_bf16.bvh");
  const Run no_bf16 = run_with("BVHTOK_CPU_BF16=0", parts_generate);
  CHECK(no_bf16.code == 1);
  CHECK(contains(no_bf16.output, "decode: precision bf16 needs a processor with bfloat16 instructions"));
  CHECK(!fs::exists(dir.file("parts_bf16.bvh")));
  if (cpu_has_bf16()) {
    const Run bf16 = run(parts_generate);
    REQUIRE_MESSAGE(bf16.code == 0, bf16.output);
    Expected<Bvh> a = read_bvh(dir.file("parts.bvh")), b = read_bvh(dir.file("parts_bf16.bvh"));
    REQUIRE(a.ok());
    REQUIRE(b.ok());
    CHECK(a->frames == b->frames);
    CHECK(a->values != b->values);  // decoded in bfloat16: not bit-identical, but close (degrees and cm)
    double largest = 0;
    for (std::size_t i = 0; i < a->values.size() && i < b->values.size(); ++i)
      largest = std::max(largest, std::abs(a->values[i] - b->values[i]));
    CHECK(largest < 5);
  }
  // The prior's other ways of predicting several streams, on the body parts.
  for (const std::string mode : {"parallel", "interleaved"}) {
    CAPTURE(mode);
    REQUIRE(write_file_atomically(dir.file(mode + ".yaml"), "transformer: {layers: 1, heads: 2, width: 32, streams: " + mode + "}\n"
                                                             "audio: {channels: [4, 4, 8, 8]}\n"
                                                             "text: {embedding_dim: 8, channels: 8, output_dim: 8}\n"
                                                             "training: {batch_size: 8, validate_every: 5, warmup_steps: 0}\n").ok());
    const Run prior = run("prior train --dataset " + dir.file("ds") + " --codec " + dir.file("parts.model") + " --config " +
                          dir.file(mode + ".yaml") + " --threads 1 --steps 10 --checkpoint-every 0 -o " + dir.file(mode + ".prior"));
    REQUIRE_MESSAGE(prior.code == 0, prior.output);
    const Run generate = run("generate --codec " + dir.file("parts.model") + " --prior " + dir.file(mode + ".prior") + " --audio " + wav +
                             " --seed 3 -o " + dir.file(mode + ".bvh"));
    REQUIRE_MESSAGE(generate.code == 0, generate.output);
    Expected<Bvh> bvh = read_bvh(dir.file(mode + ".bvh"));
    REQUIRE(bvh.ok());
    CHECK(bvh->frames > 300);
  }
  // The parts trained together, with checkpoints (the parts meet at each), then resumed further.
  REQUIRE(write_file_atomically(dir.file("together.yaml"), configs.at("parts") + "training: together\n").ok());
  const std::string together = "codec train --dataset " + dir.file("ds") + " --threads 2 --checkpoint-every 5 ";
  const Run trained =
      run(together + "--codec parts --config " + dir.file("together.yaml") + " --steps 10 -o " + dir.file("together.model"));
  REQUIRE_MESSAGE(trained.code == 0, trained.output);
  CHECK(fs::exists(dir.file("together.model.ckpt")));
  const Run extended = run(together + "--steps 15 --resume " + dir.file("together.model.ckpt") + " -o " + dir.file("longer.model"));
  REQUIRE_MESSAGE(extended.code == 0, extended.output);
  CHECK(contains(extended.output, "15 steps"));
  // With the run's own config again (the checkpoint stores it with the parts written out).
  const Run same_config = run(together + "--config " + dir.file("together.yaml") + " --steps 20 --resume " +
                              dir.file("longer.model.ckpt") + " -o " + dir.file("longest.model"));
  REQUIRE_MESSAGE(same_config.code == 0, same_config.output);
  CHECK(contains(same_config.output, "20 steps"));
  // A prior over one codec's streams refuses a codec with other streams.
  const Run other = run("generate --codec " + dir.file("rvq.model") + " --prior " + dir.file("fsq.prior") + " --audio " + wav +
                        " -o " + dir.file("x.bvh"));
  CHECK(other.code == 1);
  CHECK(!fs::exists(dir.file("x.bvh")));
}

TEST_CASE("prior train and generate: checkpoints and resume, takes as long as the speech, seeds, samples, streaming") {
  test::TempDir dir;
  const std::string takes = std::string(BVHTOK_REPO_DATA) + "/takes";
  const std::string wav = takes + "/val/wav/demo_001.wav", tsv = takes + "/val/tsv/demo_001.tsv";
  REQUIRE(run("dataset build " + takes + " -o " + dir.file("ds") + " --joints trinity-upper").code == 0);
  REQUIRE(write_file_atomically(dir.file("codec.yaml"), "network: {width: 32, code_dim: 16}\nvq: {codebook_size: 16}\n"
                                                        "training: {batch_size: 8, warmup_steps: 0}\n").ok());
  const std::string codec = "codec train --dataset " + dir.file("ds") + " --codec vqvae --config " + dir.file("codec.yaml") +
                            " --threads 1 --steps 10 --checkpoint-every 0 ";
  REQUIRE(run(codec + "--seed 1 -o " + dir.file("a.model")).code == 0);
  REQUIRE(run(codec + "--seed 2 -o " + dir.file("b.model")).code == 0);
  REQUIRE(write_file_atomically(dir.file("prior.yaml"), "transformer: {layers: 1, heads: 2, width: 32}\n"
                                                        "audio: {channels: [4, 4, 8, 8]}\n"
                                                        "text: {embedding_dim: 8, channels: 8, output_dim: 8}\n"
                                                        "training: {batch_size: 8, validate_every: 5, warmup_steps: 0}\n").ok());
  // A bad config is refused before the dataset is read or tokenized, naming the file and line.
  REQUIRE(write_file_atomically(dir.file("early.yaml"), "transformer:\n  layer: 2\n").ok());
  const Run early = run("prior train --dataset " + dir.file("ds") + " --codec " + dir.file("a.model") + " --config " +
                        dir.file("early.yaml") + " --threads 1 --steps 5 -o " + dir.file("early.prior"));
  CHECK(early.code == 1);
  CHECK(contains(early.output, "early.yaml:2"));
  CHECK(contains(early.output, "transformer.layer"));
  CHECK(!contains(early.output, "tokeniz"));
  CHECK(!contains(early.output, "cache"));
  const std::string train = "prior train --dataset " + dir.file("ds") + " --codec " + dir.file("a.model") + " --config " +
                            dir.file("prior.yaml") + " --threads 1 --seed 3 --checkpoint-every 5 ";
  const Run straight = run(train + "--steps 10 -o " + dir.file("straight.prior"));
  REQUIRE_MESSAGE(straight.code == 0, straight.output);
  CHECK(contains(straight.output, "step 10/10"));
  CHECK(contains(straight.output, "val nll"));
  CHECK(contains(straight.output, "prior gpt, 10 steps, 16 tokens per window over codebook 16"));
  CHECK(contains(straight.output, "cached the tokens"));
  const Run half = run(train + "--steps 5 -o " + dir.file("half.prior"));
  REQUIRE_MESSAGE(half.code == 0, half.output);
  CHECK(contains(half.output, "tokens from the cache"));
  const Run resumed = run("prior train --dataset " + dir.file("ds") + " --codec " + dir.file("a.model") + " --resume " +
                          dir.file("half.prior.ckpt") + " --threads 1 --steps 10 -o " + dir.file("resumed.prior"));
  REQUIRE_MESSAGE(resumed.code == 0, resumed.output);
  std::string a, b;
  REQUIRE(read_file(dir.file("straight.prior"), a).ok());
  REQUIRE(read_file(dir.file("resumed.prior"), b).ok());
  CHECK(a == b);
  // The run's own command with --resume (its --config given again) continues it to the same prior;
  // another config is refused.
  const Run again = run(train + "--resume " + dir.file("half.prior.ckpt") + " --steps 10 -o " + dir.file("again.prior"));
  REQUIRE_MESSAGE(again.code == 0, again.output);
  std::string c;
  REQUIRE(read_file(dir.file("again.prior"), c).ok());
  CHECK(a == c);
  const Run changed = run("prior train --dataset " + dir.file("ds") + " --codec " + dir.file("a.model") + " --config " +
                          dir.file("early.yaml") + " --resume " + dir.file("half.prior.ckpt") + " --steps 10 -o " + dir.file("x.prior"));
  CHECK(changed.code == 1);
  CHECK(contains(changed.output, "early.yaml:2"));
  CHECK(!fs::exists(dir.file("x.prior")));
  // Word vectors from a .vec file: their dimension replaces the embedding's; words not in it are learned.
  REQUIRE(write_file_atomically(dir.file("words.vec"), "3 4\nwhen 0.1 0.2 0.3 0.4\nExplain 1 2 3 4\nunused 0 0 0 1\n").ok());
  const Run vectors = run(train + "--steps 2 --word-vectors " + dir.file("words.vec") + " -o " + dir.file("vec.prior"));
  REQUIRE_MESSAGE(vectors.code == 0, vectors.output);
  CHECK(contains(vectors.output, "word vectors: 2 of the"));
  CHECK(contains(vectors.output, "(4-d); the others are learned"));
  std::string vec_prior;
  REQUIRE(read_file(dir.file("vec.prior"), vec_prior).ok());
  CHECK(contains(vec_prior, "embedding_dim: 4"));
  REQUIRE(write_file_atomically(dir.file("broken.vec"), "when 0.1 0.2\nexplain 1\n").ok());
  const Run broken = run(train + "--steps 2 --word-vectors " + dir.file("broken.vec") + " -o " + dir.file("x.prior"));
  CHECK(broken.code == 1);
  CHECK(contains(broken.output, dir.file("broken.vec") + ":2:"));
  REQUIRE(write_file_atomically(dir.file("bad.yaml"), "transformer:\n  heads: 3\n").ok());
  const Run bad = run("prior train --dataset " + dir.file("ds") + " --codec " + dir.file("a.model") + " --config " +
                      dir.file("bad.yaml") + " -o " + dir.file("bad.prior"));
  CHECK(bad.code == 1);
  CHECK(contains(bad.output, "multiple of transformer.heads"));
  CHECK(!fs::exists(dir.file("bad.prior")));

  const std::string generate = "generate --codec " + dir.file("a.model") + " --prior " + dir.file("straight.prior") +
                               " --audio " + wav + " ";
  const Run one = run(generate + "--transcript " + tsv + " --seed 5 -o " + dir.file("g.bvh"));
  REQUIRE_MESSAGE(one.code == 0, one.output);
  CHECK(contains(one.output, "x real time"));
  Expected<Audio> audio = read_audio(wav);
  REQUIRE(audio.ok());
  Expected<Bvh> take = read_bvh(dir.file("g.bvh"));
  REQUIRE(take.ok());
  CHECK(std::abs(take->frames - audio->duration() * 20) <= 1.0);
  const Run same = run(generate + "--transcript " + tsv + " --seed 5 -o " + dir.file("g2.bvh"));
  REQUIRE(same.code == 0);
  std::string x, y, z;
  REQUIRE(read_file(dir.file("g.bvh"), x).ok());
  REQUIRE(read_file(dir.file("g2.bvh"), y).ok());
  CHECK(x == y);
  REQUIRE(run(generate + "--transcript " + tsv + " --seed 6 -o " + dir.file("g3.bvh")).code == 0);
  REQUIRE(read_file(dir.file("g3.bvh"), z).ok());
  CHECK(x != z);
  REQUIRE(run(generate + "--top-k 1 --seed 1 -o " + dir.file("k1a.bvh")).code == 0);
  REQUIRE(run(generate + "--top-k 1 --seed 2 -o " + dir.file("k1b.bvh")).code == 0);
  REQUIRE(read_file(dir.file("k1a.bvh"), x).ok());
  REQUIRE(read_file(dir.file("k1b.bvh"), y).ok());
  CHECK(x == y);
  const Run samples = run(generate + "--samples 2 --stitch paper -o " + dir.file("s.bvh"));
  REQUIRE_MESSAGE(samples.code == 0, samples.output);
  CHECK(contains(samples.output, "no transcript: the gestures are conditioned on the audio alone"));
  REQUIRE(read_file(dir.file("s_1.bvh"), x).ok());
  REQUIRE(read_file(dir.file("s_2.bvh"), y).ok());
  CHECK(x != y);
  const Run full = run(generate + "-o " + dir.file("full.bvh") + " --template " + takes + "/trn/bvh/demo_000.bvh");
  REQUIRE_MESSAGE(full.code == 0, full.output);
  Expected<Bvh> template_bvh = read_bvh(takes + "/trn/bvh/demo_000.bvh"), on_full = read_bvh(dir.file("full.bvh"));
  REQUIRE(on_full.ok());
  CHECK(on_full->skeleton.joint_count() == template_bvh->skeleton.joint_count());
  // Onto the user's character: GENEA's 83-joint skeleton, bones along the generated ones.
  const std::string genea = test::shared_file("genea2022_skeleton/genea2022_baseline_pipe_skeleton_restpose_1frame.bvh");
  const Run mine = run(generate + "-o " + dir.file("mine.bvh") + " --template " + takes + "/trn/bvh/demo_000.bvh --target " + genea);
  REQUIRE_MESSAGE(mine.code == 0, mine.output);
  Expected<Bvh> on_mine = read_bvh(dir.file("mine.bvh"));
  REQUIRE(on_mine.ok());
  CHECK(on_mine->skeleton.joint_count() == 83);
  CHECK(on_mine->frames == on_full->frames);
  CHECK(run(generate + "--stream --target " + genea).code == 2);

  // Streaming writes a valid BVH of the same length to stdout and reports the latency on stderr.
  // (stdout into the file, stderr through cat into the captured output)
  const Run streamed = run(generate + "--transcript " + tsv + " --seed 5 --stream 2>&1 > " + dir.file("stream.bvh") + " | cat");
  CHECK_MESSAGE(contains(streamed.output, "latency per window"), streamed.output);
  Expected<Bvh> stream_take = read_bvh(dir.file("stream.bvh"));
  REQUIRE_MESSAGE(stream_take.ok(), (stream_take.ok() ? "" : stream_take.error().to_string()));
  CHECK(stream_take->frames == take->frames);

  // A prior is refused with any codec but its own, and nothing is written.
  const Run wrong = run("generate --codec " + dir.file("b.model") + " --prior " + dir.file("straight.prior") + " --audio " +
                        wav + " -o " + dir.file("w.bvh"));
  CHECK(wrong.code == 1);
  CHECK(contains(wrong.output, "this prior was trained with the codec model"));
  CHECK(!fs::exists(dir.file("w.bvh")));
  // A transcript running past the audio, an empty transcript, a silent WAV: clear notes, still a take.
  REQUIRE(write_file_atomically(dir.file("long.tsv"), "0.5\t0.9\thello\n30.0\t30.5\tlate\n").ok());
  const Run late = run(generate + "--transcript " + dir.file("long.tsv") + " -o " + dir.file("late.bvh"));
  REQUIRE_MESSAGE(late.code == 0, late.output);
  CHECK(contains(late.output, "word(s) after the audio's end are ignored"));
  REQUIRE(write_file_atomically(dir.file("empty.tsv"), "").ok());
  const Run empty = run(generate + "--transcript " + dir.file("empty.tsv") + " -o " + dir.file("empty.bvh"));
  REQUIRE_MESSAGE(empty.code == 0, empty.output);
  CHECK(contains(empty.output, "the transcript has no words"));
  Audio silence;
  silence.sample_rate = 16000;
  silence.samples.assign(16000 * 2, 0.0f);
  REQUIRE(write_wav(dir.file("silence.wav"), silence).ok());
  const Run quiet = run("generate --codec " + dir.file("a.model") + " --prior " + dir.file("straight.prior") + " --audio " +
                        dir.file("silence.wav") + " -o " + dir.file("quiet.bvh"));
  REQUIRE_MESSAGE(quiet.code == 0, quiet.output);
  CHECK(contains(quiet.output, "the audio is silent"));
  Expected<Bvh> quiet_take = read_bvh(dir.file("quiet.bvh"));
  REQUIRE(quiet_take.ok());
  CHECK(quiet_take->frames == 40);
  for (const char* help : {"prior train --help", "generate --help"}) CHECK(run(help).code == 0);
  CHECK(contains(run("generate --help").output, "--stitch"));
}
TEST_CASE("--precision bf16: codec train records it, tokenize and decode use it; refused without bfloat16 instructions; fp32 overrides") {
  test::TempDir dir;
  const std::string takes = std::string(BVHTOK_REPO_DATA) + "/takes";
  const std::string clip = takes + "/trn/bvh/demo_000.bvh";
  REQUIRE(run("dataset build " + takes + " -o " + dir.file("ds") + " --joints trinity-upper").code == 0);
  REQUIRE(write_file_atomically(dir.file("tiny.yaml"), "network: {width: 32, code_dim: 16}\nvq: {codebook_size: 16}\n"
                                                       "training: {batch_size: 8, warmup_steps: 0}\n").ok());
  const std::string train = "codec train --dataset " + dir.file("ds") + " --codec vqvae --config " + dir.file("tiny.yaml") +
                            " --threads 1 --steps 10 ";
  const std::string no_bf16 = "BVHTOK_CPU_BF16=0";
  REQUIRE(run(train + "-o " + dir.file("fp32.model")).code == 0);
  // A processor without bfloat16 instructions: refused, naming the way out; nothing written.
  const Run refused = run_with(no_bf16, train + "--precision bf16 -o " + dir.file("refused.model"));
  CHECK(refused.code == 1);
  CHECK(contains(refused.output, "codec train: precision bf16 needs a processor with bfloat16 instructions"));
  CHECK(contains(refused.output, "use --precision fp32"));
  CHECK(!fs::exists(dir.file("refused.model")));
  const Run tokenize_refused =
      run_with(no_bf16, "tokenize " + clip + " --model " + dir.file("fp32.model") + " --precision bf16 -o " + dir.file("r.tokens"));
  CHECK(tokenize_refused.code == 1);
  CHECK(contains(tokenize_refused.output, "encode: precision bf16 needs"));
  CHECK(!fs::exists(dir.file("r.tokens")));
  const Run typo = run("tokenize " + clip + " --model " + dir.file("fp32.model") + " --precision fp16 -o " + dir.file("r.tokens"));
  CHECK(typo.code == 2);
  CHECK(contains(typo.output, "--precision"));
  if (!cpu_has_bf16()) return;  // the rest needs the instructions (this machine's processor lacks them: refused above)
  const Run bf16 = run(train + "--precision bf16 -o " + dir.file("bf16.model"));
  REQUIRE_MESSAGE(bf16.code == 0, bf16.output);
  std::string model;  // its header holds the codec's config as text
  REQUIRE(read_file(dir.file("bf16.model"), model).ok());
  CHECK(contains(model, "precision: bf16"));
  const Run tokenize = run("tokenize " + clip + " --model " + dir.file("bf16.model") + " -o " + dir.file("t.tokens"));
  REQUIRE_MESSAGE(tokenize.code == 0, tokenize.output);
  const Run decode = run("decode " + dir.file("t.tokens") + " --model " + dir.file("bf16.model") + " -o " + dir.file("d.bvh"));
  REQUIRE_MESSAGE(decode.code == 0, decode.output);
  CHECK(read_bvh(dir.file("d.bvh")).ok());
  // The model says bf16; without the instructions it is refused unless --precision fp32 is given.
  CHECK(run_with(no_bf16, "tokenize " + clip + " --model " + dir.file("bf16.model") + " -o " + dir.file("u.tokens")).code == 1);
  const Run fp32 = run_with(no_bf16, "tokenize " + clip + " --model " + dir.file("bf16.model") + " --precision fp32 -o " + dir.file("u.tokens"));
  CHECK_MESSAGE(fp32.code == 0, fp32.output);
}

#endif
