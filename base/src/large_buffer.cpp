#include "bvhtok/base/large_buffer.hpp"

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <system_error>
#include <thread>

namespace bvhtok {
inline namespace base {
namespace detail {

void* allocate_huge(std::size_t bytes) {
  const std::size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
  void* p = std::aligned_alloc(kHugePage, rounded);
  if (p == nullptr) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
  ::madvise(p, rounded, MADV_HUGEPAGE);  // advice only: without THP support it is a no-op
#endif
  return p;
}

void free_huge(void* p) { std::free(p); }

}  // namespace detail

void advise_huge_pages(void* data, std::size_t bytes) {
#ifdef MADV_HUGEPAGE
  if (bytes < 2 * detail::kHugePage) return;
  const std::uintptr_t begin = reinterpret_cast<std::uintptr_t>(data), end = begin + bytes;
  const std::uintptr_t first = (begin + detail::kHugePage - 1) / detail::kHugePage * detail::kHugePage;
  const std::uintptr_t last = end / detail::kHugePage * detail::kHugePage;
  if (last > first) ::madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#else
  (void)data;
  (void)bytes;
#endif
}
struct PrefaultAhead::Helper {
  std::atomic<bool> stop{false};
  std::thread thread;
};

PrefaultAhead::PrefaultAhead(void* data, std::size_t bytes) {
#ifdef MADV_POPULATE_WRITE
  constexpr std::size_t kSmallest = std::size_t{8} << 20;
  if (bytes < kSmallest || std::thread::hardware_concurrency() < 2) return;
  helper_ = std::make_unique<Helper>();
  Helper* h = helper_.get();
  const std::uintptr_t page = static_cast<std::uintptr_t>(::sysconf(_SC_PAGESIZE));
  const std::uintptr_t begin = reinterpret_cast<std::uintptr_t>(data) / page * page, end = reinterpret_cast<std::uintptr_t>(data) + bytes;
  try {
    h->thread = std::thread([h, begin, end] {
      for (std::uintptr_t at = begin; at < end && !h->stop.load(std::memory_order_relaxed); at += detail::kHugePage) {
        const std::size_t length = static_cast<std::size_t>(std::min<std::uintptr_t>(detail::kHugePage, end - at));
        if (::madvise(reinterpret_cast<void*>(at), length, MADV_POPULATE_WRITE) != 0) break;  // old kernel, or no memory: the caller's touches fault as usual
      }
    });
  } catch (const std::system_error&) {
    helper_.reset();  // no thread: the caller's touches fault as usual
  }
#else
  (void)data;
  (void)bytes;
#endif
}

PrefaultAhead::~PrefaultAhead() {
  if (!helper_) return;
  helper_->stop.store(true, std::memory_order_relaxed);
  if (helper_->thread.joinable()) helper_->thread.join();
}

}  // namespace base
}  // namespace bvhtok
