// Data-parallel codec training over c10d/Gloo on loopback, through the bvhtok program: 2 ranks give
// the weights of 1 rank with the same whole batch and seed; the ranks' codebooks stay identical
// through dead-code resets (training checks it and fails otherwise); a checkpoint resumes with
// another number of ranks; a rank that dies or never connects ends the job with an error, in time.
#include <torch/torch.h>
#undef CHECK

#include <doctest/doctest.h>

#include <chrono>
#include <cmath>
#include <sstream>

#include "bvhtok/codec/codec_config.hpp"
#include "bvhtok/pipeline/model_file.hpp"
#include "bvhtok/base/files.hpp"
#include "test_support.hpp"
#include "torch_codec.hpp"  // codec/src

using namespace bvhtok;

namespace {

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// The parameters and buffers of a model file's vqvae state, by name.
std::map<std::string, torch::Tensor> weights(const std::string& path) {
  Expected<ModelFile> model = read_model_file(path);
  REQUIRE_MESSAGE(model.ok(), (model ? "" : model.error().to_string()));
  Expected<codec::CodecConfig> config = codec::parse_codec_config(model->codec_config, "vq", model->window_frames, model->feature_size);
  REQUIRE(config.ok());
  codec::VqVae net(*config, model->feature_size);
  std::istringstream state(model->state);
  torch::serialize::InputArchive archive;
  archive.load_from(state);
  net->load(archive);
  std::map<std::string, torch::Tensor> out;
  for (const auto& p : net->named_parameters()) out[p.key()] = p.value().detach().clone();
  for (const auto& b : net->named_buffers()) out[b.key()] = b.value().clone();
  return out;
}

struct Job {
  test::TempDir dir;
  std::string train;   // the codec train command line up to the output
  std::string resume;  // the same without codec, config and seed
  Job() {
    const std::string takes = std::string(BVHTOK_REPO_DATA) + "/takes";
    REQUIRE(test::run_bvhtok("", "dataset build " + takes + " -o " + dir.file("ds") + " --joints trinity-upper").code == 0);
    // A small codebook with a high dead-code threshold: codes are reset at almost every step.
    REQUIRE(write_file_atomically(dir.file("c.yaml"), "network: {width: 32, code_dim: 16}\n"
                                                      "vq: {codebook_size: 16, dead_fraction: 0.5, ema_decay: 0.8}\n"
                                                      "training: {batch_size: 8, warmup_steps: 0, velocity_weight: 0.5}\n").ok());
    resume = "codec train --dataset " + dir.file("ds") + " --threads 1 ";
    train = resume + "--codec vqvae --config " + dir.file("c.yaml") + " --seed 3 ";
  }
};

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

TEST_CASE("data-parallel codec training: 2 ranks train the weights of 1 rank; resume with other rank counts") {
  Job job;
  const test::CliRun one = test::run_bvhtok("", job.train + "--steps 30 --checkpoint-every 0 -o " + job.dir.file("one.model"));
  REQUIRE_MESSAGE(one.code == 0, one.output);
  const test::CliRun two =
      test::run_bvhtok("", job.train + "--steps 30 --checkpoint-every 10 --nproc 2 -o " + job.dir.file("two.model"));
  REQUIRE_MESSAGE(two.code == 0, two.output);
  CHECK(contains(two.output, "started 2 ranks"));
  CHECK(contains(two.output, "all-reduce"));
  // Resets happened, and training's own check found every rank's codebook equal to rank 0's.
  CHECK(!contains(two.output, "resets 0 (total)"));
  CHECK(!contains(two.output, "differ"));

  const auto a = weights(job.dir.file("one.model")), b = weights(job.dir.file("two.model"));
  REQUIRE(a.size() == b.size());
  double largest = 0, scale = 0;
  for (const auto& [name, tensor] : a) {
    REQUIRE(b.count(name) == 1);
    largest = std::max(largest, (tensor - b.at(name)).abs().max().item<double>());
    scale = std::max(scale, tensor.abs().max().item<double>());
  }
  CAPTURE(largest);
  CHECK(scale > 0.1);
  CHECK(largest < 1e-3 * scale);

  // The 2-rank checkpoint at step 30 continues on 1 rank and on 3 ranks, to nearly the same weights.
  const test::CliRun alone = test::run_bvhtok("", job.resume + "--resume " + job.dir.file("two.model.ckpt") +
                                                      " --steps 40 --checkpoint-every 0 -o " + job.dir.file("alone.model"));
  REQUIRE_MESSAGE(alone.code == 0, alone.output);
  const test::CliRun three = test::run_bvhtok("", job.resume + "--resume " + job.dir.file("two.model.ckpt") +
                                                      " --steps 40 --checkpoint-every 0 --nproc 3 -o " + job.dir.file("three.model"));
  REQUIRE_MESSAGE(three.code == 0, three.output);
  const auto c = weights(job.dir.file("alone.model")), d = weights(job.dir.file("three.model"));
  double resumed = 0;
  for (const auto& [name, tensor] : c) resumed = std::max(resumed, (tensor - d.at(name)).abs().max().item<double>());
  CHECK(resumed < 1e-3 * scale);
}

TEST_CASE("data-parallel codec training: a rank that dies or never connects stops the job with an error in time") {
  Job job;
  // Two ranks started by hand, as on two machines; rank 1 is killed while they train.
  const std::string cli = BVHTOK_CLI;
  const std::string command = job.train + "--steps 1000000 --checkpoint-every 0 --dist-timeout 5 -o " + job.dir.file("k.model");
  const auto start = std::chrono::steady_clock::now();
  const test::CliRun killed = test::run_shell(
      "export WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT=$((20000 + $$ % 20000)); "
      "RANK=0 " + cli + " " + command + " > " + job.dir.file("rank0.log") + " 2>&1 & p0=$!; "
      "RANK=1 " + cli + " " + command + " > /dev/null 2>&1 & p1=$!; "
      "sleep 3; kill -9 $p1; wait $p0; echo exit=$?; cat " + job.dir.file("rank0.log"));
  CAPTURE(killed.output);
  CHECK(contains(killed.output, "exit=1"));
  CHECK(contains(killed.output, "training as rank 0 of 2 (another rank stopped"));
  CHECK(seconds_since(start) < 3 + 5 + 12);  // slack for start-up on a busy machine; a hang would be minutes
  CHECK(!std::filesystem::exists(job.dir.file("k.model")));

  // Rank 0 of 2 alone: nobody connects.
  const auto lonely_start = std::chrono::steady_clock::now();
  const test::CliRun lonely = test::run_bvhtok("WORLD_SIZE=2 RANK=0 MASTER_PORT=29977", job.train + "--steps 5 --dist-timeout 2 -o " +
                                                                                        job.dir.file("l.model"));
  CHECK(lonely.code != 0);
  CHECK(lonely.code != 2);
  CHECK(seconds_since(lonely_start) < 2 * 2 + 12);

  // A bad environment is a usage error naming the variable; --nproc with WORLD_SIZE set is refused.
  const test::CliRun bad = test::run_bvhtok("WORLD_SIZE=2 RANK=5", job.train + "--steps 5 -o " + job.dir.file("b.model"));
  CHECK(bad.code == 2);
  CHECK(contains(bad.output, "RANK=5"));
  CHECK(test::run_bvhtok("WORLD_SIZE=2", job.train + "--steps 5 --nproc 2 -o " + job.dir.file("b.model")).code == 2);
}

namespace {

// The last "val nll X" of a training run's progress output.
double last_validation_nll(const std::string& output) {
  const std::size_t at = output.rfind("val nll ");
  REQUIRE(at != std::string::npos);
  return std::stod(output.substr(at + 8));
}

}  // namespace

TEST_CASE("data-parallel prior training over several token streams: 2 ranks reach the validation NLL of 1 rank") {
  Job job;
  // An rvq codec of 3 layers: the prior learns 3 token streams.
  REQUIRE(write_file_atomically(job.dir.file("rvq.yaml"), "network: {width: 32, code_dim: 16}\nvq: {codebook_size: 16}\n"
                                                          "residual: {layers: 3}\ntraining: {batch_size: 8, warmup_steps: 0}\n").ok());
  const test::CliRun codec = test::run_bvhtok("", job.resume + "--codec rvq --config " + job.dir.file("rvq.yaml") +
                                                      " --steps 10 --checkpoint-every 0 -o " + job.dir.file("rvq.model"));
  REQUIRE_MESSAGE(codec.code == 0, codec.output);
  // No dropout: the ranks' shares of a batch then see what one rank sees.
  REQUIRE(write_file_atomically(job.dir.file("p.yaml"), "transformer: {layers: 1, heads: 2, width: 32, dropout: 0}\n"
                                                        "audio: {channels: [4, 4, 8, 8]}\n"
                                                        "text: {embedding_dim: 8, channels: 8, output_dim: 8}\n"
                                                        "training: {batch_size: 8, validate_every: 20, warmup_steps: 0}\n").ok());
  const std::string prior = "prior train --dataset " + job.dir.file("ds") + " --codec " + job.dir.file("rvq.model") + " --config " +
                            job.dir.file("p.yaml") + " --threads 1 --seed 4 --steps 20 --checkpoint-every 0 ";
  const test::CliRun one = test::run_bvhtok("", prior + "-o " + job.dir.file("one.prior"));
  REQUIRE_MESSAGE(one.code == 0, one.output);
  CHECK(contains(one.output, "48 tokens per window"));
  const test::CliRun two = test::run_bvhtok("", prior + "--nproc 2 -o " + job.dir.file("two.prior"));
  REQUIRE_MESSAGE(two.code == 0, two.output);
  CHECK(contains(two.output, "started 2 ranks"));
  const double a = last_validation_nll(one.output), b = last_validation_nll(two.output);
  CAPTURE(a);
  CAPTURE(b);
  CHECK(a < std::log(16.0));  // it learned something
  CHECK(std::abs(a - b) < 2e-3 * a);
}
