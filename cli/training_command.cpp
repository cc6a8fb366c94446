#include "training_command.hpp"

namespace bvhtok::cli {

void add_training_flags(CLI::App* command, TrainingFlags& flags, const std::string& what, const std::string& config_help,
                        long steps) {
  flags.steps = steps;
  command->add_option("--config", flags.config, config_help)->check(kInputFile);
  command->add_option("-o,--output", flags.output, what + " to write")->required();
  command->add_option("--steps", flags.steps, "Total training steps (default " + std::to_string(steps) + ")")
      ->check(CLI::PositiveNumber);
  command->add_option("--seed", flags.seed, "Random seed (default 0)");
  command->add_option("--threads", flags.threads, "Compute threads (default: all cores)")->check(CLI::PositiveNumber);
  command->add_option("--checkpoint-every", flags.checkpoint_every, "Steps between checkpoints to OUTPUT.ckpt (default 500; 0: none)")
      ->check(CLI::NonNegativeNumber);
  command->add_option("--resume", flags.resume, "Continue the run saved in this checkpoint (with any number of ranks)")
      ->check(kInputFile);
  add_launch_options(command, flags.launch);
  command->add_option("--plugin", flags.plugins, "A plugin library to load first (repeatable; also BVHTOK_PLUGIN_PATH)")
      ->check(kInputFile);
}

}  // namespace bvhtok::cli
