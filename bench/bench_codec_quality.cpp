// bench_codec_quality: reconstruction quality of the built-in codecs on real motion after a fixed
// training time. Windows of 64 frames (step 10) from every clip, upper body (trinity-upper) at
// 20 fps; every 5th window (20 %) is held out. Each codec (vqvae with |V| = 128, fsq with levels
// [5, 5, 5] = 125 codes; otherwise the default config, W = 256) trains for --seconds on all cores,
// then the held-out windows are encoded and decoded: mean geodesic angle (degrees), root-aligned FK
// position error (cm), codes used and perplexity.
// Usage: bench_codec_quality [--seconds 600] [--codecs vqvae,fsq] CLIP.bvh [CLIP.bvh ...]
//   (the closing note's figures used the three Trinity-skeleton clips of the team's test data:
//    rand_21.bvh, sampled_3_temp100_0k_2.bvh, gen_motion.bvh)
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <thread>

#include "bench_support.hpp"
#include "bvhtok/codec/codecs.hpp"
#include "bvhtok/motion/clip_windows.hpp"
#include "bvhtok/pipeline/codec_eval.hpp"

using namespace bench;

namespace {

bvhtok::TensorView view_of(const std::vector<float>& v, std::size_t n, int frames, int features) {
  bvhtok::TensorView t;
  t.shape = {static_cast<std::int64_t>(n), frames, features};
  t.data = v.data();
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  if (!std::getenv("OMP_WAIT_POLICY")) {  // libgomp reads it at load time: re-run with it set
    setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
    execv("/proc/self/exe", argv);
  }
  double seconds = 600;
  std::vector<std::string> codecs = {"vqvae", "fsq"}, clips;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--seconds" && i + 1 < argc) seconds = std::atof(argv[++i]);
    else if (a == "--codecs" && i + 1 < argc) {
      codecs.clear();
      std::stringstream list(argv[++i]);
      for (std::string c; std::getline(list, c, ',');) codecs.push_back(c);
    } else clips.push_back(a);
  }
  if (clips.empty()) {
    std::fprintf(stderr, "usage: bench_codec_quality [--seconds 600] [--codecs vqvae,fsq] CLIP.bvh [CLIP.bvh ...]\n");
    return 2;
  }
  bvhtok::DatasetOptions options;
  options.joints = *bvhtok::joint_subset_preset("trinity-upper");
  bvhtok::Expected<bvhtok::DatasetWindows> w = bvhtok::windows_from_clips(clips, options, 5);
  if (!w) die(w.error().to_string());
  const unsigned threads = std::max(1u, std::thread::hardware_concurrency());

  Report report;
  report.fact("cpu", cpu_name());
  report.fact("threads", std::to_string(threads));
  report.fact("clips", std::to_string(clips.size()));
  report.fact("windows", std::to_string(w->train_count) + " train, " + std::to_string(w->validation_count) + " held out");
  report.fact("training_seconds", format_number(seconds));
  for (const std::string& name : codecs) {
    const std::string yaml = name == "fsq" ? "fsq: {levels: [5, 5, 5]}\n" : "vq: {codebook_size: 128}\n";
    bvhtok::Expected<std::unique_ptr<bvhtok::Codec>> made = bvhtok::codec::create_codec(name, yaml, w->frames, w->features);
    if (!made) die(made.error().to_string());
    bvhtok::Codec& codec = **made;
    bvhtok::TrainOptions train;
    train.threads = threads;
    train.steps = 0;
    const double start = now_seconds();
    // Train in rounds of 100 steps until the time is spent: each round continues the same run.
    // The warm-up length is fixed by the first round (a tenth of it), like any run of 100 steps.
    double validation = -1;
    while (now_seconds() - start < seconds) {
      train.steps += 100;
      if (bvhtok::Status s = codec.train({view_of(w->train, w->train_count, w->frames, w->features),
                                          view_of(w->validation, w->validation_count, w->frames, w->features)},
                                         train, [&](const bvhtok::CodecTrainProgress& p) {
                                           if (p.validation_reconstruction >= 0) validation = p.validation_reconstruction;
                                         });
          !s)
        die(s.error().to_string());
    }
    const double elapsed = now_seconds() - start;
    bvhtok::ModelFile model;
    model.codec = name;
    model.window_frames = w->frames;
    model.feature_size = w->features;
    model.joints = w->joints;
    model.skeleton_bvh = w->skeleton_bvh;
    model.mean = w->mean;
    model.std = w->std;
    bvhtok::Expected<bvhtok::CodecEvaluation> held_out = bvhtok::evaluate_codec_on_windows(model, codec, w->validation);
    bvhtok::Expected<bvhtok::CodecEvaluation> trained = bvhtok::evaluate_codec_on_windows(model, codec, w->train);
    if (!held_out || !trained) die("evaluation failed");
    const std::string k = name + "_";
    report.add({k + "steps", name + " (" + std::to_string(codec.codebook_size()) + " codes): steps trained",
                static_cast<double>(codec.trained_steps()), "steps"});
    report.add({k + "seconds", "  training time", elapsed, "s"});
    report.add({k + "val_loss", "  held-out reconstruction loss (L1 / variance)", validation, ""});
    report.add({k + "heldout_degrees", "  held-out mean geodesic angle", held_out->mean_angle_degrees, "deg"});
    report.add({k + "heldout_cm", "  held-out root-aligned FK position error", held_out->mean_position_cm, "cm"});
    report.add({k + "heldout_codes_used", "  held-out codes used", static_cast<double>(held_out->codes_used), "codes"});
    report.add({k + "heldout_perplexity", "  held-out perplexity", held_out->perplexity, ""});
    report.add({k + "train_degrees", "  training windows: mean geodesic angle", trained->mean_angle_degrees, "deg"});
    report.add({k + "train_cm", "  training windows: FK position error", trained->mean_position_cm, "cm"});
    report.add({k + "train_codes_used", "  training windows: codes used", static_cast<double>(trained->codes_used), "codes"});
    report.add({k + "train_perplexity", "  training windows: perplexity", trained->perplexity, ""});
  }
  report.print();
  return 0;
}
