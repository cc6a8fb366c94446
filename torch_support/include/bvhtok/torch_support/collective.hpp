// The collectives of data-parallel training, between processes over PyTorch's c10d with the Gloo
// backend (a TCP rendezvous store on rank 0, MASTER_ADDR:MASTER_PORT, and a Gloo process group over
// it), or between threads of one process through shared memory: the sums and broadcasts training
// needs. With world_size 1 nothing is connected and every
// collective is the identity, so one code path trains on one process or many. Every wait is
// bounded by the options' timeout: a peer that dies is noticed at once (its socket closes), one that
// hangs after `timeout_seconds`; either way a collective throws, and training ends with an error.
// The c10d and Gloo headers stay in torch_support/src/collective.cpp; this header needs <torch/torch.h> only.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "bvhtok/base/error.hpp"
#include "bvhtok/plugins/distributed.hpp"
#include "bvhtok/plugins/training.hpp"

namespace bvhtok::torch_support {

class ThreadGroup;  // ranks that are threads of one process (src/thread_group.hpp)

class Collective {
 public:
  /// Connects to the other ranks (rank 0 listens); throws c10::Error or std::exception when they
  /// do not all arrive within the timeout.
  explicit Collective(const DistributedOptions& options);
  /// Rank `rank` of `group`, whose ranks are threads of this process (run_on_thread_ranks).
  Collective(std::shared_ptr<ThreadGroup> group, int rank);
  ~Collective();
  Collective(const Collective&) = delete;
  Collective& operator=(const Collective&) = delete;

  int rank() const { return options_.rank; }
  int world_size() const { return options_.world_size; }
  bool distributed() const { return options_.distributed(); }
  /// Whether the ranks are threads that all see the whole data set, each taking its shard of it
  /// (shard()); process ranks each read only their own shard.
  bool shares_data() const { return threads_ != nullptr; }

  /// Replaces `tensor` (contiguous, on the CPU) by its sum over the ranks.
  void sum(torch::Tensor& tensor);
  /// Sums several tensors in place: the float32 ones in one message (flattened into one buffer and
  /// back), any other in a message of its own (so nothing loses precision).
  void sum(const std::vector<torch::Tensor>& tensors);
  /// Replaces `tensor` on every rank by rank `root`'s.
  void broadcast(torch::Tensor& tensor, int root = 0);
  /// Makes every rank hold rank 0's values of `tensors` (each contiguous).
  void broadcast(const std::vector<torch::Tensor>& tensors);
  /// Whether every rank holds exactly rank 0's values of `tensors` (the same answer on every rank).
  bool same_everywhere(const std::vector<torch::Tensor>& tensors);
  /// Thread ranks only (shares_data()): every rank brings `mine`; once all have, each runs `work` with
  /// every rank's, in rank order, and returns when every rank's work is done, so that what one rank's
  /// work writes is seen by all after it. Counted as communication time. Throws std::logic_error
  /// where the ranks are not threads.
  void meet_threads(const void* mine, const std::function<void(const std::vector<const void*>& all)>& work);
  /// Seconds spent in sum(), broadcast() and meet_threads() so far (communication time, for benchmarks).
  double seconds_communicating() const { return seconds_; }

 private:
  // sum (root < 0) or broadcast from `root` between thread ranks.
  void exchange_between_threads(const std::vector<torch::Tensor>& tensors, int root);

  struct Group;  // the c10d store and Gloo process group (null on one process and for thread ranks)
  DistributedOptions options_;
  std::unique_ptr<Group> group_;
  std::shared_ptr<ThreadGroup> threads_;  // null unless the ranks are threads
  double seconds_ = 0;
};

/// Runs `rank_main` on `world_size` ranks that are threads of this process (rank 0 on the calling
/// thread), each computing with one libtorch thread; returns the error of the first rank that
/// failed (the others then stop at their next collective), else OK. The calling thread's libtorch
/// thread count is restored afterwards.
Status run_on_thread_ranks(int world_size, const std::function<Status(Collective&)>& rank_main);

/// The most thread ranks a training run uses (each holds a copy of the model and its optimizer).
constexpr int kMaxThreadRanks = 256;

/// How many thread ranks a training run of batches of `batch_size` windows uses on this process: one
/// per compute thread (options.threads), at most one per window of a batch and kMaxThreadRanks; 1
/// with one thread and in a job of processes (whose ranks use their threads inside each operation).
int thread_rank_count(const TrainOptions& options, int batch_size);

/// The options thread rank `rank` trains with: one compute thread; ranks past 0 write no checkpoint
/// (they only join rank 0's check that every rank holds the same weights) and ask no stop check.
TrainOptions thread_rank_options(const TrainOptions& options, int rank);

/// This rank's shard of windows (N, ...) that every rank sees (validation windows, the training set
/// when measuring it): for thread ranks the rows rank, rank + W, rank + 2W, ... (a strided view, no
/// copy), window t in shard t % W as for process ranks, which read their own shard: for those, and
/// on one process, `windows` itself.
torch::Tensor shard(const torch::Tensor& windows, const Collective& ranks);

/// This rank's part of a batch drawn from the whole training set.
struct BatchShare {
  std::vector<std::int64_t> rows;       ///< rows of this rank's shard (window t of the whole set is row t / world_size), or for thread ranks of the whole set
  std::vector<std::int64_t> positions;  ///< each row's place in the whole batch
};

/// Draws `batch_size` window numbers of the whole set of `total` from `rng` (every rank draws the
/// same, so the batch is the one a single process would draw) and keeps this rank's: for process
/// ranks those in its shard (t % world_size == rank), for thread ranks, which share the data, those
/// at batch positions b with b % world_size == rank (equal shares, so no rank waits for a larger
/// one); in batch order.
BatchShare draw_batch_share(std::mt19937_64& rng, std::int64_t total, int batch_size, const Collective& ranks);

/// Sums the gradients of `module`'s parameters over the ranks (a parameter without one counts as
/// zero), in one message. Nothing on one process.
void sum_gradients(Collective& ranks, torch::nn::Module& module);

/// Every parameter (detached) and buffer of `module`: what must be the same on every rank.
std::vector<torch::Tensor> state_tensors(torch::nn::Module& module);

/// An error unless every rank holds exactly rank 0's parameters and buffers of `module` (`what`
/// names the model: "codec", "prior").
Status check_same_everywhere(Collective& ranks, torch::nn::Module& module, const std::string& what);

/// The label of a training run's errors: "training the prior", or in a job "training the prior as
/// rank R of W (another rank stopped, or did not answer within the timeout of T s)".
std::string training_label(const std::string& what, const DistributedOptions& job);

}  // namespace bvhtok::torch_support
