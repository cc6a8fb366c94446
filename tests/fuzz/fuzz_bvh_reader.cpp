// libFuzzer harness for the BVH reader (skeleton/src/bvh_reader.cpp) and what runs on its output.
// Build and run with scripts/fuzz.sh; seeds are in tests/fuzz/seeds/, the dictionary in tests/fuzz/bvh.dict.
//
// Per input:
//   1. parse_bvh with default options, and again in strict mode with an on_warning callback. Strict
//      mode only turns the Frames:/rows mismatch warning into an error, so a strict success implies
//      a default success with the same structure (checked).
//   2. On success: format_bvh, then parse the text again; it must parse and keep the frame count,
//      channel count and node count. Values are not compared (the writer rounds to 6 decimals).
//   3. On success, with bounded work: forward_kinematics(bvh), and select_joints with a subset made
//      of the first joint's name only (its errors are ignored).
// Any violated check prints what differed and aborts, which libFuzzer reports as a crash.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/skeleton/bvh_writer.hpp"
#include "bvhtok/skeleton/forward_kinematics.hpp"
#include "bvhtok/skeleton/joint_subset.hpp"
#include "fuzz_check.hpp"

namespace {

// frames x nodes above which FK and select_joints are skipped, so each input stays fast (frames is
// bounded by the input size: a hierarchy with no channels reads as 0 frames).
constexpr long long kMaxPoseWork = 100000;
// frames x (channels + 1) above which format_bvh (and the re-parse) is skipped: the text it writes
// has about that many numbers and line breaks.
constexpr long long kMaxFormatWork = 1000000;

using fuzz_check::fail;

std::string shape(const bvhtok::Bvh& bvh) {
  return "frames=" + std::to_string(bvh.frames) + " channels=" + std::to_string(bvh.skeleton.channel_count()) +
         " nodes=" + std::to_string(bvh.skeleton.size()) + " values=" + std::to_string(bvh.values.size());
}

bool same_shape(const bvhtok::Bvh& a, const bvhtok::Bvh& b) {
  return a.frames == b.frames && a.skeleton.channel_count() == b.skeleton.channel_count() &&
         a.skeleton.size() == b.skeleton.size();
}

void check_round_trip(const bvhtok::Bvh& bvh) {
  const long long frames = bvh.frames;
  if (frames * (bvh.skeleton.channel_count() + 1LL) > kMaxFormatWork) return;
  const std::string text = bvhtok::format_bvh(bvh);
  const bvhtok::Expected<bvhtok::Bvh> again = bvhtok::parse_bvh(text, "fuzz-roundtrip.bvh");
  if (!again) fail("format_bvh output does not parse again", again.error().to_string() + "\n--- text ---\n" + text);
  if (!same_shape(bvh, *again))
    fail("format_bvh output parses to a different shape",
         "original: " + shape(bvh) + "\nre-parsed: " + shape(*again) + "\n--- text ---\n" + text);
}

void exercise(const bvhtok::Bvh& bvh) {
  // Parsing guarantees one value per channel per frame; everything downstream relies on it.
  if (bvh.values.size() != static_cast<std::size_t>(bvh.frames) * static_cast<std::size_t>(bvh.skeleton.channel_count()))
    fail("values.size() != frames * channel_count", shape(bvh));

  check_round_trip(bvh);

  const long long work = static_cast<long long>(bvh.frames) * bvh.skeleton.size();
  if (work > kMaxPoseWork) return;

  const bvhtok::WorldPoses world = bvhtok::forward_kinematics(bvh);
  if (world.frames != bvh.frames || world.nodes != bvh.skeleton.size() ||
      world.positions.size() != static_cast<std::size_t>(work) || world.rotations.size() != static_cast<std::size_t>(work))
    fail("forward_kinematics result has the wrong size", shape(bvh));

  for (const bvhtok::Joint& joint : bvh.skeleton.nodes()) {
    if (joint.end_site) continue;
    bvhtok::JointSubset subset{"fuzz-first-joint", {joint.name}};
    (void)bvhtok::select_joints(bvh, subset, "fuzz.bvh");  // errors are fine, crashes are not
    break;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);

  const bvhtok::Expected<bvhtok::Bvh> lenient = bvhtok::parse_bvh(text, "fuzz.bvh");

  bvhtok::BvhReadOptions strict_options;
  strict_options.strict = true;
  int warnings = 0;
  strict_options.on_warning = [&warnings](const bvhtok::Error& w) {
    ++warnings;
    (void)w.to_string("warning");  // exercise the diagnostic text
  };
  const bvhtok::Expected<bvhtok::Bvh> strict = bvhtok::parse_bvh(text, "fuzz.bvh", strict_options);

  if (!lenient) fuzz_check::check_error(lenient.error(), "fuzz.bvh", "parse_bvh");
  if (!strict) fuzz_check::check_error(strict.error(), "fuzz.bvh", "parse_bvh (strict)");
  if (strict && !lenient)
    fail("strict parse succeeded but the default parse failed", lenient.error().to_string());
  if (strict && lenient && !same_shape(*strict, *lenient))
    fail("strict and default parses differ", "strict: " + shape(*strict) + "\ndefault: " + shape(*lenient));

  if (lenient) exercise(*lenient);
  return 0;
}
