// The collectives of data-parallel training over PyTorch's c10d with the Gloo backend: a TCP
// rendezvous store on rank 0 (MASTER_ADDR:MASTER_PORT), a Gloo process group over it, and the
// sums and broadcasts training needs. With world_size 1 nothing is connected and every
// collective is the identity, so one code path trains on one process or many. Every wait is
// bounded by the options' timeout: a peer that dies is noticed at once (its socket closes), one that
// hangs after `timeout_seconds`; either way a collective throws, and training ends with an error.
// Header-only; only the torch plugins include it.
#pragma once

#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#include <torch/torch.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "bvhtok/plugins/distributed.hpp"
#include "bvhtok/skeleton/error.hpp"

namespace bvhtok::torch_support {

class Collective {
 public:
  /// Connects to the other ranks (rank 0 listens); throws c10::Error or std::exception when they
  /// do not all arrive within the timeout.
  explicit Collective(const DistributedOptions& options) : options_(options) {
    if (!options.distributed()) return;
    const auto timeout = std::chrono::milliseconds(static_cast<long>(options.timeout_seconds * 1000));
    c10d::TCPStoreOptions store;
    store.port = static_cast<std::uint16_t>(options.master_port);
    store.isServer = options.rank == 0;
    store.numWorkers = static_cast<std::size_t>(options.world_size);
    store.waitWorkers = false;
    store.timeout = timeout;
    store_ = c10::make_intrusive<c10d::TCPStore>(options.master_address, store);
    auto group = c10d::ProcessGroupGloo::Options::create(timeout);
    group->devices.push_back(c10d::ProcessGroupGloo::createDefaultDevice());
    group->threads = 1;
    group_ = c10::make_intrusive<c10d::ProcessGroupGloo>(store_, options.rank, options.world_size, group);
  }
  int rank() const { return options_.rank; }
  int world_size() const { return options_.world_size; }
  bool distributed() const { return options_.distributed(); }

  /// Replaces `tensor` (contiguous, on the CPU) by its sum over the ranks.
  void sum(torch::Tensor& tensor) {
    if (!distributed()) return;
    const auto start = std::chrono::steady_clock::now();
    std::vector<torch::Tensor> tensors{tensor};
    group_->allreduce(tensors)->wait();
    seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  /// Sums several tensors in place: the float32 ones in one message (flattened into one buffer and
  /// back), any other in a message of its own (so nothing loses precision).
  void sum(const std::vector<torch::Tensor>& tensors) {
    if (!distributed() || tensors.empty()) return;
    std::vector<torch::Tensor> floats, flat;
    for (const torch::Tensor& t : tensors) {
      if (t.scalar_type() == torch::kFloat) {
        floats.push_back(t);
        flat.push_back(t.reshape({-1}));
      } else {
        torch::Tensor own = t.contiguous();
        sum(own);
        if (!own.is_same(t)) t.copy_(own);
      }
    }
    if (floats.empty()) return;
    torch::Tensor buffer = torch::cat(flat);
    sum(buffer);
    std::int64_t at = 0;
    for (const torch::Tensor& t : floats) {
      const std::int64_t n = t.numel();
      t.copy_(buffer.slice(0, at, at + n).view_as(t));
      at += n;
    }
  }
  /// Replaces `tensor` on every rank by rank `root`'s.
  void broadcast(torch::Tensor& tensor, int root = 0) {
    if (!distributed()) return;
    const auto start = std::chrono::steady_clock::now();
    std::vector<torch::Tensor> tensors{tensor};
    c10d::BroadcastOptions options;
    options.rootRank = root;
    group_->broadcast(tensors, options)->wait();
    seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  /// Makes every rank hold rank 0's values of `tensors` (each contiguous).
  void broadcast(const std::vector<torch::Tensor>& tensors) {
    for (torch::Tensor t : tensors) broadcast(t);
  }
  /// Whether every rank holds exactly rank 0's values of `tensors` (the same answer on every rank).
  bool same_everywhere(const std::vector<torch::Tensor>& tensors) {
    if (!distributed()) return true;
    double differs = 0;
    for (const torch::Tensor& t : tensors) {
      torch::Tensor theirs = t.detach().clone().contiguous();
      broadcast(theirs);
      if (!torch::equal(theirs, t.detach())) differs = 1;
    }
    torch::Tensor flag = torch::tensor({differs});
    sum(flag);
    return flag.item<double>() == 0;
  }
  /// Seconds spent in sum() and broadcast() so far (communication time, for benchmarks).
  double seconds_communicating() const { return seconds_; }

 private:
  DistributedOptions options_;
  c10::intrusive_ptr<c10d::Store> store_;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> group_;
  double seconds_ = 0;
};

/// This rank's part of a batch drawn from the whole training set.
struct BatchShare {
  std::vector<std::int64_t> rows;       ///< rows of this rank's shard (window t of the whole set is row t / world_size)
  std::vector<std::int64_t> positions;  ///< each row's place in the whole batch
};

/// Draws `batch_size` window numbers of the whole set of `total` from `rng` (every rank draws the
/// same, so the batch is the one a single process would draw) and keeps those in this rank's shard
/// (t % world_size == rank), in batch order.
template <class Rng>
BatchShare draw_batch_share(Rng& rng, std::int64_t total, int batch_size, const Collective& ranks) {
  std::uniform_int_distribution<std::int64_t> pick(0, total - 1);
  BatchShare share;
  for (int b = 0; b < batch_size; ++b) {
    const std::int64_t t = pick(rng);
    if (t % ranks.world_size() != ranks.rank()) continue;
    share.rows.push_back(t / ranks.world_size());
    share.positions.push_back(b);
  }
  return share;
}

/// Sums the gradients of `module`'s parameters over the ranks (a parameter without one counts as
/// zero), in one message. Nothing on one process.
inline void sum_gradients(Collective& ranks, torch::nn::Module& module) {
  if (!ranks.distributed()) return;
  std::vector<torch::Tensor> gradients;
  for (torch::Tensor& p : module.parameters()) {
    if (!p.mutable_grad().defined()) p.mutable_grad() = torch::zeros_like(p);
    gradients.push_back(p.mutable_grad());
  }
  ranks.sum(gradients);
}

/// Every parameter (detached) and buffer of `module`: what must be the same on every rank.
inline std::vector<torch::Tensor> state_tensors(torch::nn::Module& module) {
  std::vector<torch::Tensor> out;
  for (const torch::Tensor& p : module.parameters()) out.push_back(p.detach());
  for (const torch::Tensor& b : module.buffers()) out.push_back(b);
  return out;
}

/// An error unless every rank holds exactly rank 0's parameters and buffers of `module` (`what`
/// names the model: "codec", "prior").
inline Status check_same_everywhere(Collective& ranks, torch::nn::Module& module, const std::string& what) {
  if (ranks.same_everywhere(state_tensors(module))) return {};
  return Error{"", 0, 0, "the ranks' " + what + " weights differ (rank " + std::to_string(ranks.rank()) +
                             "): a rank computed something else; was every rank started with the same options?"};
}

/// The label of a training run's errors: "training the prior", or in a job "training the prior as
/// rank R of W (another rank stopped, or did not answer within the timeout of T s)".
inline std::string training_label(const std::string& what, const DistributedOptions& job) {
  if (!job.distributed()) return what;
  char timeout[32];
  std::snprintf(timeout, sizeof timeout, "%g", job.timeout_seconds);
  return what + " as rank " + std::to_string(job.rank) + " of " + std::to_string(job.world_size) +
         " (another rank stopped, or did not answer within the timeout of " + timeout + " s)";
}

}  // namespace bvhtok::torch_support
