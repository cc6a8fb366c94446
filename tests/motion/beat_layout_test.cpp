// BEAT (v1) folders: per-speaker folders of 120 fps takes on BEAT's skeleton with Praat TextGrid word
// alignments, BEAT's joint presets, and the refusal of takes of different skeletons in one dataset.
// Every take here is SYNTHETIC (test::beat_like_skeleton, sine motion, a tone): no BEAT file is shipped.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>

#include "bvhtok/audio/audio.hpp"
#include "bvhtok/motion/dataset.hpp"
#include "bvhtok/motion/dataset_index.hpp"
#include "bvhtok/motion/take_files.hpp"
#include "bvhtok/skeleton/bvh_writer.hpp"
#include "bvhtok/skeleton/joint_subset.hpp"
#include "bvhtok/skeleton/skeleton_compare.hpp"
#include "test_support.hpp"

using namespace bvhtok;
namespace fs = std::filesystem;

namespace {

// Words of 0.3 s every 0.5 s from 0.2 s to the end, as Praat's long text format writes them, the gaps
// as empty intervals (a tier covers its whole range).
std::string words_textgrid(double seconds, int& word_count) {
  std::string intervals;
  int n = 0;
  double at = 0;
  auto add = [&](double end, const std::string& text) {
    ++n;
    intervals += "        intervals [" + std::to_string(n) + "]:\n            xmin = " + std::to_string(at) +
                 "\n            xmax = " + std::to_string(end) + "\n            text = \"" + text + "\"\n";
    at = end;
  };
  word_count = 0;
  for (double start = 0.2; start + 0.3 <= seconds; start += 0.5) {
    add(start, "");
    add(start + 0.3, word_count % 2 ? "beat" : "gesture");
    ++word_count;
  }
  add(seconds, "");
  return "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\nxmin = 0\nxmax = " + std::to_string(seconds) +
         "\ntiers? <exists>\nsize = 1\nitem []:\n    item [1]:\n        class = \"IntervalTier\"\n        name = \"words\"\n"
         "        xmin = 0\n        xmax = " + std::to_string(seconds) + "\n        intervals: size = " + std::to_string(n) +
         "\n" + intervals;
}

// One BEAT-like take in `folder`: NAME.bvh (120 fps), NAME.wav (16 kHz tone), NAME.TextGrid, and BEAT's
// other files (NAME.json facial blendshapes, NAME.csv emotion, NAME.txt semantic labels), which no
// bvhtok reader accepts: the take must be built without reading them. `edit` changes the skeleton.
int write_beat_take(const fs::path& folder, const std::string& name, double seconds, unsigned seed,
                    const std::function<void(Skeleton&)>& edit = {}) {
  fs::create_directories(folder);
  Bvh bvh = test::beat_like_skeleton();
  if (edit) edit(bvh.skeleton);
  test::synthesise_smooth_motion(bvh, static_cast<int>(std::lround(seconds * 120)) + 1, 20.0, seed);
  REQUIRE(write_bvh((folder / (name + ".bvh")).string(), bvh).ok());
  Audio audio;
  audio.sample_rate = 16000;
  audio.samples.resize(static_cast<std::size_t>(seconds * 16000));
  for (std::size_t i = 0; i < audio.samples.size(); ++i)
    audio.samples[i] = 0.2f * static_cast<float>(std::sin(0.1 * static_cast<double>(i)));
  REQUIRE(write_wav((folder / (name + ".wav")).string(), audio).ok());
  int words = 0;
  std::ofstream(folder / (name + ".TextGrid")) << words_textgrid(seconds, words);
  std::ofstream(folder / (name + ".json")) << "{\"names\": [\"browDownLeft\"], \"frames\": [{\"weights\": [0.1], \"time\": 0}]}";
  std::ofstream(folder / (name + ".csv")) << "0,0.5,neutral\n";
  std::ofstream(folder / (name + ".txt")) << "0\t1.0\tbeat\n";
  return words;
}

DatasetOptions beat_upper() {
  DatasetOptions options;
  options.joints = *joint_subset_preset("beat-upper");
  options.threads = 2;
  return options;
}

std::string error_of(const Expected<DatasetReport>& r) { return r.ok() ? "" : r.error().to_string(); }

}  // namespace

TEST_CASE("BEAT layout: speaker folders, the speaker from a BEAT name or its folder, TextGrid words, 120 fps decimated") {
  test::TempDir dir;
  const fs::path beat = dir.path / "beat_english_v0.2.1";
  const int words = write_beat_take(beat / "2", "2_scott_0_1_1", 6.0, 1);
  write_beat_take(beat / "2", "2_scott_0_2_2", 6.0, 2);
  write_beat_take(beat / "10", "10_kieks_0_1_1", 6.0, 3);
  write_beat_take(beat / "extra", "my_capture", 6.0, 4);  // not a BEAT name: the folder names the speaker
  std::ofstream(beat / "readme.txt") << "not a take\n";

  Expected<std::vector<TakeFiles>> takes = find_takes(beat.string());
  REQUIRE_MESSAGE(takes.ok(), (takes.ok() ? "" : takes.error().to_string()));
  REQUIRE(takes->size() == 4);
  const std::vector<std::pair<std::string, std::string>> expected = {
      {"10_kieks_0_1_1", "10"}, {"2_scott_0_1_1", "2"}, {"2_scott_0_2_2", "2"}, {"my_capture", "extra"}};
  for (std::size_t i = 0; i < expected.size(); ++i) {
    CAPTURE(i);
    CHECK((*takes)[i].name == expected[i].first);
    CHECK((*takes)[i].speaker == expected[i].second);
    CHECK((*takes)[i].split == "trn");
    CHECK(fs::path((*takes)[i].transcript).extension() == ".TextGrid");  // never the facial .json
    CHECK(fs::path((*takes)[i].audio).extension() == ".wav");
  }

  Expected<DatasetReport> report = build_dataset(*takes, (dir.path / "ds").string(), beat_upper());
  REQUIRE_MESSAGE(report.ok(), error_of(report));
  REQUIRE(report->takes.size() == 4);
  for (const TakeReport& t : report->takes) {
    CAPTURE(t.name);
    CHECK(t.ok);
    CHECK(t.has_transcript);
    CHECK(t.words == words);
    CHECK(t.frames == 121);  // 6 s at 120 fps, decimated by 6 to 20 fps
    CHECK(t.windows_kept + t.windows_dropped == 6);
    CHECK(t.windows_kept == 6);  // a word every 0.5 s: every window has speech
  }
  CHECK(report->feature_size == 15 * 6);
  Expected<DatasetIndex> index = read_dataset_index((dir.path / "ds").string());
  REQUIRE(index.ok());
  CHECK(index->takes[0].speaker == "10");
  CHECK(index->takes[3].speaker == "extra");
  // Words per window, from the TextGrid: window k spans [0.5 k, 0.5 k + 3.2) s; word w spans [0.2 + 0.5 w, 0.5 + 0.5 w).
  REQUIRE(index->window_word_count.size() == 24);
  for (std::size_t row = 0; row < 24; ++row) {
    const double start = 0.5 * static_cast<double>(row % 6), end = start + 3.2;
    int expected = 0;
    for (int w = 0; w < words; ++w) expected += (0.2 + 0.5 * w < end && 0.5 + 0.5 * w > start) ? 1 : 0;
    CAPTURE(row);
    CHECK(index->window_word_count[row] == expected);
  }
}

TEST_CASE("BEAT layout: a take name in two speaker folders is refused, naming both") {
  test::TempDir dir;
  write_beat_take(dir.path / "1", "1_wayne_0_1_1", 1.0, 1);
  write_beat_take(dir.path / "2", "1_wayne_0_1_1", 1.0, 2);
  Expected<std::vector<TakeFiles>> takes = find_takes(dir.path.string());
  REQUIRE_FALSE(takes.ok());
  CHECK(takes.error().file == (dir.path / "2" / "1_wayne_0_1_1.bvh").string());
  CHECK(takes.error().message.find("also in another speaker folder (" + (dir.path / "1" / "1_wayne_0_1_1.bvh").string()) !=
        std::string::npos);
}

TEST_CASE("beat_speaker_id: only names of BEAT's form give a speaker") {
  CHECK(beat_speaker_id("2_scott_0_3_3") == "2");
  CHECK(beat_speaker_id("30_katya_1_12_12") == "30");
  CHECK(beat_speaker_id("2_scott_0_3") == "");
  CHECK(beat_speaker_id("x_scott_0_3_3") == "");
  CHECK(beat_speaker_id("2_sc0tt_0_3_3") == "");
  CHECK(beat_speaker_id("trn_2022_v1_000") == "");
  CHECK(beat_speaker_id("") == "");
}

TEST_CASE("BEAT joint presets on a BEAT-like skeleton: upper and full body, with and without fingers") {
  Bvh bvh = test::beat_like_skeleton();
  REQUIRE(bvh.skeleton.joint_count() == 75);
  REQUIRE(bvh.skeleton.channel_count() == 228);
  test::synthesise_smooth_motion(bvh, 3, 10.0);
  for (const auto& [name, joints] : std::vector<std::pair<std::string, int>>{
           {"beat-upper", 15}, {"beat-upper-fingers", 51}, {"beat-full", 24}, {"beat-full-fingers", 60}}) {
    CAPTURE(name);
    std::optional<JointSubset> preset = joint_subset_preset(name);
    REQUIRE(preset);
    CHECK(preset->joints.size() == static_cast<std::size_t>(joints));
    Expected<Bvh> subset = select_joints(bvh, *preset);
    REQUIRE_MESSAGE(subset.ok(), (subset.ok() ? "" : subset.error().to_string()));
    CHECK(subset->skeleton.joint_count() == joints);
    const bool fingers = name.find("fingers") != std::string::npos;
    // The last kept joint of a finger (or the hand, without fingers) ends at an End Site where the tip was.
    const int end = subset->skeleton.find(fingers ? "RHandM3" : "RHand");
    REQUIRE(end >= 0);
    const std::vector<int> children = subset->skeleton.children(end);
    CHECK(children.size() == 1u);
    if (!children.empty()) CHECK(subset->skeleton.node(children[0]).end_site);
  }
  const std::vector<std::string> names = joint_subset_preset_names();
  CHECK(std::count(names.begin(), names.end(), "beat-full-fingers") == 1);
}

TEST_CASE("takes of different skeletons in one dataset are refused, naming both; another actor's bone lengths are not") {
  test::TempDir dir;
  const fs::path takes_dir = dir.path / "mixed";
  write_beat_take(takes_dir, "a_first", 4.0, 1);
  write_beat_take(takes_dir, "b_taller", 4.0, 2, [](Skeleton& s) {  // the same rig, 10 % larger: accepted
    for (const Joint& j : s.nodes()) const_cast<Joint&>(j).offset *= 1.1;
  });
  DatasetOptions options = beat_upper();
  options.motion_only = true;
  Expected<std::vector<TakeFiles>> takes = find_takes(takes_dir.string());
  REQUIRE(takes.ok());
  Expected<DatasetReport> same = build_dataset(*takes, (dir.path / "same").string(), options);
  CHECK_MESSAGE(same.ok(), error_of(same));

  SUBCASE("another rest pose: arms down") {
    write_beat_take(takes_dir, "c_apose", 4.0, 3, [](Skeleton& s) {
      const_cast<Joint&>(s.node(s.find("LArm"))).offset = Eigen::Vector3d(0, -13, 0);
    });
  }
  SUBCASE("other units: metres") {
    write_beat_take(takes_dir, "c_metres", 4.0, 3, [](Skeleton& s) {
      for (const Joint& j : s.nodes()) const_cast<Joint&>(j).offset *= 0.01;
    });
  }
  takes = find_takes(takes_dir.string());
  REQUIRE(takes.ok());
  REQUIRE(takes->size() == 3);
  Expected<DatasetReport> mixed = build_dataset(*takes, (dir.path / "ds").string(), options);
  REQUIRE_FALSE(mixed.ok());
  const std::string message = mixed.error().to_string();
  CAPTURE(message);
  CHECK(mixed.error().file == (*takes)[2].bvh);
  CHECK(message.find("is not the one of " + (*takes)[0].bvh + ", the dataset's first take") != std::string::npos);
  CHECK(message.find("build one dataset per skeleton") != std::string::npos);
  const bool rest = message.find("'LArm' rests 90 degrees away") != std::string::npos;
  const bool units = message.find("times smaller than") != std::string::npos && message.find("other units?") != std::string::npos;
  CHECK((rest || units));
  CHECK(message.find("set retarget_to to retarget them onto one skeleton, or build one dataset per skeleton") != std::string::npos);
  CHECK_FALSE(fs::exists(dir.path / "ds"));

  // Retargeted onto the first take's skeleton while building: one dataset of all three.
  options.retarget_to = (*takes)[0].bvh;
  Expected<DatasetReport> retargeted = build_dataset(*takes, (dir.path / "retargeted").string(), options);
  REQUIRE_MESSAGE(retargeted.ok(), error_of(retargeted));
  REQUIRE(retargeted->takes.size() == 3);
  for (const TakeReport& t : retargeted->takes) CHECK(t.ok);
  CHECK(retargeted->takes[0].warnings.empty());  // already on that skeleton (b_taller too: only its bones are longer)
  CHECK(retargeted->takes[1].warnings.empty());
  REQUIRE(retargeted->takes[2].warnings.size() == 1);
  CHECK(retargeted->takes[2].warnings[0].find("note: retargeted onto " + (*takes)[0].bvh + " (75 of 75 joints mapped") != std::string::npos);
  // The output folder may not hold the skeleton file.
  DatasetOptions inside = options;
  inside.retarget_to = (dir.path / "retargeted" / "skeletons" / "a_first.bvh").string();
  inside.overwrite = true;
  Expected<DatasetReport> refused = build_dataset(*takes, (dir.path / "retargeted").string(), inside);
  REQUIRE_FALSE(refused.ok());
  CHECK(refused.error().message.find("holds the input") != std::string::npos);
}

TEST_CASE("skeleton_difference: names, order, parents, rest directions and size") {
  Skeleton a;
  Joint root;
  root.name = "root";
  root.channels = {Channel::Zrotation, Channel::Xrotation, Channel::Yrotation};
  a.add(root);
  auto joint = [](const std::string& name, int parent, Eigen::Vector3d offset) {
    Joint j;
    j.name = name;
    j.parent = parent;
    j.offset = offset;
    j.channels = {Channel::Zrotation, Channel::Xrotation, Channel::Yrotation};
    return j;
  };
  a.add(joint("spine", 0, {0, 10, 0}));
  a.add(joint("arm", 1, {10, 0, 0}));
  CHECK(skeleton_difference(a, a, "A", "B").empty());

  Skeleton renamed = a;
  const_cast<Joint&>(renamed.node(2)).name = "limb";
  CHECK(skeleton_difference(a, renamed, "A", "B") == "joint 3 is 'limb' in B and 'arm' in A");

  Skeleton reparented;
  reparented.add(root);
  reparented.add(joint("spine", 0, {0, 10, 0}));
  reparented.add(joint("arm", 0, {10, 0, 0}));
  CHECK(skeleton_difference(a, reparented, "A", "B") == "the parent of 'arm' is 'root' in B and 'spine' in A");

  Skeleton shorter;
  shorter.add(root);
  shorter.add(joint("spine", 0, {0, 10, 0}));
  CHECK(skeleton_difference(a, shorter, "A", "B") == "B has 2 joints, A 3");

  Skeleton bent = a;
  const_cast<Joint&>(bent.node(2)).offset = {10, 10, 0};  // 45 degrees
  CHECK(skeleton_difference(a, bent, "A", "B").find("'arm' rests 45 degrees away from its direction in A") == 0);
  SkeletonCompareOptions lenient;
  lenient.max_rest_angle_degrees = 50;
  CHECK(skeleton_difference(a, bent, "A", "B", lenient).empty());

  Skeleton inches = a;
  for (const Joint& j : inches.nodes()) const_cast<Joint&>(j).offset /= 2.54;
  CHECK(skeleton_difference(a, inches, "A", "B") == "B's skeleton is 2.54 times smaller than A's (bone lengths summed): other units?");
  // An End Site more or less is no difference.
  Skeleton tipped = a;
  Joint end;
  end.name = "arm_End";
  end.parent = 2;
  end.offset = {3, 0, 0};
  end.end_site = true;
  tipped.add(end);
  CHECK(skeleton_difference(a, tipped, "A", "B").empty());
}
