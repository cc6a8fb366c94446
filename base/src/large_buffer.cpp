#include "bvhtok/base/large_buffer.hpp"

#include <sys/mman.h>

#include <cstdint>
#include <cstdlib>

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
}  // namespace base
}  // namespace bvhtok
