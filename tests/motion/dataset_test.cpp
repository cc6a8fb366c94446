// Building a dataset from a small GENEA-style folder assembled here, and reading it back.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <tuple>

#include "bvhtok/base/files.hpp"
#include "bvhtok/audio/audio.hpp"
#include "bvhtok/motion/dataset.hpp"
#include "bvhtok/motion/dataset_index.hpp"
#include "bvhtok/motion/dataset_info.hpp"
#include "bvhtok/motion/dataset_reader.hpp"
#include "bvhtok/motion/features.hpp"
#include "bvhtok/motion/npy.hpp"
#include "bvhtok/motion/resample.hpp"
#include "bvhtok/skeleton/bvh_writer.hpp"
#include "bvhtok/skeleton/forward_kinematics.hpp"
#include "test_support.hpp"

using namespace bvhtok;
namespace fs = std::filesystem;

namespace {

// A GENEA-skeleton take with SYNTHETIC motion (30 fps) and SYNTHETIC audio (a 220 Hz tone at 44.1 kHz).
void write_take(const fs::path& split, const std::string& name, double seconds, const std::string& transcript_text,
                unsigned seed) {
  fs::create_directories(split / "bvh");
  fs::create_directories(split / "tsv");
  fs::create_directories(split / "wav");
  Bvh bvh = test::genea_skeleton();
  test::synthesise_smooth_motion(bvh, static_cast<int>(seconds * 30) + 1, 30.0, seed);
  REQUIRE(write_bvh((split / "bvh" / (name + ".bvh")).string(), bvh).ok());
  std::ofstream(split / "tsv" / (name + ".tsv")) << transcript_text;
  Audio audio;
  audio.sample_rate = 44100;
  audio.samples.resize(static_cast<std::size_t>(seconds * 44100));
  for (std::size_t i = 0; i < audio.samples.size(); ++i)
    audio.samples[i] = 0.3f * static_cast<float>(std::sin(2 * 3.14159265358979 * 220.0 * static_cast<double>(i) / 44100.0));
  REQUIRE(write_wav((split / "wav" / (name + ".wav")).string(), audio).ok());
}

std::string file_text(const std::string& path) {
  std::string text;
  REQUIRE(read_file(path, text).ok());
  return text;
}

// Words of 0.3 s every 0.5 s from 0 to 9.8 s, then silence.
std::string talk_then_silence() {
  std::string tsv;
  for (int k = 0; k < 20; ++k) tsv += std::to_string(0.5 * k) + "\t" + std::to_string(0.5 * k + 0.3) + "\tword" + std::to_string(k % 3) + "\n";
  return tsv;
}

struct Folder {
  test::TempDir dir;
  fs::path root = dir.path / "genea";
  Folder() {
    write_take(root / "trn", "take_a", 63.6, file_text(test::shared_file("genea2023_tsv/trn_2023_v0_000_main-agent.tsv")), 1);
    write_take(root / "trn", "take_b", 30.0, talk_then_silence(), 2);
    write_take(root / "val", "take_c", 65.0, file_text(test::shared_file("genea2023_tsv/trn_2023_v0_095_main-agent.tsv")), 3);
    // A broken take (malformed BVH) and one without its transcript.
    fs::copy_file(std::string(BVHTOK_TEST_CORPUS) + "/reject/row_too_few.bvh", root / "trn" / "bvh" / "broken.bvh");
    fs::copy_file(root / "trn" / "tsv" / "take_b.tsv", root / "trn" / "tsv" / "broken.tsv");
    fs::copy_file(root / "trn" / "wav" / "take_b.wav", root / "trn" / "wav" / "broken.wav");
    fs::copy_file(root / "trn" / "bvh" / "take_b.bvh", root / "trn" / "bvh" / "lonely.bvh");
    std::ofstream(root / "trn" / "trn_metadata.csv") << "take_a,finger_incl,7\ntake_b,finger_excl,8\n";
  }
};

DatasetOptions upper_options() {
  DatasetOptions options;
  options.joints = *joint_subset_preset("twh-upper");
  options.threads = 2;
  return options;
}

}  // namespace

TEST_CASE("find_takes reads the GENEA layout, partners and speakers") {
  Folder folder;
  Expected<std::vector<TakeFiles>> takes = find_takes(folder.root.string());
  REQUIRE(takes.ok());
  REQUIRE(takes->size() == 5);
  CHECK((*takes)[0].name == "broken");
  CHECK((*takes)[1].name == "lonely");
  CHECK((*takes)[1].transcript.empty());
  CHECK((*takes)[2].name == "take_a");
  CHECK((*takes)[2].speaker == "7");
  CHECK((*takes)[4].split == "val");
  CHECK_FALSE(find_takes((folder.root / "trn" / "tsv").string()).ok());  // no BVH there
}

TEST_CASE("build a dataset: windows, drops, skipped takes, statistics, and the files numpy reads") {
  Folder folder;
  const fs::path out = folder.dir.path / "dataset";
  Expected<std::vector<TakeFiles>> takes = find_takes(folder.root.string());
  REQUIRE(takes.ok());
  std::vector<std::string> seen;
  Expected<DatasetReport> report = build_dataset(*takes, out.string(), upper_options(),
                                                 [&](const TakeReport& t) { seen.push_back(t.name); });
  REQUIRE_MESSAGE(report.ok(), (report.ok() ? "" : report.error().to_string()));
  CHECK(seen.size() == 5);
  REQUIRE(report->takes.size() == 5);
  CHECK_FALSE(report->takes[0].ok);
  CHECK(report->takes[0].error.find("broken.bvh:20:") != std::string::npos);
  CHECK_FALSE(report->takes[1].ok);
  CHECK(report->takes[1].error.find("no transcript") != std::string::npos);
  CHECK(report->feature_size == 18 * 6);
  // take_b: 30 s at 20 fps = 601 frames -> 54 windows; words until 9.8 s -> 19 kept (computed by hand).
  const TakeReport& b = report->takes[3];
  CHECK(b.name == "take_b");
  CHECK(b.frames == 601);
  CHECK(b.windows_kept == 19);
  CHECK(b.windows_dropped == 35);

  Expected<DatasetSummary> summary = read_dataset_summary(out.string());
  REQUIRE(summary.ok());
  CHECK(summary->takes == 3);
  CHECK(summary->skipped_takes == 2);
  CHECK(summary->takes_per_split["trn"] == 2);
  CHECK(summary->takes_per_split["val"] == 1);
  CHECK(summary->takes_per_speaker["7"] == 1);
  CHECK(summary->windows_kept == report->windows_kept);
  CHECK(summary->joints.size() == 18);
  CHECK(summary->mean.size() == 108);
  int histogram_total = 0;
  for (const auto& [words, n] : summary->words_per_window) {
    CHECK(words >= 2);
    histogram_total += n;
  }
  CHECK(static_cast<std::size_t>(histogram_total) == report->windows_kept);

  Expected<NpyArray> windows = read_npy((out / "windows.npy").string());
  REQUIRE(windows.ok());
  CHECK(windows->shape == std::vector<std::size_t>{report->windows_kept, 64, 108});
  // No temporary directory is left beside the dataset.
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(folder.dir.path)) ++entries;
  CHECK(entries == 2);  // genea/ and dataset/

  // numpy alone reads everything (Debian's python3-numpy).
  const std::string script =
      "import json, numpy as np; d = '" + out.string() + "'; i = json.load(open(d + '/index.json'));"
      "w = np.load(d + '/windows.npy'); a = np.load(d + '/audio.npy'); t = np.load(d + '/word_ids.npy');"
      "m = np.load(d + '/mean.npy'); s = np.load(d + '/std.npy'); v = json.load(open(d + '/vocab.json'));"
      "print(w.shape, w.dtype, a.shape, a.dtype, t.shape, t.dtype, m.shape, s.shape, i['version'],"
      " len(i['windows']['take']) == w.shape[0], int(t.max()) <= len(v['words']), int((t > 0).sum(axis=1).min()) > 0,"
      " bool(np.allclose(m, w[[k for k, x in enumerate(i['windows']['take']) if i['takes'][x]['split'] == 'trn']]"
      ".reshape(-1, 108).mean(axis=0), atol=1e-4)))";
  FILE* pipe = popen(("/usr/bin/python3 -c \"" + script + "\"").c_str(), "r");
  REQUIRE(pipe);
  char line[512] = {0};
  const bool got = std::fgets(line, sizeof line, pipe) != nullptr;
  pclose(pipe);
  REQUIRE(got);
  const std::string n = std::to_string(report->windows_kept);
  CHECK(std::string(line) == "(" + n + ", 64, 108) float32 (" + n + ", 51200) int16 (" + n +
                                 ", 64) int32 (108,) (108,) 1 True True True True\n");
}

TEST_CASE("takes without speech: audio alone keeps every window; motion-only datasets hold windows and statistics only") {
  Folder folder;
  // take_b's motion and audio without a transcript: conditioned on audio alone, not skipped.
  fs::copy_file(folder.root / "trn" / "bvh" / "take_b.bvh", folder.root / "trn" / "bvh" / "hum.bvh");
  fs::copy_file(folder.root / "trn" / "wav" / "take_b.wav", folder.root / "trn" / "wav" / "hum.wav");
  Expected<std::vector<TakeFiles>> takes = find_takes(folder.root.string());
  REQUIRE(takes.ok());
  REQUIRE(takes->size() == 6);
  Expected<DatasetReport> mixed = build_dataset(*takes, (folder.dir.path / "mixed").string(), upper_options());
  REQUIRE_MESSAGE(mixed.ok(), (mixed.ok() ? "" : mixed.error().to_string()));
  const TakeReport& hum = mixed->takes[1];
  REQUIRE(hum.name == "hum");
  CHECK(hum.ok);
  CHECK(hum.has_audio);
  CHECK_FALSE(hum.has_transcript);
  CHECK(hum.windows_kept == 54);  // all of take_b's 54 windows: no words to filter on
  CHECK(hum.windows_dropped == 0);
  REQUIRE(hum.warnings.size() == 1);
  CHECK(hum.warnings[0].find("note: no transcript (hum.tsv, .TextGrid or .json): its windows skip the word filter") != std::string::npos);
  const TakeReport& lonely = mixed->takes[2];  // neither audio nor transcript: skipped, and says so
  CHECK_FALSE(lonely.ok);
  CHECK(lonely.lacks_speech);
  CHECK(lonely.error.find("no audio (lonely.wav) and no transcript") != std::string::npos);
  Expected<DatasetSummary> mixed_summary = read_dataset_summary((folder.dir.path / "mixed").string());
  REQUIRE(mixed_summary.ok());
  CHECK(mixed_summary->has_speech);
  CHECK(mixed_summary->audio_only_takes == 1);

  DatasetOptions motion = upper_options();
  motion.motion_only = true;
  const fs::path out = folder.dir.path / "motion";
  Expected<DatasetReport> report = build_dataset(*takes, out.string(), motion);
  REQUIRE_MESSAGE(report.ok(), (report.ok() ? "" : report.error().to_string()));
  CHECK(report->motion_only);
  CHECK_FALSE(report->takes[0].ok);  // the malformed BVH is still refused
  for (std::size_t i = 1; i < report->takes.size(); ++i) {
    CAPTURE(report->takes[i].name);
    CHECK(report->takes[i].ok);
    CHECK_FALSE(report->takes[i].has_audio);
    CHECK(report->takes[i].windows_dropped == 0);
  }
  CHECK(report->takes[2].windows_kept == 54);  // lonely: take_b's motion
  for (const char* absent : {"audio.npy", "word_ids.npy", "vocab.json"}) CHECK_FALSE(fs::exists(out / absent));
  Expected<DatasetIndex> index = read_dataset_index(out.string());
  REQUIRE(index.ok());
  CHECK_FALSE(index->has_speech);
  CHECK(index->takes.size() == 5);
  CHECK_FALSE(index->takes[0].has_audio);
  Expected<DatasetWindows> windows = load_dataset_windows(out.string());
  REQUIRE_MESSAGE(windows.ok(), (windows.ok() ? "" : windows.error().to_string()));
  CHECK(windows->train_count + windows->validation_count == report->windows_kept);
  CHECK(windows->features == 108);
  Expected<DatasetOptions> recorded = dataset_options_from_json(index->options);
  REQUIRE(recorded.ok());
  CHECK(recorded->motion_only);
  // Without motion_only, takes that all lack audio give no dataset, and the error names the remedy.
  std::vector<TakeFiles> silent = {(*takes)[2]};
  DatasetOptions speech = upper_options();
  speech.motion_only_remedy = "try motion only";
  Expected<DatasetReport> none = build_dataset(silent, (folder.dir.path / "none").string(), speech);
  REQUIRE_FALSE(none.ok());
  CHECK(none.error().message == "no take has audio, so no window has speech to learn from: try motion only");
  CHECK_FALSE(fs::exists(folder.dir.path / "none"));
}

TEST_CASE("read_dataset_index: the one reader of index.json; a window of a missing take or a bad rate refused") {
  Folder folder;
  const fs::path out = folder.dir.path / "dataset";
  Expected<std::vector<TakeFiles>> takes = find_takes(folder.root.string());
  REQUIRE(takes.ok());
  DatasetOptions options = upper_options();
  Expected<DatasetReport> report = build_dataset(*takes, out.string(), options);
  REQUIRE(report.ok());
  Expected<DatasetIndex> index = read_dataset_index(out.string());
  REQUIRE_MESSAGE(index.ok(), (index.ok() ? "" : index.error().to_string()));
  CHECK(index->fps == options.windows.fps);
  CHECK(index->window_frames == options.windows.frames);
  CHECK(index->audio_rate == options.audio_rate);
  CHECK(index->feature_size == 108);
  CHECK(index->takes.size() == 3);
  CHECK(index->skipped.size() == 2);
  CHECK(index->window_take.size() == report->windows_kept);
  CHECK(index->window_word_count.size() == report->windows_kept);
  const std::vector<bool> validation = index->validation_windows();
  std::size_t validation_count = 0;
  for (std::size_t w = 0; w < validation.size(); ++w) {
    CHECK(validation[w] == (index->takes[static_cast<std::size_t>(index->window_take[w])].split == "val"));
    validation_count += validation[w];
  }
  CHECK(validation_count > 0);
  CHECK(validation_count < validation.size());
  // The windows loader and the summary read the same index.
  Expected<DatasetWindows> windows = load_dataset_windows(out.string());
  REQUIRE(windows.ok());
  CHECK(windows->validation_total == validation_count);
  CHECK(windows->options == index->options);

  const std::string index_path = (out / "index.json").string();
  const std::string original = file_text(index_path);
  auto with_index = [&](const std::string& text) {
    std::ofstream(index_path, std::ios::binary) << text;
    return read_dataset_index(out.string());
  };
  std::string bad_take = original;
  const std::size_t at = bad_take.find("\"take\": [");
  REQUIRE(at != std::string::npos);
  bad_take.insert(at + 9, "99,");
  Expected<DatasetIndex> refused = with_index(bad_take);
  REQUIRE_FALSE(refused.ok());
  CHECK(refused.error().file == index_path);
  CHECK(refused.error().message.find("take 99") != std::string::npos);
  std::string bad_fps = original;
  const std::size_t fps = bad_fps.find("\"fps\": ");
  REQUIRE(fps != std::string::npos);
  bad_fps.insert(fps + 7, "-");
  refused = with_index(bad_fps);
  REQUIRE_FALSE(refused.ok());
  CHECK(refused.error().message.find("fps and window must be positive") != std::string::npos);
  refused = with_index("{\"format\": \"bvhtok-dataset\", \"version\": 1}");
  REQUIRE_FALSE(refused.ok());
  CHECK(refused.error().message.find("malformed index") != std::string::npos);
  CHECK_FALSE(read_dataset_summary(out.string()).ok());
  CHECK_FALSE(load_dataset_windows(out.string()).ok());
}

TEST_CASE("dataset shards: each part reads only its windows, the parts interleave to the whole") {
  Folder folder;
  const fs::path out = folder.dir.path / "dataset";
  Expected<std::vector<TakeFiles>> takes = find_takes(folder.root.string());
  REQUIRE(takes.ok());
  REQUIRE(build_dataset(*takes, out.string(), upper_options(), {}).ok());
  Expected<DatasetWindows> whole = load_dataset_windows(out.string());
  REQUIRE(whole.ok());
  REQUIRE(whole->train_count > 3);
  CHECK(whole->train_total == whole->train_count);
  const std::size_t window = static_cast<std::size_t>(whole->frames) * whole->features;
  for (int count : {2, 3}) {
    std::size_t train = 0, validation = 0;
    for (int index = 0; index < count; ++index) {
      Expected<DatasetWindows> part = load_dataset_windows(out.string(), 10, {index, count});
      REQUIRE(part.ok());
      CHECK(part->train_total == whole->train_count);
      CHECK(part->validation_total == whole->validation_count);
      train += part->train_count;
      validation += part->validation_count;
      // Row r of part `index` is window r * count + index of the whole.
      for (std::size_t r = 0; r < part->train_count; ++r)
        CHECK(std::equal(part->train.begin() + r * window, part->train.begin() + (r + 1) * window,
                         whole->train.begin() + (r * count + index) * window));
    }
    CHECK(train == whole->train_count);
    CHECK(validation == whole->validation_count);
  }
  CHECK_FALSE(load_dataset_windows(out.string(), 10, {2, 2}).ok());
  // read_npy_rows keeps the rows asked for and reports the file's row count.
  std::size_t rows = 0;
  Expected<NpyArray> odd = read_npy_rows((out / "windows.npy").string(), [](std::size_t r) { return r % 2 == 1; }, &rows);
  REQUIRE(odd.ok());
  CHECK(rows == whole->train_count + whole->validation_count);
  CHECK(odd->shape[0] == rows / 2);
  CHECK_FALSE(read_npy_rows((out / "index.json").string(), [](std::size_t) { return true; }).ok());
}

TEST_CASE("dataset round trip: a window's features decode to the cleaned take's frames") {
  Folder folder;
  const fs::path out = folder.dir.path / "dataset";
  Expected<std::vector<TakeFiles>> takes = find_takes(folder.root.string());
  REQUIRE(takes.ok());
  REQUIRE(build_dataset(*takes, out.string(), upper_options()).ok());
  Expected<NpyArray> windows = read_npy((out / "windows.npy").string());
  REQUIRE(windows.ok());
  Expected<Bvh> skeleton = read_bvh((out / "skeletons" / "take_a.bvh").string());
  REQUIRE(skeleton.ok());
  Expected<CleanedTake> cleaned = clean_take((folder.root / "trn" / "bvh" / "take_a.bvh").string(),
                                             (folder.root / "trn" / "tsv" / "take_a.tsv").string(), upper_options());
  REQUIRE(cleaned.ok());
  // take_a's windows come first; pick its 5th kept window.
  std::vector<const Window*> kept;
  for (const Window& w : cleaned->windows)
    if (w.kept) kept.push_back(&w);
  REQUIRE(kept.size() > 5);
  const std::size_t index = 5;
  Features features;
  features.frames = 64;
  features.joints = 18;
  features.rotations_6d.assign(windows->data.begin() + static_cast<std::ptrdiff_t>(index * 64 * 108),
                               windows->data.begin() + static_cast<std::ptrdiff_t>((index + 1) * 64 * 108));
  Expected<Bvh> decoded = bvh_from_features(skeleton->skeleton, features, 0.05);
  REQUIRE(decoded.ok());
  const LocalPoses a = local_poses_from_channels(*decoded);
  const LocalPoses b = local_poses_from_channels(cleaned->bvh);
  double worst = 0;
  for (int f = 0; f < 64; ++f)
    for (int n = 0; n < a.nodes; ++n)
      worst = std::max(worst, a.rotations[a.at(f, n)].angularDistance(b.rotations[b.at(kept[index]->start_frame + f, n)]));
  CHECK(worst < 1e-5);
}

TEST_CASE("dataset errors: strict mode, an existing output, nothing half-written") {
  Folder folder;
  const fs::path out = folder.dir.path / "dataset";
  Expected<std::vector<TakeFiles>> takes = find_takes(folder.root.string());
  REQUIRE(takes.ok());
  DatasetOptions strict = upper_options();
  strict.strict = true;
  Expected<DatasetReport> failed = build_dataset(*takes, out.string(), strict);
  REQUIRE_FALSE(failed.ok());
  CHECK(failed.error().to_string().find("broken.bvh:20:") != std::string::npos);
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(folder.dir.path)) ++entries;
  CHECK(entries == 1);  // only genea/: no dataset, no temporary directory
  REQUIRE(build_dataset(*takes, out.string(), upper_options()).ok());
  Expected<DatasetReport> again = build_dataset(*takes, out.string(), upper_options());
  REQUIRE_FALSE(again.ok());
  CHECK(again.error().message.find("already exists") != std::string::npos);
  DatasetOptions force = upper_options();
  force.overwrite = true;
  force.mirror = true;
  force.root = RootMode::Velocity;
  Expected<DatasetReport> mirrored = build_dataset(*takes, out.string(), force);
  REQUIRE(mirrored.ok());
  CHECK(mirrored->feature_size == 18 * 6 + 4);
  CHECK(mirrored->takes.size() == 10);
  CHECK(mirrored->takes[5].name == "take_a~mirror");
}

namespace {

// Largest world rotation (radians) and position (file units) difference between `a` and `b` over the
// joints of `joints` (found by name in both); positions relative to joint `relative_to` when given.
std::pair<double, double> world_gap(const Bvh& a, const Bvh& b, const Skeleton& joints, const std::string& relative_to = "") {
  REQUIRE(a.frames == b.frames);
  const WorldPoses wa = forward_kinematics(a), wb = forward_kinematics(b);
  const int ra = relative_to.empty() ? -1 : a.skeleton.find(relative_to), rb = relative_to.empty() ? -1 : b.skeleton.find(relative_to);
  double rotation = 0, position = 0;
  for (const Joint& j : joints.nodes()) {
    if (j.end_site) continue;
    const int na = a.skeleton.find(j.name), nb = b.skeleton.find(j.name);
    REQUIRE(na >= 0);
    REQUIRE(nb >= 0);
    for (int f = 0; f < a.frames; ++f) {
      rotation = std::max(rotation, wa.rotations[wa.at(f, na)].angularDistance(wb.rotations[wb.at(f, nb)]));
      Eigen::Vector3d pa = wa.positions[wa.at(f, na)], pb = wb.positions[wb.at(f, nb)];
      if (ra >= 0) pa -= wa.positions[wa.at(f, ra)];
      if (rb >= 0) pb -= wb.positions[wb.at(f, rb)];
      position = std::max(position, (pa - pb).norm());
    }
  }
  return {rotation, position};
}

Bvh synthetic_genea(int frames, unsigned seed) {
  Bvh bvh = test::genea_skeleton();
  test::synthesise_smooth_motion(bvh, frames, 30.0, seed);  // SYNTHETIC motion, 30 fps
  return bvh;
}

// `subset` on poses changed by `change` (called on the subset's poses), as channels.
template <class Change>
Bvh subset_clip(const Bvh& full, const std::string& preset, Change change) {
  const LocalPoses source = local_poses_from_channels(full);
  Expected<PoseSubset> subset = select_joint_poses(full.skeleton, source, *joint_subset_preset(preset));
  REQUIRE(subset.ok());
  change(*subset, source);
  Bvh out;
  out.skeleton = subset->skeleton;
  out.frames = full.frames;
  out.frame_time = full.frame_time;
  out.frame_time_text = full.frame_time_text;
  out.values = subset_channels(*subset, full.skeleton, full.frame(0));
  return out;
}

}  // namespace

TEST_CASE("unfold_onto_template: the template resampled to the clip's rate, its last frame held (keep)") {
  const Bvh full = synthetic_genea(91, 21);  // 3 s at 30 fps: 61 frames at 20 fps
  Expected<Bvh> other20 = resample_to_fps(synthetic_genea(181, 22), 20);  // 6 s: 121 frames
  REQUIRE(other20.ok());
  Expected<Bvh> modelled = select_joints(*other20, *joint_subset_preset("twh-upper"));
  REQUIRE(modelled.ok());
  Expected<Bvh> out = unfold_onto_template(*modelled, full, RootMode::Keep, "full.bvh");
  REQUIRE_MESSAGE(out.ok(), (out.ok() ? "" : out.error().to_string()));
  CHECK(out->frames == 121);
  CHECK(out->frame_time == modelled->frame_time);
  CHECK(out->skeleton.size() == full.skeleton.size());
  CHECK(out->skeleton.channel_count() == full.skeleton.channel_count());

  Expected<Bvh> full20 = resample_to_fps(full, 20);
  REQUIRE(full20.ok());
  REQUIRE(full20->frames == 61);
  for (const Joint& j : full.skeleton.nodes()) {
    if (j.end_site || modelled->skeleton.find(j.name) >= 0) continue;
    for (int f = 0; f < out->frames; ++f)
      for (std::size_t c = 0; c < j.channels.size(); ++c) {
        const int column = j.first_channel + static_cast<int>(c);
        REQUIRE(out->frame(f)[column] == full20->frame(std::min(f, 60))[column]);
      }
  }
  // Rotations as decoded; positions as decoded relative to the root, which stays on the template's body.
  const auto [rotation, position] = world_gap(*out, *modelled, modelled->skeleton, "b_spine0");
  CHECK(rotation < 1e-6);
  CHECK(position < 1e-5);
  Bvh held = *full20;
  held.frames = 121;
  held.values.resize(static_cast<std::size_t>(121) * static_cast<std::size_t>(held.skeleton.channel_count()));
  for (int f = 61; f < 121; ++f) std::copy_n(full20->frame(60), held.skeleton.channel_count(), held.frame(f));
  Skeleton spine;
  spine.add(modelled->skeleton.node(0));
  CHECK(world_gap(*out, held, spine).second < 1e-9);  // b_spine0 at the template's place
  CHECK(world_gap(*out, held, modelled->skeleton).first > 0.1);
}

TEST_CASE("unfold_onto_template: fix is relative to the root's template parent, velocity is re-placed") {
  const Bvh full = synthetic_genea(60, 8);
  // fix: b_spine0 keeps only its rotation relative to b_root and its frame-0 translation.
  const Bvh fixed = subset_clip(full, "twh-upper", [](PoseSubset& s, const LocalPoses& source) { apply_root_mode(s, source, RootMode::Fix); });
  Expected<Bvh> out = unfold_onto_template(fixed, full, RootMode::Fix, "full.bvh");
  REQUIRE(out.ok());
  auto [rotation, position] = world_gap(*out, full, fixed.skeleton);
  CHECK(rotation < 1e-6);
  CHECK(position < 1e-5);
  Expected<Bvh> as_keep = unfold_onto_template(fixed, full, RootMode::Keep, "full.bvh");
  REQUIRE(as_keep.ok());
  CHECK(world_gap(*as_keep, full, fixed.skeleton).first > 0.05);  // the mode matters

  // velocity: the decoded trajectory starts elsewhere with another heading (integrate_root_velocity starts
  // at the origin, heading 0); here the root is turned by 0.8 rad about +Y and moved on the ground.
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(0.8, Eigen::Vector3d::UnitY()));
  const Bvh moved = subset_clip(full, "twh-upper", [&](PoseSubset& s, const LocalPoses&) {
    for (int f = 0; f < s.poses.frames; ++f) {
      s.poses.rotations[s.poses.at(f, 0)] = turn * s.poses.rotations[s.poses.at(f, 0)];
      s.poses.translations[s.poses.at(f, 0)] = turn * s.poses.translations[s.poses.at(f, 0)] + Eigen::Vector3d(40, 0, -25);
    }
  });
  CHECK(world_gap(moved, full, moved.skeleton).first > 0.5);
  out = unfold_onto_template(moved, full, RootMode::Velocity, "full.bvh");
  REQUIRE(out.ok());
  std::tie(rotation, position) = world_gap(*out, full, moved.skeleton);
  CHECK(rotation < 1e-6);
  CHECK(position < 1e-5);
}

TEST_CASE("unfold_onto_template: a 0-frame template gives the rest pose; errors name the template") {
  const std::string skeleton_file = test::shared_file("genea2022_skeleton/genea2022_baseline_pipe_skeleton_0frames.bvh");
  Expected<Bvh> rest = read_bvh(skeleton_file);
  REQUIRE(rest.ok());
  REQUIRE(rest->frames == 0);
  Expected<Bvh> modelled = select_joints(synthetic_genea(40, 3), *joint_subset_preset("twh-upper"));
  REQUIRE(modelled.ok());
  Expected<Bvh> out = unfold_onto_template(*modelled, *rest, RootMode::Keep, skeleton_file);
  REQUIRE(out.ok());
  CHECK(out->frames == 40);
  for (const Joint& j : rest->skeleton.nodes()) {
    if (j.end_site || modelled->skeleton.find(j.name) >= 0) continue;
    for (int f = 0; f < out->frames; ++f)
      for (std::size_t c = 0; c < j.channels.size(); ++c)
        REQUIRE(out->frame(f)[j.first_channel + static_cast<int>(c)] == (is_rotation(j.channels[c]) ? 0.0 : j.offset[axis_of(j.channels[c])]));
  }
  const auto [rotation, position] = world_gap(*out, *modelled, modelled->skeleton, "b_spine0");
  CHECK(rotation < 1e-6);
  CHECK(position < 1e-5);

  const std::string trinity = test::shared_file("naogestures_trinity/rand_21.bvh");
  Expected<Bvh> other = unfold_onto_template(*modelled, *read_bvh(trinity), RootMode::Velocity, trinity);
  REQUIRE_FALSE(other.ok());
  CHECK(other.error().file == trinity);
  CHECK(other.error().message.find("lacks 18 joint(s) of the model: 'b_spine0'") != std::string::npos);
}
