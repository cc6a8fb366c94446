// What `codec train` and `prior train` share: their flags (--config, -o, --steps, --seed, --threads,
// --checkpoint-every, --resume, --nproc, --dist-timeout, --plugin) and the steps around the training
// itself (start the local ranks, find this rank, load plugins, read the config; rank 0 writes the result).
#pragma once

#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "bvhtok/pipeline/train_request.hpp"
#include "commands.hpp"
#include "launch.hpp"

namespace bvhtok::cli {

/// The flags of a training command.
struct TrainingFlags {
  std::string config, output, resume;
  std::vector<std::string> plugins;
  long steps = 1000, checkpoint_every = 500;
  unsigned seed = 0;
  unsigned threads = 0;  ///< compute threads per process; 0 (no --threads): the cores, shared by this machine's ranks
  LaunchFlags launch;
  std::string checkpoint() const { return output + ".ckpt"; }
};

/// Adds the shared flags to `command`: `what` names its output ("Model file", "Prior file"),
/// `config_help` the --config flag, `steps` is the default of --steps.
void add_training_flags(CLI::App* command, TrainingFlags& flags, const std::string& what, const std::string& config_help,
                        long steps);

/// The compute threads of each training process: --threads, or without it this machine's cores
/// divided by its ranks (--nproc, or LOCAL_WORLD_SIZE in a launched rank), at least 1.
unsigned threads_per_process(const TrainingFlags& flags);

/// Warns on stderr when --threads times --nproc asks for more compute threads than this machine has
/// cores (threads beyond the cores share them: every step gets slower, not faster). Silent in a rank
/// started by a launcher (WORLD_SIZE set), so that a job warns once.
void warn_if_more_threads_than_cores(const TrainingFlags& flags);

/// Runs a training command: checks that the output may be written and is none of `inputs` (nor the
/// config or the resumed checkpoint), fills the shared part of `request` (a CodecTrainRequest or PriorTrainRequest)
/// from the flags, then `train(request, lead)` trains (lead: this process is rank 0, which prints);
/// `write(path, file)` writes the result and `summary(file)` prints it, on rank 0 only. Errors of the
/// config (named `config_kind` by the plugin) are reported against the --config file.
template <class File, class Request>
int run_training_command(const TrainingFlags& flags, Request request, std::vector<std::string> inputs, const std::string& config_kind,
                         const std::function<Expected<File>(const Request&, bool)>& train,
                         const std::function<Status(const std::string&, const File&)>& write,
                         const std::function<void(const File&)>& summary) {
  // The output is checked before the run, not after hours of training (the checkpoint, OUTPUT.ckpt, may
  // be the --resume input: it is this run's own file).
  inputs.insert(inputs.end(), {flags.config, flags.resume});
  if (!outputs_writable({flags.output}, inputs) || !outputs_writable({flags.checkpoint()}, {flags.config})) return kExitOutputError;
  warn_if_more_threads_than_cores(flags);
  if (std::optional<int> job = spawn_local_ranks(flags.launch, threads_per_process(flags))) return *job;
  const std::optional<DistributedOptions> rank = this_rank(flags.launch);
  if (!rank) return kExitUsage;
  if (int code = load_requested_plugins(flags.plugins); code != kExitOk) return code;
  if (!read_config_file(flags.config, request.config_yaml)) return kExitInputError;
  request.options.distributed = *rank;
  request.options.steps = flags.steps;
  request.options.seed = flags.seed;
  request.options.threads = threads_per_process(flags);
  request.options.checkpoint_every = flags.checkpoint_every;
  request.checkpoint = flags.checkpoint();
  request.resume = flags.resume;
  const bool lead = rank->rank == 0;
  Expected<File> trained = train(request, lead);
  name_config_file(trained, config_kind, flags.config);
  File file;
  if (!value_or_report(std::move(trained), file)) {
    if (rank->distributed()) std::cerr << "rank " << rank->rank << " of " << rank->world_size << " stopped\n";
    return kExitInputError;
  }
  if (!lead) return kExitOk;  // rank 0 writes
  if (!ok_or_report(write(flags.output, file))) return kExitOutputError;
  summary(file);
  if (flags.checkpoint_every > 0)
    std::printf("%s: checkpoint of the finished run (continue it with --resume and a larger --steps)\n", flags.checkpoint().c_str());
  return kExitOk;
}

}  // namespace bvhtok::cli
