// Converting clips and folders of clips as a library call (the `convert` command only maps flags).
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "bvhtok/motion/convert.hpp"
#include "bvhtok/skeleton/bvh_writer.hpp"
#include "test_support.hpp"

using namespace bvhtok;
namespace fs = std::filesystem;

TEST_CASE("convert_jobs_for_directory: every .bvh under the folder, sorted, at the same relative paths") {
  test::TempDir dir;
  const fs::path in = dir.path / "in";
  fs::create_directories(in / "b" / "deep");
  Bvh clip = test::genea_skeleton();
  test::synthesise_smooth_motion(clip, 12, 20);
  for (const char* name : {"b/deep/z.bvh", "a.BVH", "b/c.bvh"}) REQUIRE(write_bvh((in / name).string(), clip).ok());
  std::ofstream(in / "notes.txt") << "not motion\n";
  const std::vector<ConvertJob> jobs = convert_jobs_for_directory(in.string(), dir.file("out"), dir.file("feats"));
  REQUIRE(jobs.size() == 3);
  CHECK(jobs[0].input == (in / "a.BVH").string());
  CHECK(jobs[0].output == (dir.path / "out" / "a.BVH").string());
  CHECK(jobs[0].features == (dir.path / "feats" / "a.npy").string());
  CHECK(jobs[2].output == (dir.path / "out" / "b" / "deep" / "z.bvh").string());
  CHECK(convert_jobs_for_directory(in.string(), dir.file("out"), "")[1].features.empty());

  // Converting them on two threads: every job reported once; a broken file is an input error, the others are written.
  std::ofstream(in / "b" / "c.bvh") << "HIERARCHY\nROOT Hips\n{\n";
  for (const ConvertJob& job : jobs) fs::create_directories(fs::path(job.output).parent_path());
  for (const ConvertJob& job : jobs) fs::create_directories(fs::path(job.features).parent_path());
  ConvertOptions options;
  options.fps = 20;
  std::set<std::size_t> reported;
  int failed = 0;
  convert_files(jobs, options, 2, [&](std::size_t i, const Status& s) {
    CHECK(reported.insert(i).second);
    if (!s) {
      ++failed;
      CHECK(s.error().file == jobs[i].input);
      CHECK_FALSE(jobs[i].is_output_error(s.error()));
    }
  });
  CHECK(reported.size() == 3);
  CHECK(failed == 1);
  CHECK(fs::exists(jobs[0].output));
  CHECK(fs::exists(jobs[0].features));
  CHECK_FALSE(fs::exists(jobs[1].output));
  CHECK(jobs[0].is_output_error(file_error(jobs[0].features, "disk full")));
}
