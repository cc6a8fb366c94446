// Where a training process stands in a data-parallel job: its rank among world_size processes and
// how to reach the others, as PyTorch users start distributed jobs (MASTER_ADDR, MASTER_PORT,
// WORLD_SIZE, RANK, LOCAL_RANK). Plain data: the torch plugins connect with it (c10d over Gloo).
// How to run a job on several machines: data-spec/distributed.md.
#pragma once

#include <string>

#include "bvhtok/base/error.hpp"

namespace bvhtok {
inline namespace plugins {

struct DistributedOptions {
  int rank = 0;                          ///< this process, 0 .. world_size - 1 (rank 0 writes files and progress)
  int world_size = 1;                    ///< number of processes; 1: not distributed
  int local_rank = 0;                    ///< rank on this machine (informational)
  std::string master_address = "127.0.0.1";  ///< host of rank 0, where the rendezvous store listens
  int master_port = 29500;               ///< TCP port on the master
  double timeout_seconds = 60;           ///< a peer that does not answer for this long ends the job with an error
  bool distributed() const { return world_size > 1; }
};

/// The options the environment gives: WORLD_SIZE (default 1), RANK (0), LOCAL_RANK (RANK),
/// MASTER_ADDR (127.0.0.1), MASTER_PORT (29500). Errors name the variable for a value that is not a
/// number, a rank outside 0 .. WORLD_SIZE - 1 or a port outside 1 .. 65535.
Expected<DistributedOptions> distributed_options_from_environment();

}  // namespace plugins
}  // namespace bvhtok
