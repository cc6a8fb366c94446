// libFuzzer harness for the FBX and Collada character reader (read_assimp_character,
// interchange/src/assimp_character.cpp, through assimp's importers; rules in data-spec/gltf.md). Build and
// run with `scripts/fuzz.sh SECONDS character`; seeds in tests/fuzz/character_seeds/ (tiny Blender-made
// characters), the dictionary in tests/fuzz/character.dict.
//
// assimp picks its importer by the file name's extension, so each input is written into a per-process
// folder in /dev/shm as `in.fbx` when it starts as an FBX does ("Kaydara" or "; FBX"), else as `in.dae`.
//
// Per input:
//   1. read_assimp_character. On failure: the error names the path and has a message.
//   2. On success: one frame of skeleton.channel_count() finite values, at least one joint, parents before
//      children, names unique, non-empty and without whitespace, finite OFFSETs.
// Any violated check prints what differed and aborts, which libFuzzer reports as a crash.
#include <cctype>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <set>
#include <string>

#include "bvhtok/interchange/assimp_character.hpp"
#include "fuzz_check.hpp"
#include "fuzz_files.hpp"

namespace {

using fuzz_check::fail;

void check(const bvhtok::Bvh& rest) {
  const bvhtok::Skeleton& s = rest.skeleton;
  if (s.joint_count() < 1) fail("success without a joint", std::to_string(s.size()));
  if (rest.frames != 1 || rest.values.size() != static_cast<std::size_t>(s.channel_count()))
    fail("not one frame of channel values", std::to_string(rest.values.size()));
  for (double v : rest.values)
    if (!std::isfinite(v)) fail("a rest value is not finite", std::to_string(v));
  std::set<std::string> names;
  for (int n = 0; n < s.size(); ++n) {
    const bvhtok::Joint& j = s.node(n);
    if (j.parent >= n) fail("a parent after its child", j.name);
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(j.offset[k])) fail("an OFFSET is not finite", j.name);
    if (j.end_site) continue;
    if (j.name.empty() || !names.insert(j.name).second) fail("an empty or repeated joint name", j.name);
    for (char ch : j.name)
      if (std::isspace(static_cast<unsigned char>(ch))) fail("whitespace in a joint name", j.name);
  }
}

bool looks_like_fbx(const std::uint8_t* data, std::size_t size) {
  return (size >= 7 && std::memcmp(data, "Kaydara", 7) == 0) || (size >= 5 && std::memcmp(data, "; FBX", 5) == 0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static fuzz_files::TempDir folder;
  const std::string name = looks_like_fbx(data, size) ? "in.fbx" : "in.dae";
  folder.write(name, data, size);
  const bvhtok::Expected<bvhtok::Bvh> rest = bvhtok::read_assimp_character(folder.file(name));
  if (!rest) {
    fuzz_check::check_error(rest.error(), folder.file(name), "read_assimp_character");
    return 0;
  }
  check(*rest);
  return 0;
}
