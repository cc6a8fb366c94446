// Ranks that are threads of one process (internal to torch_support; Collective uses it): a barrier,
// one slot per rank for the tensors of the collective in progress, and a failure flag that wakes
// every waiting rank.
#pragma once

#include <torch/torch.h>

#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <vector>

namespace bvhtok::torch_support {

/// Thrown in a rank's collective once another rank of its group has failed.
struct RankGroupFailed : std::runtime_error {
  RankGroupFailed() : std::runtime_error("another rank (thread) of this training run stopped with an error") {}
};

class ThreadGroup {
 public:
  explicit ThreadGroup(int world_size);

  int world_size() const { return world_size_; }
  /// Every rank calls it with tensors of the same count, sizes, strides and types (dense, float32,
  /// float64, int64 or int32); each ends holding the elementwise sum over the ranks, added in rank
  /// order (rank 0's + rank 1's + ...), so the result does not depend on timing. Each rank adds up
  /// its own slice of the elements, then every rank has all of them.
  void sum(int rank, const std::vector<torch::Tensor>& tensors);
  /// Every rank's `tensors` take rank `root`'s values (same sizes on every rank).
  void broadcast(int rank, const std::vector<torch::Tensor>& tensors, int root);
  /// Every rank calls it with its own `mine`; once all have, each runs `work` with every rank's
  /// (in rank order), and returns when every rank's work is done, so that what one rank's work
  /// writes is seen by all after it. An exception from `work` leaves this rank only after that.
  void meet(int rank, const void* mine, const std::function<void(const std::vector<const void*>& all)>& work);
  /// Marks the group failed: every rank waiting in a collective, or entering one later, throws
  /// RankGroupFailed.
  void fail();

 private:
  // Waits until every rank has arrived; throws RankGroupFailed once the group failed.
  void arrive_and_wait();

  const int world_size_;
  std::mutex mutex_;
  std::condition_variable arrived_all_;
  int arrived_ = 0;
  std::atomic<long> generation_{0};
  std::atomic<bool> failed_{false};
  std::vector<const void*> slots_;  // what each rank brought to the collective in progress (sum, broadcast: its tensors)
};

}  // namespace bvhtok::torch_support
