// The BVH reader against the acceptance and rejection corpus in tests/corpus, and real files.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>

#include "bvhtok/base/files.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "test_support.hpp"

using namespace bvhtok;

namespace {

std::string corpus(const std::string& name) { return std::string(BVHTOK_TEST_CORPUS) + "/" + name; }

Bvh read_ok(const std::string& path, const BvhReadOptions& options = {}) {
  Expected<Bvh> bvh = read_bvh(path, options);
  REQUIRE_MESSAGE(bvh.ok(), (bvh.ok() ? std::string() : bvh.error().to_string()));
  return std::move(bvh).value();
}

}  // namespace

TEST_CASE("the base file parses into the expected hierarchy and values") {
  const Bvh bvh = read_ok(corpus("accept/crlf.bvh"));
  REQUIRE(bvh.skeleton.size() == 3);
  CHECK(bvh.skeleton.node(0).name == "Hips");
  CHECK(bvh.skeleton.node(0).parent == -1);
  CHECK(bvh.skeleton.node(1).name == "Spine");
  CHECK(bvh.skeleton.node(1).parent == 0);
  CHECK(bvh.skeleton.node(2).end_site);
  CHECK(bvh.skeleton.node(2).offset == Eigen::Vector3d(0, 5, 0));
  CHECK(bvh.skeleton.channel_count() == 9);
  CHECK(bvh.skeleton.node(1).first_channel == 6);
  CHECK(bvh.skeleton.node(1).channels ==
        std::vector<Channel>{Channel::Zrotation, Channel::Xrotation, Channel::Yrotation});
  CHECK(bvh.frames == 2);
  CHECK(bvh.frame_time_text == "0.0333333");
  CHECK(bvh.nominal_fps() == 30);
  CHECK(bvh.frame(1)[0] == 1.5);
  CHECK(bvh.frame(1)[8] == 6);
}

TEST_CASE("every accepted variant parses, and each means what it says") {
  for (const auto& entry : std::filesystem::directory_iterator(corpus("accept"))) {
    CAPTURE(entry.path().string());
    read_ok(entry.path().string());
  }
  const Bvh sci = read_ok(corpus("accept/scientific_leading_dot.bvh"));
  CHECK(sci.frame_time_text == ".0083333");
  CHECK(sci.nominal_fps() == 120);
  CHECK(sci.frame(0)[1] == 90.0);
  CHECK(sci.frame(0)[2] == doctest::Approx(-3.55271e-15));
  CHECK(sci.frame(0)[3] == 0.5);
  CHECK(sci.frame(0)[4] == -0.25);
  CHECK(sci.frame(0)[5] == 30.0);

  const Bvh names = read_ok(corpus("accept/names_colon_dash.bvh"));
  CHECK(names.skeleton.find("mixamorig:Hips") == 0);
  CHECK(names.skeleton.find("Spine-01") == 1);

  const Bvh childless = read_ok(corpus("accept/childless_joint.bvh"));
  CHECK(childless.skeleton.size() == 2);
  CHECK(childless.skeleton.node(1).channels.size() == 3);

  const Bvh anywhere = read_ok(corpus("accept/position_channels_anywhere.bvh"));
  CHECK(anywhere.skeleton.node(1).has_position_channels());
  CHECK(anywhere.skeleton.channel_count() == 12);

  const Bvh spaced = read_ok(corpus("accept/spaces_tabs_trailing.bvh"));
  const Bvh crlf = read_ok(corpus("accept/crlf.bvh"));
  CHECK(spaced.values == crlf.values);
  CHECK(read_ok(corpus("accept/utf8_bom.bvh")).values == crlf.values);
  CHECK(read_ok(corpus("accept/end_site_case.bvh")).skeleton.node(2).end_site);
  CHECK(read_ok(corpus("accept/zero_frames.bvh")).frames == 0);
  CHECK(read_ok(corpus("accept/blank_lines_after_rows.bvh")).frames == 2);
  CHECK(read_ok(corpus("accept/no_final_newline.bvh")).frame(1)[8] == 6);
}

TEST_CASE("a Frames: count that disagrees with the rows: warning by default, error in strict mode") {
  std::vector<Error> warnings;
  BvhReadOptions lenient;
  lenient.on_warning = [&](const Error& w) { warnings.push_back(w); };
  const Bvh bvh = read_ok(corpus("accept/frames_mismatch_more_rows.bvh"), lenient);
  CHECK(bvh.frames == 2);
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0].line == 17);
  CHECK(warnings[0].message.find("'Frames: 1' but the file has 2 data rows") != std::string::npos);

  BvhReadOptions strict;
  strict.strict = true;
  Expected<Bvh> rejected = read_bvh(corpus("accept/frames_mismatch_more_rows.bvh"), strict);
  REQUIRE_FALSE(rejected.ok());
  CHECK(rejected.error().line == 17);
  CHECK(rejected.error().message.find("strict") != std::string::npos);
}

TEST_CASE("every malformed file is rejected with file:line:column and what was expected") {
  struct Case {
    const char* file;
    int line;  // 0: do not check
    const char* message;
  };
  const Case cases[] = {
      {"empty", 1, "expected 'HIERARCHY'"},
      {"not_bvh", 1, "expected 'HIERARCHY' at the start of a BVH file, found 'hello'"},
      {"binary", 5, "not a text file"},
      {"unknown_keyword", 8, "unknown keyword 'OFSET' in joint 'Spine'"},
      {"channel_count_too_big", 9, "expected the channel count (0 to 6)"},
      {"channel_count_not_number", 9, "found 'three'"},
      {"channel_name_wrong", 9, "found 'Wrotation'"},
      {"channel_names_too_few", 10, "as channel 3 of 3, found 'End'"},
      {"channel_twice", 9, "'Zrotation' is listed twice"},
      {"offset_not_number", 8, "expected the OFFSET y value (a finite number), found 'ten'"},
      {"offset_nan", 8, "found 'nan'"},
      {"value_not_number", 20, "expected a finite number as value 2 of frame 1, found 'abc'"},
      {"value_inf", 20, "found 'inf'"},
      {"value_overflow", 20, "found '1e999'"},
      {"value_comma", 20, "found '1,5'"},
      {"row_too_few", 20, "too few values on frame 1: found 8, expected 9"},
      {"row_too_many", 20, "too many values on frame 1: expected 9"},
      {"truncated_row", 20, "too few values on frame 1: found 5, expected 9"},
      {"missing_motion", 0, "missing MOTION section"},
      {"missing_frames", 17, "expected 'Frames:' after MOTION"},
      {"frames_negative", 17, "expected a frame count"},
      {"frames_huge", 17, "expected a frame count"},
      {"frame_time_zero", 18, "frame time must be greater than 0"},
      {"frame_time_negative", 18, "frame time must be greater than 0"},
      {"frame_time_missing", 18, "expected 'Frame Time:'"},
      {"duplicate_names", 6, "duplicate joint name 'Hips' (first defined on line 2)"},
      {"missing_brace", 8, "expected '{' after the name of joint 'Spine'"},
      {"unclosed_block", 0, "unexpected end of file inside joint 'Hips'"},
      {"missing_offset", 9, "joint 'Spine' has no OFFSET"},
      {"end_site_without_site", 10, "expected 'Site' after 'End'"},
      {"end_site_with_channels", 13, "expected '}' to close the End Site"},
      {"no_root", 2, "MOTION before any ROOT"},
      {"two_offsets", 9, "second OFFSET in joint 'Spine'"},
      {"too_deep", 0, "nesting deeper than 256 levels"},
  };
  std::size_t checked = 0;
  for (const Case& c : cases) {
    const std::string path = corpus(std::string("reject/") + c.file + ".bvh");
    CAPTURE(path);
    Expected<Bvh> bvh = read_bvh(path);
    REQUIRE_FALSE(bvh.ok());
    const Error& e = bvh.error();
    CAPTURE(e.to_string());
    CHECK(e.file == path);
    CHECK(e.line >= 1);
    CHECK(e.column >= 1);
    if (c.line > 0) CHECK(e.line == c.line);
    CHECK(e.message.find(c.message) != std::string::npos);
    CHECK(e.to_string().rfind(path + ":" + std::to_string(e.line) + ":" + std::to_string(e.column) + ": error: ", 0) == 0);
    ++checked;
  }
  // Every file in the rejection corpus is in the table above.
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(corpus("reject"))) files += entry.is_regular_file();
  CHECK(files == checked);
}

TEST_CASE("the column of an error points at the offending token") {
  Expected<Bvh> bvh = read_bvh(corpus("reject/value_not_number.bvh"));
  REQUIRE_FALSE(bvh.ok());
  CHECK(bvh.error().column == 5);  // "1.5 abc 2.5": 'abc' starts at column 5
}

TEST_CASE("hostile headers do not allocate what they claim") {
  // A file that claims two billion frames of 498 values but holds one short row.
  std::string text = "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n}\n"
                     "MOTION\nFrames: 2147483647\nFrame Time: 0.01\n1 2 3\n";
  Expected<Bvh> bvh = parse_bvh(text, "hostile.bvh");
  REQUIRE(bvh.ok());
  CHECK(bvh->frames == 1);
  CHECK(bvh->values.capacity() < 1000);
  CHECK_FALSE(read_bvh("/nonexistent/take.bvh").ok());
  CHECK(read_bvh("/nonexistent/take.bvh").error().message.find("cannot open") != std::string::npos);
  CHECK(read_bvh(BVHTOK_TEST_CORPUS).error().message == "is a directory, not a file");
}

TEST_CASE("every BVH file in the shared data parses with the documented counts") {
  struct Expect {
    const char* file;
    int joints, end_sites, channels, frames;
  };
  const Expect files[] = {
      {"pymo_demo/AV_8Walk_Meredith_HVHA_Rep1.bvh", 23, 7, 72, 1064},
      {"bvh_python_tests/test_freebvh.bvh", 55, 15, 168, 69},
      {"assimp_cmu/01_01.bvh", 31, 7, 96, 2752},
      {"genea2022_skeleton/genea2022_baseline_pipe_skeleton_0frames.bvh", 83, 27, 498, 0},
      {"genea2022_skeleton/genea2022_baseline_pipe_skeleton_restpose_1frame.bvh", 83, 27, 498, 1},
      {"naogestures_trinity/rand_21.bvh", 57, 14, 174, 200},
      {"naogestures_trinity/sampled_3_temp100_0k_2.bvh", 57, 14, 174, 380},
      {"gesticulator_demo/gen_motion.bvh", 57, 14, 174, 520},
  };
  for (const Expect& e : files) {
    CAPTURE(e.file);
    BvhReadOptions strict;
    strict.strict = true;  // every file here has as many rows as its header says
    const Bvh bvh = read_ok(test::shared_file(e.file), strict);
    CHECK(bvh.skeleton.joint_count() == e.joints);
    CHECK(bvh.skeleton.size() - bvh.skeleton.joint_count() == e.end_sites);
    CHECK(bvh.skeleton.channel_count() == e.channels);
    CHECK(bvh.frames == e.frames);
  }
}

TEST_CASE("a hierarchy without channels has no frames, whatever the header claims") {
  const std::string text = "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 0\n}\nMOTION\nFrames: 2000000000\nFrame Time: 1\n";
  std::vector<Error> warnings;
  BvhReadOptions options;
  options.on_warning = [&](const Error& w) { warnings.push_back(w); };
  Expected<Bvh> bvh = parse_bvh(text, "empty_channels.bvh", options);
  REQUIRE(bvh.ok());
  CHECK(bvh->frames == 0);
  CHECK(warnings.size() == 1);
  BvhReadOptions strict;
  strict.strict = true;
  CHECK_FALSE(parse_bvh(text, "empty_channels.bvh", strict).ok());
}

TEST_CASE("a NUL byte anywhere is 'not a text file' at the first NUL, before any other error or warning") {
  const std::string base = corpus("accept/crlf.bvh");
  std::string text;
  REQUIRE(read_file(base, text));
  REQUIRE(parse_bvh(text, "t.bvh").ok());
  const std::size_t rows_at = text.find("Frame Time");
  REQUIRE(rows_at != std::string::npos);
  // Frames: 1 against 2 rows: the mismatch warning, which a NUL must pre-empt.
  std::string mismatched = text;
  const std::size_t frames_at = mismatched.find("Frames:");
  mismatched.replace(frames_at, mismatched.find('\n', frames_at) - frames_at, "Frames: 1\r");
  REQUIRE(parse_bvh(mismatched, "t.bvh").ok());
  for (const std::string* source : {&text, &mismatched}) {
    for (const std::size_t at : {std::size_t(0), std::size_t(12), text.find("Spine") + 2, frames_at + 8, rows_at + 3,
                                 source->size() - 8, source->size() - 1}) {
      for (const bool replace : {true, false}) {
        CAPTURE(at);
        CAPTURE(replace);
        std::string bad = *source;
        if (replace) bad[at] = '\0';
        else bad.insert(at, 1, '\0');
        bad += std::string("\0 trailing", 10);  // a second NUL later: the first one is reported
        int warnings = 0;
        BvhReadOptions options;
        options.on_warning = [&](const Error&) { ++warnings; };
        const Expected<Bvh> bvh = parse_bvh(bad, "t.bvh", options);
        REQUIRE_FALSE(bvh.ok());
        CHECK(bvh.error().message.find("not a text file") != std::string::npos);
        CHECK(bvh.error().to_string() == error_at_offset(bad, bad.find('\0'), "t.bvh", bvh.error().message).to_string());
        CHECK(warnings == 0);
      }
    }
  }
}
