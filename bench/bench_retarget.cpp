// bench_retarget: retargeting a 60 s clip of the synthesised GENEA 2022 skeleton (83 joints, 30 fps,
// smooth SYNTHETIC motion from a fixed seed) onto the Trinity skeleton of the demo takes and onto the
// real CMU skeleton (data/skeletons/cmu_01_01_rest.bvh, its OFFSETs as the rest pose), on one
// thread, best of 3 (goal: under 1 s each, joint matching included); then the round trip
// GENEA -> CMU -> GENEA: the angle between the original and the returned world bone directions,
// per body part, over the bones both skeletons carry, for the synthetic clip and for real motion (the demo take,
// a gesture model's output on the Trinity skeleton, first put onto the GENEA skeleton).
//
//   cmake --build build --target bench_retarget && ./build/bench/bench_retarget
#include <cstdio>
#include <map>
#include <string>

#include "bench_support.hpp"
#include "bvhtok/skeleton/bvh_reader.hpp"
#include "bvhtok/skeleton/retarget.hpp"

namespace {

using namespace bench;

constexpr std::uint64_t kSeed = 20221217;
constexpr double kFps = 30.0;
constexpr int kSeconds = 60;

bvhtok::Bvh rest_skeleton(const std::string& path) {
  bvhtok::Expected<bvhtok::Bvh> bvh = bvhtok::read_bvh(path);
  if (!bvh) die(bvh.error().to_string());
  bvh->frames = 0;
  bvh->values.clear();
  return std::move(bvh).value();
}

bvhtok::Bvh retargeted(const bvhtok::Bvh& source, const bvhtok::Bvh& target, bvhtok::RetargetReport* report = nullptr) {
  bvhtok::Expected<bvhtok::JointMap> map = bvhtok::match_joints(source.skeleton, target.skeleton);
  if (!map) die(map.error().to_string());
  bvhtok::Expected<bvhtok::Bvh> out = bvhtok::retarget(source, target, *map, report);
  if (!out) die(out.error().to_string());
  return std::move(out).value();
}

// "torso" (spine, neck, head, root), "arms" (shoulder to wrist), "hands" (fingers), "legs".
std::string body_part(const std::string& joint) {
  for (const char* finger : {"thumb", "index", "middle", "ring", "pinky"})
    if (joint.find(finger) != std::string::npos) return "hands";
  for (const char* arm : {"shoulder", "arm", "wrist"})
    if (joint.find(arm) != std::string::npos) return "arms";
  for (const char* leg : {"leg", "foot", "toe"})
    if (joint.find(leg) != std::string::npos) return "legs";
  return "torso";
}

// A -> CMU -> A for `clip` (on the GENEA skeleton): per body part the mean of the bones' mean angles and the
// largest angle between the clip's world bone directions and the returned clip's.
void round_trip(Report& report, const std::string& key, const std::string& what, const bvhtok::Bvh& clip, const bvhtok::Bvh& cmu,
                bvhtok::RetargetReport* there) {
  bvhtok::RetargetReport out_report, back_report;
  const bvhtok::Bvh on_cmu = retargeted(clip, cmu, &out_report);
  bvhtok::Bvh rest = clip;
  rest.frames = 0;
  rest.values.clear();
  const bvhtok::Bvh back = retargeted(on_cmu, rest, &back_report);
  bvhtok::JointMap same;
  for (const auto& pair : back_report.map.pairs) same.pairs.emplace_back(pair.first, pair.first);
  std::map<std::string, std::pair<double, double>> parts;  // mean of the bones' means, max
  std::map<std::string, int> counts;
  for (const bvhtok::BoneDirectionError& b : bvhtok::bone_direction_errors(clip, back, same)) {
    auto& [mean, max] = parts[body_part(b.joint)];
    mean += b.mean_degrees;
    max = std::max(max, b.max_degrees);
    ++counts[body_part(b.joint)];
  }
  for (auto& [part, value] : parts) {
    report.add({key + "_" + part + "_mean_degrees", what + " round trip, " + part + " (" + std::to_string(counts[part]) + " bones): mean",
                value.first / counts[part], "deg", Goal::Info, 0});
    report.add({key + "_" + part + "_max_degrees", what + " round trip, " + part + ": max", value.second, "deg", Goal::Info, 0});
  }
  if (there) *there = out_report;
}

int run_benchmarks() {
  Report report;
  Rng rng(kSeed);
  const int frames = static_cast<int>(kSeconds * kFps);
  const bvhtok::Bvh clip = synthetic_clip(rng, frames, kFps);
  const bvhtok::Bvh trinity = rest_skeleton(std::string(BVHTOK_REPO_DATA) + "/takes/trn/bvh/demo_000.bvh");
  bvhtok::Expected<bvhtok::Bvh> take = bvhtok::read_bvh(std::string(BVHTOK_REPO_DATA) + "/takes/trn/bvh/demo_000.bvh");
  if (!take) die(take.error().to_string());
  const bvhtok::Bvh trinity_take = std::move(take).value();
  const bvhtok::Bvh cmu = rest_skeleton(std::string(BVHTOK_REPO_DATA) + "/skeletons/cmu_01_01_rest.bvh");
  const double load = load_average();
  std::printf("bench_retarget: synthetic GENEA skeleton (%d joints), %d frames (%d s at %g fps) onto Trinity (%d joints) and "
              "CMU (%d joints); cpu: %s; single-threaded; load average %.2f%s\n",
              kGeneaJointCount, frames, kSeconds, kFps, trinity.skeleton.joint_count(), cmu.skeleton.joint_count(),
              cpu_name().c_str(), load, load >= 1.0 ? " (other work running: figures may be noisy)" : "");
  report.fact("frames", std::to_string(frames));
  report.fact("seed", std::to_string(kSeed));

  for (const auto& [name, target] : std::vector<std::pair<std::string, const bvhtok::Bvh*>>{{"trinity", &trinity}, {"cmu", &cmu}}) {
    std::fprintf(stderr, "bench_retarget: onto %s (best of 3)...\n", name.c_str());
    bvhtok::Bvh out;
    const Timing t = best_of(3, [&] { out = retargeted(clip, *target); }, [&] { out = bvhtok::Bvh{}; });
    report.add({"retarget_" + name + "_seconds", "retarget 60 s of 83 joints onto " + name, t.seconds, "s", Goal::AtMost, 1.0}, &t);
  }

  std::fprintf(stderr, "bench_retarget: round trip GENEA -> CMU -> GENEA (synthetic motion)...\n");
  bvhtok::Bvh genea_rest = clip;
  genea_rest.frames = 0;
  genea_rest.values.clear();
  bvhtok::RetargetReport there;
  round_trip(report, "round_trip", "synthetic", clip, cmu, &there);
  // Real motion on the TWH/GENEA skeleton: the demo take (a gesture model's output, Trinity skeleton) put onto it.
  std::fprintf(stderr, "bench_retarget: round trip GENEA -> CMU -> GENEA (real motion: demo_000 on GENEA's skeleton)...\n");
  const bvhtok::Bvh real = retargeted(trinity_take, genea_rest);
  round_trip(report, "real_round_trip", "real demo_000", real, cmu, nullptr);
  report.fact("cmu_mapped_joints", std::to_string(there.map.pairs.size()));
  report.print();
  return report.all_pass() ? 0 : 1;
}

}  // namespace

int main() {
  try {
    return run_benchmarks();
  } catch (const BenchError& e) {
    std::fprintf(stderr, "bench_retarget: %s\n", e.what());
    return 1;
  }
}
