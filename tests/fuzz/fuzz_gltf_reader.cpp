// libFuzzer harness for the glTF character reader (read_gltf_character, interchange/src/gltf_character.cpp,
// which parses through tinygltf; rules in data-spec/gltf.md). Build and run with `scripts/fuzz.sh SECONDS gltf`;
// seeds are in tests/fuzz/gltf_seeds/ (small GLB and glTF JSON characters), the dictionary in tests/fuzz/gltf.dict.
//
// Each input is written to an anonymous memfd and read as "/proc/self/fd/N": read_gltf_character tells
// GLB from glTF JSON by the magic "glTF", not by the name, so both kinds are fuzzed through one path.
//
// Per input:
//   1. read_gltf_character. On failure: the error names the path and has a message (a malformed file,
//      no skin, nodes that are not a forest, a joint transform that is not finite or not invertible).
//   2. On success: a skeleton of at least one joint; every parent index smaller than its child's; one
//      frame of skeleton.channel_count() finite values; nodes has one entry per skeleton node, -1 exactly
//      for the End Sites; names unique, non-empty, without whitespace.
// Any violated check prints what differed and aborts, which libFuzzer reports as a crash.
#include <cctype>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <set>
#include <string>

#include "bvhtok/interchange/gltf_character.hpp"
#include "fuzz_check.hpp"
#include "fuzz_files.hpp"

namespace {

using fuzz_check::fail;

void check(const bvhtok::GltfCharacter& c) {
  const bvhtok::Skeleton& s = c.rest.skeleton;
  if (s.size() < 1 || s.joint_count() < 1) fail("success without a joint", std::to_string(s.size()));
  if (c.nodes.size() != static_cast<std::size_t>(s.size())) fail("nodes has another size than the skeleton", std::to_string(c.nodes.size()));
  if (c.rest.frames != 1 || c.rest.values.size() != static_cast<std::size_t>(s.channel_count()))
    fail("not one frame of channel values", std::to_string(c.rest.values.size()));
  for (double v : c.rest.values)
    if (!std::isfinite(v)) fail("a rest value is not finite", std::to_string(v));
  std::set<std::string> names;
  for (int n = 0; n < s.size(); ++n) {
    const bvhtok::Joint& j = s.node(n);
    if (j.parent >= n) fail("a parent after its child", j.name);
    if ((c.nodes[static_cast<std::size_t>(n)] < 0) != j.end_site) fail("node -1 not exactly for End Sites", j.name);
    if (j.end_site) continue;
    if (j.name.empty() || !names.insert(j.name).second) fail("an empty or repeated joint name", j.name);
    for (char ch : j.name)
      if (std::isspace(static_cast<unsigned char>(ch))) fail("whitespace in a joint name", j.name);
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(j.offset[k])) fail("an OFFSET is not finite", j.name);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static fuzz_files::MemFile file("bvhtok-fuzz-gltf");
  file.write(data, size);
  const bvhtok::Expected<bvhtok::GltfCharacter> c = bvhtok::read_gltf_character(file.path());
  if (!c) {
    fuzz_check::check_error(c.error(), file.path(), "read_gltf_character");
    return 0;
  }
  check(*c);
  return 0;
}
