#include "thread_group.hpp"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <exception>
#include <thread>

namespace bvhtok::torch_support {

namespace {

constexpr auto kSpin = std::chrono::microseconds(50);  // a rank polls this long before it sleeps

// Rank r's tensor `index` of a sum or broadcast.
const torch::Tensor& tensor_of(const std::vector<const void*>& slots, std::size_t r, std::size_t index) {
  return (*static_cast<const std::vector<torch::Tensor>*>(slots[r]))[index];
}

// Adds the ranks' elements [begin, end) of tensor `index` in rank order and writes the sum to all.
template <class T>
void sum_slice(const std::vector<const void*>& slots, std::size_t index, std::int64_t begin, std::int64_t end) {
  T* __restrict total = static_cast<T*>(tensor_of(slots, 0, index).data_ptr()) + begin;  // rank 0's, then everyone's
  const std::int64_t n = end - begin;
  for (std::size_t r = 1; r < slots.size(); ++r) {
    const T* __restrict add = static_cast<const T*>(tensor_of(slots, r, index).data_ptr()) + begin;
    for (std::int64_t i = 0; i < n; ++i) total[i] += add[i];
  }
  for (std::size_t r = 1; r < slots.size(); ++r) std::copy_n(total, n, static_cast<T*>(tensor_of(slots, r, index).data_ptr()) + begin);
}

}  // namespace

ThreadGroup::ThreadGroup(int world_size) : world_size_(world_size), slots_(static_cast<std::size_t>(world_size)) {}

void ThreadGroup::fail() {
  std::lock_guard<std::mutex> lock(mutex_);
  failed_ = true;
  arrived_all_.notify_all();
}

void ThreadGroup::arrive_and_wait() {
  std::unique_lock<std::mutex> lock(mutex_);
  if (failed_) throw RankGroupFailed();
  const long generation = generation_;
  if (++arrived_ == world_size_) {
    arrived_ = 0;
    ++generation_;
    arrived_all_.notify_all();
    return;
  }
  // The ranks of a step arrive within microseconds of each other on idle cores: poll a little
  // before sleeping, since a wake-up through the kernel costs tens of microseconds on a VM.
  lock.unlock();
  const auto until = std::chrono::steady_clock::now() + kSpin;
  while (generation_ == generation && !failed_ && std::chrono::steady_clock::now() < until) std::this_thread::yield();
  lock.lock();
  arrived_all_.wait(lock, [&] { return generation_ != generation || failed_; });
  if (generation_ == generation) throw RankGroupFailed();
}

void ThreadGroup::sum(int rank, const std::vector<torch::Tensor>& tensors) {
  // Refused before the ranks meet (every rank holds the same types, so all refuse): once they have,
  // a rank that left would leave the others writing into its freed tensors.
  for (const torch::Tensor& t : tensors)
    if (t.scalar_type() != torch::kFloat && t.scalar_type() != torch::kDouble && t.scalar_type() != torch::kLong &&
        t.scalar_type() != torch::kInt)
      throw std::invalid_argument("ThreadGroup::sum: unsupported tensor type");
  slots_[static_cast<std::size_t>(rank)] = &tensors;
  arrive_and_wait();
  for (std::size_t i = 0; i < tensors.size(); ++i) {
    const torch::Tensor& t = tensors[i];
    const std::int64_t n = t.numel(), begin = n * rank / world_size_, end = n * (rank + 1) / world_size_;
    switch (t.scalar_type()) {
      case torch::kFloat: sum_slice<float>(slots_, i, begin, end); break;
      case torch::kDouble: sum_slice<double>(slots_, i, begin, end); break;
      case torch::kLong: sum_slice<std::int64_t>(slots_, i, begin, end); break;
      case torch::kInt: sum_slice<std::int32_t>(slots_, i, begin, end); break;
      default: break;  // refused above
    }
  }
  arrive_and_wait();  // every rank's slices are written before any rank goes on
}

void ThreadGroup::broadcast(int rank, const std::vector<torch::Tensor>& tensors, int root) {
  slots_[static_cast<std::size_t>(rank)] = &tensors;
  arrive_and_wait();
  if (rank != root) {
    torch::NoGradGuard no_grad;
    for (std::size_t i = 0; i < tensors.size(); ++i) tensors[i].copy_(tensor_of(slots_, static_cast<std::size_t>(root), i));
  }
  arrive_and_wait();  // the root's tensors stay unchanged until every rank has copied them
}

void ThreadGroup::meet(int rank, const void* mine, const std::function<void(const std::vector<const void*>& all)>& work) {
  slots_[static_cast<std::size_t>(rank)] = mine;
  arrive_and_wait();
  std::exception_ptr error;  // held until every rank's work is done: another rank may still read this one's slot
  try {
    work(slots_);
  } catch (...) {
    error = std::current_exception();
  }
  arrive_and_wait();  // every rank's work is done before any rank goes on (or frees what its slot points to)
  if (error) std::rethrow_exception(error);
}

}  // namespace bvhtok::torch_support
