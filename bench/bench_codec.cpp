// bench_codec: the built-in vqvae codec at paper size against the same model in PyTorch
// (bench/codec_reference.py, Debian's python3-torch), measured in the same run with the same threads:
// training steps/s at batch 32 for W = 256 and 512, tokenize (encode) and decode windows/s, and the
// fraction of the machine's matrix-multiply peak (measured here with torch::mm) that they reach.
// Where the processor has bfloat16 instructions, also the same figures with `precision: bf16` (mixed
// precision) against float32's of the same run, and bf16 training with the encoder rounding
// stochastically (training.stochastic_rounding: true) beside it: what stochastic rounding costs.
// float32 and bfloat16 run in turns in this process, so that the machine's drift falls on both alike.
// Usage: bench_codec [--threads N] [--python /usr/bin/python3] [--steps 10] [--warmup 30] [--windows 1024] [--repeats 7]
#include <torch/torch.h>

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <sstream>
#include <string>
#include <thread>

#include "bench_support.hpp"
#include "bvhtok/base/cpu_features.hpp"
#include "bvhtok/codec/codecs.hpp"
#include "networks.hpp"

using namespace bench;

namespace {

struct Options {
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::string python = "/usr/bin/python3";
  std::string reference = BVHTOK_CODEC_REFERENCE;
  long steps = 10;   // timed training steps per turn (kTrainTurns turns), and the reference's timed steps
  // Untimed training steps first, here and in the reference: until then the heaps still grow, and a
  // float32 step touches ~90 fresh pages (about 1 ms at ~12 us each) that a long run no longer does.
  long warmup = 30;
  int windows = 1024;
  int repeats = 7;  // timed runs of encode and decode (the fastest counts), here and in the reference
};

constexpr int kFrames = 64, kFeatures = 108, kCodebook = 128, kBatch = 32;  // GENEA upper body, the paper's |V|
constexpr int kTrainTurns = 4;  // turns of timed training steps, precisions alternating

// GFLOP of one window through the encoder and through the decoder (2 x the multiply-adds of every
// convolution; the quantizer's few are left out).
double encoder_gflop(int width) {
  const double w = width, p = kFeatures, d = 128, residual = 3 * (w * w * 3 + w * w);
  return 2 * (p * w * 3 * 64 + w * w * 4 * 32 + residual * 32 + w * w * 4 * 16 + residual * 16 + w * d * 3 * 16) / 1e9;
}
double decoder_gflop(int width) {
  const double w = width, p = kFeatures, d = 128, residual = 3 * (w * w * 3 + w * w);
  return 2 * (d * w * 3 * 16 + residual * 16 + w * w * 3 * 32 + residual * 32 + w * w * 3 * 64 * 2 + w * p * 3 * 64) / 1e9;
}

// GFLOP/s of the faster of `run` (after one warm-up call) over four calls doing `gflop` each.
template <class Run>
double best_gflops(double gflop, Run&& run) {
  run();
  double best = 0;
  for (int i = 0; i < 4; ++i) {
    const double start = now_seconds();
    run();
    best = std::max(best, gflop / (now_seconds() - start));
  }
  return best;
}

// The machine's float32 matrix-multiply peak as libtorch reaches it: OpenBLAS sgemm (torch::mm,
// 2048^3) and oneDNN's GEMM (a 1x1 convolution, 1024 -> 1024 channels over 64 x 256 positions).
struct Peak {
  double sgemm = 0, onednn = 0;
  double best() const { return std::max(sgemm, onednn); }
};
Peak matmul_peak() {
  torch::InferenceMode inference;
  Peak p;
  const torch::Tensor a = torch::randn({2048, 2048}), b = torch::randn({2048, 2048});
  p.sgemm = best_gflops(2.0 * 2048 * 2048 * 2048 / 1e9, [&] { (void)torch::mm(a, b); });
  const torch::Tensor x = torch::randn({128, 1024, 128}), w = torch::randn({1024, 1024, 1});
  p.onednn = best_gflops(2.0 * 128 * 128 * 1024 * 1024 / 1e9, [&] { (void)torch::conv1d(x, w); });
  return p;
}

// GFLOP per window that the compiled inference passes actually run (Winograd needs fewer
// multiply-adds than the direct count above).
struct Executed {
  double encode = 0, decode = 0;
};
Executed executed_gflop(int width) {
  bvhtok::codec::NetworkConfig config;
  config.width = width;
  bvhtok::codec::Encoder encoder(config, kFeatures);
  bvhtok::codec::Decoder decoder(config, kFeatures);
  encoder->eval();
  decoder->eval();
  if (!encoder->program() || !decoder->program()) die("the codec's inference passes did not compile");
  return {2.0 * static_cast<double>(encoder->program()->multiply_adds(kFrames)) / 1e9,
          2.0 * static_cast<double>(decoder->program()->multiply_adds(kFrames / 4)) / 1e9};
}

struct Rates {
  double train = 0, encode = 0, decode = 0;
  Timing train_timing, encode_timing, decode_timing;  // bvhtok's: with the page faults of the timed runs
};

// One codec of the bench in `precision` (fp32 or bf16, the codec config's), with its training data and
// the windows it tokenizes and decodes.
struct Subject {
  std::unique_ptr<bvhtok::Codec> codec;
  torch::Tensor data, windows;
  bvhtok::TensorView train_view, windows_view;
  bvhtok::Tensor tokens;
  long steps_done = 0;
  Rates rates;
};

// `precision` "bf16-stochastic": bf16 with the encoder's training pass rounding stochastically
// (training.stochastic_rounding: true).
Subject make_subject(int width, const Options& o, const std::string& precision) {
  const bool stochastic = precision == "bf16-stochastic";
  const std::string yaml = "precision: " + std::string(stochastic ? "bf16" : precision) + "\nnetwork: {width: " + std::to_string(width) +
                           "}\nvq: {codebook_size: " + std::to_string(kCodebook) + "}\ntraining: {batch_size: " + std::to_string(kBatch) +
                           (stochastic ? ", stochastic_rounding: true" : "") + "}\n";
  bvhtok::Expected<std::unique_ptr<bvhtok::Codec>> made = bvhtok::codec::create_codec("vqvae", yaml, kFrames, kFeatures);
  if (!made) die(made.error().to_string());
  Subject s;
  s.codec = std::move(*made);
  s.data = torch::randn({512, kFrames, kFeatures});
  s.train_view.shape = {512, kFrames, kFeatures};
  s.train_view.data = s.data.data_ptr<float>();
  s.windows = torch::randn({o.windows, kFrames, kFeatures});
  s.windows_view.shape = {o.windows, kFrames, kFeatures};
  s.windows_view.data = s.windows.data_ptr<float>();
  return s;
}

// Trains `untimed` + `steps` more steps of the subject's run in one training call; returns the time
// and page faults of the last `steps` (from the progress report of the step before them). The untimed
// first steps of a call are those in which it starts its thread ranks and their heaps take shape.
Timing train_more(Subject& s, const Options& o, long steps, long untimed = 0) {
  bvhtok::TrainOptions options;
  options.threads = static_cast<unsigned>(o.threads);
  options.steps = s.steps_done + untimed + steps;  // the timed steps continue the same run
  const long timed_from = s.steps_done + untimed;
  long faults = minor_faults();
  double start = now_seconds();
  const auto progress = [&](const bvhtok::CodecTrainProgress& p) {
    if (p.step != timed_from) return;
    faults = minor_faults();
    start = now_seconds();
  };
  if (bvhtok::Status st = s.codec->train({s.train_view, {}}, options, progress); !st) die(st.error().to_string());
  s.steps_done += untimed + steps;
  return {now_seconds() - start, minor_faults() - faults};
}

// Times `run` once; keeps it in `best` when faster.
template <class Run>
void keep_faster(Timing& best, Run&& run) {
  const long faults = minor_faults();
  const double start = now_seconds();
  run();
  const double seconds = now_seconds() - start;
  if (seconds < best.seconds) best = {seconds, minor_faults() - faults};
}

// The codec in each of `precisions`, measured in turns so that a drift of the machine's speed (up
// to 15 % between minutes on these VMs) falls on every precision alike:
// - training: o.warmup untimed steps each, then kTrainTurns turns of 2 untimed and o.steps timed
//   steps each (each turn one training call); the rate is over all turns' timed steps (as the
//   reference's one run of o.steps after o.warmup untimed steps, no choosing);
// - encode and decode: a warm-up each, then o.repeats turns; the fastest run counts (the reference
//   does the same): the least disturbed by the rest of a shared machine.
std::vector<Rates> measure_cpp(int width, const Options& o, const std::vector<std::string>& precisions) {
  std::vector<Subject> subjects;
  for (const std::string& precision : precisions) subjects.push_back(make_subject(width, o, precision));
  for (Subject& s : subjects) train_more(s, o, o.warmup);
  for (int turn = 0; turn < kTrainTurns; ++turn)
    for (Subject& s : subjects) {
      const Timing t = train_more(s, o, o.steps, 2);
      s.rates.train_timing.seconds = (turn == 0 ? 0 : s.rates.train_timing.seconds) + t.seconds;
      s.rates.train_timing.faults = (turn == 0 ? 0 : s.rates.train_timing.faults) + t.faults;
    }
  for (Subject& s : subjects) {
    bvhtok::Expected<bvhtok::Tensor> tokens = s.codec->encode(s.windows_view);
    if (!tokens) die(tokens.error().to_string());
    s.tokens = std::move(*tokens);
    (void)s.codec->decode(s.tokens.view());
  }
  for (int i = 0; i < o.repeats; ++i)
    for (Subject& s : subjects) {
      keep_faster(s.rates.encode_timing, [&] { (void)s.codec->encode(s.windows_view); });
      keep_faster(s.rates.decode_timing, [&] { (void)s.codec->decode(s.tokens.view()); });
    }
  std::vector<Rates> out;
  for (Subject& s : subjects) {
    Rates r = s.rates;
    r.train = static_cast<double>(kTrainTurns * o.steps) / r.train_timing.seconds;
    r.encode = o.windows / r.encode_timing.seconds;
    r.decode = o.windows / r.decode_timing.seconds;
    out.push_back(r);
  }
  return out;
}

// A number from the reference's one-line JSON output ("key": value).
double json_number(const std::string& json, const std::string& key) {
  const std::size_t at = json.find("\"" + key + "\":");
  if (at == std::string::npos) die("the PyTorch reference printed no " + key + ": " + json);
  return std::strtod(json.c_str() + at + key.size() + 3, nullptr);
}

// `environment`: extra variables for the reference (e.g. the allocator settings bvhtok uses).
Rates measure_python(int width, const Options& o, const std::string& environment = "") {
  const std::string command = environment + " OMP_WAIT_POLICY=PASSIVE " + o.python + " " + o.reference + " --width " +
                              std::to_string(width) + " --features " + std::to_string(kFeatures) + " --codebook " +
                              std::to_string(kCodebook) + " --batch " + std::to_string(kBatch) + " --threads " +
                              std::to_string(o.threads) + " --steps " + std::to_string(o.steps) + " --warmup " + std::to_string(o.warmup) + " --windows " +
                              std::to_string(o.windows) + " --repeats " + std::to_string(o.repeats);
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) die("cannot run " + command);
  std::string out;
  char buffer[4096];
  std::size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) out.append(buffer, n);
  if (pclose(pipe) != 0) die("the PyTorch reference failed (is python3-torch installed?): " + command + "\n" + out);
  Rates r;
  r.train = json_number(out, "train_steps_per_s");
  r.encode = json_number(out, "encode_windows_per_s");
  r.decode = json_number(out, "decode_windows_per_s");
  return r;
}

}  // namespace

int run(int argc, char** argv);

int main(int argc, char** argv) {
  reexec_with_passive_openmp(argv, true);
  return run_reporting_errors("bench_codec", run, argc, argv);
}

int run(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; i += 2) {
    const std::string flag = argv[i];
    if (i + 1 >= argc) die("flag " + flag + " needs a value");
    const std::string value = argv[i + 1];
    if (flag == "--threads") o.threads = static_cast<int>(count_flag(flag, value, 1, 1024));
    else if (flag == "--python") o.python = value;
    else if (flag == "--steps") o.steps = count_flag(flag, value, 1, 1000000);
    else if (flag == "--warmup") o.warmup = count_flag(flag, value, 1, 1000000);
    else if (flag == "--windows") o.windows = static_cast<int>(count_flag(flag, value, 1, 1 << 20));
    else if (flag == "--repeats") o.repeats = static_cast<int>(count_flag(flag, value, 1, 1000));
    else die("unknown flag " + flag + " (--threads N, --python PATH, --steps N, --warmup N, --windows N, --repeats N)");
  }
  torch::set_num_threads(o.threads);
  Report report;
  report.fact("cpu", cpu_name());
  report.fact("threads", std::to_string(o.threads));
  report.fact("load_average_1min", format_number(load_average()));
  report.fact("model", "vqvae, 64 frames x 108 features (18 joints), code dim 128, |V| 128, batch 32");
  report.fact("bf16", bvhtok::cpu_has_bf16() ? "measured (this processor has bfloat16 instructions)"
                                             : "not measured: this processor has no bfloat16 instructions");
  std::vector<std::pair<std::string, double>> achieved;  // (key, GFLOP/s), compared with the peak at the end
  for (int width : {256, 512}) {
    const std::string w = std::to_string(width);
    // The reference as a user runs it: without the OpenBLAS setting this process has.
    // float32 and (where the processor has it) bfloat16 in turns, in this process.
    const std::vector<Rates> rates =
        measure_cpp(width, o, bvhtok::cpu_has_bf16() ? std::vector<std::string>{"fp32", "bf16", "bf16-stochastic"} : std::vector<std::string>{"fp32"});
    const Rates& cpp = rates[0];
    const Rates python = measure_python(width, o, "env -u OPENBLAS_THREAD_TIMEOUT");
    // The reference again with glibc keeping freed memory in the heap, as bvhtok's codec does
    // (torch_codec.cpp), and OpenBLAS's idle threads sleeping soon, as bvhtok sets it
    // (registry.cpp): how much of the difference those settings explain.
    const Rates tuned = measure_python(
        width, o,
        "GLIBC_TUNABLES=glibc.malloc.mmap_threshold=1073741824:glibc.malloc.trim_threshold=1073741824 "
        "OPENBLAS_THREAD_TIMEOUT=4");
    const double gflop = encoder_gflop(width) + decoder_gflop(width);
    report.add({"w" + w + "_forward_gflop", "W=" + w + ": forward GFLOP per window", gflop, "GFLOP"});
    report.add({"w" + w + "_train_steps_s", "W=" + w + ": training steps/s, bvhtok", cpp.train, "steps/s"}, &cpp.train_timing);
    report.add({"w" + w + "_train_steps_s_python", "  the same in PyTorch", python.train, "steps/s"});
    report.add({"w" + w + "_train_time_ratio", "  time per step, bvhtok / PyTorch", python.train / cpp.train, "x", Goal::AtMost, 1.0});
    report.add({"w" + w + "_train_time_ratio_heap", "  ... / PyTorch with bvhtok's malloc+BLAS env", tuned.train / cpp.train, "x",
                Goal::AtMost, 0.8});  // issue 20: 1.25x PyTorch's steps/s on equal terms
    report.add({"w" + w + "_encode_windows_s", "W=" + w + ": tokenize (encode) windows/s, bvhtok", cpp.encode, "windows/s"},
               &cpp.encode_timing);
    report.add({"w" + w + "_encode_ratio", "  speed vs PyTorch (" + format_number(python.encode) + " windows/s)",
                cpp.encode / python.encode, "x", Goal::AtLeast, 1.2});
    report.add({"w" + w + "_encode_ratio_heap", "  ... vs PyTorch with bvhtok's malloc+BLAS env", cpp.encode / tuned.encode, "x"});
    report.add({"w" + w + "_decode_windows_s", "W=" + w + ": decode windows/s, bvhtok", cpp.decode, "windows/s"},
               &cpp.decode_timing);
    report.add({"w" + w + "_decode_ratio", "  speed vs PyTorch (" + format_number(python.decode) + " windows/s)",
                cpp.decode / python.decode, "x", Goal::AtLeast, 1.2});
    report.add({"w" + w + "_decode_ratio_heap", "  ... vs PyTorch with bvhtok's malloc+BLAS env", cpp.decode / tuned.decode, "x"});
    const double encode_gflops = cpp.encode * encoder_gflop(width), decode_gflops = cpp.decode * decoder_gflop(width);
    report.add({"w" + w + "_encode_gflops", "  encode rate in direct-convolution GFLOP", encode_gflops, "GFLOP/s"});
    report.add({"w" + w + "_decode_gflops", "  decode rate in direct-convolution GFLOP", decode_gflops, "GFLOP/s"});
    const Executed executed = executed_gflop(width);
    report.add({"w" + w + "_encode_executed_gflop", "  encode GFLOP run per window (Winograd)", executed.encode, "GFLOP"});
    report.add({"w" + w + "_decode_executed_gflop", "  decode GFLOP run per window (Winograd)", executed.decode, "GFLOP"});
    achieved.emplace_back("w" + w + "_encode", encode_gflops);
    achieved.emplace_back("w" + w + "_decode", decode_gflops);
    achieved.emplace_back("w" + w + "_encode_executed", cpp.encode * executed.encode);
    achieved.emplace_back("w" + w + "_decode_executed", cpp.decode * executed.decode);
    if (!bvhtok::cpu_has_bf16()) continue;
    // Mixed precision (precision: bf16) against float32 of the same run (issue 20's goals: 1.6x).
    const Rates& bf16 = rates[1];
    report.add({"w" + w + "_train_steps_s_bf16", "W=" + w + ": training steps/s, bvhtok bf16", bf16.train, "steps/s"},
               &bf16.train_timing);
    report.add({"w" + w + "_train_bf16_speedup", "  bf16 speed / fp32's", bf16.train / cpp.train, "x", Goal::AtLeast, 1.6});
    const Rates& stochastic = rates[2];
    report.add({"w" + w + "_train_steps_s_bf16_stochastic", "  the same rounding stochastically (stochastic_rounding: true)",
                stochastic.train, "steps/s"},
               &stochastic.train_timing);
    report.add({"w" + w + "_train_bf16_stochastic_speedup", "    its speed / fp32's", stochastic.train / cpp.train, "x"});
    report.add({"w" + w + "_encode_windows_s_bf16", "W=" + w + ": tokenize windows/s, bvhtok bf16", bf16.encode, "windows/s"},
               &bf16.encode_timing);
    report.add({"w" + w + "_encode_bf16_speedup", "  bf16 speed / fp32's", bf16.encode / cpp.encode, "x", Goal::AtLeast, 1.6});
    report.add({"w" + w + "_decode_windows_s_bf16", "W=" + w + ": decode windows/s, bvhtok bf16", bf16.decode, "windows/s"},
               &bf16.decode_timing);
    report.add({"w" + w + "_decode_bf16_speedup", "  bf16 speed / fp32's", bf16.decode / cpp.decode, "x", Goal::AtLeast, 1.6});
  }
  // After the codec exists, so the peak runs with the same allocator settings (warm pages).
  const Peak measured = matmul_peak();
  report.add({"sgemm_gflops", "float32 GEMM peak, OpenBLAS (torch::mm 2048^3)", measured.sgemm, "GFLOP/s"});
  report.add({"onednn_gemm_gflops", "float32 GEMM peak, oneDNN (1x1 conv, 1024 ch)", measured.onednn, "GFLOP/s"});
  for (const auto& [key, gflops] : achieved)
    report.add({key + "_peak_fraction", key + " rate / the better GEMM peak", gflops / measured.best(), ""});
  report.fact("rates", "direct-convolution rates count the multiply-adds of direct convolution, the executed ones "
                       "those the Winograd passes run (fewer): the machine's actual arithmetic rate");
  report.print();
  return report.all_pass() ? 0 : 1;
}
