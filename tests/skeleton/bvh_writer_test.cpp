// The BVH writer: read -> write -> read is exact to the printed precision, writing is idempotent,
// and output files appear whole or not at all.
#include <doctest/doctest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "bvhtok/base/files.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/skeleton/bvh_writer.hpp"
#include "test_support.hpp"

using namespace bvhtok;

namespace {

const char* const kSharedBvh[] = {
    "pymo_demo/AV_8Walk_Meredith_HVHA_Rep1.bvh",
    "bvh_python_tests/test_freebvh.bvh",
    "assimp_cmu/01_01.bvh",
    "genea2022_skeleton/genea2022_baseline_pipe_skeleton_0frames.bvh",
    "genea2022_skeleton/genea2022_baseline_pipe_skeleton_restpose_1frame.bvh",
    "naogestures_trinity/rand_21.bvh",
    "naogestures_trinity/sampled_3_temp100_0k_2.bvh",
    "gesticulator_demo/gen_motion.bvh",
};

std::size_t entries_in(const std::filesystem::path& dir) {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++n;
  return n;
}

}  // namespace

TEST_CASE("fixed-point formatting: 6 decimals, rounding, no negative zero, trimmed offsets") {
  auto fixed = [](double v, bool trim = false) {
    std::string s;
    append_fixed(s, v, trim);
    return s;
  };
  CHECK(fixed(0) == "0.000000");
  CHECK(fixed(-0.0) == "0.000000");
  CHECK(fixed(-1e-9) == "0.000000");
  CHECK(fixed(1.5) == "1.500000");
  CHECK(fixed(-12.3456789) == "-12.345679");
  CHECK(fixed(179.9999996) == "180.000000");
  CHECK(fixed(-3.55271e-15) == "0.000000");
  CHECK(fixed(1e15) == "1000000000000000.000000");
  CHECK(fixed(92.1, true) == "92.1");
  CHECK(fixed(-42.0, true) == "-42");
  CHECK(fixed(0.0, true) == "0");
  CHECK(fixed(2.52216, true) == "2.52216");
}

TEST_CASE("read -> write -> read of every shared BVH keeps hierarchy and values within 5e-7") {
  for (const char* name : kSharedBvh) {
    CAPTURE(name);
    Expected<Bvh> original = read_bvh(test::shared_file(name));
    REQUIRE(original.ok());
    const std::string text = format_bvh(*original);
    Expected<Bvh> back = parse_bvh(text, "written.bvh");
    REQUIRE_MESSAGE(back.ok(), (back.ok() ? "" : back.error().to_string()));
    REQUIRE(back->skeleton.size() == original->skeleton.size());
    for (int n = 0; n < original->skeleton.size(); ++n) {
      const Joint& a = original->skeleton.node(n);
      const Joint& b = back->skeleton.node(n);
      REQUIRE(a.name == b.name);
      REQUIRE(a.parent == b.parent);
      REQUIRE(a.end_site == b.end_site);
      REQUIRE(a.channels == b.channels);
      REQUIRE((a.offset - b.offset).cwiseAbs().maxCoeff() <= 5e-7 + 1e-12);
    }
    CHECK(back->frame_time_text == original->frame_time_text);
    REQUIRE(back->frames == original->frames);
    double worst = 0;
    for (std::size_t i = 0; i < original->values.size(); ++i)
      worst = std::max(worst, std::abs(back->values[i] - original->values[i]));
    CHECK(worst <= 5e-7 + 1e-9);  // within 1e-6 degrees / 1e-6 cm, as documented
    // Writing what was just read gives the same numbers: the text is a fixed point.
    CHECK(format_bvh(*back) == text);
  }
}

TEST_CASE("write_bvh writes atomically and leaves nothing behind on failure") {
  test::TempDir dir;
  Expected<Bvh> bvh = read_bvh(test::shared_file("naogestures_trinity/rand_21.bvh"));
  REQUIRE(bvh.ok());
  const std::string target = dir.file("out.bvh");
  REQUIRE(write_bvh(target, *bvh).ok());
  CHECK(entries_in(dir.path) == 1);  // no temporary left
  CHECK(read_bvh(target).ok());

  // A target that is a directory cannot be replaced: an error, and the directory is untouched.
  std::filesystem::create_directory(dir.file("taken"));
  Status s = write_bvh(dir.file("taken"), *bvh);
  CHECK_FALSE(s.ok());
  CHECK(s.error().file == dir.file("taken"));
  CHECK(std::filesystem::is_directory(dir.file("taken")));
  CHECK(entries_in(dir.path) == 2);

  // A missing folder: an error naming the path.
  Status missing = write_bvh(dir.file("no/such/dir/out.bvh"), *bvh);
  CHECK_FALSE(missing.ok());
  CHECK(missing.error().to_string().find("no/such/dir/out.bvh") != std::string::npos);

  // Overwriting replaces the old content whole.
  REQUIRE(write_file_atomically(target, "old").ok());
  REQUIRE(write_bvh(target, *bvh).ok());
  CHECK(read_bvh(target)->frames == 200);
}

TEST_CASE("a changed frame rate gets a new frame time text") {
  Expected<Bvh> bvh = read_bvh(test::shared_file("naogestures_trinity/rand_21.bvh"));
  REQUIRE(bvh.ok());
  bvh->set_frame_time(1.0 / 30);
  CHECK(bvh->frame_time_text == "0.0333333");
  CHECK(format_bvh(*bvh).find("\nFrame Time: 0.0333333\n") != std::string::npos);
}

TEST_CASE("a BVH written as a stream (header with the frame count, then motion in parts) is format_bvh's text") {
  Bvh whole = test::genea_skeleton();
  test::synthesise_smooth_motion(whole, 30, 40);
  const int channels = whole.skeleton.channel_count();
  std::string streamed = format_bvh_header(whole, whole.frames);
  for (int first = 0; first < whole.frames; first += 7) {  // parts of 7, 7, 7, 7, 2 frames
    Bvh part = whole;
    part.frames = std::min(7, whole.frames - first);
    part.values.assign(whole.values.begin() + static_cast<std::ptrdiff_t>(first) * channels,
                       whole.values.begin() + static_cast<std::ptrdiff_t>(first + part.frames) * channels);
    append_bvh_motion(streamed, part);
  }
  CHECK(streamed == format_bvh(whole));
  const std::string header = format_bvh_header(whole, 1234);
  CHECK(header.find("Frames: 1234\nFrame Time: " + whole.frame_time_text + "\n") != std::string::npos);
  CHECK(header.back() == '\n');
  Expected<Bvh> back = parse_bvh(streamed, "streamed");
  REQUIRE(back.ok());
  CHECK(back->frames == 30);
}
