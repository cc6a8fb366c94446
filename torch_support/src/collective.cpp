#include "bvhtok/torch_support/collective.hpp"
#include "bvhtok/torch_support/torch_support.hpp"

#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <thread>

#include "thread_group.hpp"

namespace bvhtok::torch_support {

struct Collective::Group {
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> gloo;
};

Collective::Collective(const DistributedOptions& options) : options_(options) {
  if (!options.distributed()) return;
  const auto timeout = std::chrono::milliseconds(static_cast<long>(options.timeout_seconds * 1000));
  c10d::TCPStoreOptions store;
  store.port = static_cast<std::uint16_t>(options.master_port);
  store.isServer = options.rank == 0;
  store.numWorkers = static_cast<std::size_t>(options.world_size);
  store.waitWorkers = false;
  store.timeout = timeout;
  group_ = std::make_unique<Group>();
  group_->store = c10::make_intrusive<c10d::TCPStore>(options.master_address, store);
  auto group = c10d::ProcessGroupGloo::Options::create(timeout);
  group->devices.push_back(c10d::ProcessGroupGloo::createDefaultDevice());
  group->threads = 1;
  group_->gloo = c10::make_intrusive<c10d::ProcessGroupGloo>(group_->store, options.rank, options.world_size, group);
}

Collective::Collective(std::shared_ptr<ThreadGroup> group, int rank) : threads_(std::move(group)) {
  options_.rank = rank;
  options_.world_size = threads_->world_size();
}

Collective::~Collective() = default;

namespace {
// Whether thread ranks can sum `t` in its own memory: its elements a dense block from data_ptr() on.
bool dense_block(const torch::Tensor& t) {
  if (!t.is_non_overlapping_and_dense()) return false;
  for (std::int64_t d = 0; d < t.dim(); ++d)
    if (t.stride(d) < 0) return false;
  return true;
}
}  // namespace

void Collective::exchange_between_threads(const std::vector<torch::Tensor>& tensors, int root) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<torch::Tensor> own;  // the tensors in memory the group can use, copies where needed
  for (const torch::Tensor& t : tensors) own.push_back(dense_block(t) ? t : t.contiguous());
  if (root < 0) threads_->sum(rank(), own);
  else threads_->broadcast(rank(), own, root);
  torch::NoGradGuard no_grad;
  for (std::size_t i = 0; i < tensors.size(); ++i)
    if (!own[i].is_same(tensors[i])) tensors[i].copy_(own[i]);
  seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void Collective::sum(torch::Tensor& tensor) {
  if (!distributed()) return;
  if (threads_) return exchange_between_threads({tensor}, -1);
  const auto start = std::chrono::steady_clock::now();
  std::vector<torch::Tensor> tensors{tensor};
  group_->gloo->allreduce(tensors)->wait();
  seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void Collective::sum(const std::vector<torch::Tensor>& tensors) {
  if (!distributed() || tensors.empty()) return;
  if (threads_) return exchange_between_threads(tensors, -1);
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

void Collective::meet_threads(const void* mine, const std::function<void(const std::vector<const void*>& all)>& work) {
  if (!threads_) throw std::logic_error("Collective::meet_threads: the ranks are not threads of one process");
  const auto start = std::chrono::steady_clock::now();
  threads_->meet(rank(), mine, work);
  seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void Collective::broadcast(torch::Tensor& tensor, int root) {
  if (!distributed()) return;
  if (threads_) return exchange_between_threads({tensor}, root);
  if (!tensor.is_contiguous()) {  // Gloo sends contiguous tensors only (the codec's weights are channels-last)
    torch::Tensor own = tensor.contiguous();
    broadcast(own, root);
    torch::NoGradGuard no_grad;
    tensor.copy_(own);
    return;
  }
  const auto start = std::chrono::steady_clock::now();
  std::vector<torch::Tensor> tensors{tensor};
  c10d::BroadcastOptions options;
  options.rootRank = root;
  group_->gloo->broadcast(tensors, options)->wait();
  seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void Collective::broadcast(const std::vector<torch::Tensor>& tensors) {
  if (threads_ && distributed()) return exchange_between_threads(tensors, 0);
  for (torch::Tensor t : tensors) broadcast(t);
}

bool Collective::same_everywhere(const std::vector<torch::Tensor>& tensors) {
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

namespace {
// run_on_thread_ranks without restoring the caller's thread count.
Status run_ranks(int world_size, const std::function<Status(Collective&)>& rank_main) {
  auto group = std::make_shared<ThreadGroup>(world_size);
  std::vector<Status> results(static_cast<std::size_t>(world_size));
  std::atomic<int> first_failed{-1};
  const auto run_rank = [&](int rank) {
    Status& result = results[static_cast<std::size_t>(rank)];
    try {
      at::set_num_threads(1);  // this thread's, and the count libtorch gives threads it has not seen yet
      Collective ranks(group, rank);
      result = rank_main(ranks);
    } catch (const std::exception& e) {
      result = general_error(e.what());
    } catch (...) {  // nothing may leave a thread's function
      result = general_error("an unknown exception in a training thread");
    }
    if (result.ok()) return;
    int none = -1;
    first_failed.compare_exchange_strong(none, rank);
    group->fail();
  };
  std::vector<std::thread> threads;
  try {
    for (int rank = 1; rank < world_size; ++rank) threads.emplace_back(run_rank, rank);
  } catch (const std::exception& e) {  // no thread to be had: the started ranks stop at their first collective
    group->fail();
    for (std::thread& t : threads) t.join();
    return general_error(std::string("cannot start the training threads: ") + e.what());
  }
  run_rank(0);
  for (std::thread& t : threads) t.join();
  return first_failed < 0 ? Status{} : results[static_cast<std::size_t>(first_failed.load())];
}
}  // namespace

Status run_on_thread_ranks(int world_size, const std::function<Status(Collective&)>& rank_main) {
  const int caller_threads = at::get_num_threads();
  const Status s = run_ranks(world_size, rank_main);
  at::set_num_threads(caller_threads);
  return s;
}

int thread_rank_count(const TrainOptions& options, int batch_size) {
  if (options.distributed.distributed()) return 1;
  const unsigned batch = static_cast<unsigned>(std::max(1, batch_size));
  return static_cast<int>(std::max(1u, std::min({options.threads, batch, static_cast<unsigned>(kMaxThreadRanks)})));
}

TrainOptions thread_rank_options(const TrainOptions& options, int rank) {
  TrainOptions o = options;
  o.threads = 1;
  if (rank > 0 && o.checkpoint) o.checkpoint = [](long) { return Status{}; };
  if (rank > 0) o.stop_check = nullptr;  // rank 0 asks; when it stops, the others stop at their next collective
  return o;
}

torch::Tensor shard(const torch::Tensor& windows, const Collective& ranks) {
  if (!ranks.shares_data()) return windows;
  return windows.slice(0, ranks.rank(), windows.size(0), ranks.world_size());
}

BatchShare draw_batch_share(std::mt19937_64& rng, std::int64_t total, int batch_size, const Collective& ranks) {
  std::uniform_int_distribution<std::int64_t> pick(0, total - 1);
  BatchShare share;
  for (int b = 0; b < batch_size; ++b) {
    const std::int64_t t = pick(rng);
    if (ranks.shares_data()) {  // every rank can read every window: equal shares of the batch
      if (b % ranks.world_size() != ranks.rank()) continue;
      share.rows.push_back(t);
    } else {
      if (t % ranks.world_size() != ranks.rank()) continue;
      share.rows.push_back(t / ranks.world_size());
    }
    share.positions.push_back(b);
  }
  return share;
}

void sum_gradients(Collective& ranks, torch::nn::Module& module) {
  if (!ranks.distributed()) return;
  std::vector<torch::Tensor> gradients;
  zero_missing_gradients(module);
  for (torch::Tensor& p : module.parameters()) gradients.push_back(p.mutable_grad());
  ranks.sum(gradients);
}

std::vector<torch::Tensor> state_tensors(torch::nn::Module& module) {
  std::vector<torch::Tensor> out;
  for (const torch::Tensor& p : module.parameters()) out.push_back(p.detach());
  for (const torch::Tensor& b : module.buffers()) out.push_back(b);
  return out;
}

Status check_same_everywhere(Collective& ranks, torch::nn::Module& module, const std::string& what) {
  if (ranks.same_everywhere(state_tensors(module))) return {};
  return general_error("the ranks' " + what + " weights differ (rank " + std::to_string(ranks.rank()) +
                       "): a rank computed something else; was every rank started with the same options?");
}

std::string training_label(const std::string& what, const DistributedOptions& job) {
  if (!job.distributed()) return what;
  char timeout[32];
  std::snprintf(timeout, sizeof timeout, "%g", job.timeout_seconds);
  return what + " as rank " + std::to_string(job.rank) + " of " + std::to_string(job.world_size) +
         " (another rank stopped, or did not answer within the timeout of " + timeout + " s)";
}

}  // namespace bvhtok::torch_support
