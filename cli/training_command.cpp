#include "training_command.hpp"

#include <algorithm>
#include <cstdlib>
#include <iostream>
#include <thread>

namespace bvhtok::cli {

void add_training_flags(CLI::App* command, TrainingFlags& flags, const std::string& what, const std::string& config_help,
                        long steps) {
  flags.steps = steps;
  command->add_option("--config", flags.config, config_help)->check(kInputFile);
  command->add_option("-o,--output", flags.output, what + " to write")->required();
  command->add_option("--steps", flags.steps, "Total training steps (default " + std::to_string(steps) + ")")
      ->check(CLI::PositiveNumber);
  command->add_option("--seed", flags.seed, "Random seed (default 0)");
  command->add_option("--threads", flags.threads,
                      "Compute threads per process (default: the cores, shared by the --nproc ranks; more than the cores is "
                      "slower)")
      ->check(CLI::PositiveNumber);
  command->add_option("--checkpoint-every", flags.checkpoint_every, "Steps between checkpoints to OUTPUT.ckpt (default 500; 0: none)")
      ->check(CLI::NonNegativeNumber);
  command->add_option("--resume", flags.resume, "Continue the run saved in this checkpoint (with any number of ranks)")
      ->check(kInputFile);
  add_launch_options(command, flags.launch);
  command->add_option("--plugin", flags.plugins, "A plugin library to load first (repeatable; also BVHTOK_PLUGIN_PATH)")
      ->check(kInputFile);
}

namespace {
// The training processes on this machine: --nproc in the process the user started, LOCAL_WORLD_SIZE
// (set by --nproc's launcher, or torchrun's convention) in a launched rank, else 1.
unsigned long local_processes(const TrainingFlags& flags) {
  if (flags.launch.nproc > 1) return static_cast<unsigned long>(flags.launch.nproc);
  const char* local = std::getenv("LOCAL_WORLD_SIZE");
  char* end = nullptr;
  const unsigned long n = local ? std::strtoul(local, &end, 10) : 0;
  return local && end != local && *end == '\0' && n >= 1 && n <= 4096 ? n : 1;
}
}  // namespace

unsigned threads_per_process(const TrainingFlags& flags) {
  if (flags.threads > 0) return flags.threads;
  const unsigned long cores = std::max(1u, std::thread::hardware_concurrency());
  return static_cast<unsigned>(std::max(1ul, cores / local_processes(flags)));
}

void warn_if_more_threads_than_cores(const TrainingFlags& flags) {
  const unsigned cores = std::thread::hardware_concurrency();
  if (cores == 0 || flags.threads == 0 || std::getenv("WORLD_SIZE") != nullptr) return;  // unknown, the default, or a launched rank
  const unsigned long processes = local_processes(flags);
  if (static_cast<unsigned long>(flags.threads) * processes <= cores) return;
  std::cerr << "bvhtok: warning: --threads " << flags.threads;
  if (processes > 1) std::cerr << " x --nproc " << processes;
  std::cerr << " asks for more compute threads than the " << cores << " cores here: threads beyond the cores share them and "
            << "every step gets slower; --threads " << std::max(1ul, cores / processes) << " uses all cores\n";
}

}  // namespace bvhtok::cli
