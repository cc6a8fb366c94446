// Starting data-parallel training: the flags every training command shares (--nproc, --dist-timeout),
// the rank this process is (from the environment PyTorch users set: WORLD_SIZE, RANK, MASTER_ADDR,
// MASTER_PORT), and --nproc N, which starts N ranks of the same command on this machine.
#pragma once

#include <optional>

#include "bvhtok/plugins/distributed.hpp"
#include "commands.hpp"

namespace bvhtok::cli {

struct LaunchFlags {
  int nproc = 1;          ///< ranks to start on this machine (1: this process trains alone or as its rank)
  double timeout = 60;    ///< seconds a rank waits for the others before it gives up with an error
};

/// Adds --nproc and --dist-timeout to `command`.
void add_launch_options(CLI::App* command, LaunchFlags& flags);

/// Remembers the program's command line, for spawn_local_ranks (main() calls it).
void set_command_line(int argc, char** argv);

/// This process's place in the job (environment and flags); prints the error and returns nullopt
/// when the environment is invalid.
std::optional<DistributedOptions> this_rank(const LaunchFlags& flags);

/// With --nproc N > 1: starts N copies of this command line (without --nproc) as ranks 0 .. N-1 on
/// 127.0.0.1 (a free port unless MASTER_PORT is set; LOCAL_WORLD_SIZE=N), says so with the
/// `threads_each` compute threads each rank will use, forwards their output, and returns the job's
/// exit code: 0 when every rank succeeded, else the first failing rank's (the others then stop
/// within the timeout, or are terminated). nullopt when this process should train by itself.
std::optional<int> spawn_local_ranks(const LaunchFlags& flags, unsigned threads_each);

}  // namespace bvhtok::cli
