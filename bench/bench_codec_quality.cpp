// bench_codec_quality: the tokenizers side by side on real motion, after the same number of training
// steps. The protocol of the tokenizer comparison (issue "Tokenizers past the paper"): each clip is
// cleaned to the upper body (trinity-upper) at 20 fps; its last 20 % of frames is held out; training
// windows of 64 frames every 4 frames from the first 80 %, held-out windows every 10 frames from the
// rest (motion/clip_windows.hpp, TimeSplit). Every codec trains --steps steps on all cores at W = 256
// (the default network) with batch 32, then the held-out and the training windows are encoded and
// decoded: mean geodesic angle (degrees), root-aligned FK position error (cm), codes used and
// perplexity per token stream; for rvq also every prefix of its layers. Training time per step is
// reported against vqvae's of the same run.
// Codecs: vqvae (|V| = 128), rvq (6 x 512), fsq ([5, 5, 5] = 125 codes), parts (arms-torso, vqvae
// |V| = 128 inside; its steps are per part, so it trains 3 x --steps) (--codecs vqvae,rvq,fsq,parts), and
// parts-together (the same, its parts trained at once, each on threads / 3 compute threads).
// Besides all joints, the arm joints' errors (clavicle to hand) are reported alone, and the held-out
// errors of each trained codec encoded and decoded in the other precision (fp32 / bf16).
// Usage: bench_codec_quality [--steps 2200] [--codecs vqvae,rvq,fsq] [--config YAML] [--seed N] [--threads N]
//                            [--precision fp32|bf16] CLIP.bvh [CLIP.bvh ...]
// (--precision bf16: mixed precision, issue 20: held-out error within 3 % of fp32's; --seed shows the spread of runs)
//   (--config replaces every listed codec's config, e.g. --config 'vq: {codebook_size: 4096}')
//   (the closing notes' figures use the three Trinity-skeleton clips of the team's test data:
//    rand_21.bvh, sampled_3_temp100_0k_2.bvh, gen_motion.bvh)
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <thread>

#include "bench_support.hpp"
#include "bvhtok/base/cpu_features.hpp"
#include "bvhtok/codec/codecs.hpp"
#include "bvhtok/motion/clip_windows.hpp"
#include "bvhtok/pipeline/codec_eval.hpp"
#include "bvhtok/pipeline/codec_model.hpp"
#include "bvhtok/skeleton/body_part.hpp"

using namespace bench;

namespace {

bvhtok::TensorView view_of(const std::vector<float>& v, std::size_t n, int frames, int features) {
  bvhtok::TensorView t;
  t.shape = {static_cast<std::int64_t>(n), frames, features};
  t.data = v.data();
  return t;
}

// The config each codec of the comparison is measured with.
std::string config_of(const std::string& name) {
  if (name == "vqvae") return "vq: {codebook_size: 128}\n";
  if (name == "fsq") return "fsq: {levels: [5, 5, 5]}\n";
  if (name == "parts") return "inner: vqvae\ninner_config: {vq: {codebook_size: 128}}\n";  // vqvae |V| = 128 per part
  if (name == "parts-together") return config_of("parts") + "training: together\n";       // every part at once
  return "";  // rvq: 6 x 512; others: their defaults
}

// The registered codec an entry of --codecs names.
std::string codec_of(const std::string& name) { return name == "parts-together" ? "parts" : name; }

// The errors of one set of windows decoded from the first `streams` streams (-1: all), as report lines.
void report_errors(Report& report, const std::string& key, const std::string& label, const bvhtok::ModelFile& model,
                   const bvhtok::Codec& codec, const std::vector<float>& windows, int streams, bool usage) {
  bvhtok::Expected<bvhtok::CodecEvaluation> e = bvhtok::evaluate_codec_on_windows(model, codec, windows, streams);
  if (!e) die(e.error().to_string());
  report.add({key + "_degrees", label + ": mean geodesic angle", e->mean_angle_degrees, "deg"});
  report.add({key + "_cm", label + ": root-aligned FK position error", e->mean_position_cm, "cm"});
  double arm_degrees = 0, arm_cm = 0;
  int arms = 0;
  for (std::size_t j = 0; j < e->joints.size(); ++j) {
    const bvhtok::BodyPart part = bvhtok::body_part_of_name(e->joints[j]);
    if (part != bvhtok::BodyPart::Clavicle && part != bvhtok::BodyPart::UpperArm && part != bvhtok::BodyPart::Forearm &&
        part != bvhtok::BodyPart::Hand && part != bvhtok::BodyPart::Finger)
      continue;
    arm_degrees += e->angle_degrees[j];
    arm_cm += e->position_cm[j];
    ++arms;
  }
  if (arms > 0) {
    report.add({key + "_arms_degrees", label + ": arm joints' mean geodesic angle", arm_degrees / arms, "deg"});
    report.add({key + "_arms_cm", label + ": arm joints' FK position error", arm_cm / arms, "cm"});
  }
  if (!usage) return;
  for (std::size_t s = 0; s < e->streams.size(); ++s) {
    const bvhtok::CodecEvaluation::Stream& st = e->streams[s];
    const std::string k = key + "_stream" + std::to_string(s + 1);
    const std::string what = label + ": " + st.stream.name + " (" + std::to_string(st.stream.codebook_size) + " codes)";
    report.add({k + "_codes_used", what + " codes used", static_cast<double>(st.codes_used), "codes"});
    report.add({k + "_perplexity", what + " perplexity", st.perplexity, ""});
  }
}

// The held-out errors of the trained codec when encoded and decoded in the other precision (fp32 for a
// bf16-trained codec, bf16 for an fp32-trained one where the processor has it): how much of the two
// precisions' difference comes from inference rather than from training. Leaves `trained_in` set.
void report_other_inference(Report& report, const std::string& key, const bvhtok::ModelFile& model, bvhtok::Codec& codec,
                            bvhtok::Precision trained_in, const std::vector<float>& heldout) {
  const bvhtok::Precision other =
      trained_in == bvhtok::Precision::Float32 ? bvhtok::Precision::BFloat16 : bvhtok::Precision::Float32;
  if (other == bvhtok::Precision::BFloat16 && !bvhtok::cpu_has_bf16()) return;
  if (bvhtok::Status s = codec.set_precision(other); !s) die(s.error().to_string());
  const std::string name = bvhtok::precision_name(other);
  report_errors(report, key + "_heldout_" + name + "_inference", "  held out, " + name + " inference", model, codec,
                heldout, -1, false);
  if (bvhtok::Status s = codec.set_precision(trained_in); !s) die(s.error().to_string());
}

}  // namespace

int run(int argc, char** argv);

int main(int argc, char** argv) {
  reexec_with_passive_openmp(argv, true);
  return run_reporting_errors("bench_codec_quality", run, argc, argv);
}

int run(int argc, char** argv) {
  long steps = 2200;
  unsigned seed = 0, threads = std::max(1u, std::thread::hardware_concurrency());
  std::string precision = "fp32";  // --precision: every codec's (set_precision), fp32 or bf16
  std::string config_override;  // --config YAML: replaces every codec's config (for experiments)
  std::vector<std::string> codecs = {"vqvae", "rvq", "fsq"}, clips;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--steps" && i + 1 < argc) steps = count_flag(a, argv[++i], 1, 10000000);
    else if (a == "--config" && i + 1 < argc) config_override = argv[++i];
    else if (a == "--seed" && i + 1 < argc) seed = static_cast<unsigned>(std::atol(argv[++i]));
    else if (a == "--threads" && i + 1 < argc) threads = static_cast<unsigned>(count_flag(a, argv[++i], 1, 1024));
    else if (a == "--precision" && i + 1 < argc) precision = argv[++i];
    else if (a == "--codecs" && i + 1 < argc) {
      codecs.clear();
      std::stringstream list(argv[++i]);
      for (std::string c; std::getline(list, c, ',');) codecs.push_back(c);
    } else clips.push_back(a);
  }
  if (clips.empty() || steps < 1) {
    std::fprintf(stderr, "usage: bench_codec_quality [--steps 2200] [--codecs vqvae,rvq,fsq] [--config YAML] [--seed N] [--threads N]\n"
                         "                           [--precision fp32|bf16] CLIP.bvh [CLIP.bvh ...]\n");
    return 2;
  }
  bvhtok::DatasetOptions options;
  options.joints = *bvhtok::joint_subset_preset("trinity-upper");
  bvhtok::Expected<bvhtok::DatasetWindows> w = bvhtok::windows_from_clips(clips, options, bvhtok::TimeSplit{});
  if (!w) die(w.error().to_string());
  if (w->validation_count == 0) die("no clip is long enough for a held-out window (its last 20 % must hold 64 frames)");
  const bvhtok::Expected<bvhtok::Precision> arithmetic = bvhtok::parse_precision(precision);
  if (!arithmetic) die(arithmetic.error().message);

  Report report;
  report.fact("cpu", cpu_name());
  report.fact("threads", std::to_string(threads));
  report.fact("clips", std::to_string(clips.size()));
  report.fact("windows", std::to_string(w->train_count) + " train (every 4 frames of each clip's first 80 %), " +
                             std::to_string(w->validation_count) + " held out (every 10 frames of its last 20 %)");
  report.fact("steps", std::to_string(steps));
  report.fact("seed", std::to_string(seed));
  report.fact("precision", precision);
  double reference_seconds_per_step = 0;
  for (const std::string& name : codecs) {
    bvhtok::CodecShape shape{w->frames, w->features, w->joints, {}};
    shape.create_codec = [](const std::string& inner, const std::string& yaml, const bvhtok::CodecShape& s) {
      return bvhtok::codec::create_codec(inner, yaml, s);
    };
    bvhtok::Expected<std::unique_ptr<bvhtok::Codec>> made = bvhtok::codec::create_codec(codec_of(name), config_override.empty() ? config_of(name) : config_override, shape);
    if (!made) die(made.error().to_string());
    bvhtok::Codec& codec = **made;
    if (bvhtok::Status s = codec.set_precision(*arithmetic); !s) die(s.error().to_string());
    bvhtok::TrainOptions train;
    train.threads = threads;
    train.steps = steps;
    train.seed = seed;
    const double start = now_seconds();
    if (bvhtok::Status s = codec.train({view_of(w->train, w->train_count, w->frames, w->features),
                                        view_of(w->validation, w->validation_count, w->frames, w->features)},
                                       train, {});
        !s)
      die(s.error().to_string());
    const double per_step = (now_seconds() - start) / static_cast<double>(steps);
    if (reference_seconds_per_step == 0) reference_seconds_per_step = per_step;
    const bvhtok::ModelFile model = bvhtok::describe_model(codec.name(), codec, *w);
    const std::string k = name;
    report.add({k + "_ms_per_step", name + " (" + bvhtok::describe_streams(codec.streams()) + "): training time per step",
                per_step * 1e3, "ms"});
    report.add({k + "_step_time_ratio", "  its time per step / " + codecs.front() + "'s", per_step / reference_seconds_per_step, "x"});
    report_errors(report, k + "_heldout", "  held out", model, codec, w->validation, -1, true);
    report_errors(report, k + "_train", "  training windows", model, codec, w->train, -1, true);
    report_other_inference(report, k, model, codec, *arithmetic, w->validation);
    const int stream_count = static_cast<int>(codec.streams().size());
    if (codec.decodes_stream_prefixes())
      for (int s = 1; s < stream_count; ++s) {
        const std::string prefix = std::to_string(s);
        report_errors(report, k + "_prefix" + prefix + "_heldout", "  first " + prefix + " streams, held out", model, codec,
                      w->validation, s, false);
        report_errors(report, k + "_prefix" + prefix + "_train", "  first " + prefix + " streams, training windows", model, codec,
                      w->train, s, false);
      }
  }
  report.print();
  return 0;
}
